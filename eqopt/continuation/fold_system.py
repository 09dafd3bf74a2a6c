r"""The equations of a fold followed in two parameters: a minimally augmented active-set system.

A fold (saddle-node) of the active-set equations ``R(z; a, b) = 0`` in the first parameter ``a`` is a state
where the Newton matrix ``J = dR/dz`` is singular.  Along the second parameter ``b`` the folds form a curve
in the (a, b) plane, the boundary between regimes of a two-parameter diagram.  Its equations (Govaerts,
*Numerical methods for bifurcations of dynamical equilibria*, SIAM 2000, ch. 4; the "minimally augmented"
system of AUTO / MatCont / BifurcationKit):

    R(z; a, b) = 0,    g(z; a, b) = 0,    w t . (u - u_pred) = 0,           u = (z, a, b)

with the test function ``g`` from the bordered system

    [[J, B], [C^T, 0]] [v; g] = [0; 1]

(``B``, ``C`` approximate left and right null vectors of J, fixed during one corrector and updated at every
point; the bordered matrix is regular at a simple fold, and ``g = 0`` exactly where J is singular, ``v``
then its null vector).  Its derivatives are ``dg = -w^T dJ v`` with ``w`` from the transposed bordered
system, so the gradient ``g_z`` needs only two more Jacobians: ``g_z = -(J(z + e v)^T w - J(z - e v)^T w)
/ (2 e)`` (a central difference in the direction ``v``, see :data:`HESSIAN_STEP`), and ``g_a``, ``g_b``
are ``-w^T (J(z; a +- d) v)`` differences.  The last row is the pseudo-arclength equation in
(z, a, b): Newton with the project's damped corrector (:func:`~eqopt.solvers.newton.iterate`) on
``[[J, R_a, R_b], [g_z, g_a, g_b], [w t^T]]`` (size n + 2; sparse LU, the two border rows dense).

:class:`Plane` holds the scene over (a, b) in fixed scaled units (lengths by x0, loads by |g|: one of the two
parameters is a load ratio to gravity), so that z means the same everywhere.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..cache import BoundedCache
from ..constraints import ConstraintSet, normalise_pairs
from ..scene import Scene
from ..solvers.base import DiscreteProblem
from ..solvers.newton import ActiveSystem
from .bordered import FD_STEP
from .sweeps import scene_at

__all__ = ["Plane", "FoldSystem", "Triplets", "fold_vectors", "fold_tangent", "HESSIAN_STEP"]

#: step of the central difference of J along the null vector v (largest |e v| component): truncation
#: O(e^2) of a smooth R, round-off ~ eps |J| / e ~ 1e-10 relative: g_z is then good to ~1e-9, far more than
#: Newton needs (quadratic convergence is kept to residuals ~1e-12)
HESSIAN_STEP = 1e-6
_CACHE = 24


class Plane:
    """The scene over parameters ``(first, second)`` = (a, b) in fixed scaled units (module docstring)."""

    def __init__(self, scene: Scene, first: str, second: str, pairs: np.ndarray | None = None):
        if first == second:
            raise ValueError(f"the two parameters must differ, got {first!r} twice")
        self.scene, self.first, self.second = scene, first, second
        # the two parameters differ, so at least one is a load ratio to gravity: loads in units of |g|
        self.q = abs(scene.load.intensity("g"))
        if self.q == 0.0:
            raise ValueError("scene.load.g is 0: a fold curve over a load ratio to gravity needs gravity")
        self.pairs = normalise_pairs(pairs)
        self._cache = BoundedCache(_CACHE, "fold plane: (problem, constraints) by (a, b)")

    def scene_at(self, a: float, b: float) -> Scene:
        return scene_at(scene_at(self.scene, self.second, b), self.first, a)

    def at(self, a: float, b: float) -> tuple[DiscreteProblem, ConstraintSet]:
        key = (float(a), float(b))
        return self._cache.get_or_build(key, lambda: self._build(key))

    def _build(self, key: tuple[float, float]) -> tuple[DiscreteProblem, ConstraintSet]:
        prob = DiscreteProblem.from_scene(self.scene_at(*key), load_unit=self.q)
        return prob, ConstraintSet.build(prob, self.pairs)

    def system(self, a: float, b: float, active: np.ndarray) -> ActiveSystem:
        prob, cons = self.at(a, b)
        return ActiveSystem(prob, cons, active)

    def jacobian(self, z, a, b, active) -> "Triplets":
        sysm = self.system(a, b, active)
        return Triplets(*sysm.jacobian(z), sysm.size)

    def steps(self, a: float, b: float) -> tuple[float, float]:
        """Central-difference steps in a and b (:data:`~eqopt.continuation.bordered.FD_STEP` relative)."""
        return FD_STEP * max(1.0, abs(a)), FD_STEP * max(1.0, abs(b))

    def d_residual(self, z, a, b, active) -> tuple[np.ndarray, np.ndarray]:
        """(dR/da, dR/db) at (z; a, b) by central differences."""
        da, db = self.steps(a, b)
        Ra = (self.system(a + da, b, active).residual(z) - self.system(a - da, b, active).residual(z)) / (2 * da)
        Rb = (self.system(a, b + db, active).residual(z) - self.system(a, b - db, active).residual(z)) / (2 * db)
        return Ra, Rb


class Triplets:
    """A sparse n x n matrix as COO triplets (duplicates add up), with the products the fold system needs
    (no sparse-matrix construction: scipy's costs more than the products at these sizes)."""

    def __init__(self, rows, cols, vals, n):
        self.rows, self.cols, self.vals, self.n = rows, cols, vals, n

    def matvec(self, x: np.ndarray) -> np.ndarray:
        return np.bincount(self.rows, self.vals * x[self.cols], self.n)

    def rmatvec(self, y: np.ndarray) -> np.ndarray:
        return np.bincount(self.cols, self.vals * y[self.rows], self.n)

    def toarray(self) -> np.ndarray:
        out = np.zeros((self.n, self.n))
        np.add.at(out, (self.rows, self.cols), self.vals)
        return out

    def bordered(self, cols: np.ndarray, rows: np.ndarray) -> sp.csc_matrix:
        """``[[J, cols], [rows, 0]]`` (csc): ``cols`` (n, k) extra columns, ``rows`` (k', n + k) extra rows."""
        n, k = self.n, cols.shape[1]
        m = rows.shape[0]
        cr, cc = np.meshgrid(np.arange(n), np.arange(k), indexing="ij")
        rr, rc = np.meshgrid(np.arange(m), np.arange(rows.shape[1]), indexing="ij")
        r = np.concatenate([self.rows, cr.ravel(), n + rr.ravel()])
        c = np.concatenate([self.cols, n + cc.ravel(), rc.ravel()])
        v = np.concatenate([self.vals, cols.ravel(), rows.ravel()])
        return sp.csc_matrix((v, (r, c)), shape=(n + m, n + k))


def fold_vectors(J: Triplets, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(v, w, g): right and left vectors and the test function of the bordered system (module docstring)."""
    n = J.n
    lu = spla.splu(J.bordered(B.reshape(n, 1), np.append(C, 0.0).reshape(1, n + 1)))
    e = np.zeros(n + 1)
    e[-1] = 1.0
    x, y = lu.solve(e), lu.solve(e, trans="T")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise RuntimeError("the bordered fold matrix is singular")
    return x[:n], y[:n], float(x[-1])


class FoldSystem:
    """The minimally augmented fold equations plus the arclength row, for :func:`~eqopt.solvers.newton.iterate`.

    Unknowns ``u = (z, a, b)``; ``B``, ``C`` the bordering vectors; ``pred``, ``t``, ``w`` the predicted
    point, the unit tangent and the arclength weights (``t`` = e_b, ``w`` = 1 and ``pred[-1]`` = b* pins
    b = b*: the fold at one value of the second parameter).
    """

    def __init__(self, plane: Plane, active, B, C, pred, t, w):
        self.plane, self.active = plane, np.asarray(active, dtype=bool)
        self.B, self.C, self.pred, self.t, self.w = B, C, pred, t, w
        base = plane.system(pred[-2], pred[-1], self.active)
        self.base = base
        self.p, self.N, self.l, self.load_ref, self.nx = base.p, base.N, base.l, base.load_ref, base.nx
        self.size = base.size + 2

    def residual(self, u: np.ndarray) -> np.ndarray:
        z, a, b = u[:-2], u[-2], u[-1]
        R = self.plane.system(a, b, self.active).residual(z)
        try:
            g = fold_vectors(self.plane.jacobian(z, a, b, self.active), self.B, self.C)[2]
        except RuntimeError:
            g = np.inf
        return np.concatenate([R, [g, np.dot(self.w * self.t, u - self.pred)]])

    def rows(self, u: np.ndarray) -> tuple:
        """(J, R_a, R_b, g-row (n + 2,), v, w, g) at ``u``."""
        return fold_rows(self.plane, self.active, u, self.B, self.C)

    def jacobian(self, u: np.ndarray):
        J, Ra, Rb, grow, _v, _w, _g = self.rows(u)
        n = J.n
        rows = np.concatenate([J.rows, np.arange(n), np.arange(n), np.full(n + 2, n), np.full(n + 2, n + 1)])
        cols = np.concatenate([J.cols, np.full(n, n), np.full(n, n + 1), np.arange(n + 2), np.arange(n + 2)])
        return rows, cols, np.concatenate([J.vals, Ra, Rb, grow, self.w * self.t])

    def band_order(self):
        return None  # two dense border rows: sparse LU

    def max_multiplier(self, u: np.ndarray) -> float:
        return self.base.max_multiplier(u[:-2])


def fold_rows(plane: Plane, active, u, B, C) -> tuple:
    """J, R_a, R_b, the test function's gradient (g_z, g_a, g_b), and v, w, g at ``u`` = (z, a, b)."""
    z, a, b = u[:-2], u[-2], u[-1]
    J = plane.jacobian(z, a, b, active)
    v, w, g = fold_vectors(J, B, C)
    e = HESSIAN_STEP / max(float(np.max(np.abs(v))), 1e-300)
    gz = -(plane.jacobian(z + e * v, a, b, active).rmatvec(w) - plane.jacobian(z - e * v, a, b, active).rmatvec(w)) \
        / (2 * e)
    da, db = plane.steps(a, b)
    ga = -w @ (plane.jacobian(z, a + da, b, active).matvec(v) - plane.jacobian(z, a - da, b, active).matvec(v)) / (2 * da)
    gb = -w @ (plane.jacobian(z, a, b + db, active).matvec(v) - plane.jacobian(z, a, b - db, active).matvec(v)) / (2 * db)
    Ra, Rb = plane.d_residual(z, a, b, active)
    return J, Ra, Rb, np.concatenate([gz, [ga, gb]]), v, w, g


def fold_tangent(plane: Plane, active, u, B, C, t_prev, wts) -> np.ndarray:
    """Unit tangent (weighted norm, ``t . wts t_prev > 0``) of the fold curve at ``u``."""
    J, Ra, Rb, grow, _v, _w, _g = fold_rows(plane, active, u, B, C)
    n = J.n
    A = J.bordered(np.column_stack([Ra, Rb]), np.vstack([grow, wts * t_prev]))
    rhs = np.zeros(n + 2)
    rhs[-1] = 1.0
    t = spla.splu(A).solve(rhs)
    if not np.all(np.isfinite(t)):
        raise RuntimeError("the fold curve's tangent system is singular")
    return t / np.sqrt(np.sum(wts * t * t))
