"""Linear stability of a discrete equilibrium (``solve(..., stability=True)``).

Write every constraint as ``g_k(r) >= 0`` with multiplier ``lambda_k >= 0``
(tensions, contact forces; see :mod:`eqopt.constraints.model`).  The
equilibrium is ``F(r) + sum_k lambda_k grad g_k = 0`` and the linearised
restoring stiffness is

    K = -dF/dr - sum_k lambda_k Hess g_k

(for a link ``-lambda Hess g = (T/l) [[I, -I], [-I, I]]``: tension stiffens,
compression softens).  Perturbations must keep the *strongly* active
constraints (taut links with T > 0, contacts with force > 0): with ``Z`` an
orthonormal basis of the null space of their gradients, the reduced stiffness
is ``Z^T K Z``.

* Conservative loads (gravity, weight, pressure): ``K`` is the Hessian of the
  Lagrangian, symmetric; all eigenvalues of ``Z^T K Z`` positive -> stable, one
  negative -> unstable, smallest ~0 -> neutral.
* Non-conservative loads (bridge, wind): ``K`` is not symmetric.  With unit
  nodal masses the small motions obey ``q'' = -Z^T K Z q``; every eigenvalue
  ``mu`` must be real and positive (``omega^2 = mu``) for stability; negative
  real part -> divergence, complex -> flutter (both unstable).

Above STABILITY_DENSE_MAX_SEGMENTS links a conservative state is first offered a certificate: when
``K_s + G^T W G - thr I`` (K_s = the symmetric part of K, W >= 0 diagonal, thr the neutral threshold) is
positive definite - one banded Cholesky factorisation, O(N) - every eigenvalue of Z^T K_s Z exceeds thr and
the verdict is "stable" without an eigen-solve (:func:`_stable_certificate`); its ``eigenvalues`` (those
nearest zero, by the shift-invert solve below) are then computed when first read (:class:`SpectrumOnRead`).
Otherwise, and for non-conservative loads, the verdict comes from those eigenvalues.

"Near zero" is :data:`~eqopt.tolerances.STABILITY_NEUTRAL_RTOL` times the
largest |eigenvalue| (:func:`neutral_threshold`; above
:data:`~eqopt.tolerances.STABILITY_NEUTRAL_SEGMENTS` links it falls as 1/N^2, as a string's softest
eigenvalues do).  Degenerate families (``evidence.degeneracy``) are
neutral by definition: moving along the family costs nothing.  Weakly active
links (taut at zero tension) are kept taut: a link cannot stretch, and the
one-sided folding directions (a copositivity question) are not examined, so
the verdict is the stability on the manifold of the taut links; the note
reports how many links were weakly active.  Contacts with zero force are
left free (they may separate).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:   # annotations only: scipy is imported where the matrices are built
    import scipy.sparse as sp

from . import tolerances as tol
from .result import Equilibrium, Stability, StabilityVerdict, obstacle_contact_arrays
from .solvers.base import DiscreteProblem
from .constraints import ConstraintSet, RowKind
from .constraints.model import grad_entries, hess_entries

__all__ = ["SpectrumOnRead", "assess_stability", "reduced_stiffness", "unstable_mode"]


class _Parts:
    """``K`` and ``G`` of :func:`stiffness_parts` as COO triplets (duplicates add up), their sizes and the facts
    about the constraint set: the sparse assessment assembles its KKT matrix from them in one step (the
    intermediate sparse matrices' construction, slicing and sums had cost 1.5-2 ms at N = 100, half the
    assessment)."""

    def __init__(self, k: tuple, g: tuple, n: int, m: int, info: dict):
        self.k, self.g, self.n, self.m, self.info = k, g, n, m, info

    def matrices(self) -> tuple[sp.csr_matrix, sp.csr_matrix, dict]:
        import scipy.sparse as sp      # on first use: the continuum route's first solve imports no scipy
        (kr, kc, kv), (gr, gc, gv) = self.k, self.g
        return (sp.csr_matrix((kv, (kr, kc)), shape=(self.n, self.n)),
                sp.csr_matrix((gv, (gr, gc)), shape=(self.m, self.n)), self.info)


def _parts(result: Equilibrium) -> _Parts:
    """The entries of :func:`stiffness_parts` (one evaluation of the constraint rows)."""
    problem = DiscreteProblem.from_scene(result.scene)
    N = problem.N
    Lu, Tu = problem.length_unit, problem.tension_unit
    r = np.asarray(result.nodes, dtype=float) / Lu
    T = np.asarray(result.tension, dtype=float) / Tu
    pairs = np.array([[c.i, c.j] for c in result.contacts], dtype=int).reshape(-1, 2)
    cons = ConstraintSet.build(problem, pairs)
    lam = np.zeros(cons.size)
    lam[:N] = T
    # obstacle multipliers: match (node, obstacle) rows
    # its arrays (per-contact objects cost ~0.1 s at N = 1e5)
    node, obstacle, force, _dir = obstacle_contact_arrays(result.obstacle_contacts)
    inner = (node >= 1) & (node <= N - 1)
    lam[cons.obstacle_row(node[inner], obstacle[inner])] = force[inner] / Tu
    for c in result.contacts:
        hit = cons.pair_rows([(c.i, c.j)])[0]
        if hit >= 0:
            lam[hit] = c.force / Tu
    nodal = max(float(np.max(problem.model.nodal_weight())), problem.l * 1e-300)
    floor = tol.ZERO_TENSION_NODAL * max(nodal, problem.l)
    g, nA, vA, nB, vB, hess = cons.values_and_gradients(r)
    # kept as equalities: constraints with a non-zero multiplier (a compressive "equilibrium" keeps its
    # links too) and taut links at zero tension (a taut link cannot stretch; see the module docstring)
    taut = (cons.kind == RowKind.LINK) & (np.abs(g) <= tol.SLACK_RTOL * problem.l)
    strong = (np.abs(lam) > floor) | taut
    rows = np.flatnonzero(strong)
    n = 2 * (N - 1)
    # K = -dF/dr (interior block: coordinates 2 .. 2N - 1 of the 2(N + 1)) - sum_k lam_k Hess g_k
    fr, fc, fv = problem.model.force_jacobian_entries(r)
    inner = (fr >= 2) & (fr < 2 * N) & (fc >= 2) & (fc < 2 * N)
    hr, hc, hv = hess_entries(N, rows, lam[rows], nA, nB, hess)
    k = (np.concatenate([fr[inner] - 2, hr]), np.concatenate([fc[inner] - 2, hc]),
         np.concatenate([-fv[inner], -hv]))
    info = {"active_constraints": int(rows.size),
            "weakly_active_links": int(np.sum(taut[:N] & (np.abs(T) <= floor)))}
    return _Parts(k, grad_entries(N, rows, nA, vA, nB, vB), n, int(rows.size), info)


def stiffness_parts(result: Equilibrium) -> tuple[sp.csr_matrix, sp.csr_matrix, dict]:
    """``K`` and the gradients ``G`` of the strongly active rows (sparse, scaled units; see the module docstring),
    and facts about the constraint set."""
    return _parts(result).matrices()


def reduced_stiffness(result: Equilibrium) -> tuple[np.ndarray, dict, np.ndarray]:
    """``Z^T K Z`` in scaled units (dense; see module docstring), facts about the constraint set, and ``Z``."""
    return _reduced(*stiffness_parts(result))


def _reduced(K: sp.csr_matrix, G: sp.csr_matrix, info: dict) -> tuple[np.ndarray, dict, np.ndarray]:
    import scipy.linalg as sla   # imported on use (~0.3 s): a convex answer's stability needs no spectrum
    Z = sla.null_space(G.toarray()) if G.shape[0] else np.eye(K.shape[0])
    Kr = Z.T @ K.toarray() @ Z
    return Kr, dict(info, tangent_dimension=int(Z.shape[1])), Z


def _sparse(result: Equilibrium, parts: _Parts) -> bool:
    """Whether the sparse assessment applies: more than STABILITY_DENSE_MAX_SEGMENTS links and more free
    directions than the eigenvalues it computes (with a handful the dense form is cheap and complete)."""
    return result.scene.segments > STABILITY_DENSE_MAX_SEGMENTS and parts.n - parts.m > SPARSE_EIGENVALUES + 1


def _unit_move(move: np.ndarray) -> np.ndarray:
    """A mode as interior-node displacements (N-1, 2), scaled to a largest node move of 1."""
    move = move.reshape(-1, 2)
    return move / max(float(np.max(np.hypot(move[:, 0], move[:, 1]))), 1e-300)


#: above this many links the stability is assessed sparsely (:func:`sparse_spectrum`: the eigenvalues of Z^T K Z
#: nearest zero by shift-invert Lanczos/Arnoldi on the KKT matrix, O(N) per iteration: measured 1-2 ms at
#: N = 100, 5 ms at 1000); the dense reduced stiffness (every eigenvalue) is O(N^3): 1 ms at N = 30, 5-19 ms
#: at 100, 0.5 s at 800
STABILITY_DENSE_MAX_SEGMENTS = 64
#: how many eigenvalues nearest zero the sparse assessment computes (the lowest modes of a string: an
#: instability is one of its softest modes)
SPARSE_EIGENVALUES = 6
#: the shift of the shift-invert, relative to the spectrum's scale (below zero: a neutral zero eigenvalue is not
#: singular there), a tenth of the neutral threshold STABILITY_NEUTRAL_RTOL: a string's softest eigenvalues fall
#: as 1/N^2 (6e-10 x scale at N = 1e5 for a catenary on a disk), and a larger shift (it was 1e-7) maps them all
#: onto ~1/shift, where ARPACK separates them slowly (75 applications of the inverse at N = 1e5, 4.2 s, against
#: 1.2 s with 1e-10; the eigenvalues agree to 2e-8 of themselves)
SPARSE_SHIFT_RTOL = 0.1 * tol.STABILITY_NEUTRAL_RTOL


#: ARPACK's ``tol`` in the sparse assessment (a Ritz value mu of the shifted inverse is accepted when its residual
#: estimate is below SPARSE_EIGEN_RTOL |mu|, so each eigenvalue is relatively accurate to about this much, far below
#: the verdict's threshold STABILITY_NEUTRAL_RTOL x scale).  On the bench grid (N = 100) 1e-8 takes 21.4
#: applications of the shifted inverse per assessment against 25.5 with 1e-10 (ARPACK's first pass of ncv = 20
#: vectors is the floor: 1e-6 takes 21.3); eigenvalues equal to the 1e-10 ones within 2e-9 of the smallest
SPARSE_EIGEN_RTOL = 1e-8


#: the regularisation of the sparse KKT matrix's constraint block, relative to the spectrum's scale
SPARSE_PENALTY_RTOL = 1e-13


def _summed(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, n: int) -> tuple:
    """COO triplets of an n x n matrix with the duplicates summed (one sort; no sparse-matrix construction)."""
    key, inv = np.unique(rows.astype(np.int64) * n + cols, return_inverse=True)
    return key // n, key % n, np.bincount(inv.ravel(), vals, minlength=key.size)


#: the widest band (sub- and super-diagonals each) the sparse assessment factorises as a banded matrix (LAPACK
#: dgbtrf/dgbtrs, partial pivoting); a string's KKT matrix in the interleaved order (a constraint row right after
#: the last coordinate it touches) has 5 and 5, the same with obstacle rows; wider (pairs of nodes far apart)
#: goes to the sparse LU.  At N = 100 the banded solve costs 0.4x SuperLU's (10 us against 25 us, applied ~21
#: times per assessment), the factorisation 0.5x
SPARSE_BAND_MAX = 16


def _banded_inverse(rows, cols, vals, gr, gc, n: int, m: int):
    """b -> the first n entries of A^-1 [b; 0] for the (n + m) KKT matrix A given by COO triplets (duplicates
    add up), factorised as a banded matrix in the interleaved order; None when its band is wider than
    SPARSE_BAND_MAX or the factorisation reports a zero pivot."""
    from scipy.linalg import lapack
    key = np.concatenate([np.arange(n, dtype=float), np.full(m, -1.0)])
    np.maximum.at(key, gr + n, gc + 0.5)   # constraint row k: after the last coordinate its gradient touches
    pos = np.empty(n + m, dtype=int)
    pos[np.argsort(key, kind="stable")] = np.arange(n + m)
    pr, pc = pos[rows], pos[cols]
    kl, ku = int(np.max(pr - pc)), int(np.max(pc - pr))
    if max(kl, ku) > SPARSE_BAND_MAX:
        return None
    ab = np.bincount((kl + ku + pr - pc) * (n + m) + pc, weights=vals,
                     minlength=(2 * kl + ku + 1) * (n + m)).reshape(2 * kl + ku + 1, n + m)   # np.add.at: 4x slower
    lub, piv, info = lapack.dgbtrf(ab, kl, ku)
    if info != 0:
        return None
    rhs = np.zeros(n + m)
    head = pos[:n]

    def inverse(b):
        rhs[head] = b.ravel()
        x, _info = lapack.dgbtrs(lub, kl, ku, rhs, piv)
        return x[head]
    return inverse


def sparse_spectrum(parts: _Parts, symmetric: bool, vectors: bool = False) -> tuple:
    """The eigenvalues of Z^T K Z nearest zero (Z: the null space of G, never formed), the spectrum's scale (the
    bound sqrt(||K||_1 ||K||_inf) on every |eigenvalue|) and the tangent dimension (n minus the active rows;
    with ``vectors`` also the eigenvectors, columns in the interior coordinates, in null(G)).

    (Z^T K Z - s)^-1 acts as x = Z (Z^T K Z - s)^-1 Z^T b, the first block of the solve of the sparse KKT
    system [[K - s I, G^T], [G, 0]] [x; mu] = [b; 0], assembled from ``parts``' triplets and factorised once
    (:func:`_banded_inverse`, O(N) for a string; SuperLU for wide bands)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla_s
    n, m = parts.n, parts.m
    dim = n - m
    kr, kc, kv = parts.k
    if symmetric:   # 0.5 (K + K^T)
        kr, kc, kv = np.concatenate([kr, kc]), np.concatenate([kc, kr]), np.concatenate([0.5 * kv, 0.5 * kv])
    kr, kc, kv = _summed(kr, kc, kv, n)
    # the scale: a bound on every |eigenvalue| of Z^T K Z (||Z^T K Z||_2 <= ||K||_2 <= sqrt(||K||_1 ||K||_inf));
    # a Lanczos run for the largest eigenvalue cost 20x the shift-invert solve itself (12 ms vs 0.6 ms at N = 100)
    absv = np.abs(kv)
    scale = max(float(np.sqrt(np.bincount(kc, absv, minlength=n).max() * np.bincount(kr, absv, minlength=n).max())),
                1e-300)
    shift = -SPARSE_SHIFT_RTOL * scale
    # the (2, 2) block -eps I: dependent active rows (a grounded node's link and ground rows) leave the KKT
    # matrix singular; with it the solve is the penalty form (K - s + G^T G / eps) x = b, exact to O(eps)
    gr, gc, gv = parts.g
    head, tail = np.arange(n), np.arange(n, n + m)
    vals = np.concatenate([kv, np.full(n, -shift), gv, gv, np.full(m, -SPARSE_PENALTY_RTOL * scale)])
    rows, cols = np.concatenate([kr, head, gc, gr + n, tail]), np.concatenate([kc, head, gr + n, gc, tail])
    from .solvers.blas_threads import single_blas_thread   # with scipy, where sparse work is done
    with single_blas_thread():   # the banded LU, its solves and ARPACK's dgemv (see single_blas_thread)
        inverse = _banded_inverse(rows, cols, vals, gr, gc, n, m)
        if inverse is None:   # wide coupling (self-contact pairs far apart along the string): sparse LU
            lu = sla_s.splu(sp.csc_matrix((vals, (rows, cols)), shape=(n + m, n + m)))
            rhs = np.zeros(n + m)

            def inverse(b):
                rhs[:n] = b.ravel()
                return lu.solve(rhs)[:n]
        op = sla_s.LinearOperator((n, n), matvec=inverse, dtype=float)
        k = min(SPARSE_EIGENVALUES, dim - 1)
        # eigenvectors only when asked: ARPACK's Ritz vectors cost 2-4x the eigenvalues themselves at N = 100
        # (eigs 7.7 ms against 2.5 ms; the eigenvalues agree to 1e-14 of the spectrum's scale)
        solve_eig = sla_s.eigsh if symmetric else sla_s.eigs
        found = solve_eig(op, k=k, which="LM", tol=SPARSE_EIGEN_RTOL, return_eigenvectors=vectors)
    mu, vec = found if vectors else (found, None)
    ev = shift + 1.0 / mu
    order = np.argsort(ev.real)
    if vectors:
        return ev[order], scale, dim, vec[:, order]
    return ev[order], scale, dim


#: the augmentation of the stable certificate (:func:`_stable_certificate`): strongly active row k adds
#: w_k g_k g_k^T with w_k = SPARSE_CERTIFICATE_WEIGHT x scale / |g_k|^2, which Z^T (.) Z does not see (G Z = 0).
#: Larger w brings the smallest eigenvalue of K + G^T W G towards Z^T K Z's (disk at N = 1000: 2.8e-6, 5.5e-6,
#: 6.007e-6 x scale for weights 1, 10, 1000, against 6.011e-6) and costs the Cholesky factorisation its
#: accuracy (backward error ~ kd u (1 + w) scale: 4e-15 x scale with 10, far below the smallest threshold
#: 10 SPARSE_PENALTY_RTOL x scale)
SPARSE_CERTIFICATE_WEIGHT = 10.0


def _stable_certificate(parts: _Parts, segments: int) -> tuple[float, float] | None:
    """(the neutral threshold, the spectrum's scale) when ``K_s + G^T W G - thr I`` is positive definite (K_s the
    symmetric part of K, W of SPARSE_CERTIFICATE_WEIGHT; one banded Cholesky factorisation, O(N)); None when it
    is not, or its band is wider than SPARSE_BAND_MAX.  Then every eigenvalue of Z^T K_s Z exceeds thr (for any
    orthonormal Z with G Z = 0: Z^T (K_s + G^T W G - thr I) Z = Z^T K_s Z - thr I is positive definite), the
    verdict "stable" of :func:`_classify` without an eigenvalue.  It is a sufficient test: an indefinite
    augmented matrix (a compressed string, a state near a fold) leaves the verdict to the spectrum."""
    from scipy.linalg import lapack
    n, m = parts.n, parts.m
    kr, kc, kv = parts.k
    # the lower band of K_s = 0.5 (K + K^T): an off-diagonal entry's two halves land on one lower position
    klo, khi, kw = np.maximum(kr, kc), np.minimum(kr, kc), np.where(kr == kc, kv, 0.5 * kv)
    kd = int(np.max(klo - khi, initial=0))
    if kd > SPARSE_BAND_MAX:
        return None
    ab = np.bincount((klo - khi) * n + khi, kw, minlength=(kd + 1) * n).reshape(kd + 1, n)
    # the scale of sparse_spectrum: sqrt(||K_s||_1 ||K_s||_inf) = the largest absolute row sum (K_s symmetric)
    d, j = np.divmod(np.arange(ab.size), n)
    absab = np.abs(ab).ravel()
    rowsum = np.bincount(j + d, absab, minlength=n + kd)[:n] + np.bincount(j, np.where(d > 0, absab, 0.0), minlength=n)
    scale = max(float(rowsum.max(initial=0.0)), 1e-300)
    thr = neutral_threshold(scale, segments)
    # G^T W G: per row the products of its gradient entries, each unordered pair of a row's entries once (rows
    # padded to the widest with zero entries in the row's first column, which keeps the band)
    gr, gc, gv = parts.g
    if gr.size:
        if np.any(np.diff(gr) < 0):
            order = np.argsort(gr, kind="stable")
            gr, gc, gv = gr[order], gc[order], gv[order]
        count = np.bincount(gr, minlength=m)
        start = np.cumsum(count) - count
        slot = np.arange(gr.size) - np.repeat(start, count)
        width = int(count.max())
        cols = np.repeat(gc[np.minimum(start, gr.size - 1)][:, None], width, axis=1)
        vals = np.zeros((m, width))
        cols[gr, slot], vals[gr, slot] = gc, gv
        w = SPARSE_CERTIFICATE_WEIGHT * scale / np.maximum(np.einsum("ij,ij->i", vals, vals), 1e-300)
        a, b = np.triu_indices(width)
        ca, cb = cols[:, a], cols[:, b]
        # a pair of two entries in one column (a != b) adds twice to its diagonal
        prod = (w[:, None] * vals[:, a] * vals[:, b]) * np.where((ca == cb) & (a != b), 2.0, 1.0)
        plo, phi = np.maximum(ca, cb), np.minimum(ca, cb)
        gd = int(np.max(plo - phi, initial=0))
        if gd > SPARSE_BAND_MAX:
            return None
        ab = np.vstack([ab, np.zeros((max(gd - kd, 0), n))])
        ab[:gd + 1] += np.bincount(((plo - phi) * n + phi).ravel(), prod.ravel(),
                                   minlength=(gd + 1) * n).reshape(gd + 1, n)
    ab[0] -= thr
    from .solvers.blas_threads import single_blas_thread
    with single_blas_thread():
        _factor, info = lapack.dpbtrf(ab, lower=1)
    return (thr, scale) if info == 0 else None


class SpectrumOnRead(Stability):
    """A :class:`~eqopt.result.Stability` whose verdict is settled (stable, by :func:`_stable_certificate`) and
    whose ``eigenvalues`` - those of Z^T K Z nearest zero, by the shift-invert ARPACK solve of
    :func:`sparse_spectrum`, as any other sparse verdict - are computed on the first read and kept (empty if
    that eigen-solve fails).  Equal, copied, pickled and replaced like a Stability (reading the eigenvalues)."""

    def __init__(self, verdict, eigenvalues=None, method: str = "", note: str = "", *, source=None):
        for name, value in (("verdict", StabilityVerdict(verdict)), ("method", method), ("note", note),
                            ("_values", None if eigenvalues is None else np.asarray(eigenvalues)),
                            ("_source", source)):
            object.__setattr__(self, name, value)

    @property
    def eigenvalues(self) -> np.ndarray:
        if self._values is None:
            try:
                ev = np.sort(sparse_spectrum(_parts(self._source), True)[0].real)
            except (RuntimeError, ValueError):   # ARPACK did not converge: the verdict stands without values
                ev = np.zeros(0)
            object.__setattr__(self, "_values", ev)
            object.__setattr__(self, "_source", None)
        return self._values

    @property
    def computed(self) -> bool:
        """Whether the eigenvalues have been computed (read) yet."""
        return self._values is not None

    def __repr__(self) -> str:
        ev = "<computed on read>" if self._values is None else repr(self._values)
        return f"Stability(verdict={self.verdict!r}, eigenvalues={ev}, method={self.method!r}, note={self.note!r})"


def unstable_mode(result: Equilibrium) -> tuple[float, np.ndarray] | None:
    """The most negative eigenvalue of the reduced Hessian and its mode as interior-node displacements.

    Conservative loads only; ``None`` when there is no negative eigenvalue.  The mode keeps the
    strongly active constraints to first order and is normalised to a largest node move of 1.
    """
    if not result.scene.load.is_conservative:
        return None
    parts = _parts(result)
    if _sparse(result, parts):
        if _stable_certificate(parts, result.scene.segments) is not None:
            return None   # every eigenvalue above the neutral threshold: no unstable mode
        try:
            ev, scale, _dim, vec = sparse_spectrum(parts, True, vectors=True)
        except (RuntimeError, ValueError):   # the sparse eigen-solve failed: the dense form below
            ev = None
        if ev is not None:
            if ev[0] >= -neutral_threshold(scale, result.scene.segments):
                return None
            return float(ev[0]), _unit_move(vec[:, 0].real)
    Kr, _info, Z = _reduced(*parts.matrices())
    if Kr.size == 0:
        return None
    ev, vec = np.linalg.eigh(0.5 * (Kr + Kr.T))
    if ev[0] >= -neutral_threshold(max(float(np.max(np.abs(ev))), 1e-300), result.scene.segments):
        return None
    return float(ev[0]), _unit_move(Z @ vec[:, 0])


#: ``stability=None`` (the default) assesses results of up to this many links: every scene eqopt accepts (the
#: sparse assessment above STABILITY_DENSE_MAX_SEGMENTS costs less than the solve: measured 0.05-0.08 s at
#: N = 400-1000, 0.16-0.33 s at 4000, against solves of 0.1-3 s)
STABILITY_AUTO_MAX_SEGMENTS = 10 ** 6


#: the verdict by convexity (frozen, its empty spectrum read-only: one object serves every result)
_BY_CONVEXITY = Stability("stable", np.zeros(0), "convexity", "a dead load's energy is linear (plus, for elastic links, "
                          "a convex quadratic) and its constraints convex: the minimum is global")
_BY_CONVEXITY.eigenvalues.flags.writeable = False


def default_stability(result: Equilibrium, requested: bool | None) -> Stability | None:
    """The stability a solve reports for ``requested`` (``SolveOptions.stability``): None when not assessed
    (False; None beyond STABILITY_AUTO_MAX_SEGMENTS links; an unsolved result).  With None a dead-load SOCP
    answer, or a continuum answer of a dead load with half-plane obstacles only, is stable by convexity (a linear
    energy on convex constraints: its minimum is global; the dense reduced stiffness of the continuum answer's
    100 samples had cost ~1 ms, more than the continuum solve itself)."""
    if not result.success or requested is False:
        return None
    if requested is None:
        convex = result.method == "socp" or (result.method == "continuum" and result.scene.load.is_dead
                                              and all(ob.is_convex for ob in result.scene.all_obstacles))
        if convex and not result.evidence.degenerate:   # the continuum's dead load: the same convex programme
            return _BY_CONVEXITY
        if result.scene.segments > STABILITY_AUTO_MAX_SEGMENTS:
            return None
    if result.scene.constraints or result.scene.points or result.scene.ea is not None:
        return None   # the reduced stiffness has rows for inextensible links, obstacles and pairs only
    return assess_stability(result)


def assess_stability(result: Equilibrium) -> Stability:
    """stable / unstable / neutral, with the spectrum of the reduced stiffness (see module docstring)."""
    conservative = result.scene.load.is_conservative
    method = "reduced Hessian of the Lagrangian" if conservative else "reduced linearised force Jacobian"
    if result.evidence.degenerate or result.regime_evidence.get("degenerate"):
        dim = (result.evidence.degeneracy.family_dimension if result.evidence.degeneracy is not None
               else result.regime_evidence.get("family_dimension"))
        return Stability("neutral", np.zeros(0), method,
                         f"degenerate family of equilibria (dimension {dim}): neutral along the family")
    parts = _parts(result)
    if _sparse(result, parts):
        cert = _stable_certificate(parts, result.scene.segments) if conservative else None
        if cert is not None:   # stable without an eigen-solve; the eigenvalues on read (SpectrumOnRead)
            return SpectrumOnRead("stable", None, method + " (sparse: positive definite on the tangent space, "
                                  "banded Cholesky; the eigenvalues nearest zero computed on read)",
                                  f"every eigenvalue above the neutral threshold {cert[0]:.3g} (largest <= "
                                  f"{cert[1]:.4g}): K + G^T W G - thr I is positive definite; "
                                  f"{dict(parts.info, tangent_dimension=parts.n - parts.m)}", source=result)
        try:
            ev, scale, dim = sparse_spectrum(parts, conservative)
        except (RuntimeError, ValueError) as exc:   # a singular KKT matrix (dependent rows) or no convergence
            return Stability("neutral", np.zeros(0), method + " (sparse)",
                             f"not assessed: the sparse eigen-solve failed ({exc}); solve at N <= "
                             f"{STABILITY_DENSE_MAX_SEGMENTS} for the dense assessment")
        return _classify(ev.real if conservative else ev, scale, conservative, method + " (sparse: the "
                         f"{ev.size} eigenvalues nearest zero)", dict(parts.info, tangent_dimension=int(dim)),
                         result.scene.segments)
    Kr, info, _basis = _reduced(*parts.matrices())
    if Kr.size == 0:
        return Stability("stable", np.zeros(0), method, "no free degree of freedom (fully constrained)")
    return _classify(np.linalg.eigvalsh(0.5 * (Kr + Kr.T)) if conservative else np.linalg.eigvals(Kr),
                     None, conservative, method, info, result.scene.segments)


def neutral_threshold(scale: float, segments: int) -> float:
    """|eigenvalue| below which a mode counts as neutral: STABILITY_NEUTRAL_RTOL of the spectrum's ``scale`` up to
    STABILITY_NEUTRAL_SEGMENTS links, then falling as 1/N^2 with the string's softest modes (a taut string's
    smallest eigenvalue is ~(pi / 2N)^2 of its largest), never below 10x the sparse KKT regularisation's error
    (SPARSE_PENALTY_RTOL of the scale: below that a sign is not resolved)."""
    ratio = min(1.0, tol.STABILITY_NEUTRAL_SEGMENTS / max(int(segments), 1)) ** 2
    return max(tol.STABILITY_NEUTRAL_RTOL * ratio, 10.0 * SPARSE_PENALTY_RTOL) * scale


def _classify(ev: np.ndarray, scale: float | None, conservative: bool, method: str, info: dict,
              segments: int) -> Stability:
    """The verdict from eigenvalues of the reduced stiffness (all of them, or those nearest zero with the
    spectrum's ``scale``)."""
    if conservative:
        ev = np.sort(np.asarray(ev, dtype=float))
        scale = max(float(np.max(np.abs(ev))), 1e-300) if scale is None else scale
        thr = neutral_threshold(scale, segments)
        if ev[0] < -thr:
            verdict = "unstable"
        elif ev[0] <= thr:
            verdict = "neutral"
        else:
            verdict = "stable"
        note = f"smallest eigenvalue {ev[0]:.4g} (largest {max(float(ev[-1]), scale):.4g}); {info}"
        return Stability(verdict, ev, method, note)
    ev = np.asarray(ev)
    ev = ev[np.argsort(ev.real)]
    scale = max(float(np.max(np.abs(ev))), 1e-300) if scale is None else scale
    thr = neutral_threshold(scale, segments)
    flutter = bool(np.any(np.abs(ev.imag) > thr))
    if ev[0].real < -thr or flutter:
        verdict = "unstable"
        why = "flutter (complex eigenvalues)" if flutter else "divergence (negative eigenvalue)"
    elif ev[0].real <= thr:
        verdict, why = "neutral", "zero eigenvalue"
    else:
        verdict, why = "stable", "all eigenvalues real and positive"
    note = f"{why}; smallest Re {ev[0].real:.4g}, max |Im| {float(np.max(np.abs(ev.imag))):.3g}; {info}"
    return Stability(verdict, ev, method, note)
