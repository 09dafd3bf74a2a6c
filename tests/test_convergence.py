"""Convergence order in N: the discrete equilibrium converges to the smooth one as O(1/N^2).

Errors: nodes against the continuum curve at the same arc length s_i = i L / N
(max over nodes), tensions at link midpoints against T((j + 1/2) L / N) (max over
links, relative to max T).  The log-log slope is fitted over N = 25, 50, 100, 200,
400.  Measured slopes are 2.00 +- 0.01 for the catenary; the window 1.8 < slope < 2.3
accepts the pre-asymptotic bend at N = 25 (about 1%) and rejects first-order
convergence (slope 1, e.g. a tension read at the link's end instead of its midpoint,
or a lumped load that is off by half a link) as well as any solver error floor
(a floor would flatten the fit well below 1.8 at N = 400, where the discretisation
error is ~1e-6 and an un-polished interior-point error ~1e-5).
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Pressure, Scene, Weight

from cases import CASES, catenary, catenary_positions, shoot_smooth, shoot_smooth_solution
from kkt import assert_kkt

NS = (25, 50, 100, 200, 400)
SLOPE_WINDOW = (1.8, 2.3)


def _slope(errors) -> float:
    return -float(np.polyfit(np.log(NS), np.log(errors), 1)[0])


def _errors(scene_of_n, method, pos_ref, t_ref):
    ep, et = [], []
    for N in NS:
        res = eqopt.solve(scene_of_n(N), method=method)
        assert res.success, res.message
        assert_kkt(res)
        L = res.scene.length
        s_nodes = np.linspace(0.0, L, N + 1)
        s_mid = (np.arange(N) + 0.5) * L / N
        ep.append(np.max(np.hypot(*(res.nodes - pos_ref(s_nodes)).T)))
        Tr = t_ref(s_mid)
        et.append(np.max(np.abs(res.tension - Tr)) / np.max(Tr))
    return np.array(ep), np.array(et)


@pytest.mark.parametrize("y0", [0.0, 0.4], ids=["symmetric", "asymmetric"])
def test_catenary_order_two(y0):
    L = 1.5
    cat = catenary(L, 1.0, y0)
    ep, et = _errors(lambda N: Scene(L, (1.0, y0), Gravity(1.0), segments=N), "socp",
                     lambda s: catenary_positions(cat, s), cat.tension)
    for name, err in (("positions", ep), ("tensions", et)):
        slope = _slope(err)
        assert SLOPE_WINDOW[0] < slope < SLOPE_WINDOW[1], f"{name}: slope {slope:.3f}, errors {err}"
    # the errors are the discretisation floor, not a solver floor: 400 links -> ~2e-6
    assert ep[-1] < 1e-5 and et[-1] < 1e-5


def _shoot_refs(scene):
    sol = shoot_smooth_solution(scene)
    return (lambda s: sol.sol(s)[:2].T), (lambda s: sol.sol(s)[3])


def test_non_uniform_weight_order_two():
    """Weight g(s) = 1 + 2 s/L against the shooting ODE solve (tests/cases.py)."""
    scene_of_n = lambda N: Scene(1.5, (1.0, 0.2), Weight(lambda s: 1.0 + 2.0 * s), segments=N)  # noqa: E731
    pos_ref, t_ref = _shoot_refs(scene_of_n(10))
    ep, et = _errors(scene_of_n, "socp", pos_ref, t_ref)
    assert SLOPE_WINDOW[0] < _slope(ep) < SLOPE_WINDOW[1], ep
    assert SLOPE_WINDOW[0] < _slope(et) < SLOPE_WINDOW[1], et


def test_gravity_against_pressure_order_two_nlp():
    """g - h with h/g = 0.3 (non-convex: method nlp) against the shooting ODE solve."""
    import eqopt.solvers.nlp  # noqa: F401 - ships with eqopt; a missing back-end must fail, not skip
    scene_of_n = lambda N: Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(0.3), segments=N)  # noqa: E731
    pos_ref, t_ref = _shoot_refs(scene_of_n(10))
    ep, et = _errors(scene_of_n, "nlp", pos_ref, t_ref)
    assert SLOPE_WINDOW[0] < _slope(ep) < SLOPE_WINDOW[1], ep
    assert SLOPE_WINDOW[0] < _slope(et) < SLOPE_WINDOW[1], et


@pytest.mark.parametrize("case", [c for c in CASES if "gravity-pressure" in c.tags or "weight" in c.tags],
                         ids=lambda c: c.id)
def test_shooting_reference_agrees_with_theory_smooth_solver(case):
    """The tests' own shooting solve (tests/cases.py) and eqopt.theory.smooth_solution are written
    independently; both integrate to ~1e-12, so their end slopes and tensions must agree to 1e-8."""
    from eqopt.theory import smooth_solution
    scene = case.scene(50)
    ours = shoot_smooth(scene)
    theirs = smooth_solution(scene)
    assert theirs.ok, theirs.message
    assert abs(theirs.end_slopes[0] - ours["alpha0"]) < 1e-8
    assert abs(theirs.end_slopes[1] - ours["alpha1"]) < 1e-8
    assert abs(theirs.end_tensions[0] - ours["T0"]) < 1e-8 * ours["T0"]
    assert abs(theirs.end_tensions[1] - ours["T1"]) < 1e-8 * ours["T0"]
