"""The engines behind theory.smooth_solution (closed forms, collocation) against scipy's solve_ivp.

Independent check used throughout: take the solution's start values alpha(0), T(0), integrate the
paper's ODEs (eqs. 2-5, written out here) with scipy's DOP853 at rtol 1e-12 from (0, 0) over the
length L, and compare the end point with the support (x0, y0) and the end values with the
solution's alpha(L), T(L).  The end point reached by an exact start is within ~1e-11 of the
support, and the shot amplifies a start error e by at most ~1e3 for these taut-to-moderate
curves, so END_ATOL = 1e-8 catches any solution off by more than ~1e-11 at its start.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from eqopt import Bridge, Gravity, Pressure, Scene, SlopeLoad, Weight, Wind
from eqopt.theory import chebyshev as cheb
from eqopt.theory import smooth_solution

END_ATOL = 1e-8


def _shoot(fn, ft, sol, length):
    """End (x, y, alpha, T) of the IVP from the solution's start values (scipy only)."""
    def rhs(s, z):
        return [fn(z[0], s / length) / z[1], ft(z[0], s / length), math.cos(z[0]), math.sin(z[0])]

    out = solve_ivp(rhs, (0.0, length), [sol.end_slopes[0], sol.end_tensions[0], 0.0, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-14)
    return out.y[2, -1], out.y[3, -1], out.y[0, -1], out.y[1, -1]


def _classical(g=0.0, p=0.0, w=0.0, h=0.0):
    fn = lambda a, sg: g * math.cos(a) + (p + w) * math.cos(a) * abs(math.cos(a)) + h  # noqa: E731
    ft = lambda a, sg: g * math.sin(a) + p * abs(math.cos(a)) * math.sin(a)  # noqa: E731
    return fn, ft


CASES = [
    # (load, coefficients for the scipy ODE, span, L, expected engine)
    (Gravity(1.0), dict(g=1.0), (1.0, 0.4), 1.8, "closed form"),
    (Bridge(2.0), dict(p=2.0), (1.0, -0.3), 1.5, "closed form"),
    (Pressure(0.7), dict(h=0.7), (1.0, 0.5), 2.0, "closed form"),
    (Gravity(1.0) - Wind(0.5), dict(g=1.0, w=-0.5), (1.0, 0.3), 1.6, "closed form"),
    (Wind(1.0), dict(w=1.0), (1.0, -0.2), 1.4, "closed form"),
    (Gravity(1.0) - Pressure(0.6), dict(g=1.0, h=-0.6), (1.0, 0.0), 1.5, "collocation"),
    (Gravity(1.0) - Pressure(0.3), dict(g=1.0, h=-0.3), (1.0, 0.5), 1.7, "collocation"),
    (Gravity(1.0) - Bridge(0.5), dict(g=1.0, p=-0.5), (1.0, 0.2), 1.5, "collocation"),
    (Gravity(1.0) + Bridge(0.5) - Wind(0.3) + Pressure(0.2), dict(g=1.0, p=0.5, w=-0.3, h=0.2), (1.0, -0.4),
     1.6, "collocation"),
]


@pytest.mark.parametrize("load, coef, span, length, engine", CASES)
def test_solution_solves_the_ivp(load, coef, span, length, engine):
    sol = smooth_solution(Scene(length, span, load))
    assert sol.ok, sol.message
    assert sol.method == engine
    x, y, a, t = _shoot(*_classical(**coef), sol, length)
    assert x == pytest.approx(span[0], abs=END_ATOL) and y == pytest.approx(span[1], abs=END_ATOL)
    assert a == pytest.approx(sol.end_slopes[1], abs=END_ATOL)
    assert t == pytest.approx(sol.end_tensions[1], abs=END_ATOL * max(1.0, abs(t)))
    # evaluate() is the same curve as the samples
    xe, ye, _, _ = sol.evaluate(sol.s[::100])
    assert np.allclose(xe, sol.x[::100], atol=1e-13) and np.allclose(ye, sol.y[::100], atol=1e-13)


def test_non_uniform_weight_on_sloped_supports_solves_the_ivp():
    load = Weight(lambda s: 1.0 + 0.8 * np.sin(3.0 * s)) - Pressure(0.3)
    sol = smooth_solution(Scene(1.6, (1.0, 0.3), load))
    assert sol.ok and sol.method == "collocation"
    fn = lambda a, sg: (1.0 + 0.8 * math.sin(3.0 * sg)) * math.cos(a) - 0.3  # noqa: E731
    ft = lambda a, sg: (1.0 + 0.8 * math.sin(3.0 * sg)) * math.sin(a)  # noqa: E731
    x, y, a, t = _shoot(fn, ft, sol, 1.6)
    assert x == pytest.approx(1.0, abs=END_ATOL) and y == pytest.approx(0.3, abs=END_ATOL)
    assert t == pytest.approx(sol.end_tensions[1], abs=END_ATOL)


def _cubic_load():
    """A load with no built-in equivalent: f_n = cos a - 0.5 cos^3 a, f_t = sin a (read only via f_n/f_t)."""
    return SlopeLoad(lambda a: np.cos(a) - 0.5 * np.cos(a) ** 3, lambda a: np.sin(a), name="cubic")


def _gravity_lookalike():
    """Gravity g = 2 written as a user load: the closed form must be recognised from f_n, f_t alone."""
    return SlopeLoad(lambda a: 2.0 * np.cos(a), lambda a: 2.0 * np.sin(a), name="gravity look-alike")


def test_general_load_uses_only_fn_ft():
    load = _cubic_load()
    sol = smooth_solution(Scene(1.5, (1.0, 0.2), load))
    assert sol.ok and sol.method == "collocation"
    fn = lambda a, sg: math.cos(a) - 0.5 * math.cos(a) ** 3  # noqa: E731
    ft = lambda a, sg: math.sin(a)  # noqa: E731
    x, y, a, t = _shoot(fn, ft, sol, 1.5)
    assert x == pytest.approx(1.0, abs=END_ATOL) and y == pytest.approx(0.2, abs=END_ATOL)


def test_classical_structure_recognised_from_fn_ft():
    ref = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(2.0)))
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), _gravity_lookalike()))
    assert sol.method == "closed form"
    assert sol.end_tensions[0] == pytest.approx(ref.end_tensions[0], rel=1e-14)


def test_integration_matrix_exact_for_polynomials():
    # int_0^s of a degree-n polynomial is exact (to rounding) on n + 1 Lobatto points
    n, length = 12, 1.7
    s = cheb.nodes(n, length)
    coef = np.arange(1, n + 1) * 0.1
    f = np.polyval(coef, s)
    F = np.polyval(np.polyint(coef), s)
    assert np.max(np.abs(cheb.integration_matrix(n, length) @ f - F)) < 1e-12


def test_continuum_equilibrium_samples_the_catenary():
    # nodes at equal arc length on the closed-form catenary y = a (cosh((x - 1/2)/a) - cosh(1/(2a))),
    # a = x0/(2z); link-midpoint tension g a cosh((x_mid - 1/2)/a) (tests/reference closed forms)
    from eqopt.theory import continuum_equilibrium
    from reference import catenary_z
    r = 1.5
    z = catenary_z(r)
    a = 1.0 / (2 * z)
    eq = continuum_equilibrium(Scene(r, (1.0, 0.0), Gravity(1.0), segments=40))
    assert eq.ok and eq.nodes.shape == (41, 2) and eq.tensions.shape == (40,)
    x, y = eq.nodes.T
    assert np.allclose(y, a * (np.cosh((x - 0.5) / a) - math.cosh(0.5 / a)), atol=1e-12)
    seg = np.hypot(*np.diff(eq.nodes, axis=0).T)  # chords of equal arcs: shorter than L/N, all alike by symmetry
    assert np.all(seg < r / 40) and np.allclose(seg, seg[::-1], atol=1e-12)
    s_mid = (np.arange(40) + 0.5) * r / 40  # arc length from the left support -> x via asinh
    x_mid = 0.5 + a * np.arcsinh((s_mid - r / 2) / a)
    assert np.allclose(eq.tensions, a * np.cosh((x_mid - 0.5) / a), rtol=1e-12)


def test_continuum_equilibrium_reports_obstacles_and_bad_samples():
    from eqopt import Ground
    from eqopt.theory import continuum_equilibrium
    from eqopt import Pressure  # a ground is covered for gravity alone (tests/test_continuum_ground.py)
    eq = continuum_equilibrium(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(0.3), ground=Ground(-0.1)))
    assert not eq.ok and "ground line" in eq.message
    with pytest.raises(ValueError, match="samples"):
        continuum_equilibrium(Scene(1.5, (1.0, 0.0), Gravity(1.0)), samples=1)


@pytest.mark.slow
def test_shooting_fallback_for_a_kinked_load_past_vertical():
    # bridge + pressure curled past vertical: f_t = p |cos a| sin a has a kink at a = +-pi/2, the
    # collocation cannot resolve it spectrally and the shooting fallback takes over (~2-6 s)
    sol = smooth_solution(Scene(3.0, (1.0, 0.0), Bridge(1.0) + Pressure(0.5)))
    assert sol.ok and sol.method == "shooting"
    assert abs(sol.end_slopes[1]) > math.pi / 2
    x, y, a, t = _shoot(*_classical(p=1.0, h=0.5), sol, 3.0)
    assert x == pytest.approx(1.0, abs=END_ATOL) and y == pytest.approx(0.0, abs=END_ATOL)


def test_ill_conditioned_bifurcation_point_is_reported():
    # g - h at h/g = L/x0: the symmetric arch has horizontal end tangents (alpha = +-pi) and the BVP's
    # linearisation is singular (asymmetric windows branch off, see tests/test_exact_ranges_independent):
    # the result must say that it is less accurate; an ordinary case must not
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(1.5)))
    assert sol.ok and "ill-conditioned" in sol.message
    assert abs(abs(sol.end_slopes[0]) - math.pi) < 1e-3
    assert "ill-conditioned" not in smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(1.4))).message
