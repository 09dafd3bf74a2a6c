"""Linear algebra of the Newton core: banded / sparse LU of the Newton matrix, the LM step.

With the unknowns ordered along the string the Newton matrix is banded
(bandwidth ~6) and solved by LAPACK's banded LU (``scipy.linalg.solve_banded``);
self-contact pairs couple distant nodes, and then the sparse LU
(``scipy.sparse.linalg.splu``) is used.  When the matrix is singular the
regularised least-squares (Levenberg-Marquardt) step
``(J^T J + mu I) dz = -J^T R`` with ``mu = cfg.NEWTON.lm_reg * max diag(J^T J)``
is the fallback (on a degenerate family it is the minimum-norm least-squares
step and moves along the family to a member).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ... import tolerances as tol
from .. import settings as cfg

__all__ = ["NewtonMatrix", "lm_step", "norm", "smallest_singular_values"]


class NewtonMatrix:
    """Newton-matrix solves for one system: LAPACK banded LU when banded, sparse LU otherwise.

    ``order`` is a symmetric permutation making the matrix banded (None: use the sparse LU).
    """

    def __init__(self, size: int, order: np.ndarray | None):
        self.n = size
        self.pos = None
        self._cache = None
        if order is not None:
            self.pos = np.empty(self.n, dtype=int)
            self.pos[order] = np.arange(self.n)
            self.order = order

    def matrix(self, r, c, v) -> sp.csc_matrix:
        return sp.csc_matrix((v, (r, c)), shape=(self.n, self.n))

    def solve(self, r, c, v, rhs) -> np.ndarray:
        """J^{-1} rhs; raises LinAlgError / RuntimeError when J is singular."""
        if self.pos is None:
            return spla.splu(self.matrix(r, c, v)).solve(rhs)
        if self._cache is None or self._cache[0] is not r:
            pr, pc = self.pos[r], self.pos[c]
            lo, up = int(max(np.max(pr - pc, initial=0), 0)), int(max(np.max(pc - pr, initial=0), 0))
            self._cache = (r, lo, up, (up + pr - pc) * self.n + pc)
        _, lo, up, flat = self._cache
        ab = np.bincount(flat, weights=v, minlength=(lo + up + 1) * self.n).reshape(lo + up + 1, self.n)
        x = sla.solve_banded((lo, up), ab, rhs[self.order], check_finite=False)
        out = np.empty_like(x)
        out[self.order] = x
        return out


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
    for _ in range(12):
        w = J.T @ (J @ v)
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
