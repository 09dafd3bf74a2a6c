"""A user-defined SlopeLoad through solve, the reference solver and sweep.

* imitating a built-in load, the SlopeLoad has the same lumped forces on taut links (tests/test_slope_load.py),
  so the discrete equilibrium must be the same state: 1e-7 x0 allows for the two solver paths' tolerances
  (equations back-end / nlp or socp for the built-in; both polished to ~1e-12);
* on a load with no built-in equivalent, f_n = cos a - 0.5 cos^3 a, f_t = sin a, the discrete answer must
  converge at second order to the reference ODE solver's smooth solution (theory.smooth_solution, ~1e-10).
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Pressure, Scene, SlopeLoad
from eqopt.theory import smooth_solution

G_MINUS_H = SlopeLoad(lambda a: np.cos(a) - 0.3, lambda a: np.sin(a), name="g - 0.3h by hand")
GRAVITY = SlopeLoad(lambda a: np.cos(a), lambda a: np.sin(a), potential=lambda x, y, a: y, name="gravity by hand")
CUBIC = SlopeLoad(lambda a: np.cos(a) - 0.5 * np.cos(a) ** 3, lambda a: np.sin(a), name="cubic")


@pytest.mark.parametrize("slope,builtin,method", [
    (G_MINUS_H, Gravity(1.0) - Pressure(0.3), "equations"),   # no potential: the equations back-end
    (GRAVITY, Gravity(1.0), "nlp"),                           # with a potential: energy minimisation
])
def test_imitation_solves_to_the_same_shape(slope, builtin, method):
    mine = eqopt.solve(Scene(1.5, (1.0, 0.1), slope, segments=60))
    ref = eqopt.solve(Scene(1.5, (1.0, 0.1), builtin, segments=60))
    assert mine.success and ref.success and mine.method == method
    assert np.max(np.hypot(*(mine.nodes - ref.nodes).T)) < 1e-7
    assert np.max(np.abs(mine.tension - ref.tension)) < 1e-7 * np.max(ref.tension)


def test_load_without_builtin_equivalent_converges_to_the_reference_solver():
    ref = smooth_solution(Scene(1.5, (1.0, 0.2), CUBIC))
    assert ref.ok
    errors = []
    for N in (40, 80):
        res = eqopt.solve(Scene(1.5, (1.0, 0.2), CUBIC, segments=N))
        assert res.success and res.method == "equations"
        s = np.linspace(0.0, 1.5, N + 1)
        x, y, _, _ = ref.evaluate(s)
        errors.append(float(np.max(np.hypot(res.nodes[:, 0] - x, res.nodes[:, 1] - y))))
    assert errors[1] < 1e-3 and 3.0 < errors[0] / errors[1] < 5.0   # O(1/N^2)


def test_sweep_over_a_scene_with_a_slope_load_term():
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0) + 0.2 * CUBIC, segments=30)
    res = eqopt.sweep(scene, "h", [0.0, 0.2, 0.4], directions="up", progress=False)
    assert all(p.ok for p in res.points)
