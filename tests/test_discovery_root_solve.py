"""The search's full solve of a Newton root starts on the root's own active set (``_Search.solve_root``; the
per-state cut of docs/discovery.md "Speed").  References: the route before (the equations back-end from the
root's shape with the pairs within reach, ``_Search.solve_from``) solves the same discrete problem, so both
must reach one equilibrium - two converged solves of one root agree to the solver tolerance (< 1e-8 x0; the
search's SAME_ROOT) - with the same stability claim.  (What the cut saves - the route before's active-set rounds where
the shape holds pairs the probe released - is measured in studies/bench_discover_cuts.py, not timed here.)"""

import numpy as np

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import search
from eqopt.discovery.distance import state_distance
from eqopt.discovery.result import Stable
from eqopt.discovery.search import _Search
from eqopt.discovery.starts import SAME_ROOT, probe_newton, warm_start
from eqopt.options import SolveOptions

OPTS = SolveOptions(stability=True, descend=False, verify=False, restart=False)


def _tent_contact_state():
    """The tent (g - h, h/g = 1.2) at N = 30: a double strand held by self-contact pairs (the default solve)."""
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.2)
    res = eqopt.solve(sc, options=OPTS)
    assert res.success and len(res.warm.pairs()) > 0   # the test needs a contact state
    return sc, res


def _recording(monkeypatch):
    calls = []
    real = search.solve

    def spy(scene, *, options=None, warm_start=None, **kw):
        out = real(scene, options=options, warm_start=warm_start, **kw)
        calls.append((warm_start, out))
        return out
    monkeypatch.setattr(search, "solve", spy)
    return calls


def test_a_probe_root_is_solved_on_its_own_active_set_and_is_the_same_state(monkeypatch):
    sc, res = _tent_contact_state()
    S = _Search(sc, OPTS, None)   # nothing known: Newton's root goes to the full solve
    w = warm_start(sc, res.nodes, "state")
    calls = _recording(monkeypatch)
    got = S.newton(w.nodes, w.tension, "from the state")
    assert got is not None and got.success
    assert len(calls) == 1, "the root start answered: no fallback solve"
    start, _out = calls[0]
    # the root's active set and multipliers handed over (the route before handed the shape's pairs only)
    assert start.warm.active is not None and start.warm.multipliers is not None
    root = probe_newton(sc, w.nodes, w.tension)[0]
    assert {tuple(sorted(map(int, p))) for p in start.warm.pairs()} == \
        {tuple(sorted(map(int, p))) for p in root.pairs}
    monkeypatch.undo()
    before = S.solve_from(root.nodes, root.tension, "the route before", fallback=False)
    assert before.success
    assert state_distance(sc, got.nodes, before.nodes) < SAME_ROOT
    assert Stable.of(got) is Stable.of(before)


def test_a_root_start_that_fails_falls_back_to_the_shapes_pairs(monkeypatch):
    sc, res = _tent_contact_state()
    S = _Search(sc, OPTS, None)
    w = warm_start(sc, res.nodes, "state")
    real = search.solve
    seen = []

    def failing_root_start(scene, *, options=None, warm_start=None, **kw):
        seen.append(warm_start.warm.active is not None)
        out = real(scene, options=options, warm_start=warm_start, **kw)
        if warm_start.warm.active is not None:   # the root start "fails"
            from dataclasses import replace
            return replace(out, status=eqopt.Status.CHECK_FAILED)
        return out
    monkeypatch.setattr(search, "solve", failing_root_start)
    got = S.newton(w.nodes, w.tension, "from the state")
    assert seen == [True, False], "root start first, then the shape's pairs"
    assert got is not None and got.success and S.root_starts == [0, 1]
    assert float(np.max(np.abs(got.nodes - res.nodes))) < SAME_ROOT * sc.x0


def test_the_shift_pass_and_the_hairpins_cap_their_root_solves(monkeypatch):
    # starts.ROOT_SOLVE_ITER (its comment: successes of eight searches took <= 15 iterations, failures 32 - 115):
    # both callers hand the cap to the back-end, and a root that confirms needs far fewer iterations than it
    from types import SimpleNamespace as NS

    from eqopt.discovery import hairpins, shifts
    from eqopt.discovery.starts import ROOT_SOLVE_ITER
    sc, res = _tent_contact_state()
    w = warm_start(sc, res.nodes, "state")
    root = probe_newton(sc, w.nodes, w.tension)
    assert root is not None
    seen = []   # the iteration limit of each solve: both callers certify through shifts.solve_root_start
    real = shifts.solve

    def spy(scene, *, options=None, warm_start=None, **kw):
        out = real(scene, options=options, warm_start=warm_start, **kw)
        seen.append(options.max_iter)
        return out
    monkeypatch.setattr(shifts, "solve", spy)
    out = shifts._solve_root(NS(scene=sc, options=OPTS), root[0], "the state's own root")
    assert out is not None and out.success and out.stats.iterations < ROOT_SOLVE_ITER
    n_shift = len(seen)
    offered = []
    hairpins.offer_support_hairpins(NS(scene=sc, options=OPTS, symmetric=True,
                                       offer=lambda r, name: offered.append(name)))
    assert n_shift == 1 and offered and len(seen) >= 2   # the hairpins' roots went through it too
    assert all(cap == ROOT_SOLVE_ITER < OPTS.max_iter for cap in seen)
