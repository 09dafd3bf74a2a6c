"""The theory's non-smooth starts inside the cascade (TheoryStarts) where the theory decides a degenerate family.

References: the pipeline's certificate (eqopt.pipeline.certificate) runs, from each theory candidate, a
restart=False solve whose first contact round is Newton on the pair-free rows from the candidate's nodes - the
computation TheoryStarts runs inside a pairs-free cold cascade.  So the answers with and without the strategy must
be the same states (exact comparisons: the same deterministic Newton on the same rows): g - p at L/x0 = 1.5 inside
Corollary 1's range, p/g = 1.13 (no equilibrium of the discrete model at N = 60: the claim, its certified starts
and message) and p/g = 1.073 at N = 400 (the upward-V candidate converges: the same nodes and tensions as the
certificate's state).
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt.loads import Bridge, Gravity, Wind
from eqopt.options import SolveOptions
from eqopt.result import Status
from eqopt.scene import Scene
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.equations import cascade
from eqopt.solvers.equations import theory_gate
from eqopt.solvers.equations.newton_starts import TheoryStarts


def _scene(load, N):
    return Scene(1.5, (1.0, 0.0), load, segments=N)


def _context(scene, depth=0, pairs=None):
    problem = DiscreteProblem.from_scene(scene)
    return problem, cascade.new_context(problem, SolveOptions(), None, pairs, depth)


@pytest.mark.parametrize("load, depth, pairs, applies", [
    (Gravity(1) - Bridge(1.13), 0, None, True),          # Corollary 1's range: a degenerate family
    (Gravity(1) - Bridge(1.13), 1, None, False),         # the coarse seed's N/2 solve: left as it was
    (Gravity(1) - Bridge(1.13), 0, np.array([[3, 9]]), False),   # a later contact round: other rows
    (Gravity(1) - Bridge(0.6), 0, None, False),          # smooth range
    (Gravity(1) - Wind(1.5), 0, None, False),            # the theory decides kinked, not degenerate
])
def test_theory_starts_apply_only_where_the_theory_decides_a_degenerate_family(load, depth, pairs, applies):
    problem, context = _context(_scene(load, 40), depth, pairs)
    assert (TheoryStarts().applies(problem, context) is None) is applies


def _without_strategy(monkeypatch):
    monkeypatch.setattr(theory_gate, "decides_degenerate", lambda scene: False)


def _solve(scene):
    from eqopt.pipeline.core import solve_discrete
    cascade._BEFORE_COARSE.clear()
    return solve_discrete(scene, SolveOptions(stability=False))


@pytest.mark.slow
def test_claim_is_the_same_with_the_starts_moved_into_the_cascade(monkeypatch):
    import dataclasses
    from eqopt.solvers import settings
    # the searches' claim (the closed-form one after the starts, eqopt.solvers.bridge_claim, needs them run first)
    monkeypatch.setattr(settings, "ZERO_TENSION", dataclasses.replace(settings.ZERO_TENSION, closed_form_claim=False))
    sc = _scene(Gravity(1) - Bridge(1.13), 60)
    fast = _solve(sc)
    assert fast.status is Status.NO_EQUILIBRIUM
    assert set(fast.evidence.theory_starts_failed) == set(fast.evidence.certified_starts) != set()
    with monkeypatch.context() as m:
        _without_strategy(m)
        full = _solve(sc)
    assert full.status is Status.NO_EQUILIBRIUM and not full.evidence.theory_starts_failed
    assert fast.evidence.certified_starts == full.evidence.certified_starts
    assert fast.message == full.message      # the same least squares, and the same starts listed as tried
    assert np.array_equal(fast.nodes, full.nodes) and np.array_equal(fast.tension, full.tension)


@pytest.mark.slow
def test_found_state_is_the_certificates_state(monkeypatch):
    sc = _scene(Gravity(1) - Bridge(1.073), 400)
    fast = _solve(sc)
    with monkeypatch.context() as m:
        _without_strategy(m)
        full = _solve(sc)
    assert fast.status is full.status is Status.SOLVED
    assert fast.evidence.start == full.evidence.start       # the same candidate, the same label
    assert np.array_equal(fast.nodes, full.nodes) and np.array_equal(fast.tension, full.tension)
    assert fast.discrete_regime is full.discrete_regime and np.array_equal(fast.kinks, full.kinks)
