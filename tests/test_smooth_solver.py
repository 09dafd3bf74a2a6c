"""Reference smooth solver against closed forms and its refusal of inadmissible solutions."""

import math

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, Scene, Weight, Wind
from eqopt.theory import SmoothSolveError, SolveStatus, catenary_parameter, smooth_solution
from reference import catenary, circular_arc, parabola

#: Closed forms vs the shooting solver (DOP853 rtol 1e-12, boundary residual 1e-10):
#: observed agreement ~1e-12; 1e-8 relative is the accuracy the brief asks for.
CLOSED_FORM_RTOL = 1e-8
#: Mirror symmetry of level-support solutions holds to the integration accuracy.
SYMMETRY_ATOL = 1e-9

RATIOS = (1.2, 1.5, 2.5)


@pytest.mark.parametrize("ratio", RATIOS)
def test_catenary_matches_closed_form(ratio):
    # reference: tests/reference.catenary (sinh z / z = L/x0, a = x0/(2z)), independent of eqopt
    ref = catenary(ratio, g=2.0)
    sol = smooth_solution(Scene(ratio, (1.0, 0.0), Gravity(2.0)))
    assert sol.status is SolveStatus.SOLVED, sol.message
    assert sol.sag == pytest.approx(ref.sag, rel=CLOSED_FORM_RTOL)
    assert -sol.end_slopes[0] == pytest.approx(ref.end_slope, rel=CLOSED_FORM_RTOL)
    assert sol.end_slopes[1] == pytest.approx(ref.end_slope, rel=CLOSED_FORM_RTOL)
    assert sol.end_tensions[0] == pytest.approx(ref.end_tension, rel=CLOSED_FORM_RTOL)
    assert sol.end_tensions[1] == pytest.approx(ref.end_tension, rel=CLOSED_FORM_RTOL)


@pytest.mark.parametrize("ratio", RATIOS)
def test_bridge_load_gives_parabola(ratio):
    # reference: tests/reference.parabola (y'' = p/H, length integral in closed form)
    ref = parabola(ratio, p=1.5)
    sol = smooth_solution(Scene(ratio, (1.0, 0.0), Bridge(1.5)))
    assert sol.ok, sol.message
    assert sol.sag == pytest.approx(ref.sag, rel=CLOSED_FORM_RTOL)
    assert sol.end_slopes[1] == pytest.approx(ref.end_slope, rel=CLOSED_FORM_RTOL)
    assert sol.end_tensions[1] == pytest.approx(ref.end_tension, rel=CLOSED_FORM_RTOL)
    x, y, _, _ = sol.evaluate(np.linspace(0, ratio, 7))
    k = math.tan(ref.end_slope)
    assert np.allclose(y, k * x * (x - 1.0), atol=1e-9)  # the shape is the parabola itself


@pytest.mark.parametrize("ratio", (1.2, 1.5, 3.0))
def test_pressure_gives_circular_arc(ratio):
    # reference: tests/reference.circular_arc (sin phi / phi = x0/L); ratio 3 curls past vertical
    ref = circular_arc(ratio, h=0.7)
    sol = smooth_solution(Scene(ratio, (1.0, 0.0), Pressure(0.7)))
    assert sol.ok, sol.message
    assert sol.sag == pytest.approx(ref.sag, rel=CLOSED_FORM_RTOL)
    assert sol.end_slopes[1] == pytest.approx(ref.end_slope, rel=CLOSED_FORM_RTOL)
    assert sol.end_tensions[0] == pytest.approx(ref.end_tension, rel=CLOSED_FORM_RTOL)
    assert np.ptp(sol.T) < 1e-9  # f_t = 0: constant tension


def test_upward_pressure_gives_mirrored_arc():
    ref = circular_arc(1.5, h=1.0)
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Pressure(-1.0)))
    assert sol.ok and sol.branch.value == "arch"
    assert sol.rise == pytest.approx(ref.sag, rel=CLOSED_FORM_RTOL)


def test_wind_alone_is_catenary_with_constant_tension():
    # paper eq. (wind): same shape as the catenary, |T| constant (f_t = 0)
    ref = catenary(1.5)
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Wind(1.0)))
    assert sol.ok
    assert sol.sag == pytest.approx(ref.sag, rel=CLOSED_FORM_RTOL)
    assert np.ptp(sol.T) < 1e-9


def test_gravity_minus_wind_below_one_is_the_same_catenary():
    # ranges docstring: y = K sec(a) + C for any w/g; T = K g (sec a - w/g)
    ref = catenary(1.5)
    lam = 0.6
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Wind(lam)))
    assert sol.ok
    assert sol.sag == pytest.approx(ref.sag, rel=CLOSED_FORM_RTOL)
    a = ref.end_tension / math.cosh(catenary_parameter(1.5))  # a = x0/(2z), g = 1
    assert sol.end_tensions[1] == pytest.approx(a * (1.0 / math.cos(ref.end_slope) - lam), rel=CLOSED_FORM_RTOL)


def test_gravity_minus_wind_just_above_exact_range_is_inverted_catenary():
    # exact range upper end cosh z: just above, the inverted catenary with T = |K| g (lam - sec a) > 0
    ratio = 1.5
    z = catenary_parameter(ratio)
    lam = math.cosh(z) * 1.05
    a = 1.0 / (2.0 * z)
    sol = smooth_solution(Scene(ratio, (1.0, 0.0), Gravity(1.0) - Wind(lam)))
    assert sol.ok, sol.message
    assert sol.rise == pytest.approx(a * (math.cosh(z) - 1.0), rel=CLOSED_FORM_RTOL)
    assert sol.end_tensions[0] == pytest.approx(a * (lam - math.cosh(z)), rel=1e-7)


def test_gravity_minus_bridge_sag_and_arch():
    # g - p: sag for p/g < 1, arch for p/g > L/x0 (Corollary 1 exact); H = T cos a is constant
    for lam, branch in ((0.5, "sag"), (2.0, "arch")):
        sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Bridge(lam)))
        assert sol.ok, sol.message
        assert sol.branch.value == branch
        H = sol.T * np.cos(sol.alpha)
        assert np.ptp(H) < 1e-9 * H.mean()


def test_gravity_minus_pressure_sag_below_x0_over_L():
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(0.6)))
    assert sol.ok and sol.branch.value == "sag"
    # T - g y = const (f_t = g sin a)
    assert np.ptp(sol.T - sol.y) < 1e-9


def test_asymmetric_supports_catenary():
    # catenary through (0,0), (1, 0.5), L = 2: sqrt(L^2 - y0^2) = 2 a sinh(x0/(2a)), H = g a constant
    sol = smooth_solution(Scene(2.0, (1.0, 0.5), Gravity(1.0)))
    assert sol.ok
    z = 0.0
    from reference import catenary_z
    z = catenary_z(math.sqrt(4.0 - 0.25))
    a = 1.0 / (2.0 * z)
    H = sol.T * np.cos(sol.alpha)
    assert H.mean() == pytest.approx(a, rel=CLOSED_FORM_RTOL)
    assert sol.x[-1] == pytest.approx(1.0, abs=1e-10) and sol.y[-1] == pytest.approx(0.5, abs=1e-10)


def test_non_uniform_weight_is_solved_and_mirror_consistent():
    # g(s) = 1 + s/L; mirrored problem g = 2 - s/L must give the reversed curve
    w = Weight(lambda s: 1.0 + s)
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), w))
    mir = smooth_solution(Scene(1.5, (1.0, 0.0), Weight(lambda s: 2.0 - s)))
    assert sol.ok and mir.ok
    assert sol.end_tensions[0] == pytest.approx(mir.end_tensions[1], abs=SYMMETRY_ATOL)
    assert sol.end_slopes[0] == pytest.approx(-mir.end_slopes[1], abs=SYMMETRY_ATOL)
    assert sol.end_tensions[1] > sol.end_tensions[0]  # heavier end carries more
    # vertical force balance: T sin a at the ends carries the total weight int g ds = 1.5 L
    total = sol.T[-1] * math.sin(sol.alpha[-1]) - sol.T[0] * math.sin(sol.alpha[0])
    assert total == pytest.approx(1.5 * 1.5, rel=1e-9)


def test_refuses_compressed_arch():
    # gravity on the arch branch: a converged solution with T < 0 everywhere
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0)), branch="arch")
    assert sol.status is SolveStatus.NONPOSITIVE_TENSION
    assert sol.min_tension < 0
    with pytest.raises(SmoothSolveError):
        smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0)), branch="arch", throw=True)


def test_refuses_self_intersecting_solution():
    # g - h at h/g = 0.8 (inside Corollary 3): the paper says smooth solutions must self-intersect.
    # A one-sided shot from the catenary guess once converged to such a curve (ends curled through
    # ~320 degrees, crossing); its end values, rounded, serve as the initial guess here.
    guess = (-0.70, 0.54, -5.58, 0.54)
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(0.8)), initial=guess)
    assert sol.status is SolveStatus.SELF_INTERSECTING, sol.message
    assert "critical length" in sol.message


def test_critical_direction_is_not_converged():
    # g - h at h/g = 1: alpha_0 = 0 is a (double) critical root; no smooth solution
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(1.0)))
    assert sol.status is SolveStatus.NOT_CONVERGED


def test_weight_profile_with_corners_is_resolved_and_the_lumped_string_converges_to_it():
    """A weight profile given as samples, Weight([1, 3, 1, 2]), is linearly interpolated: corners at
    s = L/3 and 2L/3.  The collocation elements end there (Load.sigma_kinks), so the solution is found
    (before, element halving across the corners took 6.6 s).  The independent reference is the discrete
    model itself, whose nodes converge to the continuum at O(l^2): the largest node distance from the
    smooth curve falls by 4 per halving of the link length (measured 4.00, 4.00; a wrong continuum answer
    would leave a floor), and is 1.3e-6 x0 at N = 600."""
    from eqopt import solve

    load = Weight([1.0, 3.0, 1.0, 2.0])
    sol = smooth_solution(Scene(1.5, (1.0, 0.0), load, segments=100))
    assert sol.status is SolveStatus.SOLVED and sol.method == "collocation"
    assert load.sigma_kinks == pytest.approx((1 / 3, 2 / 3))
    dist = []
    for n in (150, 300, 600):
        r = solve(Scene(1.5, (1.0, 0.0), load, segments=n))
        x, y, _, _ = sol.evaluate(np.linspace(0.0, 1.5, n + 1))
        dist.append(float(np.max(np.hypot(r.nodes[:, 0] - x, r.nodes[:, 1] - y))))
    assert dist[0] / dist[1] == pytest.approx(4.0, rel=0.02) and dist[1] / dist[2] == pytest.approx(4.0, rel=0.02)
    assert dist[2] < 2e-6
