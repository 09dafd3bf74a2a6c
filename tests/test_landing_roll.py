"""A contact rolling over a support node: the active-set loop's roll rule and the self-contact loop's rolling pairs.

On the tent's curled end the contact with the support node moves one node at a time, (k, N), (k+1, N) ->
(k+1, N), (k+2, N) (the curl unrolling, or rolling on as h/g falls).  Two loops handled that node by node and
paid for it: the active-set loop (the proximal Newton step of the landing's gradient flow) released the pulling
row (k, N), Newton then put node k through the support, the row came back and the loop cycled or stagnated;
the sweep's self-contact loop started each step without the pair (k - 1, N) the contact rolls onto, and its warm
round ran to its iteration cap before the lookahead round added it.  References: counts (rounds, a converged
step), the step's own inequalities (feasible, forces >= 0, no rise of the proximal objective), and the contact
pattern itself (the run shifted by one node).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import eqopt
from eqopt.constraints import ConstraintSet
from eqopt.continuation import stepper
from eqopt.continuation.sweeps import scene_at, sweep
from eqopt.result import Status
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.contact import rolling_pairs
from eqopt.solvers.proximal import ProximalStep
from eqopt.solvers.proximal_newton import ProximalModel, newton_proximal_step

DATA = Path(__file__).parent / "data"


def test_newtons_proximal_step_rolls_a_curl_over_its_support():
    """A proximal step of the landing flow at the tent's down jump near h/g = 0.8 (N = 40; the flow's state
    stored in tests/data/rolling_step_tent40.npz: its shape, tau = 2.43, the constrained pairs and the last
    step's forces, contacts (27, 40), (28, 40), (29, 40)).  The step's minimiser near the start has the run
    rolled on by one node, (28, 40), (29, 40), (30, 40): releasing (27, 40) alone puts node 27 through the
    support (it penetrates, is re-added, and the loop did not converge: Refusal.NOT_CONVERGED before the roll
    rule).  With the rule Newton converges there.  Checked against the step's own conditions: every row of the
    step feasible (links at most l, pairs at least the contact distance, to 1e-9 l: Newton's residual is
    ~1e-12), contact forces >= 0, the proximal objective no higher than at the start (to the 1e-10 relative
    round-off of DESCENT_RTOL), and the support's contacts the start's shifted by one node."""
    d = np.load(DATA / "rolling_step_tent40.npz")
    scene = scene_at(eqopt.builtin_scene("tent").replace(segments=40), "h", float(d["h"]))
    problem = DiscreteProblem.from_scene(scene)
    N, l = problem.N, problem.l
    pairs = {(int(a), int(b)) for a, b in d["pairs"]}
    last = ProximalStep(d["x"], np.zeros(0), d["tension"], d["contacts"], Status.SOLVED, "stored", 0, 0.0)
    st, why = newton_proximal_step(problem, d["x"], float(d["tau"]), pairs, last)
    assert st is not None, why
    cons = ConstraintSet.build(problem, np.array(sorted(pairs)).reshape(-1, 2))
    g = cons.values(st.nodes)
    assert np.all(g[cons.pair_start:cons.pair_stop] > -1e-9 * l)
    assert np.all(np.hypot(*np.diff(st.nodes, axis=0).T) < l * (1 + 1e-9))
    assert np.all(st.contacts[:, 2] >= 0.0) and np.all(st.tension >= 0.0)
    prox = ProximalModel(problem.model, d["x"], l / float(d["tau"]))
    e0 = problem.model.energy(d["x"])
    assert prox.energy(st.nodes) <= e0 + 1e-10 * max(abs(e0), 1.0)
    before = sorted(int(i) for i, j, _f in d["contacts"] if int(j) == N)
    after = sorted(int(i) for i, j, f in st.contacts if int(j) == N and f > 0.0)
    assert before == [27, 28, 29] and after == [k + 1 for k in before]


def test_rolling_pairs_are_the_pairs_past_a_support_runs_ends():
    """A run of two pairs at the support node N, (N-4, N) and (N-3, N) at the contact distance, the node N-5
    1.6 l and N-2 1.5 l from the support (inside CONTACT.lookahead = 2.5 contact distances), a node pair far
    from both supports touching too: the rolling pairs are (N-5, N) and (N-2, N), nothing else (the interior
    contact is the lookahead's business, not a roll over a support); with N-5 beyond the lookahead it is left out."""
    scene = eqopt.builtin_scene("tent").replace(segments=20)
    problem = DiscreteProblem.from_scene(scene)
    N, l = problem.N, problem.l
    x = np.column_stack([np.linspace(0.0, 1.0, N + 1) * N * l, np.zeros(N + 1)])
    s = x[N]
    for k, r, ang in ((N - 4, 1.0, 0.5), (N - 3, 1.0, 1.5), (N - 5, 1.6, 0.0), (N - 2, 1.5, 2.5)):
        x[k] = s + r * l * np.array([np.cos(ang), np.sin(ang)])
    x[8], x[12] = (5.0 * l, 3.0 * l), (5.0 * l, 4.0 * l)
    pairs = {(N - 4, N), (N - 3, N), (8, 12)}
    assert rolling_pairs(problem, x, pairs) == {(N - 5, N), (N - 2, N)}
    x[N - 5] = s + 3.0 * l * np.array([1.0, 0.0])
    assert rolling_pairs(problem, x, pairs) == {(N - 2, N)}


def test_the_sweep_follows_a_curl_rolling_over_its_support_one_contact_round_a_step(monkeypatch):
    """Tent, N = 40, h/g from 2 down to 1.15 in steps of 0.05, ``land=True``: the arch's down jump near 1.45
    lands on the right-end curl (contacts at the support node 40), and the down branch follows it while its
    contact rolls over the support, (29, 40), (30, 40) -> ... -> (27, 40), (28, 40).  Every step from the curl
    is one round of the self-contact loop: the pair the contact rolls onto is constrained from the start
    (before, the step to 1.2 took two rounds: its warm round ran to its iteration cap, 120 iterations, before
    the lookahead round added (27, 40))."""
    rounds = []
    solve = stepper.Stepper._solve

    def counted(self, value, prev, probe=False):
        r = solve(self, value, prev, probe)
        if not probe and prev is not None and any(c.j == 40 for c in prev.contacts):
            rounds.append((value, len(r.evidence.contact_history), sorted(c.i for c in r.contacts if c.j == 40)))
        return r

    monkeypatch.setattr(stepper.Stepper, "_solve", counted)
    tent = eqopt.builtin_scene("tent").replace(segments=40)
    res = sweep(tent, "h", np.linspace(1.15, 2.0, 18), directions="down", land=True, verify=False, progress=False)
    assert all(p.ok for p in res.points) and [la.changed for la in res.landings] == [True]
    assert len(rounds) >= 5, rounds
    assert all(n == 1 for _v, n, _k in rounds), rounds
    firsts = [k[0] for _v, _n, k in rounds if k]
    assert firsts[-1] < firsts[0], rounds     # the contact rolled over the support on the way


@pytest.mark.slow
def test_a_landed_curl_gets_its_coarse_level_from_itself_and_keeps_its_regime():
    """The main job's down jump (tent, N = 100): the arch followed down to h/g = 1.52, the jump to 1.48 landed
    (``landing.land``: the flow to the right-end curl, one contact pair at the support, stable).  Its verdict
    compares N = 100 with N = 50.  The sweep's coarse level for a landed state is the state resampled at N = 50
    with its contact pairs, solved by the NLP (``CoarseShadow.follow(landed=True)``): the N = 50 curl, in
    self-contact at the support, within SHADOW_MATCH of the fine shape, and the verdict is self_contact.  (The
    verdict's own start, Newton from the same resampled shape, did not converge, and its cold N = 50 solve found
    the smooth arch: "the regime changes with N", regime unknown.)"""
    from eqopt.discovery.landing import land
    from eqopt.options import SolveOptions
    from eqopt.verdict import verify
    tent = eqopt.builtin_scene("tent")
    kw = dict(verify=False, stability=False, descend=False)
    arch = eqopt.solve(scene_at(tent, "h", 2.0), **kw)
    for h in np.linspace(2.0, 1.52, 13)[1:]:   # the sweep's down branch: the arch, warm, its branch only
        arch = eqopt.solve(scene_at(tent, "h", h), warm_start=arch, restart=False, **kw)
    assert arch.success and not arch.contacts
    scene = scene_at(tent, "h", 1.48)
    solver = eqopt.solve(scene, warm_start=arch, **kw)
    la = land(scene, arch, solver, value=1.48, direction="down")
    assert la.changed and "right end curled" in la.description and "stable" in la.description
    options = SolveOptions(**kw)
    coarse = stepper.CoarseShadow().follow(la.state, options, 1.48, jump=True, landed=True)
    assert coarse is not None and coarse.scene.segments == 50
    assert coarse.contacts and all(c.j == 50 for c in coarse.contacts)
    v = verify(la.state, options=options.replace(verify=True), coarse=coarse)
    assert v.regime.value == "self_contact", v.note
