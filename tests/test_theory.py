"""Critical roots, stripes, relevant roots, Theorem 1, Corollaries 1-3, exact ranges, Table 1."""

import math

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, Scene, Weight, Wind
from eqopt.loads import Load
from eqopt.theory import (ArchBranchEnd, RangeMethod, critical_length, critical_roots, identify_pair,
                          limiting_geometry, nonsmooth_range, pressure_arch_end, relevant_roots,
                          smooth_solution, stripes, table1)
from eqopt.theory.ranges import _arch_residual
from reference import catenary_z

#: Roots are closed-form arccos of exact quadratic roots: agreement to rounding (~1e-15);
#: 1e-12 leaves room for the quadratic's cancellation-free formula.
ROOT_ATOL = 1e-12
#: lambda* from the continuation is bisected to 1e-8; the smooth-solver cross-check
#: steps this far on either side of it.
ARCH_BRACKET_STEP = 0.01

RATIOS = (1.1, 1.5, 2.0, 4.0)


def test_table1_rows_1_to_4():
    # paper Table 1 rows 1-4: +-pi/2 for g, p, w; no roots for h
    rows = table1()
    by_row = {r: [x.root for x in rows if x.row == r] for r in range(1, 8)}
    for r in (1, 2, 3):
        assert np.allclose(by_row[r], [-math.pi / 2, math.pi / 2], atol=ROOT_ATOL)
    assert by_row[4] == [None]


@pytest.mark.parametrize("ratio", RATIOS)
def test_table1_rows_5_to_7(ratio):
    # paper: +-theta_p = arccos(g/p), +-theta_w = arccos(g/w), +-theta_h = arccos(h/g)
    h = 1.0 / ratio  # h/g < 1 so theta_h exists
    rows = table1({"p": ratio, "w": ratio, "h": h})
    th = math.acos(1.0 / ratio)
    expect6 = [-(math.pi - th), -math.pi / 2, -th, th, math.pi / 2, math.pi - th]
    for r in (5, 6):
        got = [x.root for x in rows if x.row == r]
        assert [x.index for x in rows if x.row == r] == [1, 2, 3, 4, 5, 6]
        assert np.allclose(got, expect6, atol=ROOT_ATOL)
    th_h = math.acos(h)
    assert np.allclose([x.root for x in rows if x.row == 7], [-th_h, th_h], atol=ROOT_ATOL)


@pytest.mark.parametrize("p, h", [(1.0, 0.5), (2.0, 0.3), (1.0, 0.9)])
def test_bridge_minus_pressure_has_no_spurious_roots(p, h):
    # f_n = p c|c| - h: only c = +sqrt(h/p); the cos^2 form would add +-(pi - arccos sqrt(h/p))
    roots = critical_roots(Bridge(p) - Pressure(h))
    a = math.acos(math.sqrt(h / p))
    assert np.allclose(roots, [-a, a], atol=ROOT_ATOL)
    assert np.allclose((Bridge(p) - Pressure(h)).f_n(roots), 0.0, atol=1e-12)


def test_double_roots_reported_once():
    assert np.allclose(critical_roots(Gravity(1) - Pressure(1)), [0.0])           # tangential at c = 1
    assert np.allclose(critical_roots(Gravity(1) + Pressure(1)), [math.pi])       # c = -1, -pi == pi
    assert np.allclose(critical_roots(Gravity(1) - Bridge(1)),
                       [-math.pi / 2, 0.0, math.pi / 2, math.pi])                  # theta_p = 0


def test_roots_are_roots_for_random_slope_loads():
    rng = np.random.default_rng(7)
    for _ in range(200):
        g, p, w, h = rng.normal(size=4)
        load = Load(g, p, w, h)
        r = critical_roots(load)
        assert np.all(np.diff(r) > 0) and np.all(r > -math.pi) and np.all(r <= math.pi)
        assert np.allclose(load.f_n(r), 0.0, atol=1e-9 * load.scale)
        # no root missed: a sign change of f_n on a fine grid lies within ~ one grid step of a root
        a = np.linspace(-math.pi, math.pi, 20001)
        f = load.f_n(a)
        for i in np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]:
            d = np.abs(np.angle(np.exp(1j * (r - a[i])))) if r.size else np.array([np.inf])
            assert d.min() < 1e-3


def test_theory_refuses_non_uniform_weight_and_zero_load():
    with pytest.raises(ValueError, match="slope-only"):
        critical_roots(Weight(lambda s: 1 + s))
    with pytest.raises(ValueError, match="identically zero"):
        critical_roots(Load())


def test_stripes_wrap_around():
    st = stripes(Gravity(1) - Pressure(0.5))
    assert len(st) == 2
    assert st[-1].lower == pytest.approx(math.pi / 3) and st[-1].upper == pytest.approx(2 * math.pi - math.pi / 3)
    assert sum(s.width for s in st) == pytest.approx(2 * math.pi)
    assert stripes(Pressure(1.0)) == ()


def test_relevant_roots_and_critical_length():
    # g - h: relevant +-theta_h, L_crit = x0/cos(theta_h) = x0 g/h  (Corollary 3)
    rr = relevant_roots(Gravity(1) - Pressure(0.8), 0.0)
    assert rr.lower == pytest.approx(-math.acos(0.8)) and rr.upper == pytest.approx(math.acos(0.8))
    assert critical_length(Gravity(1) - Pressure(0.8), (1.0, 0.0)) == pytest.approx(1.25)
    # g - p: L_crit = x0 p/g (Corollary 1)
    assert critical_length(Gravity(1) - Bridge(1.7), (2.0, 0.0)) == pytest.approx(3.4)
    # classical loads: stripe width pi exactly -> not relevant
    for load in (Gravity(1), Bridge(1), Wind(1), Pressure(1)):
        assert relevant_roots(load, 0.0) is None
        assert critical_length(load, (1.0, 0.0)) == math.inf
    # loads with p, w, h along gravity: roots move beyond pi/2, width > pi: not relevant
    assert relevant_roots(Gravity(1) + Pressure(0.5), 0.0) is None


def test_critical_length_rotated_frame():
    # sloped chord inside the stripe (-theta, theta): x_bar0 = x0 cos(phi) + y0 sin(phi) with phi = 0
    load = Gravity(1) - Pressure(0.5)  # theta = pi/3
    assert critical_length(load, (1.0, 0.3)) == pytest.approx(2.0)
    # an asymmetric stripe: g - p at lambda = 1 has stripes (-pi/2, 0), (0, pi/2); chord slope 0.2
    lc = critical_length(Gravity(1) - Bridge(1.0), (1.0, math.tan(0.2)))
    phi = math.pi / 4
    assert lc == pytest.approx((math.cos(phi) + math.tan(0.2) * math.sin(phi)) / math.cos(math.pi / 4))
    # boundary slope outside any narrow stripe: none
    assert relevant_roots(Gravity(1) - Pressure(0.9), 1.0) is None


@pytest.mark.parametrize("r", (1.2, 2.0))
def test_corollary_intervals(r):
    for kind in ("p", "w"):
        c = nonsmooth_range(kind, r)
        assert (c.lower, c.upper, c.lower_closed, c.upper_closed) == (1.0, r, False, False)
        assert c.method is RangeMethod.COROLLARY
    c = nonsmooth_range("h", r)
    assert (c.lower, c.upper) == (pytest.approx(1 / r), 1.0)


def test_corollary_agrees_with_theorem():
    # Theorem 1 says "no smooth solution" exactly where L > L_crit: compare with Corollaries
    for r in (1.3, 2.5):
        # grid avoids the end points (at p/g = 1 the Theorem with the double root alpha_0 = 0 already
        # excludes L > x0 while the Corollary is open: the exact range is closed there)
        for lam in np.linspace(0.213, 3.47, 29):
            for kind, make in (("p", Bridge), ("w", Wind), ("h", Pressure)):
                lc = critical_length(Gravity(1) - make(lam), (1.0, 0.0))
                assert (r > lc) == nonsmooth_range(kind, r).contains(lam), (kind, lam, r)


@pytest.mark.parametrize("r", (1.2, 1.5, 2.0, 3.0))
def test_exact_range_wind_closed_form(r):
    z = catenary_z(r)  # independent root of sinh(z)/z = L/x0
    ex = nonsmooth_range("w", r, exact=True)
    assert ex.lower == 1.0 and ex.upper == pytest.approx(math.cosh(z), rel=1e-13)
    assert ex.lower_closed and ex.upper_closed
    assert ex.upper > r  # wider than Corollary 2


def test_exact_range_wind_checked_by_ode():
    # Independent ODE check of the upper end cosh z: integrate the half arch from the apex,
    # a(0) = 0, T(0) = T_top, with a = x0/(2z): just OUTSIDE (lam > cosh z) the inverted
    # catenary T_top = g a (lam - 1) reaches x0/2 with T > 0 at the support; just INSIDE
    # no T_top > 0 reaches x0/2 with the string length (T -> 0 as alpha -> theta_w first).
    from scipy.integrate import solve_ivp
    r = 1.5
    z = catenary_z(r)
    a = 1.0 / (2 * z)

    def half(lam, t_top):
        rhs = lambda s, u: [math.cos(u[0]) * (1 - lam * abs(math.cos(u[0]))) / u[1], math.sin(u[0]),
                            math.cos(u[0]), math.sin(u[0])]
        ev = lambda s, u: u[1] - 1e-12
        ev.terminal = True
        return solve_ivp(rhs, (0, r / 2), [0, t_top, 0, 0], rtol=1e-11, atol=1e-13, events=ev)

    lam_out = math.cosh(z) * 1.01
    sol = half(lam_out, a * (lam_out - 1))
    assert sol.status == 0 and sol.y[2, -1] == pytest.approx(0.5, abs=1e-8)
    assert sol.y[1, -1] == pytest.approx(a * (lam_out - math.cosh(z)), rel=1e-7) and sol.y[1, -1] > 0
    lam_in = math.cosh(z) * 0.99
    reach = []
    for t_top in np.geomspace(1e-4, 10, 80):
        s = half(lam_in, t_top)
        if s.status == 0:  # T stayed positive over the half length
            reach.append(s.y[2, -1])
    # every tension-positive half arch overshoots x0/2 (small T_top: T reaches 0 before L/2), so no
    # smooth tension-positive arch exists; the catenary itself has T = g a (lam - cosh z) < 0 at the ends
    assert len(reach) > 5 and min(reach) > 0.5
    assert a * (lam_in - math.cosh(z)) < 0


@pytest.mark.parametrize("r", (1.2, 1.5, 3.0))
def test_exact_range_bridge_equals_corollary(r):
    ex = nonsmooth_range("p", r, exact=True)
    co = nonsmooth_range("p", r)
    assert (ex.lower, ex.upper) == (co.lower, co.upper)
    assert ex.lower_closed and ex.upper_closed and not co.lower_closed


def test_exact_range_bridge_numerically():
    # just outside [1, L/x0] smooth solutions exist (sag below, arch above)
    r = 1.5
    for lam in (0.95, r * 1.2):  # (the reference solver does not reach the near-wedge arches closer to L/x0)
        assert smooth_solution(Scene(r, (1.0, 0.0), Gravity(1) - Bridge(lam))).ok


def test_exact_range_pressure_lower_end_and_bracket():
    r = 1.5
    ex = nonsmooth_range("h", r, exact=True)
    assert ex.lower == pytest.approx(1 / r)
    assert ex.upper > 1.0 and ex.method is RangeMethod.CONTINUATION
    # sag just below x0/L exists
    assert smooth_solution(Scene(r, (1.0, 0.0), Gravity(1) - Pressure(0.97 / r))).ok
    # arch just above lambda* exists (independent general two-sided shooting solver) ...
    above = smooth_solution(Scene(r, (1.0, 0.0), Gravity(1) - Pressure(ex.upper + ARCH_BRACKET_STEP)))
    assert above.ok, above.message
    # ... and just below it the apex residual x(L/2) - x0/2 has no sign change in T_top
    lam = ex.upper - ARCH_BRACKET_STEP
    res = np.array([_arch_residual(lam, t, r) for t in np.linspace(0.05, 1.0, 80)])
    res = res[np.isfinite(res)]
    assert res.size > 10 and (np.all(res > 0) or np.all(res < 0))


def test_pressure_arch_end_type():
    # issue 10: the fold (1.29519, checked independently in test_exact_ranges_independent.py) is NOT
    # the end of the admissible family at L/x0 = 1.5: just above it the symmetric arches cross
    # themselves, so the range ends where self-intersection ends on the upper branch.
    end = pressure_arch_end(1.5)
    assert end.end is ArchBranchEnd.SELF_CONTACT and end.upper_closed
    assert end.fold < end.self_intersection_end == end.upper
    assert end.margin > 0.01  # T > 0 and off the axis there: the contact is within one arm
    assert not end.lower_branch_admissible


def test_exact_range_consistent_with_smooth_solver():
    # issue 10: smooth_solution (collocation along a homotopy, a different engine and parametrisation)
    # must find only self-intersecting arches between the fold and the range's upper end, and an
    # admissible one just above it.  1e-4 is far above both ends' accuracy (~1e-8, test above).
    r = 1.5
    end = pressure_arch_end(r)
    load = lambda lam: Gravity(1) - Pressure(lam)  # noqa: E731
    inside = smooth_solution(Scene(r, (1.0, 0.0), load(0.5 * (end.fold + end.upper))))
    assert inside.status.value == "self-intersecting", inside.message
    above = smooth_solution(Scene(r, (1.0, 0.0), load(end.upper + 1e-4)))
    assert above.ok, above.message
    assert nonsmooth_range("h", r, exact=True).contains(0.5 * (end.fold + end.upper))


def test_identify_pair():
    assert identify_pair(Gravity(1) - Pressure(0.8)).kind == "h"
    assert identify_pair(Gravity(2) - Bridge(3)).ratio == pytest.approx(1.5)
    assert identify_pair(Gravity(1) + Pressure(0.8)) is None
    assert identify_pair(Gravity(1) - Pressure(0.8) - Wind(1)) is None


@pytest.mark.parametrize("kind", ("p", "w", "h"))
@pytest.mark.parametrize("end", ("lower", "upper"))
def test_limiting_geometry_nodes(kind, end):
    r = 1.6
    nodes = limiting_geometry(kind, r, end, segments=64)
    assert nodes.shape == (65, 2)
    assert np.allclose(nodes[0], [0, 0]) and np.allclose(nodes[-1], [1, 0])
    seg = np.hypot(*np.diff(nodes, axis=0).T)
    assert seg.max() <= r / 64 + 1e-12  # equal arc-length spacing (chords shorter at corners)
    if (kind, end) in (("p", "upper"), ("h", "lower")):
        # wedge: legs of length L/2 make the angle arccos(x0/L) with the chord
        apex = nodes[32]
        assert abs(math.atan2(abs(apex[1]), 0.5)) == pytest.approx(math.acos(1 / r))
    if (kind, end) == ("w", "upper"):
        z = catenary_z(r)
        assert nodes[32, 1] == pytest.approx((math.cosh(z) - 1) / (2 * z))


def test_cli_theory_text_and_json(capsys, tmp_path):
    import json

    from eqopt.cli import main
    assert main(["theory"]) == 0  # built-in tent: h/g = 0.8, L/x0 = 1.5
    out = capsys.readouterr().out
    assert "critical length (Theorem 1): 1.25" in out and "no smooth equilibrium" in out
    assert main(["theory", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["pair"]["kind"] == "h" and info["pair"]["corollary"]["contains_ratio"]
    assert info["relevant_roots"] == pytest.approx([-math.acos(0.8), math.acos(0.8)])
    path = tmp_path / "w.toml"
    path.write_text('length = 1.5\nspan = [1.0, 0.0]\n[load]\nweight = [1.0, 2.0]\n')
    assert main(["theory", str(path)]) == 2  # s-dependent load: a clean ValueError
    assert "slope-only" in capsys.readouterr().err
