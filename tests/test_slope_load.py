"""The user-defined SlopeLoad: against the built-in terms it can imitate, and on a load with no
built-in equivalent whose critical roots are derived by hand below.

Reference values: closed forms (the built-in terms' exact quadratic roots, arccos values,
Theorem 1's L_crit = x_bar_0 / cos(delta / 2) evaluated by hand).  Tolerances: simple roots
are refined by brentq to machine precision (1e-12 leaves room for the arccos rounding
near c = +-1); a tangential (double) root is located by minimising |f_n|, which resolves
alpha only to ~sqrt(eps) ~ 1e-8 because f_n is quadratic there (1e-7).  Discrete forces of
an imitation equal the built-in lumping exactly on taut links (|d_j| = l), up to rounding
of the trigonometric evaluation (1e-12 relative).
"""

import math
import pickle

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, SlopeLoad, Wind
from eqopt.discrete import LoadModel
from eqopt.theory import critical_length, critical_roots, relevant_roots

cos, sin, aabs = np.cos, np.sin, np.abs


def slope_gravity(g):
    return SlopeLoad(lambda a: g * cos(a), lambda a: g * sin(a), name="gravity by hand")


def slope_bridge(p):
    return SlopeLoad(lambda a: p * cos(a) * aabs(cos(a)), lambda a: p * aabs(cos(a)) * sin(a), name="bridge by hand")


def slope_wind(w):
    return SlopeLoad(lambda a: w * cos(a) * aabs(cos(a)), lambda a: 0.0 * a, name="wind by hand")


def slope_pressure(h):
    return SlopeLoad(lambda a: h + 0.0 * a, lambda a: 0.0 * a, name="pressure by hand")


PAIRS = [
    (Gravity(1.3), slope_gravity(1.3)),
    (Bridge(0.8), slope_bridge(0.8)),
    (Wind(-1.1), slope_wind(-1.1)),
    (Gravity(1) - Pressure(0.5), slope_gravity(1) + slope_pressure(-0.5)),
    (Gravity(1) - Bridge(2.0), slope_gravity(1) + slope_bridge(-2.0)),
    (Gravity(1) - Wind(1.5), slope_gravity(1) + slope_wind(-1.5)),
    (Gravity(1) + Pressure(0.3) - Bridge(0.7) + Wind(0.2),
     slope_gravity(1) + slope_pressure(0.3) + slope_bridge(-0.7) + slope_wind(0.2)),
    (Gravity(1) - Pressure(0.9) + Bridge(1.5), Gravity(1) + slope_pressure(-0.9) + slope_bridge(1.5)),
]


@pytest.mark.parametrize("builtin, slope", PAIRS)
def test_imitation_has_the_same_critical_roots(builtin, slope):
    assert builtin.cos_poly() is not None and slope.cos_poly() is None  # exact path vs numeric path
    exact, numeric = critical_roots(builtin), critical_roots(slope)
    assert exact.size == numeric.size
    np.testing.assert_allclose(numeric, exact, rtol=0, atol=1e-12)


def test_pressure_alone_has_no_roots_either_way():
    assert critical_roots(Pressure(0.4)).size == 0 and critical_roots(slope_pressure(0.4)).size == 0


@pytest.mark.parametrize("builtin, slope", [
    (Gravity(1) - Pressure(1.0), slope_gravity(1) + slope_pressure(-1.0)),   # tangential at alpha = 0
    (Gravity(1) + Pressure(1.0), slope_gravity(1) + slope_pressure(1.0)),    # tangential at alpha = pi
    (Gravity(1) - Bridge(1.0), slope_gravity(1) + slope_bridge(-1.0)),       # +-pi/2 simple, 0 and pi double
])
def test_tangential_roots_are_found(builtin, slope):
    exact, numeric = critical_roots(builtin), critical_roots(slope)
    assert exact.size == numeric.size
    np.testing.assert_allclose(numeric, exact, rtol=0, atol=1e-7)


@pytest.mark.parametrize("builtin, slope", PAIRS)
def test_imitation_has_the_same_lumped_forces_on_taut_links(builtin, slope):
    rng = np.random.default_rng(11)
    length, n = 1.6, 12
    l = length / n
    mb, ms = LoadModel.from_load(builtin, length, n, scale=1.4), LoadModel.from_load(slope, length, n, scale=1.4)
    for _ in range(10):
        ang = rng.uniform(-math.pi, math.pi, n)
        r = np.vstack([[0.0, 0.0], np.cumsum(l * np.column_stack([np.cos(ang), np.sin(ang)]), axis=0)])
        Fb = mb.forces(r)
        assert np.max(np.abs(ms.forces(r) - Fb)) <= 1e-12 * np.max(np.abs(Fb))


# A load with no built-in equivalent: f_n = cos(a) - 2 cos(a)^3 = cos(a) (1 - 2 cos(a)^2).
# By hand: cos(a) = 0 gives a = +-pi/2; cos(a)^2 = 1/2 gives cos(a) = +-1/sqrt(2), a = +-pi/4, +-3pi/4.
CUBIC = SlopeLoad(lambda a: cos(a) - 2.0 * cos(a) ** 3, lambda a: sin(a) * aabs(cos(a)), name="cubic")
CUBIC_ROOTS = np.array([-3, -2, -1, 1, 2, 3]) * math.pi / 4


def test_roots_of_a_load_without_builtin_equivalent():
    np.testing.assert_allclose(critical_roots(CUBIC), CUBIC_ROOTS, rtol=0, atol=1e-12)
    np.testing.assert_allclose(critical_roots(2.5 * CUBIC), CUBIC_ROOTS, rtol=0, atol=1e-12)


def test_relevant_roots_and_critical_length_without_builtin_equivalent():
    # horizontal chord: alpha_0 = 0 lies in the stripe (-pi/4, pi/4), width pi/2 < pi, phi = 0, so
    # L_crit = x0 / cos(pi/4) = sqrt(2) x0
    rr = relevant_roots(CUBIC, 0.0)
    assert rr.lower == pytest.approx(-math.pi / 4, abs=1e-12) and rr.upper == pytest.approx(math.pi / 4, abs=1e-12)
    assert critical_length(CUBIC, (1.0, 0.0)) == pytest.approx(math.sqrt(2.0), rel=1e-12)
    # span (1, 2): alpha_0 = atan(2) ~ 1.107 lies in (pi/4, pi/2): phi = 3pi/8, delta/2 = pi/8,
    # x_bar_0 = cos(3pi/8) + 2 sin(3pi/8), L_crit = x_bar_0 / cos(pi/8)
    xbar = math.cos(3 * math.pi / 8) + 2.0 * math.sin(3 * math.pi / 8)
    assert critical_length(CUBIC, (1.0, 2.0)) == pytest.approx(xbar / math.cos(math.pi / 8), rel=1e-12)


def test_rotated_gravity_roots():
    # f_n = cos a + 0.5 sin a (gravity tilted by atan(1/2), no built-in): tan a = -2, a = -atan 2, pi - atan 2
    load = SlopeLoad(lambda a: cos(a) + 0.5 * sin(a), lambda a: sin(a) - 0.5 * cos(a), name="tilted")
    np.testing.assert_allclose(critical_roots(load), [-math.atan(2.0), math.pi - math.atan(2.0)], atol=1e-12)


def test_close_pair_of_roots_inside_one_grid_step():
    # f_n = cos(a) - cos(1e-4) (gravity against pressure just below the tangency): roots +-1e-4,
    # closer than the scan step 2 pi / 4096 ~ 1.5e-3, found by the local-minimum search
    c = math.cos(1e-4)
    load = SlopeLoad(lambda a: cos(a) - c, lambda a: sin(a), name="near tangent")
    np.testing.assert_allclose(critical_roots(load), [-1e-4, 1e-4], atol=1e-10)


def test_potential_for_a_uniform_field_is_accepted_and_matches_gravity():
    rng = np.random.default_rng(12)
    load = SlopeLoad(lambda a: 1.3 * cos(a), lambda a: 1.3 * sin(a), potential=lambda x, y, a: 1.3 * y)
    assert load.is_conservative and not load.is_dead
    m, g = LoadModel.from_load(load, 1.5, 10), LoadModel.from_load(Gravity(1.3), 1.5, 10)
    for _ in range(5):
        r = np.vstack([[0, 0], np.cumsum(rng.normal(scale=0.1, size=(10, 2)), axis=0)])
        assert m.energy(r) == pytest.approx(g.energy(r), rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("potential", [lambda x, y, a: -y, lambda x, y, a: 0.5 * (x * sin(a) - y * cos(a))])
def test_inconsistent_potential_is_rejected(potential):
    # wrong sign of gravity; and pressure's continuum energy density, which is not consistent
    # with the material-length lumping (the built-in Pressure uses the chord instead)
    with pytest.raises(ValueError, match="SlopeLoad.potential"):
        SlopeLoad(lambda a: cos(a), lambda a: sin(a), potential=potential)


def test_non_conservative_without_potential():
    assert not CUBIC.is_conservative and not CUBIC.is_dead and CUBIC.is_slope_only


@pytest.mark.parametrize("kwargs, match", [
    (dict(f_n=1.0, f_t=np.sin), "SlopeLoad.f_n must be a callable"),
    (dict(f_n=np.cos, f_t=lambda a: np.log(cos(a))), "SlopeLoad.f_t must be finite"),
    (dict(f_n=lambda a: np.ones(3), f_t=np.sin), "SlopeLoad.f_n"),
    (dict(f_n=np.cos, f_t=np.sin, potential="y"), "SlopeLoad.potential must be a callable"),
])
def test_bad_slope_loads_rejected(kwargs, match):
    with np.errstate(all="ignore"), pytest.raises(ValueError, match=match):
        SlopeLoad(**kwargs)


def test_casadi_form_needs_sx_capable_callables():
    import casadi as ca
    bad = SlopeLoad(lambda a: np.cos(np.asarray(a, dtype=float)), np.sin, name="numpy only")
    model = LoadModel.from_load(bad, 1.5, 4)
    with pytest.raises(TypeError, match="numpy only.*CasADi"):
        model.casadi_forces(ca.SX.sym("X", 5, 2))


def test_slope_load_algebra_text_and_pickling():
    two = CUBIC + CUBIC
    assert len(two.terms) == 1 and two.terms[0].intensity == 2.0 and two == 2 * CUBIC
    assert (Gravity(1) - 0.5 * CUBIC).describe() == "g=1 - 0.5*cubic"
    assert repr(CUBIC) == "1*SlopeLoad('cubic')"
    assert CUBIC.scale == pytest.approx(1.0)  # max |cos - 2 cos^3| = 1 at alpha = 0 and pi
    plain = SlopeLoad(np.cos, np.sin, name="plain")
    assert pickle.loads(pickle.dumps(plain)) == plain
    np.testing.assert_allclose(plain.f_n([0.0, 1.0]), np.cos([0.0, 1.0]))


def test_potential_of_a_tilted_uniform_field_and_its_casadi_energy():
    # load per unit length q = (0.5, -1): f_t = -q.t = -0.5 cos a + sin a, f_n = -q.n = 0.5 sin a + cos a,
    # potential V = -q.r = -0.5 x + y (exactly consistent with the link lumping -l (f_t t + f_n n) = l q)
    import casadi as ca
    load = SlopeLoad(lambda a: 0.5 * sin(a) + cos(a), lambda a: -0.5 * cos(a) + sin(a),
                     potential=lambda x, y, a: -0.5 * x + y + 0.0 * a, name="tilted field")
    n = 8
    m = LoadModel.from_load(Gravity(0.3) + 2.0 * load, 1.4, n, scale=1.1)
    assert m.is_conservative and m.parameters().size == n + 1
    X, P = ca.SX.sym("X", n + 1, 2), ca.SX.sym("P", n + 1)
    f = ca.Function("e", [X, P], [m.casadi_energy(X, P)])
    rng = np.random.default_rng(13)
    for _ in range(5):
        r = np.vstack([[0, 0], np.cumsum(rng.normal(scale=0.15, size=(n, 2)), axis=0)])
        e = m.energy(r)
        assert abs(float(f(r, m.parameters())) - e) <= 1e-14 * max(1.0, abs(e))
        # lumped forces on every link are l q exactly: nodal forces 2 q l / 1.1 (+ the gravity part)
        l = 1.4 / n
        F = m.forces(r)
        np.testing.assert_allclose(F[1:-1], np.tile([2.0 * 0.5 * l / 1.1, -(2.0 + 0.3) * l / 1.1], (n - 1, 1)),
                                   rtol=1e-13)


@pytest.mark.parametrize("f_n, roots, tol", [
    (np.sin, [0.0, math.pi], 1e-12),                                   # simple root at the wrap -pi == pi
    (lambda a: sin(a) ** 2, [0.0, math.pi], 1e-7),                     # double roots (minimiser: ~sqrt(eps))
    (lambda a: cos(a) + 1.0, [math.pi], 1e-7),                         # double root at the wrap
    (lambda a: sin(3.0 * a), [k * math.pi / 3 for k in (-2, -1, 0, 1, 2, 3)], 1e-12),
    (lambda a: aabs(sin(a)) - 0.5, [-5 * math.pi / 6, -math.pi / 6, math.pi / 6, 5 * math.pi / 6], 1e-12),
    (lambda a: 1.0 + 0.0 * a, [], 0.0),                                # never zero
])
def test_numeric_roots_edge_cases(f_n, roots, tol):
    # roots by hand: sin a = 0 at 0, pi; cos a = -1 at pi; sin 3a = 0 at k pi / 3; |sin a| = 1/2 at +-pi/6, +-5pi/6
    found = critical_roots(SlopeLoad(f_n, np.sin, name="edge"))
    assert found.size == len(roots)
    np.testing.assert_allclose(found, roots, rtol=0, atol=tol)
