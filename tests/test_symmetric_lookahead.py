"""The symmetric shooting's look-ahead bisection (issue 24 goal 2: the g - w critical points).

``symmetric_search`` bisects each sign change of the half-span miss.  Each halving used to be one shoot of
one midpoint per bracket; the shooting's per-link Python loop costs about as much for one shot as for a few
hundred, so the search now shoots every midpoint the next few halvings can visit at once and replays the
halvings from that table.  The reference is the same search with the look-ahead off
(``SHOOTING.symmetric_lookahead_samples = 1``: one halving per shoot, the old bisection): it must visit the
same points (the same report: sample counts, brackets, best miss) and give the same starts; the starts agree
to round-off only (the shots of a longer array may round differently in the last bit: measured <= 2e-14
in the angles), hence the 1e-10 tolerance, far below the 0.25-link closing threshold the bisection stops at.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from eqopt.loads import Bridge, Gravity, Wind
from eqopt.scene import Scene
from eqopt.solvers import settings as cfg
from eqopt.solvers import symmetric_shooting as ss
from eqopt.solvers.base import DiscreteProblem


def _search(problem, monkeypatch, lookahead=None):
    calls = []
    shoot = ss.shoot

    def counted(*a, **k):
        calls.append(1)
        return shoot(*a, **k)

    with monkeypatch.context() as m:
        m.setattr(ss, "shoot", counted)
        if lookahead is not None:
            m.setattr(cfg, "SHOOTING", dataclasses.replace(cfg.SHOOTING, symmetric_lookahead_samples=lookahead))
        rep = ss.symmetric_search(problem)
    return rep, len(calls)


@pytest.mark.parametrize("load", [Gravity(1) - Wind(2.145), Gravity(1) - Bridge(1.227)],
                         ids=["g-w 2.145 (kinked V)", "g-p 1.227 (zero-tension range)"])
def test_lookahead_bisection_visits_the_points_of_the_plain_bisection_in_fewer_shoots(load, monkeypatch):
    problem = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), load, segments=100))
    plain, plain_calls = _search(problem, monkeypatch, lookahead=1)
    fast, fast_calls = _search(problem, monkeypatch)
    assert fast.describe() == plain.describe()         # same samples, brackets, best miss, start count
    assert len(fast.roots) == len(plain.roots) >= 1
    for (r1, t1), (r2, t2) in zip(fast.roots, plain.roots):
        np.testing.assert_allclose(r1, r2, rtol=0, atol=1e-10)
        np.testing.assert_allclose(t1, t2, rtol=1e-10, atol=1e-10)
    # the bisection's halvings (up to SHOOTING.symmetric_bisect_iter per bracket set) took one shoot each;
    # with the look-ahead at least 4 halvings share one (256 samples over <= 12 brackets: log2(256/12 + 1))
    assert fast_calls <= plain_calls / 2, (fast_calls, plain_calls)
