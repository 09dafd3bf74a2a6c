"""Linear algebra of the Newton core: banded / sparse LU of the Newton matrix, the LM step.

With the unknowns ordered along the string the Newton matrix is banded
(bandwidth ~6) and solved by LAPACK's banded LU (``scipy.linalg.solve_banded``);
self-contact pairs couple distant nodes, and then the sparse LU
(``scipy.sparse.linalg.splu``) is used.  When the matrix is singular the
regularised least-squares (Levenberg-Marquardt) step
``(J^T J + mu I) dz = -J^T R`` with ``mu = cfg.NEWTON.lm_reg * max diag(J^T J)``
is the fallback (on a degenerate family it is the minimum-norm least-squares
step and moves along the family to a member); in band order it is a banded
Cholesky solve (``J^T J`` has twice J's bandwidth).  The sparse matrix of a
system is assembled into a CSC structure built once per system (only the
values are summed each step).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .. import settings as cfg

#: LAPACK's banded LU solve (what scipy.linalg.solve_banded calls after its checks and copies)
_gbsv, = sla.get_lapack_funcs(("gbsv",), (np.zeros(1),))

__all__ = ["NewtonMatrix", "lm_step", "norm", "smallest_singular_values", "permutation_sign", "lu_determinant_sign"]


class NewtonMatrix:
    """Newton-matrix solves for one system: LAPACK banded LU when banded, sparse LU otherwise.

    ``order`` is a symmetric permutation making the matrix banded (None: use the sparse LU).
    """

    def __init__(self, size: int, order: np.ndarray | None):
        self.n = size
        self.pos = None
        self._cache = None
        self._csc = None
        if order is not None:
            self.pos = np.empty(self.n, dtype=int)
            self.pos[order] = np.arange(self.n)
            self.order = order

    def matrix(self, r, c, v) -> sp.csc_matrix:
        """The CSC matrix of COO triplets (duplicates summed).  The structure (sorted row indices per column,
        and where each triplet lands) is built once for the ``r`` array of a system (the same object every
        iteration, :meth:`ActiveSystem.jacobian`); each call then only sums the values into it (scipy's
        COO -> CSC conversion was half of a Newton step with contact pairs)."""
        hit = self._csc
        if hit is None or hit[0] is not r or hit[1] is not c:
            r, c = np.asarray(r), np.asarray(c)
            key = c.astype(np.int64) * self.n + r
            uniq, slot = np.unique(key, return_inverse=True)
            indptr = np.searchsorted(uniq // self.n, np.arange(self.n + 1)).astype(np.int32)
            hit = self._csc = (r, c, slot.ravel(), (uniq % self.n).astype(np.int32), indptr)
        _, _, slot, indices, indptr = hit
        data = _summed(slot, v, indices.size)
        m = sp.csc_matrix((data, indices, indptr), shape=(self.n, self.n))
        m.has_sorted_indices = True   # built sorted and without duplicates
        return m

    def solve(self, r, c, v, rhs) -> np.ndarray:
        """J^{-1} rhs; raises LinAlgError / RuntimeError when J is singular."""
        if self.pos is None:
            return spla.splu(self.matrix(r, c, v)).solve(rhs)
        if self._cache is None or self._cache[0] is not r:
            pr, pc = self.pos[r], self.pos[c]
            lo, up = int(max(np.max(pr - pc, initial=0), 0)), int(max(np.max(pc - pr, initial=0), 0))
            # LAPACK's gbsv layout: lo + up + 1 rows of the band under lo rows for the LU's fill (what
            # scipy.linalg.solve_banded copies its input into), entries summed straight into it
            self._cache = (r, lo, up, (lo + up + pr - pc) * self.n + pc)
        _, lo, up, flat = self._cache
        if self.n < 2 or lo == up == 1:   # solve_banded's own special cases (1 x 1; gtsv when tridiagonal)
            ab = _summed(flat - lo * self.n, v, (lo + up + 1) * self.n).reshape(lo + up + 1, self.n)
            x = sla.solve_banded((lo, up), ab, rhs[self.order], check_finite=False)
        else:
            ab = _summed(flat, v, (2 * lo + up + 1) * self.n).reshape(2 * lo + up + 1, self.n)
            _lu, _piv, x, info = _gbsv(lo, up, ab, rhs[self.order], overwrite_ab=True, overwrite_b=True)
            if info > 0:
                raise np.linalg.LinAlgError("singular matrix")
            if info < 0:
                raise ValueError(f"illegal value in argument {-info} of LAPACK gbsv")
        out = np.empty_like(x)
        out[self.order] = x
        return out

    def least_squares(self, r, c, v, R) -> np.ndarray:
        """The regularised least-squares step of :func:`lm_step` for J (triplets) and R.  In band order
        ``J^T J + mu I`` is banded (twice J's bandwidth) and symmetric positive definite: a banded
        Cholesky solve; the sparse LU where there is no band order or the Cholesky fails."""
        J = self.matrix(r, c, v)
        if self.pos is None:
            return lm_step(J, R)
        JtJ = (J.T @ J).tocoo()
        p, q = self.pos[JtJ.row], self.pos[JtJ.col]
        low = p >= q
        k = int(np.max(p[low] - q[low], initial=0))
        ab = _summed((p[low] - q[low]) * self.n + q[low], JtJ.data[low], (k + 1) * self.n).reshape(k + 1, self.n)
        mu = cfg.NEWTON.lm_reg * max(float(ab[0].max(initial=0.0)), 1.0)
        ab[0] += mu
        try:
            x = sla.solveh_banded(ab, -(J.T @ R)[self.order], lower=True, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            return lm_step(J, R)
        out = np.empty_like(x)
        out[self.order] = x
        return out


def _summed(index: np.ndarray, values: np.ndarray, size: int) -> np.ndarray:
    """``values`` summed into ``size`` bins by ``index``, in input order (np.bincount; float even when empty,
    where bincount returns integers)."""
    return np.bincount(index, weights=values, minlength=size).astype(float, copy=False)


def permutation_sign(p: np.ndarray) -> int:
    """Sign of a permutation given as an index array (+1 even, -1 odd: a cycle of even length flips it)."""
    seen = np.zeros(p.size, dtype=bool)
    sign = 1
    for i in range(p.size):
        if not seen[i]:
            j, k = i, 0
            while not seen[j]:
                seen[j] = True
                j = p[j]
                k += 1
            if k % 2 == 0:
                sign = -sign
    return sign


def lu_determinant_sign(lu) -> int:
    """Sign of ``det A`` from SuperLU's factors of ``A`` (``spla.splu``: unit L, row and column permutations):
    the signs of U's diagonal times the two permutations' signs (0 with a zero pivot)."""
    return int(np.prod(np.sign(lu.U.diagonal()))) * permutation_sign(lu.perm_r) * permutation_sign(lu.perm_c)


def norm(v: np.ndarray) -> float:
    """Euclidean norm without BLAS (BLAS threads contend on a shared machine: 10 ms for 12k entries)."""
    return float(np.sqrt(np.sum(v * v)))


def lm_step(J: sp.csc_matrix, R: np.ndarray) -> np.ndarray:
    """Regularised least-squares step (J^T J + mu I) dz = -J^T R (NaN if even that fails)."""
    JtJ = (J.T @ J).tocsc()
    mu = cfg.NEWTON.lm_reg * max(float(JtJ.diagonal().max(initial=0.0)), 1.0)
    A = JtJ + mu * sp.identity(J.shape[1], format="csc")
    try:
        return spla.spsolve(A, -(J.T @ R))
    except (RuntimeError, ValueError):
        return np.full(J.shape[1], np.nan)


def smallest_singular_values(J: sp.spmatrix, k: int = 4, iterations: int = 6, seed: int = 0
                             ) -> tuple[np.ndarray, float]:
    """The ``k`` smallest singular values of the sparse square ``J`` and an estimate of the largest, in O(nnz).

    Block inverse iteration on ``J^T J`` with one sparse LU of ``J`` (no dense SVD):
    ``X <- J^{-1} J^{-T} X`` then orthonormalise, ``iterations`` times, and Rayleigh-Ritz on
    ``J Q`` (a thin (n, k) SVD).  Each sweep multiplies the error in a Ritz vector by
    ``(sigma_i / sigma_{k+1})^2``, so an exact null vector (sigma ~ eps) is resolved in one
    sweep and well-separated small values in a few.  An exactly singular ``J`` (zero pivot)
    is factored as ``J + delta I`` with ``delta = eps_rel * sigma_max``: its near-null vectors are
    those of ``J`` to within ``delta``.  The largest singular value comes from a few power steps on
    ``J^T J``.  Returns (sorted small values (<= k), sigma_max).
    """
    J = sp.csc_matrix(J)
    n = J.shape[0]
    if n == 0:
        return np.zeros(0), 0.0
    rng = np.random.default_rng(seed)
    v = rng.standard_normal(n)
    smax = 0.0
    JT = J.T    # a transposed view, made once (each J.T builds a new matrix object)
    for _ in range(12):
        w = JT @ (J @ v)
        nw = norm(w)
        if nw == 0.0:
            break
        smax = np.sqrt(nw / max(norm(v), 1e-300))
        v = w / nw
    smax = max(smax, float(abs(J).max()) if J.nnz else 0.0)
    if smax == 0.0:
        return np.zeros(min(k, n)), 0.0
    k = min(k, n)
    try:
        lu = spla.splu(J)
        if not np.all(np.isfinite(lu.U.diagonal())) or np.min(np.abs(lu.U.diagonal())) == 0.0:
            raise RuntimeError("zero pivot")
    except RuntimeError:
        lu = spla.splu((J + 64 * np.finfo(float).eps * smax * sp.identity(n, format="csc")).tocsc())
    X = np.linalg.qr(rng.standard_normal((n, k)))[0]
    for _ in range(iterations):
        Y = lu.solve(X, trans="T")
        Z = lu.solve(Y)
        if not np.all(np.isfinite(Z)):
            break
        X = np.linalg.qr(Z)[0]
    s = np.linalg.svd(J @ X, compute_uv=False)
    return np.sort(s), float(smax)
