"""The stable certificate of the sparse stability assessment and its eigenvalues on read (eqopt.stability).

Above STABILITY_DENSE_MAX_SEGMENTS links a conservative state is called stable, without an eigen-solve, when
``K_s + G^T W G - thr I`` is positive definite (one banded Cholesky factorisation): then every eigenvalue of the
reduced Hessian Z^T K_s Z exceeds the neutral threshold thr.  The reference everywhere is the dense assessment
of the same state (every eigenvalue of Z^T K Z, Z = null(G) by SVD, LAPACK), an independent route to the same
matrix problem.  The certificate's eigenvalues, computed when first read, are those of the shift-invert ARPACK
solve, so they agree with the dense ones to ARPACK's tolerance (SPARSE_EIGEN_RTOL 1e-8 relative: 1e-7 asserted,
as tests/test_stability.py does for the sparse assessment).
"""

from __future__ import annotations

import dataclasses
import functools
import pickle

import numpy as np
import pytest

from eqopt import Disk, Ground, builtin_scene
from eqopt.loads import Gravity, Pressure
from eqopt.scene import Scene
from eqopt.solve import solve

STATES = {   # (scene, the dense verdict: the certificate must hold for the stable ones and not for the saddle)
    "disk": (Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=100, obstacles=[Disk((0.35, -0.45), 0.15)]), "stable"),
    "seabed": (Scene(1.4, (1.0, 0.6), Gravity(1.0), segments=100, ground=Ground(height=0.0)), "stable"),
    "tensile arch": (Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(1.8), segments=100), "stable"),
    "double-strand saddle": (builtin_scene("tent").replace(load=Gravity(1) - Pressure(0.85)), "unstable"),
}


@functools.lru_cache(maxsize=None)
def _solved(name: str):
    """The state of STATES[name] (solved once per test session), no stability attached.  The saddle is the
    pressure ramp's symmetric double strand: CONTACT.strand_start off while it is solved (the continuum
    double strand's start lands on the stable staggered strand directly, as in tests/test_stability.py)."""
    from eqopt.solvers import settings
    saved = settings.CONTACT
    if STATES[name][1] == "unstable":
        settings.CONTACT = dataclasses.replace(saved, strand_start=False)
    try:
        res = solve(STATES[name][0], stability=False, descend=False, verify=False)
    finally:
        settings.CONTACT = saved
    assert res.success
    return res


def _dense(monkeypatch, st, res):
    with monkeypatch.context() as m:
        m.setattr(st, "STABILITY_DENSE_MAX_SEGMENTS", 10 ** 6)
        dense = st.assess_stability(res)
    assert "sparse" not in dense.method
    return dense


@pytest.mark.parametrize("name", list(STATES))
def test_the_certificate_holds_exactly_where_the_dense_spectrum_is_above_the_threshold(monkeypatch, name):
    """Sound: where the certificate holds, the dense smallest eigenvalue is above its threshold (Z^T W Z-free
    augmentation: the certificate bounds the reduced spectrum from below).  It holds on the tensile states
    (the disk and seabed cases of studies/bench_disk.py, a tensile pressure arch: their augmented smallest
    eigenvalue ~0.5-1x the reduced one, thousands of times the threshold at N = 100) and not on the saddle
    (a negative reduced eigenvalue), whose verdict stays the spectrum's."""
    import eqopt.stability as st
    scene, verdict = STATES[name]
    res = _solved(name)
    dense = _dense(monkeypatch, st, res)
    assert dense.verdict == verdict
    cert = st._stable_certificate(st._parts(res), scene.segments)
    assert (cert is not None) == (verdict == "stable")
    if cert is not None:
        thr, scale = cert
        assert float(np.min(dense.eigenvalues)) > thr
        assert scale >= float(np.max(np.abs(dense.eigenvalues))) * (1 - 1e-12)   # sqrt(|K|_1 |K|_inf) >= |K|_2
    sparse = st.assess_stability(res)
    assert "sparse" in sparse.method and sparse.verdict == dense.verdict
    assert isinstance(sparse, st.SpectrumOnRead) == (cert is not None)
    assert (st.unstable_mode(res) is None) == (verdict == "stable")


def test_the_factorised_band_is_the_augmented_stiffness(monkeypatch):
    """The matrix the certificate factorises, against K_s + G^T W G - thr I built independently with scipy.sparse
    from the same stiffness and gradient triplets (W = SPARSE_CERTIFICATE_WEIGHT x scale / |g_k|^2): equal to
    round-off in the summation order (1e-14 of the largest entry asserted) and nothing outside the band."""
    import scipy.sparse as sp
    from scipy.linalg import lapack
    import eqopt.stability as st
    got = {}
    factor = lapack.dpbtrf

    def keep(ab, lower=0):
        got["ab"] = ab.copy()
        return factor(ab, lower=lower)
    monkeypatch.setattr(lapack, "dpbtrf", keep)
    res = _solved("disk")
    parts = st._parts(res)
    thr, scale = st._stable_certificate(parts, res.scene.segments)
    K, G, _ = parts.matrices()
    w = st.SPARSE_CERTIFICATE_WEIGHT * scale / np.asarray(G.multiply(G).sum(axis=1)).ravel()
    ref = np.tril((0.5 * (K + K.T) + G.T @ sp.diags(w) @ G - thr * sp.eye(parts.n)).toarray())
    ab = got["ab"]
    band = np.zeros_like(ref)
    for d in range(ab.shape[0]):
        band[np.arange(d, parts.n), np.arange(parts.n - d)] = ab[d, :parts.n - d]
    assert np.max(np.abs(band - ref)) <= 1e-14 * np.max(np.abs(ref))


def test_the_eigenvalues_are_computed_on_read_and_equal_the_dense_ones(monkeypatch):
    """A certified state's ``eigenvalues`` are not computed by the assessment (nor by its repr), and when read
    are the smallest of the dense spectrum (to ARPACK's tolerance); a pickled copy and ``dataclasses.replace``
    give the same values, and the default ``solve`` reports the certified verdict."""
    import eqopt.stability as st
    scene = STATES["disk"][0]
    res = _solved("disk")
    ref = np.sort(_dense(monkeypatch, st, res).eigenvalues)
    got = st.assess_stability(res)
    assert isinstance(got, st.SpectrumOnRead) and got.verdict == "stable" and not got.computed
    assert "computed on read" in repr(got) and not got.computed
    copy = pickle.loads(pickle.dumps(got))
    ev = got.eigenvalues
    assert got.computed and ev.size == st.SPARSE_EIGENVALUES
    np.testing.assert_allclose(ev[:3], ref[:3], rtol=1e-7, atol=1e-9 * float(np.max(np.abs(ref))))
    np.testing.assert_allclose(copy.eigenvalues, ev, rtol=1e-9)
    np.testing.assert_array_equal(dataclasses.replace(got, note="x").eigenvalues, ev)
    default = solve(scene, verify=False).stability
    assert isinstance(default, st.SpectrumOnRead) and default.verdict == "stable"


SWEEP = ([Scene(L, (1.0, 0.0), Gravity(1), segments=100) for L in (1.1, 2.5)]
         + [Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(h), segments=100) for h in (0.3, 1.2, 2.5)]
         + [Scene(1.5, (1.0, 0.0), Gravity(1), segments=120, obstacles=[Disk(c, R)])
            for c, R in (((0.5, -0.45), 0.15), ((0.2, -0.3), 0.1), ((0.6, -0.6), 0.3), ((0.5, -0.2), 0.1))]
         + [Scene(2.0, (1.0, 0.0), Gravity(1), segments=100, ground=Ground(height=y)) for y in (-0.3, -0.5, -0.6)])


@pytest.mark.slow
@pytest.mark.parametrize("k", range(len(SWEEP)))
def test_the_certificate_never_contradicts_the_dense_spectrum(monkeypatch, k):
    """A wider sweep than the default test (slow only as a set: 12 solves).  Measured: the certificate holds on 8
    of these 12; not on the g - h self-contact state (its distant pairs widen the band), the two grounded lines
    with zero-tension links lying on the ground (their stiffness there comes only from the constraints: W would
    need ~1e6 x scale, too ill-conditioned to trust) and the unstable symmetric drape on the centred disk.
    Wherever it holds the dense smallest eigenvalue is above the threshold, and the sparse verdict equals the
    dense one everywhere."""
    import eqopt.stability as st
    scene = SWEEP[k]
    res = solve(scene, stability=False, descend=False, verify=False)
    assert res.success
    dense = _dense(monkeypatch, st, res)
    cert = st._stable_certificate(st._parts(res), scene.segments)
    if cert is not None:
        assert dense.verdict == "stable" and float(np.min(dense.eigenvalues)) > cert[0]
    assert st.assess_stability(res).verdict == dense.verdict
