"""The snow load kind (eqopt/loads/snow.py): identities, closed forms, an independent ODE solve, shedding,
shadowing, drift, files and bad input."""

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

from eqopt import Bridge, Gravity, Load, Pressure, Scene, Snow, solve
from eqopt.constraints.validation import SceneError
from eqopt.continuation.sweeps import parameter_value, scene_at
from eqopt.discrete import LoadModel
from eqopt.loads.snow import Drift, Shedding, SnowTerm, exposure, mu1, mu3_cylindrical
from eqopt.theory import critical_roots


def _random_polygon(n=30, seed=3):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.uniform(0.0, 1.0, n + 1))
    x[0], x[-1] = 0.0, 1.0
    return np.column_stack([x, rng.normal(0.0, 0.2, n + 1)])


@pytest.mark.parametrize("shadow", [True, False])
def test_snow_is_the_bridge_load_downward(shadow):
    # identity by construction (no shedding, a graph over x: nothing shadowed): the forces and their Jacobians
    # agree to round-off, and so do the solved states (same equations; 1e-12 x0 covers Newton's last step)
    r = _random_polygon()
    ms = LoadModel.from_load(Gravity(1) + Snow(0.7, shadow=shadow), 1.4, 30)
    mb = LoadModel.from_load(Gravity(1) + Bridge(0.7), 1.4, 30)
    assert np.allclose(ms.forces(r), mb.forces(r), rtol=0, atol=1e-15)
    assert np.allclose(ms.force_jacobian(r).toarray(), mb.force_jacobian(r).toarray(), rtol=0, atol=1e-15)
    a = solve(Scene(1.3, (1.0, 0.0), Gravity(1) + Snow(0.5, shadow=shadow), segments=40))
    b = solve(Scene(1.3, (1.0, 0.0), Gravity(1) + Bridge(0.5), segments=40))
    assert a.success and b.success
    assert np.max(np.abs(a.nodes - b.nodes)) < 1e-12


def _parabola_k(L):
    """Closed form: the arc length of y = -k x (1 - x) on [0, 1] is L (k > 0)."""
    def arc(k):
        u = k  # |y'| at the ends: y' = k (2x - 1)
        return (u * np.sqrt(1 + u * u) + np.arcsinh(u)) / (2 * k)
    return brentq(lambda k: arc(k) - L, 1e-9, 100.0)


def test_snow_alone_hangs_as_a_parabola():
    # closed form: a funicular polygon under nodal loads s (x_{i+1} - x_{i-1}) / 2 has its nodes on the parabola
    # y = -(s / 2H) x (x0 - x) exactly, whatever the spacing (second differences of a parabola); the
    # equal-link polygon's k = s / 2H tends to the continuum parabola's (arc length L) as O(1/N^2)
    L, s = 1.25, 0.8
    kc = _parabola_k(L)
    errs = []
    for N in (40, 80):
        res = solve(Scene(L, (1.0, 0.0), Snow(s), segments=N))
        assert res.success
        x, y = res.nodes.T
        d = np.diff(res.nodes, axis=0)
        H = res.tension * d[:, 0] / (L / N)
        assert np.ptp(H) < 1e-9 * H.mean()                    # constant horizontal tension
        k = s / (2 * H.mean())
        assert np.max(np.abs(y + k * x * (1 - x))) < 1e-9      # on the parabola to Newton's tolerance
        errs.append(abs(k - kc))
    assert errs[1] < errs[0] / 3.5 and errs[1] < 2e-3 * kc    # O(1/N^2): ratio 4 (3.5 allows the next order)


def _bvp_catenary_parabola(L, g, s):
    """The paper's eqs 2-3 (dalpha/ds = f_n / T, dT/ds = f_t, f_n = g c + s c|c|, f_t = (g + s|c|) sin a),
    written here afresh and solved by scipy's collocation to 1e-10."""
    def rhs(t, u):
        x, y, a, T = u
        c = np.cos(a)
        return np.vstack([c, np.sin(a), (g * c + s * c * np.abs(c)) / T, (g + s * np.abs(c)) * np.sin(a)])

    t = np.linspace(0.0, L, 201)
    x0, y0 = t / L, -0.3 * np.sin(np.pi * t / L)
    a0 = np.arctan2(np.gradient(y0, t), np.gradient(x0, t))
    sol = solve_bvp(rhs, lambda ua, ub: np.array([ua[0], ua[1], ub[0] - 1.0, ub[1]]), t,
                    np.vstack([x0, y0, a0, np.ones_like(t)]), tol=1e-10, max_nodes=100000)
    assert sol.status == 0
    return sol


def test_catenary_parabola_against_an_independent_ode_solve():
    # reference: scipy solve_bvp of eqs 2-3; the lumped string converges to it as O(1/N^2) (measured errors
    # 6.0e-5, 1.5e-5, 3.7e-6 in the midspan sag at N = 50, 100, 200: ratio 4.0); the bounds allow 25 %
    L, g, s = 1.2, 1.0, 0.8
    sol = _bvp_catenary_parabola(L, g, s)
    ymid = sol.sol(L / 2)[1]
    H = sol.sol(0.0)[3] * np.cos(sol.sol(0.0)[2])
    errs = []
    for N in (50, 100):
        res = solve(Scene(L, (1.0, 0.0), Gravity(g) + Snow(s), segments=N))
        d = np.diff(res.nodes, axis=0)
        errs.append((abs(res.nodes[N // 2, 1] - ymid), abs(res.tension[0] * d[0, 0] / (L / N) - H)))
    e = np.array(errs)
    assert np.all(e[1] < e[0] / 3.2)
    assert e[1, 0] < 1.25 * 1.5e-5 and e[1, 1] < 1.25 * 3.2e-5


def test_mu1_at_its_breakpoints():
    # EN 1991-1-3 Table 5.2: 0.8 to 30 degrees, 0.8 (60 - a) / 30 between, 0 from 60
    beta = np.array([0.0, 15.0, 30.0, 40.0, 45.0, 59.0, 60.0, 75.0, 90.0])
    want = np.array([0.8, 0.8, 0.8, 0.8 * 20 / 30, 0.4, 0.8 / 30, 0.0, 0.0, 0.0])
    assert np.allclose(mu1(beta), want, rtol=0, atol=1e-15)
    # the link force applies it at each link's slope: links at 0, 45, 70 degrees and one going left at 45
    ang = np.radians([0.0, 45.0, 70.0, 135.0])
    d = 0.1 * np.column_stack([np.cos(ang), np.sin(ang)])
    f = SnowTerm(2.0, Shedding()).link_forces(d, 0.1)
    assert np.allclose(f[:, 1], -2.0 * mu1(np.array([0.0, 45.0, 70.0, 45.0])) * np.abs(d[:, 0]), atol=1e-15)
    # the continuum normal component matches: f_n = s mu c|c|
    assert np.isclose(SnowTerm(1.0, Shedding()).f_n(np.radians(45.0)), 0.4 * 0.5)
    assert mu3_cylindrical(0.1, 1.0) == pytest.approx(1.2) and mu3_cylindrical(0.5, 1.0) == 2.0


def test_shedding_roots_numerically():
    # with shedding f_n has no polynomial in cos(a); the theory finds roots numerically; each is a zero of f_n
    load = Gravity(1) - Pressure(1.2) + Snow(0.6, shedding=True)
    assert load.cos_poly() is None
    roots = critical_roots(load)
    assert len(roots) > 0 and np.all(np.abs(load.f_n(np.asarray(roots))) < 1e-9)


def _exposure_brute(r, K=4):
    """Independent loop version of the shadow rule: sample m of link j is shadowed if some other link's segment
    crosses the vertical through it strictly above."""
    n = len(r) - 1
    out = np.zeros(n)
    for j in range(n):
        hit = 0
        for m in range(K):
            t = (m + 0.5) / K
            px, py = r[j] + t * (r[j + 1] - r[j])
            covered = False
            for i in range(n):
                if i == j:
                    continue
                (ax, ay), (bx, by) = r[i], r[i + 1]
                if min(ax, bx) < px < max(ax, bx):
                    yi = ay + (px - ax) / (bx - ax) * (by - ay)
                    covered = covered or yi > py
            hit += covered
        out[j] = 1 - hit / K
    return out


def test_shadow_on_a_double_strand():
    # a hand-made curled state: the string goes right, turns back above itself, and right again at the top:
    # the lowest strand lies under the other two and the middle one under the top one
    x = np.r_[np.linspace(0, 0.8, 9), np.linspace(0.75, 0.05, 8), np.linspace(0.1, 1.0, 10)]
    y = np.r_[np.zeros(9), np.full(8, 0.1), np.full(10, 0.2)]
    r = np.column_stack([x, y])
    e = exposure(r)
    assert np.allclose(e, _exposure_brute(r))
    # the first link [0, 0.1] sticks out by 0.05 to the left of the middle strand: half its samples are exposed
    assert e[0] == 0.5 and np.all(e[1:8] == 0.0) and np.all(e[-8:] == 1.0)
    model = LoadModel.from_load(Snow(1.0), 3.0, len(r) - 1)
    F = model.forces(r)
    assert np.all(F[2:8, 1] == 0.0)    # no snow on the bottom strand's inner nodes


def test_shadow_on_an_overhanging_tent():
    # L/x0 = 3 under strong pressure bulges beyond its supports: the overhangs get no snow, the solve's state
    # is consistent with its own mask (the independent check re-evaluates the forces with the shadow), and it
    # differs from the state with the snow on every part
    shaded = solve(Scene(3.0, (1.0, 0.0), Gravity(1) - Pressure(3.0) + Snow(0.5), segments=60))
    bare = solve(Scene(3.0, (1.0, 0.0), Gravity(1) - Pressure(3.0) + Snow(0.5, shadow=False), segments=60))
    assert shaded.success and bare.success
    e = exposure(shaded.nodes)
    assert np.allclose(e, _exposure_brute(shaded.nodes))
    assert e[0] == 0.0 and e[-1] == 0.0 and e[30] == 1.0 and 0 < e.mean() < 1
    assert np.max(shaded.nodes[:, 1]) > np.max(bare.nodes[:, 1]) + 0.01   # less snow on the bulb: it stands higher


def test_positional_jacobian_matches_finite_differences():
    # the assembled Jacobian of snow with drift and shedding (exposure frozen) against central differences
    # (step 1e-7: error ~1e-7 relative, bound 1e-5) on a polygon with no link at a shedding breakpoint
    r = _random_polygon(20, seed=5)
    model = LoadModel.from_load(Gravity(1) + Snow(0.9, shedding=True, drift=Drift.linear(0.5, 2.0)), 1.6, 20)
    J = model.force_jacobian(r).toarray()
    h = 1e-7
    Jfd = np.zeros_like(J)
    for k in range(2, r.size - 2):
        rp, rm = r.copy().ravel(), r.copy().ravel()
        rp[k] += h
        rm[k] -= h
        Jfd[:, k] = (model.forces(rp.reshape(r.shape)) - model.forces(rm.reshape(r.shape))).ravel() / (2 * h)
    assert np.max(np.abs(J[:, 2:-2] - Jfd[:, 2:-2])) < 1e-5 * np.max(np.abs(J))


def test_drift_loads_the_leeward_side():
    # a drift rising to the right: the sag's lowest point moves right of midspan; the total vertical load of
    # the lumped snow equals s times the integral of phi over the nodes' projection (trapezoid-exact: phi is
    # linear and evaluated at link midpoints)
    drift = Drift.linear(0.2, 1.8)
    res = solve(Scene(1.2, (1.0, 0.0), Gravity(0.2) + Snow(1.0, drift=drift), segments=60))
    assert res.success
    assert res.nodes[np.argmin(res.nodes[:, 1]), 0] > 0.55
    F = LoadModel.from_load(Snow(1.0, drift=drift), 1.2, 60).forces(res.nodes)
    assert np.isclose(-F[:, 1].sum(), 1.0, rtol=1e-12)        # integral of 0.2 + 1.6 xi over [0, 1]
    m = Scene(1.2, (1.0, 0.0), Snow(1.0, drift=drift)).mirrored().load.terms[0].drift
    assert m.phi == (1.8, 0.2)


def test_sweep_parameter_counts_snow_with_gravity():
    # s/g = 0.3 is Gravity(1) + Snow(0.3) (snow acts with gravity); the shape options survive a sweep step,
    # also from zero snow
    base = Scene(1.2, (1.0, 0.0), Gravity(1) - Pressure(1.5) + Snow(0.0, shedding=True), segments=30)
    sc = scene_at(base, "s", 0.3)
    term = [t for t in sc.load.terms if t.kind == "s"][0]
    assert term.intensity == 0.3 and term.shedding == Shedding()
    assert parameter_value(sc, "s") == pytest.approx(0.3)
    assert scene_at(base, "h", 1.5).load.intensity("h") == -1.5   # the other kinds unchanged


def test_scene_file_round_trip(tmp_path):
    load = Gravity(1) - Pressure(1.2) + Snow(0.4, shedding=Shedding(25.0, 55.0, 0.7), drift=[[0, 0.5], [1, 1.5]],
                                             shadow=False)
    sc = Scene(1.3, (1.0, 0.0), load, segments=20)
    p = tmp_path / "roof.toml"
    p.write_text(sc.to_toml())
    back = Scene.from_toml(p)
    assert back.load == sc.load
    p.write_text(sc.to_toml().replace("snow = {", "snow = {shedding = true, ", 1).replace(
        ", shedding = [25.0, 55.0, 0.7]", ""))
    assert Scene.from_toml(p).load.terms[-1].shedding == Shedding()


@pytest.mark.parametrize("make, words", [
    (lambda: Snow(-0.1), ["load.s", "snow", "-0.1"]),
    (lambda: Gravity(1) - Snow(0.2), ["load.s", "-0.2"]),
    (lambda: Snow(0.2, shedding=Shedding(60.0, 30.0)), ["start < stop", "60", "30"]),
    (lambda: Snow(0.2, shedding=Shedding(30.0, 95.0)), ["snow.shedding.stop", "95"]),
    (lambda: Snow(0.2, drift=[[0.0, 1.0], [1.0, -0.5]]), ["non-negative", "phi[1]", "-0.5"]),
    (lambda: Snow(0.2, drift=[[0.5, 1.0], [0.2, 1.0]]), ["xi must increase"]),
])
def test_bad_input_is_named(make, words):
    with pytest.raises(ValueError) as err:
        make()
    for w in words:
        assert w in str(err.value)


def test_bad_scene_file_is_named(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('length = 1.2\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\nsnow = -0.3\n')
    with pytest.raises(SceneError, match="load.snow"):
        Scene.from_toml(p)
    p.write_text('length = 1.2\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\nsnow = {intensity = 0.3, drift = [[0, 1], '
                 '[1, -1]]}\n')
    with pytest.raises(SceneError, match="non-negative"):
        Scene.from_toml(p)
    with pytest.raises(ValueError, match="snow"):
        Load(s=-1.0)
