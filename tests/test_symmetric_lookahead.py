"""The symmetric shooting's look-ahead bisection and its theory-first bracket (issue 24 goal 2: the g - w
critical points).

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


def test_the_kinked_v_bracket_is_bisected_first_inside_the_g_w_critical_range(monkeypatch):
    """1 < w/g < cosh z: the theory (eqopt.families) allows only the kinked V, whose sides leave the downward
    kink at +-theta_w (cos theta_w = g/w), so the symmetric shooting bisects the sign change nearest that middle
    slope first.  At w/g = 2.145, N = 100 the four starts the plain bracket order gave first were an arch at
    the boundary (links 2 and 97 at T ~ 0: Newton's active set cycles) and two loops that cross themselves, and
    the V came from the N/2 solution after the least squares had failed (~3x the time).  Asserted: the answer
    comes from the depth-0 shooting and is the V of the theory - kinked at the middle node, the tip below the
    supports (mirror-symmetric, so at x0/2 to round-off), its sides within 0.1 rad of theta_w (the discrete V at
    N = 100 has tip-link slopes 1.05 rad against theta_w = 1.086: the tip is blunted to the contact distance)."""
    from eqopt.result import Regime
    from eqopt.solve import solve

    n, w = 100, 2.145
    # the shooting itself (the theory's own V, tried before it, answers this point: tests/test_theory_window.py)
    monkeypatch.setattr(cfg, "SHOOTING", dataclasses.replace(cfg.SHOOTING, theory_v_first=False))
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(w), segments=n))
    assert res.regime is Regime.KINKED
    assert res.evidence.start.startswith("Newton from shooting root"), res.evidence.start
    assert list(res.kinks) == [n // 2]
    tip, right = res.nodes[n // 2], res.nodes[n // 2 + 1]
    assert tip[1] < 0.0 and abs(tip[0] - 0.5) < 1e-9
    assert abs(np.arctan2(right[1] - tip[1], right[0] - tip[0]) - np.arccos(1.0 / w)) < 0.1
