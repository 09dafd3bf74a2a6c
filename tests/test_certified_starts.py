"""A claim of no equilibrium records the theory candidates its certificate exhausted; the verdict skips them.

References: the logic of eqopt.pipeline.certificate._exhausted (a restart=True solve from a candidate whose
Newton failed in its first round, on a scene solved by direct rounds only, repeats that Newton and the claim's
own cold cascade), checked on hand-made results; and the end-to-end equivalence on the point issue 24 names
(g - p at p/g = 1.13, L/x0 = 1.5, N = 100: the discrete model has no equilibrium there, the string is
degenerate): the verdict with the skip equals the verdict that re-solves every candidate (regime, confidence,
levels, starts tried, note) - an exact comparison, both runs are the same deterministic computations.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from eqopt import verdict as verdict_module
from eqopt.families import candidate_starts
from eqopt.loads import Bridge, Gravity
from eqopt.options import SolveOptions
from eqopt.pipeline.certificate import confirm_no_equilibrium, start_state
from eqopt.result import Status
from eqopt.scene import Scene


def _scene(N=40, ratio=1.13):
    return Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(ratio), segments=N)


def _result(scene, status, history):
    base = start_state(scene, np.zeros((scene.segments + 1, 2)), np.zeros(scene.segments), "x")
    return replace(base, status=status, evidence=base.evidence.replace(contact_history=tuple(history)))


FAILED_FIRST_ROUND = [{"stage": "direct", "round": 1, "pairs": 0, "iterations": 25, "status": "stagnated"}]


@pytest.mark.parametrize("claim_history, trial_history, exhausted", [
    (FAILED_FIRST_ROUND, FAILED_FIRST_ROUND, True),
    # the trial converged to a crossing state and went on with pairs: a restart=True solve would search further
    (FAILED_FIRST_ROUND, [{"stage": "direct", "round": 1, "pairs": 0, "crossings": 2, "unconstrained_close": 0},
                          {"stage": "direct", "round": 2, "pairs": 2, "status": "stagnated"}], False),
    # the claim came through the pressure continuation: a warm restart=True solve takes other rounds
    (FAILED_FIRST_ROUND + [{"stage": "continuation", "round": 1, "pairs": 0, "status": "stagnated"}],
     FAILED_FIRST_ROUND, False),
])
def test_certificate_marks_only_exhausted_candidates(claim_history, trial_history, exhausted):
    sc = _scene()
    cands = candidate_starts(sc)
    assert cands                                    # g - p inside (1, L/x0): strands + V candidates
    claim = _result(sc, Status.NO_EQUILIBRIUM, claim_history)

    def solve(scene, options, warm):
        assert not options.restart                  # candidates are followed only
        return _result(scene, Status.ITERATION_LIMIT, trial_history)

    out = confirm_no_equilibrium(sc, SolveOptions(), claim, solve)
    assert out.status is Status.NO_EQUILIBRIUM
    assert out.evidence.certified_starts == (tuple(c.name for c in cands) if exhausted else ())
    assert all(c.name in out.message for c in cands)   # the message still names every start tried


def test_verdict_does_not_resolve_certified_candidates(monkeypatch):
    sc = _scene()
    cands = candidate_starts(sc)
    claim = _result(sc, Status.NO_EQUILIBRIUM, FAILED_FIRST_ROUND)
    claim = replace(claim, evidence=claim.evidence.replace(certified_starts=tuple(c.name for c in cands)))

    def no_solve(*a, **k):
        raise AssertionError("a certified candidate was solved again")

    monkeypatch.setattr(verdict_module, "solve_discrete", no_solve)
    tried = []
    assert verdict_module._with_candidates(claim, SolveOptions(), tried) is claim
    assert tried == [f"N={sc.segments}: {c.name}" for c in cands]   # still reported as tried


@pytest.mark.slow
def test_skip_gives_the_verdict_of_the_full_search(monkeypatch):
    from eqopt.solve import solve
    sc = _scene(N=100)
    fast = solve(sc, stability=False)
    assert fast.status is Status.NO_EQUILIBRIUM and fast.evidence.certified_starts
    with monkeypatch.context() as m:   # the previous behaviour: every candidate re-solved with restart=True
        m.setattr(verdict_module, "_with_candidates", _full_search)
        full = solve(sc, stability=False)
    a, b = fast.verdict, full.verdict
    # repr: the levels of a no-equilibrium claim hold NaN tensions (NaN != NaN)
    assert repr((a.regime, a.confidence, a.levels, a.starts_tried, a.note, a.certificate)) == \
        repr((b.regime, b.confidence, b.levels, b.starts_tried, b.note, b.certificate))


def _full_search(result, opts, tried):
    result = verdict_module._repair(result, opts, tried)
    if verdict_module._usable(result):
        return result
    for cand in candidate_starts(result.scene):
        tried.append(f"N={result.scene.segments}: {cand.name}")
        trial = verdict_module.solve_discrete(result.scene, opts,
                                              warm_start=verdict_module._candidate_equilibrium(result.scene, cand))
        trial = verdict_module._repair(trial, opts, tried)
        if verdict_module._usable(trial):
            return replace(trial, evidence=trial.evidence.replace(start=trial.evidence.start or cand.name))
    return result


def _strip_times(lines):
    import re
    return [re.sub(r"\(\d+ ms\)", "", s) for s in lines]


@pytest.mark.slow
def test_cascade_resumes_at_the_coarse_seed_with_the_same_answer(monkeypatch):
    # the verdict's N/2 level of a claim repeats the coarse seed's own N/2 solve up to CoarseSeed; resuming there
    # from the stored state must give what the full cascade gives (same deterministic computations)
    import dataclasses
    from eqopt.solvers import settings
    # the searches' cascade (the closed-form claim of eqopt.solvers.bridge_claim would answer before the seed)
    monkeypatch.setattr(settings, "ZERO_TENSION", dataclasses.replace(settings.ZERO_TENSION, closed_form_claim=False))
    from eqopt.solvers.base import DiscreteProblem
    from eqopt.solvers.equations import cascade
    problem = DiscreteProblem.from_scene(_scene(N=50))     # no equilibrium at N = 50: every strategy runs
    opts = SolveOptions()
    cascade._BEFORE_COARSE.clear()
    full = cascade.solve_problem(problem, opts)   # depth 0: runs everything, stores only its own N/2 = 25 solve
    assert all(k[1] != problem.N for k in cascade._BEFORE_COARSE)
    assert full.status is Status.NO_EQUILIBRIUM
    cascade.solve_problem(problem, opts, depth=1)                # the coarse seed's solve: stores its state
    key = next(k for k in cascade._BEFORE_COARSE if k[1] == problem.N)
    cascade._BEFORE_COARSE[key][0]["tried"].append("<stored>")    # shows that the solve below resumed
    resumed = cascade.solve_problem(problem, opts)
    assert "<stored>" in resumed.evidence.attempts
    resumed = resumed.with_(evidence=resumed.evidence.replace(
        attempts=tuple(a for a in resumed.evidence.attempts if a != "<stored>")))
    assert resumed.status is full.status and resumed.message == full.message
    assert np.array_equal(resumed.nodes, full.nodes) and np.array_equal(resumed.tension, full.tension)
    # TheoryStarts runs at depth 0 only: the resumed solve takes the depth-1 state, which never ran it (its claim's
    # certificate in the pipeline runs that Newton instead, eqopt.pipeline.certificate); the rest is the same
    theory = [a for a in full.evidence.attempts if a.startswith("Newton from the theory's")]
    assert len(theory) == 2 and full.evidence.theory_starts_failed and not resumed.evidence.theory_starts_failed
    assert _strip_times(resumed.evidence.attempts) == _strip_times([a for a in full.evidence.attempts
                                                                      if a not in theory])
    cascade._BEFORE_COARSE.clear()


# N = 200 in the slow set (the same claim refuted at the finer resolution, where every start of the equations
# back-end fails first: most of the test's ~1 s of CPU); N = 20, the other failing resolution, by default
@pytest.mark.parametrize("N", [20, pytest.param(200, marks=pytest.mark.slow)])
def test_the_continuum_smooth_state_refutes_a_false_claim(N):
    # found by the fuzz pass (seed 20261226): g - 2.3754 p, L = 2.19053, supports (0, 0) and (1, -0.446769).  The
    # continuum has a smooth tension-positive arch there (eqopt.theory.smooth_solution: min T 0.043, one
    # collocation step) and N = 50 and 100 solve it; at N = 20 and 200 every start of the equations back-end failed
    # and the default claimed no equilibrium.  Before the claim stands the continuum state sampled at the nodes is
    # a start: SOLVED, the independent check passed, and the state is the continuum curve to the lumping's O(l^2)
    # (measured 0.81 l^2 at N = 20, 0.84 l^2 at N = 200, x0 = 1; bound 2 l^2).
    import eqopt
    from eqopt.pipeline.certificate import SMOOTH_START
    from eqopt.theory import smooth_solution
    sc = Scene(2.19053, (1.0, -0.446769), Gravity(1) - Bridge(2.3754), segments=N)
    r = eqopt.solve(sc)
    assert r.status is Status.SOLVED and r.residuals.ok, r.message
    assert r.evidence.start == SMOOTH_START
    sol = smooth_solution(sc)
    x, y = sol.evaluate(np.linspace(0.0, sc.length, N + 1))[:2]
    assert np.max(np.hypot(x - r.nodes[:, 0], y - r.nodes[:, 1])) < 2 * sc.link_length ** 2


def test_no_smooth_start_inside_the_critical_range():
    # the start is only built where a short homotopy finds a smooth T > 0 state: inside g - p's critical range
    # (the degenerate family at p/g = 1.13, L/x0 = 1.5) there is none
    from eqopt.pipeline.certificate import smooth_start
    assert smooth_start(_scene(40, 1.13)) is None
