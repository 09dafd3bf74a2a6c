"""The sweep's coarse shadow by Newton (eqopt.continuation.stepper.newton_continued): the N/2 level of a sweep point
from the previous point's N/2 state by Newton on its active set, in place of the warm NLP solve.

The reference is the path it replaces: the NLP warm from the same start, with its polish
(``pipeline.core.solve_discrete``, restart off as the shadow runs it).  Both end at a KKT point of the same discrete
problem; where the polish runs (states with contacts) both end at the polish's Newton tolerance (a relative residual
of NEWTON.tol = 1e-12, or its round-off floor, 64 eps T_max / l^2 ~ 2e-11 nodal loads at N = 50), so the shapes agree
to round-off (measured 1e-16 x0) and 1e-10 x0 is asserted (that residual times a compliance of a few hundred x0 per
nodal load, with a margin for another BLAS's round-off); contact-free answers of IPOPT are kept unpolished when
their residuals are below POLISH_SKIP_RTOL = 1e-9 (pipeline.core._at_newton_accuracy), and then differ from the
Newton state by what that residual allows (measured 2e-10 - 4e-10 x0 on the arch at N = 50), so 1e-7 x0 is asserted
there (the residual 1e-9 times the arch's compliance, a few hundred in x0 per nodal load at these tensions).  Kinks,
contact pairs and the regime must be the same.  Where a contact pair appears during the step (the self-contact state
at h/g 1.0 -> 1.04 gains a fifth pair) Newton on the old active set is refused (the contact loop's clean test finds
an unconstrained close pair) and the caller solves with the NLP.
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt import Disk
from eqopt.continuation.stepper import newton_continued
from eqopt.continuation.sweeps import scene_at
from eqopt.options import SolveOptions
from eqopt.pipeline.core import solve_discrete
from eqopt.result import Status
from eqopt.scene import builtin_scene

TENT = builtin_scene("tent").replace(segments=50)
COLD = SolveOptions(verify=False, stability=False, descend=False)
SHADOW = COLD.replace(restart=False)   # the options CoarseShadow._continued solves with


def _pair(a: float, b: float):
    start = solve_discrete(scene_at(TENT, "h", a), COLD)
    assert start.success
    target = scene_at(TENT, "h", b)
    return start, newton_continued(target, start), solve_discrete(target, SHADOW, warm_start=start)


def _distance(a, b) -> float:
    return float(np.max(np.hypot(*(a.nodes - b.nodes).T))) / TENT.x0


@pytest.mark.parametrize("a, b, tol_x0", [(1.9, 1.94, 1e-7),    # the smooth arch above the up jump
                                          (0.4, 0.44, 1e-7),    # the smooth sag below the self-contact range
                                          (1.0, 1.01, 1e-10),   # self-contact, 4 pairs
                                          (1.6, 1.64, 1e-10)])  # self-contact, 10 pairs
def test_newton_step_is_the_nlp_state(a, b, tol_x0):
    start, newton, nlp = _pair(a, b)
    assert newton is not None, "Newton from the previous coarse state should converge on this step"
    assert newton.status is Status.SOLVED and newton.residuals.ok
    assert nlp.success
    assert _distance(newton, nlp) <= tol_x0
    assert list(newton.kinks) == list(nlp.kinks)
    assert sorted((c.i, c.j) for c in newton.contacts) == sorted((c.i, c.j) for c in nlp.contacts)
    assert newton.regime is nlp.regime
    assert len(start.contacts) == len(newton.contacts)   # the active set carried over (no pair added or dropped)


def test_newton_step_refused_where_a_pair_appears():
    start, newton, nlp = _pair(1.0, 1.04)
    assert nlp.success and len(nlp.contacts) > len(start.contacts)   # the NLP adds a pair on this step
    assert newton is None


def test_newton_step_not_for_obstacles_or_failed_starts():
    start = solve_discrete(scene_at(TENT, "h", 0.4), COLD)
    ground = TENT.replace(obstacles=(Disk((0.5, -5.0), 0.1),))   # far below the string: never touched
    assert newton_continued(scene_at(ground, "h", 0.44), start) is None      # obstacles: the NLP's
    failed = solve_discrete(scene_at(TENT, "h", 0.4), COLD.replace(max_iter=1))
    assert not failed.success
    assert newton_continued(scene_at(TENT, "h", 0.44), failed) is None
