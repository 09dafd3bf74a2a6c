"""The equations back-end: force balance + inextensibility with T >= 0 complementarity, any load.

Reference values come from closed forms and quadratures written out here
(independent of eqopt.theory and of the solver):

* gravity against bridge load, g - p: no horizontal load, so H = T cos(alpha)
  is constant and with v = y', a = H / g:  a v' = sqrt(1 + v^2) - lam,
  lam = p / g.  Separable: with D(v) = sqrt(1 + v^2) - lam, the right half of a
  symmetric string (y0 = 0) from the vertex (v = 0) to the support (v = v1) has
  x = a X(v1), s = a S(v1), rise = a Y(v1), where X = int dv / D,
  S = int sqrt(1 + v^2) dv / D, Y = int v dv / D.  S(v1)/X(v1) = L/x0 fixes v1,
  then a = x0 / (2 X).  lam < 1: hanging (v1 > 0); lam > L/x0: a tensile arch
  (v1 < 0, |v1| < sqrt(lam^2 - 1)).
* gravity against wind, g - w: T' = g sin(alpha) and T alpha' = g cos(alpha) -
  w cos^2(alpha) are solved by T = K g (sec(alpha) - lam), alpha' = cos^2(alpha)/K,
  i.e. a catenary of parameter K with 2 |K| sinh(x0 / (2|K|)) = L: hanging for
  lam < 1 (K > 0), inverted with T = |K| g (lam - sec(alpha)) for lam >= cosh z,
  z = x0 / (2|K|) (T >= 0 at the supports where sec(alpha) = cosh z).

The discrete model lumps loads at the nodes, so shapes converge as O(1/N^2);
tolerances below are a few times the measured N = 60..80 discretisation error
and each test also checks that doubling N reduces the error (so a tolerance
cannot hide a wrong answer).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from eqopt import tolerances as tol
from eqopt.loads import Bridge, Gravity, Pressure, Wind
from eqopt.result import Regime, Status
from eqopt.scene import Ground, Scene
from eqopt.solve import solve
from eqopt.solvers.base import DiscreteProblem, SolveOptions
from eqopt.solvers.bridge_claim import CLAIM_NAME
from eqopt.solvers.equations import (STATUS_MAP, ConstraintSet, EquationsBackend, kkt_system)

from kkt import assert_kkt

L_RATIO = 1.5


# ---------------------------------------------------------------------------
# independent references
# ---------------------------------------------------------------------------
def bridge_reference(lam: float, L: float = L_RATIO):
    """(sag = y_support - y_vertex, H/g) of the smooth g - p string over x0 = 1, y0 = 0."""
    D = lambda v: math.sqrt(1 + v * v) - lam  # noqa: E731
    X = lambda v1: quad(lambda v: 1 / D(v), 0, v1, epsabs=1e-14, epsrel=1e-12, limit=400)[0]  # noqa: E731
    S = lambda v1: quad(lambda v: math.sqrt(1 + v * v) / D(v), 0, v1, epsabs=1e-14, epsrel=1e-12, limit=400)[0]  # noqa
    Y = lambda v1: quad(lambda v: v / D(v), 0, v1, epsabs=1e-14, epsrel=1e-12, limit=400)[0]  # noqa: E731
    if lam < 1:
        lo, hi = 1e-9, 50.0
    else:
        vmax = math.sqrt(lam * lam - 1)
        lo, hi = -vmax * (1 - 1e-12), -1e-9
    v1 = brentq(lambda v: S(v) / X(v) - L, lo, hi, xtol=1e-15)
    a = 0.5 / X(v1)
    return a * Y(v1), a


def wind_K(L: float = L_RATIO) -> float:
    """|K| of the catenary 2K sinh(1/(2K)) = L (x0 = 1)."""
    return brentq(lambda K: 2 * K * math.sinh(0.5 / K) - L, 0.05, 100.0, xtol=1e-15)


def wind_critical(L: float = L_RATIO) -> float:
    """cosh z with sinh z / z = L: upper end of the exact no-equilibrium range of g - w."""
    z = brentq(lambda z: math.sinh(z) / z - L, 1e-6, 20.0, xtol=1e-15)
    return math.cosh(z)


def scene(load, N=60, **kw):
    return Scene(L_RATIO, (1.0, 0.0), load, segments=N, **kw)


def mid_sag(res):
    return float(res.nodes[0, 1] - res.nodes[res.scene.segments // 2, 1])


# ---------------------------------------------------------------------------
# internals: the CasADi transcription and the KKT Jacobian
# ---------------------------------------------------------------------------
def test_casadi_forces_match_the_discrete_model():
    """The IPOPT fallback's symbolic loads (LoadModel.casadi_forces) transcribe LoadModel.forces: same numbers."""
    import casadi as ca
    rng = np.random.default_rng(7)
    sc = scene(Gravity(1) - Bridge(0.7) + Wind(0.4) - Pressure(0.3), N=12)
    pr = DiscreteProblem.from_scene(sc)
    r = np.cumsum(rng.normal(size=(13, 2)) * 0.05, axis=0)
    X = ca.DM(r)
    Fx, Fy = pr.model.casadi_forces(X)
    F = pr.model.forces(r)
    np.testing.assert_allclose(np.asarray(ca.evalf(Fx)).ravel(), F[:, 0], atol=1e-14)
    np.testing.assert_allclose(np.asarray(ca.evalf(Fy)).ravel(), F[:, 1], atol=1e-14)


def test_kkt_jacobian_matches_finite_differences():
    """Newton's Jacobian (load Jacobian + constraint Hessians + gradients) equals central differences."""
    rng = np.random.default_rng(3)
    sc = scene(Gravity(1) - Bridge(0.6) - Wind(0.5) - Pressure(0.2), N=10, ground=Ground(-0.9))
    pr = DiscreteProblem.from_scene(sc)
    cons = ConstraintSet.build(pr, np.array([[2, 6], [3, 8]]))
    r = np.cumsum(np.column_stack([np.full(11, 0.09), rng.normal(size=11) * 0.05]), axis=0)  # no dx = 0 link
    r[0], r[-1] = pr.start, pr.end
    lam = rng.uniform(0.1, 1.0, cons.size)
    active = rng.uniform(size=cons.size) < 0.6
    res, J, _, _ = kkt_system(pr, cons, r, lam, active)
    n = 2 * (pr.N - 1)
    rows = np.flatnonzero(active)
    z0 = np.concatenate([r[1:-1].ravel(), lam[rows]])

    def f(z):
        rr = r.copy()
        rr[1:-1] = z[:n].reshape(-1, 2)
        ll = lam.copy()
        ll[rows] = z[n:]
        return kkt_system(pr, cons, rr, ll, active, jacobian=False)[0]

    h = 1e-6
    Jfd = np.column_stack([(f(z0 + h * e) - f(z0 - h * e)) / (2 * h) for e in np.eye(z0.size)])
    np.testing.assert_allclose(J.toarray(), Jfd, atol=1e-7)


def test_status_map_is_explicit():
    """Every IPOPT return status eqopt can meet maps to an eqopt Status (never a bare string)."""
    for code in ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Infeasible_Problem_Detected",
                 "Maximum_Iterations_Exceeded", "Restoration_Failed", "Invalid_Number_Detected"):
        assert isinstance(STATUS_MAP[code][0], Status)
    assert STATUS_MAP["Maximum_Iterations_Exceeded"][0] is Status.ITERATION_LIMIT


# ---------------------------------------------------------------------------
# gravity alone: same answer as the exact SOCP
# ---------------------------------------------------------------------------
def test_gravity_matches_socp():
    """For a dead load the SOCP is exact; the equations back-end must land on the same state."""
    sc = scene(Gravity(1), N=40)
    a = solve(sc, method="equations")
    b = solve(sc, method="socp")
    assert a.success and b.success
    np.testing.assert_allclose(a.nodes, b.nodes, atol=1e-9)
    np.testing.assert_allclose(a.tension, b.tension, atol=1e-9)
    assert a.regime is Regime.SMOOTH


# ---------------------------------------------------------------------------
# gravity against bridge load outside the critical range
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("lam, rtol", [(0.5, 2e-3), (2.0, 2e-3)])
def test_bridge_against_gravity_matches_reference(lam, rtol):
    """p/g = 0.5 (hanging) and p/g = 2 > L/x0 (tensile arch): sag and H vs the quadrature.

    rtol: the N = 60 discretisation error is ~3e-4 (measured); the N = 120 error must be smaller.
    """
    sag_ref, H_ref = bridge_reference(lam)
    errs = []
    for N in (60, 120):
        res = solve(scene(Gravity(1) - Bridge(lam), N=N))
        assert res.success, res.summary()
        assert res.method == "equations"
        assert_kkt(res)
        assert res.min_tension > 0
        d = np.diff(res.nodes, axis=0)
        H = res.tension * d[:, 0] / np.hypot(*d.T)
        np.testing.assert_allclose(H, H.mean(), rtol=1e-8)  # H = T cos(alpha) constant: no horizontal load
        e_sag = abs(mid_sag(res) - sag_ref) / abs(sag_ref)
        e_H = abs(H.mean() - H_ref) / H_ref
        errs.append(max(e_sag, e_H))
        assert res.regime in (Regime.SMOOTH,)
    assert errs[0] < rtol
    assert errs[1] < errs[0]
    if lam > 1:
        assert sag_ref < 0  # an arch: the vertex is above the supports


# ---------------------------------------------------------------------------
# gravity against wind outside its exact range
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("lam", [0.5, 3.0])
def test_wind_against_gravity_is_a_catenary(lam):
    """w/g = 0.5: hanging catenary, T = K g (sec a - lam); w/g = 3 > cosh z: inverted catenary.

    Checks the shape (sag of a catenary of parameter K) and the link tensions against
    the closed form at each link's slope; rtol 2e-3 is ~5x the measured N = 60 error.
    """
    K = wind_K()
    assert lam < 1 or lam > wind_critical()
    sign = 1.0 if lam < 1 else -1.0
    sag_ref = sign * K * (math.cosh(0.5 / K) - 1.0)
    errs = []
    for N in (60, 120):
        res = solve(scene(Gravity(1) - Wind(lam), N=N))
        assert res.success, res.summary()
        assert_kkt(res)
        assert res.min_tension > 0
        alpha = res.slopes
        T_ref = K * sign * (1.0 / np.cos(alpha) - lam)
        e_T = float(np.max(np.abs(res.tension - T_ref)) / np.max(T_ref))
        e_sag = abs(mid_sag(res) - sag_ref) / abs(sag_ref)
        errs.append(max(e_T, e_sag))
        assert res.regime is Regime.SMOOTH
    assert errs[0] < 2e-3
    assert errs[1] < errs[0]


# ---------------------------------------------------------------------------
# inside the critical ranges: no equilibrium or degenerate, never compression
# ---------------------------------------------------------------------------
def _assert_honest(res):
    """NO_EQUILIBRIUM with evidence, or SOLVED without compression (and then degenerate for g - p)."""
    assert res.status in (Status.NO_EQUILIBRIUM, Status.SOLVED), res.summary()
    if res.status is Status.SOLVED:
        assert res.min_tension >= -tol.CHECK_TENSION_RTOL * max(res.max_tension, 1e-300)
        assert res.residuals.ok
    else:
        # the N-link model has none; the string may still have a degenerate family (the verdict, from the theory)
        assert res.discrete_regime is Regime.NONE and res.regime in (Regime.NONE, Regime.DEGENERATE)
        ne = res.evidence.no_equilibrium
        if ne.ipopt_status == CLAIM_NAME:   # the closed-form claim of eqopt.solvers.bridge_claim (no residual)
            assert "proved" in ne.certificate and "not excluded" in ne.certificate
        else:
            assert ne.best_force_residual >= tol.NO_EQUILIBRIUM_FORCE_RTOL
        assert "best_force_residual" in res.regime_evidence


@pytest.mark.parametrize("lam", [1.1, 1.3])
def test_bridge_inside_corollary_1_is_never_a_compressive_string(lam):
    """1 < p/g < L/x0: no smooth solution (Corollary 1); the discrete answer is honest."""
    res = solve(scene(Gravity(1) - Bridge(lam), N=40))
    _assert_honest(res)
    if res.status is Status.SOLVED:
        assert res.regime is Regime.DEGENERATE


def test_bridge_degenerate_family_vertical_strands_and_zero_tension_wedge():
    """p/g = 1.2, N = 50: 40 links at slope +-theta_p carry zero net load (n l cos theta_p = x0 exactly).

    The solver finds vertical strands hanging from the supports joined by a V of
    zero-tension links at +-theta_p (cos theta_p = g/p), and reports the family
    (its null space: the V can slide sideways, trading strand lengths).
    """
    res = solve(scene(Gravity(1) - Bridge(1.2), N=50))
    assert res.success, res.summary()
    assert res.regime is Regime.DEGENERATE
    ev = res.regime_evidence
    assert ev["family_dimension"] >= 1
    zero = np.array(ev["zero_tension_links"])
    assert zero.size >= 30
    theta_p = math.acos(1 / 1.2)
    np.testing.assert_allclose(np.abs(res.slopes[zero]), theta_p, atol=1e-5)
    # the discrete family is wider than the straight V: a node between two zero-tension links
    # balances iff p (|dx_j| + |dx_j+1|) = 2 g l, i.e. cos a_j + cos a_j+1 = 2 g / p (links may alternate)
    c = np.abs(np.cos(res.slopes))
    consecutive = zero[:-1][np.diff(zero) == 1]
    np.testing.assert_allclose(c[consecutive] + c[consecutive + 1], 2 / 1.2, atol=1e-9)
    assert res.stability is None or res.stability.verdict == "neutral"


@pytest.mark.parametrize("lam, N", [(1.2, 40), (2.0, 40), (1.8, 30)])
def test_wind_inside_exact_range_has_no_smooth_tensile_equilibrium(lam, N):
    """1 < w/g < cosh z (= 2.63 for L/x0 = 1.5; wider than Corollary 2's (1, L/x0)).

    The continuum has no equilibrium there.  The discrete answer is either
    NO_EQUILIBRIUM with the links that would need compression, or - found at
    w/g = 1.2, N = 40 - a sub-grid sawtooth: zero-tension links alternating
    at +-a with cos^3 a = g/w, where each node balances its weight against the
    two halves of the wind load (horizontal parts cancel).  That artefact of
    lumping must be reported as KINKED (a chain of zigzag kinks), never as a
    smooth string; lam = 2.0 lies beyond Corollary 2 but inside the exact range.
    """
    assert 1 < lam < wind_critical()
    res = solve(scene(Gravity(1) - Wind(lam), N=N))
    _assert_honest(res)
    if res.status is Status.NO_EQUILIBRIUM:
        assert res.evidence.no_equilibrium.compressive_links
    elif len(res.kinks) == 1:
        # the kinked V of two catenary arcs (eqopt.families: it exists for every w/g > 1; found by the
        # symmetric shooting): one kink in the middle, its sides mirror images at -+theta_w,
        # cos theta_w = g/w, to within the discretisation (0.4-1.0 degrees measured at N = 30-40)
        assert res.regime is Regime.KINKED
        k = int(res.kinks[0])
        assert k == N // 2
        a = res.slopes
        assert abs(a[k - 1] + a[k]) < 1e-9
        assert abs(abs(a[k]) - math.acos(1 / lam)) < math.radians(3.0)
    else:
        assert res.regime in (Regime.KINKED, Regime.DEGENERATE)
        assert res.regime_evidence["zigzag_kinks"] >= 2
        zero = res.tension < 1e-6 * res.max_tension
        taut = np.hypot(*np.diff(res.nodes, axis=0).T) > res.scene.link_length * (1 - 1e-9)
        saw = zero & taut
        saw[[0, -1]] = False
        inner = np.flatnonzero(saw[:-2] & saw[1:-1] & saw[2:]) + 1
        np.testing.assert_allclose(np.cos(res.slopes[inner]) ** 3, 1 / lam, atol=1e-6)


def test_no_equilibrium_is_raised_with_throw():
    from eqopt.result import SolveError
    # g - w at w/g = 2.0 has the kinked V (eqopt.families), found since the symmetric shooting;
    # g - p inside Corollary 1's range at N = 30, p/g = 1.08: no zero-tension chain fits without
    # self-contact and no taut state exists (at p/g = 1.25 the discrete model has the zero-tension family:
    # 25 links at +-theta_p span x0 exactly, eqopt.solvers.zero_tension builds it)
    with pytest.raises(SolveError):
        solve(scene(Gravity(1) - Bridge(1.08), N=30), throw=True)


def test_wind_at_L_over_x0_is_a_downward_wedge_with_one_kink():
    """w/g = L/x0 exactly: theta_w = arccos(x0/L), so a V of two straight pieces at -+theta_w spans x0.

    On a straight piece f_n = 0 and T' = g sin(alpha): T falls linearly to the
    bottom, where a single mathematical kink joins the two pieces (the paper:
    at most one kink for wind).  Discretely the bottom tension is about half
    a link weight (the bottom node's load), T_top - T_bottom = g (L/2) sin theta_w.
    """
    res = solve(scene(Gravity(1) - Wind(L_RATIO), N=30))
    assert res.success, res.summary()
    assert res.regime is Regime.KINKED
    assert list(res.kinks) == [15]
    theta = math.acos(1 / L_RATIO)
    np.testing.assert_allclose(np.abs(res.slopes), theta, atol=1e-9)
    np.testing.assert_allclose(res.tension[0] - res.tension[14], 14 * (L_RATIO / 30) * math.sin(theta), rtol=1e-9)


# ---------------------------------------------------------------------------
# mixes, obstacles, warm start
# ---------------------------------------------------------------------------
def test_mixed_load_with_ground_satisfies_kkt():
    """A mix of all four loads resting on a sloped ground: KKT holds, contact forces push outward."""
    load = Gravity(1) - Bridge(0.3) + Wind(0.2) - Pressure(0.1)
    res = solve(scene(load, N=50, ground=Ground(-0.4, slope=0.05)))
    assert res.success, res.summary()
    assert_kkt(res)
    assert res.obstacle_contacts and all(oc.force > 0 for oc in res.obstacle_contacts)
    assert res.regime is Regime.GROUND_CONTACT


def test_warm_start_reuses_the_active_set():
    """A warm start from a nearby load converges in fewer Newton iterations than a cold start."""
    a = solve(scene(Gravity(1) - Bridge(0.5), N=60))
    cold = solve(scene(Gravity(1) - Bridge(0.55), N=60))
    warm = solve(scene(Gravity(1) - Bridge(0.55), N=60), warm_start=a)
    assert warm.success and cold.success
    np.testing.assert_allclose(warm.nodes, cold.nodes, atol=1e-10)
    assert warm.stats.iterations <= cold.stats.iterations


def test_backend_never_raises_and_reports_status():
    """The back-end answers with a Status even for a hopeless scene, and SOLVED is never compressive."""
    b = EquationsBackend()
    pr = DiscreteProblem.from_scene(scene(Gravity(1) - Wind(1.6), N=20, self_contact=False))
    raw = b.solve(pr, SolveOptions())
    assert isinstance(raw.status, Status)
    assert raw.status is not Status.SOLVED or np.min(raw.tension) >= 0
