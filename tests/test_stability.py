"""Linear stability (eqopt.stability) on cases whose answer is known.

* The hanging catenary is the energy minimum of a dead load: stable.
* The inverted catenary (same shape mirrored, tensions negated) balances
  gravity in compression: not an equilibrium of a string (the check rejects
  it) and, as a state of a bar chain, unstable - tension softens to compression.
* The reduced Hessian is checked against the energy itself: moving along an
  eigenvector and projecting back onto the constraint manifold changes the
  energy by 1/2 eps^2 mu + O(eps^3) (independent of the Hessian assembly).
* Non-conservative loads: tensile arches/hangings under gravity against
  bridge or wind have a real positive reduced spectrum (stable); the
  degenerate g - p family is neutral.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

from eqopt.loads import Bridge, Gravity, Pressure, Wind
from eqopt.result import Regime, Status
from eqopt.scene import Scene
from eqopt.solve import solve
from eqopt.solvers.base import DiscreteProblem
from eqopt.constraints import ConstraintSet, RowKind
from eqopt.stability import assess_stability, reduced_stiffness


def catenary(N=40):
    return solve(Scene(1.5, (1.0, 0.0), Gravity(1), segments=N), stability=True)


def test_hanging_catenary_is_stable():
    res = catenary()
    assert res.success and res.stability is not None
    assert res.stability.verdict == "stable"
    assert res.stability.eigenvalues.min() > 0
    assert res.stability.method.startswith("reduced Hessian")


def test_inverted_arch_without_tension_is_unstable_and_not_an_equilibrium():
    """The mirrored catenary in compression: the check rejects it, and its reduced Hessian is negative."""
    from eqopt.check import check_equilibrium
    res = catenary()
    inv = dataclasses.replace(res, nodes=res.nodes * np.array([1.0, -1.0]), tension=-res.tension,
                              status=Status.CHECK_FAILED, stability=None)
    resid = check_equilibrium(inv.scene, inv.nodes, inv.tension)
    assert resid.force < 1e-9          # it does balance gravity ...
    assert not resid.ok and resid.compression > 0.5   # ... but only in compression
    st = assess_stability(inv)
    assert st.verdict == "unstable"
    assert st.eigenvalues.max() < 0    # every mode softens: the exact mirror of the stable spectrum
    np.testing.assert_allclose(np.sort(-st.eigenvalues), np.sort(res.stability.eigenvalues), rtol=1e-9)
    # and the equations back-end never returns it for gravity alone: it finds the hanging string
    other = solve(inv.scene, method="equations")
    assert other.success and other.min_tension > 0 and other.sag > 0


@pytest.mark.parametrize("flip", [False, True])
def test_reduced_hessian_predicts_the_energy_change(flip):
    """E(project(r + eps v)) - E(r) = 1/2 eps^2 mu along the longest-wave mode (hanging: mu > 0; inverted: < 0)."""
    res = catenary(N=30)
    if flip:
        res = dataclasses.replace(res, nodes=res.nodes * np.array([1.0, -1.0]), tension=-res.tension)
    pr = DiscreteProblem.from_scene(res.scene)
    N = pr.N
    cons = ConstraintSet.build(pr)
    r0 = res.nodes / pr.length_unit
    act = np.flatnonzero(cons.kind == RowKind.LINK)
    Z = sla.null_space(cons.gradient_matrix(act, r0).toarray())
    Kr, _, _ = reduced_stiffness(res)
    w, V = np.linalg.eigh(0.5 * (Kr + Kr.T))
    k = int(np.argmin(np.abs(w)))  # the long-wave mode (short waves need tiny eps for the quadratic model)
    assert (w[k] < 0) == flip
    v = (Z @ V[:, k]).reshape(-1, 2)
    E0 = pr.model.energy(r0)
    for eps in (3e-3, 1e-3):
        x = r0.copy()
        x[1:-1] += eps * v
        for _ in range(30):  # Gauss-Newton projection back onto the taut-link manifold
            g = cons.values(x)
            G = cons.gradient_matrix(act, x).toarray()
            x[1:-1] -= np.linalg.lstsq(G, g[act], rcond=None)[0].reshape(-1, 2)
        dE = pr.model.energy(x) - E0
        np.testing.assert_allclose(dE, 0.5 * eps ** 2 * w[k], rtol=2e-2)  # O(eps) relative correction


def test_reduced_hessian_is_symmetric_with_pressure():
    """Pressure is conservative: -dF/dr is the Hessian of -h*area, so the reduced matrix is symmetric."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(0.3), segments=30))
    assert res.success
    Kr, _, _ = reduced_stiffness(res)
    np.testing.assert_allclose(Kr, Kr.T, atol=1e-10 * np.abs(Kr).max())


@pytest.mark.parametrize("load", [Gravity(1) - Bridge(0.5), Gravity(1) - Bridge(2.0),
                                  Gravity(1) - Wind(0.5), Gravity(1) - Wind(3.0)])
def test_tensile_non_conservative_equilibria_are_stable(load):
    """Hanging strings and tensile arches: every eigenvalue of the reduced force Jacobian real and positive."""
    res = solve(Scene(1.5, (1.0, 0.0), load, segments=40), stability=True)
    assert res.success
    st = res.stability
    assert st.method == "reduced linearised force Jacobian"
    assert st.verdict == "stable", st.note
    assert np.all(st.eigenvalues.real > 0)


def test_degenerate_family_is_neutral():
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(1.2), segments=50), stability=True)
    assert res.regime is Regime.DEGENERATE
    assert res.stability.verdict == "neutral"


def test_descend_leaves_the_symmetric_double_strand_saddle(monkeypatch):
    """g - h at h/g = 0.85 (L/x0 = 1.5, N = 100): IPOPT from the symmetric start, with the pressure ramped
    (CONTACT.strand_start off: the continuum double strand's start lands on the stable staggered strand
    directly), stops on the symmetric double strand, a saddle (one negative reduced-Hessian eigenvalue,
    measured -0.104 in scaled units).
    With descend=True the solver moves along that mode, re-minimises and must end on a state that is
    stable, SOLVED, uncrossed and strictly lower in energy (measured: -0.188108 vs -0.188070)."""
    from dataclasses import replace as dc_replace
    from eqopt import Gravity, Pressure, builtin_scene, solve
    from eqopt.solvers import settings
    monkeypatch.setattr(settings, "CONTACT", dc_replace(settings.CONTACT, strand_start=False))
    scene = builtin_scene("tent").replace(load=Gravity(1) - Pressure(0.85))
    saddle = solve(scene, stability=True, descend=False)
    assert saddle.success and saddle.stability.verdict == "unstable"
    low = solve(scene, stability=True, descend=True)
    assert low.success and low.stability.verdict == "stable"
    assert low.residuals.self_intersections == 0
    assert low.energy < saddle.energy - 1e-6 * abs(saddle.energy)
    assert low.evidence.descent.left_saddle is True
    # the lower state is no longer mirror-symmetric (the saddle was)
    mirror = np.column_stack([scene.x0 - low.nodes[::-1, 0], low.nodes[::-1, 1]])
    assert np.max(np.abs(mirror - low.nodes)) > 1e-3


def test_descend_keeps_a_stable_state():
    from eqopt import Gravity, Scene, solve
    scene = Scene(1.5, (1.0, 0.0), Gravity(1), segments=60)
    a = solve(scene, stability=True)
    b = solve(scene, stability=True, descend=True)
    assert a.stability.verdict == b.stability.verdict == "stable"
    np.testing.assert_array_equal(a.nodes, b.nodes)
    assert b.evidence.descent is None


@pytest.mark.parametrize("load, extra", [
    (Gravity(1) - Pressure(0.85), {}),      # the symmetric double-strand saddle (one negative eigenvalue)
    (Gravity(1) - Pressure(1.8), {}),       # the stable arch
    (Gravity(1) - Bridge(0.5), {}),         # non-conservative: the reduced force Jacobian
    (Gravity(1) - Wind(0.5), {}),
    (Gravity(1), {"span": (1.0, 0.3), "ground": "seabed"}),   # contact rows, some of them dependent
    (Gravity(1), {"disk": True}),           # the catenary draped on an off-centre disk: curved contact rows
    # (Disk((0.35, -0.55), 0.15): six contact nodes, IPOPT's cold solve converges in 21 iterations whatever a 1e-10
    # perturbation of its start; on Disk((0.35, -0.45), 0.15) it failed for 19 of 30 perturbed starts, a known
    # cold-start defect of that scene, not what this test is about)
])
def test_sparse_assessment_matches_the_dense_one(monkeypatch, load, extra):
    """Above STABILITY_DENSE_MAX_SEGMENTS links the stability is assessed sparsely: the eigenvalues of Z^T K Z
    nearest zero by shift-invert on the KKT matrix.  Reference: the dense reduced stiffness (all eigenvalues,
    LAPACK) of the same state at N = 100.  Both solve the same matrix problem, so the smallest eigenvalues agree
    to the eigen-solvers' tolerance (ARPACK tol 1e-10 relative to the shifted inverse: observed 1e-12), and the
    verdicts are equal; the unstable mode is the same vector up to sign."""
    import eqopt.stability as st
    from eqopt import Disk, Ground
    kw = {"ground": Ground(height=-0.3)} if extra.get("ground") else {}
    if extra.get("disk"):   # the contact multipliers reach the KKT matrix from the result's contact arrays
        kw = {"obstacles": [Disk((0.35, -0.55), 0.15)]}
    scene = Scene(2.0 if "ground" in kw else 1.5, extra.get("span", (1.0, 0.0)), load, segments=100, **kw)
    res = solve(scene, stability=False, verify=False)
    assert res.success and (len(res.obstacle_contacts) > 0 or "obstacles" not in kw)
    # N = 100 is above the default STABILITY_DENSE_MAX_SEGMENTS: raise it for the dense reference
    monkeypatch.setattr(st, "STABILITY_DENSE_MAX_SEGMENTS", 10 ** 6)
    dense = st.assess_stability(res)
    mode_dense = st.unstable_mode(res)
    assert "sparse" not in dense.method
    monkeypatch.setattr(st, "STABILITY_DENSE_MAX_SEGMENTS", 10)
    sparse = st.assess_stability(res)
    assert "sparse" in sparse.method and sparse.verdict == dense.verdict
    k = min(3, sparse.eigenvalues.size)
    scale = float(np.max(np.abs(dense.eigenvalues)))
    assert np.allclose(np.sort(sparse.eigenvalues.real)[:k], np.sort(dense.eigenvalues.real)[:k],
                       rtol=1e-7, atol=1e-9 * scale)
    mode_sparse = st.unstable_mode(res)
    assert (mode_dense is None) == (mode_sparse is None)
    if mode_dense is not None:
        assert mode_sparse[0] == pytest.approx(mode_dense[0], rel=1e-7)
        a, b = mode_dense[1].ravel(), mode_sparse[1].ravel()
        assert min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) < 1e-6


@pytest.mark.parametrize("load", [Gravity(1) - Pressure(0.85), Gravity(1) - Bridge(0.5)])
def test_banded_and_sparse_lu_factorisations_agree(monkeypatch, load):
    """The sparse assessment factorises its KKT matrix as a banded matrix (LAPACK, a string's band is 5 + 5 in
    the interleaved order) and falls back to SuperLU for wide bands (distant self-contact pairs).  Reference: the
    same assessment with the fallback forced (SPARSE_BAND_MAX = 0) and the dense one (all eigenvalues, LAPACK).
    Both factorisations solve the same matrix problem, so the eigenvalues nearest zero agree to ARPACK's
    tolerance (SPARSE_EIGEN_RTOL 1e-8 relative: 1e-7 asserted), and the verdicts are equal."""
    import eqopt.stability as st
    res = solve(Scene(1.5, (1.0, 0.0), load, segments=100), stability=False, verify=False)
    assert res.success
    banded = st.assess_stability(res)
    monkeypatch.setattr(st, "SPARSE_BAND_MAX", 0)
    wide = st.assess_stability(res)
    monkeypatch.setattr(st, "STABILITY_DENSE_MAX_SEGMENTS", 10 ** 6)
    dense = st.assess_stability(res)
    assert "sparse" in banded.method and banded.verdict == wide.verdict == dense.verdict
    scale = float(np.max(np.abs(dense.eigenvalues)))
    ref = np.sort(dense.eigenvalues.real)[:3]
    for got in (banded, wide):
        assert np.allclose(np.sort(got.eigenvalues.real)[:3], ref, rtol=1e-7, atol=1e-9 * scale)


@pytest.mark.parametrize("N", [100, 10_000, 100_000, 1_000_000])
def test_a_taut_string_s_softest_mode_is_not_called_neutral_at_any_N(N):
    """The reduced Hessian of a taut string under tension T is (T / l) times the Dirichlet Laplacian of the N - 1
    interior nodes (transverse modes), whose eigenvalues are 4 sin^2(k pi / 2N), k = 1 .. N - 1 (closed form); the
    smallest is ~(pi / 2N)^2 of the largest: 2.5e-10 at N = 1e5, below the fixed 1e-9 of the neutral rule, which
    called a catenary draped on a disk at N = 1e5 "neutral" (found by issue 24's scaling benchmark).  The threshold
    now follows the softest modes: stable at every N up to STABILITY_AUTO_MAX_SEGMENTS; a zero mode (a degenerate
    family) stays neutral and a mode just below zero (minus the smallest) stays unstable."""
    from eqopt.stability import _classify
    k = np.arange(1, 7)
    ev = 4.0 * np.sin(k * np.pi / (2 * N)) ** 2
    assert _classify(ev, 4.0, True, "closed form", {}, N).verdict == "stable"
    assert _classify(np.r_[0.0, ev[1:]], 4.0, True, "closed form", {}, N).verdict == "neutral"
    assert _classify(np.r_[-ev[0], ev[1:]], 4.0, True, "closed form", {}, N).verdict == "unstable"


@pytest.mark.slow
def test_the_catenary_draped_on_a_disk_is_stable_at_N_1e5():
    """The case that found the fixed threshold's limit (studies/bench_scaling.py, obstacle case): at N = 1e5 its
    smallest reduced-Hessian eigenvalue is ~6e-10 of the largest (measured 1.05e-4 / 1.75e5), a string's softest
    mode, not a zero mode; the catenary hanging on a fixed disk is an energy minimum, so "stable"."""
    from eqopt import Disk
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=100_000, obstacles=[Disk((0.35, -0.45), 0.15)]))
    assert res.status is Status.SOLVED and res.obstacle_contacts
    assert res.stability.verdict == "stable", res.stability.note
