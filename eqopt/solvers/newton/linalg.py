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

__all__ = ["NewtonMatrix", "lm_step", "norm"]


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
