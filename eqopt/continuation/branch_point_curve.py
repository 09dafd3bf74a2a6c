r"""Two-parameter continuation of a symmetry-breaking branch point: :func:`branch_point_curve`.

A mirror-symmetric scene (the tent's g - h: a horizontal chord, loads symmetric about its bisector) has
symmetric branches on which a pitchfork breaks the symmetry: the Newton matrix ``J`` becomes singular with
an *antisymmetric* null vector ``v`` (the arch's branch point at h/g = L/x0, where its end tangents turn
horizontal).  The fold system of :mod:`eqopt.continuation.fold_system` is singular there: the load direction
``R_a`` is symmetric and so lies in the range of ``J``, and ``(v, 0, 0)`` is a null vector of the augmented
matrix.  With the reflection ``S`` (node i <-> N - i, x -> x_start + x_end - x, link j <-> N - 1 - j; ``P``
its linear part) the standard remedy for equivariant problems (Werner & Spence 1984; Govaerts 2000, ch. 7)
is to unfold the residual by an antisymmetric vector and pin the antisymmetric part of the state:

    R(z; a, b) + mu B = 0,    g(z; a, b) = 0,    C . (z - S z) / 2 = 0,    w t . (u - u_pred) = 0

with ``u = (z, mu, a, b)``, ``B``, ``C`` the antisymmetric left and right null-vector estimates of ``J``
that border the test function ``g`` (as for a fold; with antisymmetric borders ``g`` is the test function
of ``J``'s antisymmetric block, and ``v`` comes out antisymmetric).  At a simple symmetry-breaking branch
point the matrix of this system splits into the antisymmetric block ``[[J_a, B], [C^T, 0]]`` (regular: the
fold-vector bordering) and the symmetric block ``[[J_s, R_a], [g_z, g_a]]`` (regular where ``g`` crosses
zero transversally along the symmetric branch), so Newton converges quadratically; ``mu`` = 0 at a
solution (to round-off: a check that the point is a branch point of the symmetric branch).

The walk, its step control, the located points and the result are :func:`~eqopt.continuation.fold_curve`'s
(a :class:`~eqopt.continuation.fold_continuation.FoldCurve`); a point's ``transversality`` |w.R_a| and
``curvature`` w.J_z[v]v are both 0 here by symmetry (the signature of a pitchfork, not of a fold).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..scene import Scene
from .branches import BRANCH_POINT, SpecialPoint
from .fold_continuation import FoldCurve, _null_pair, _targets, _validate, _Walker, both_ways, scaled_state
from .fold_system import Plane, fold_rows, fold_vectors

__all__ = ["branch_point_curve", "Mirror", "BranchPointSystem"]

#: a branch point is symmetry-breaking when its null vector's antisymmetric part carries at least this share
#: of its norm (a simple pitchfork of a symmetric branch: 1 to round-off; a symmetric fold or branch point: ~0)
ANTISYMMETRIC_SHARE = 0.9
#: mirror symmetry of the start: |R(S z) - P R(z)| relative to |R_a| (the load scale of the residual) below
#: this; round-off of the residual is ~1e-12, a non-symmetric load or chord gives O(1)
SYMMETRY_TOL = 1e-6


class Mirror:
    """The reflection about the chord's bisector on the unknowns z of one active set: ``S z = P z + c``.

    Links only (no contact pairs, obstacles, user rows or free points): the symmetric branches whose
    branch points this module follows.  ``P`` is a signed permutation (x coordinates negated), an
    involution with ``P^T = P``.
    """

    def __init__(self, sysm):
        if sysm.K or sysm.M or sysm.U or sysm.P:
            raise ValueError("branch_point_curve: the branch point's active set holds contacts, obstacle rows, user "
                             "rows or free points; only a symmetric state with link rows alone is supported")
        N, n_in = sysm.N, sysm.n_in
        start, end = np.asarray(sysm.p.start, float), np.asarray(sysm.p.end, float)
        if abs(start[1] - end[1]) > 1e-12 * max(1.0, abs(end[0] - start[0])):
            raise ValueError("branch_point_curve: the chord is not horizontal, the scene has no mirror symmetry")
        taut = np.asarray(sysm.taut)
        where = {int(j): k for k, j in enumerate(taut)}
        if any(N - 1 - int(j) not in where for j in taut):
            raise ValueError("branch_point_curve: the set of taut links is not mirror-symmetric")
        perm = np.arange(sysm.size)
        sign = np.ones(sysm.size)
        shift = np.zeros(sysm.size)
        k = np.arange(1, N)                        # interior nodes 1..N-1 at z[2(k-1) + c]
        for c in (0, 1):
            perm[2 * (k - 1) + c] = 2 * (N - k - 1) + c
        sign[0:n_in:2] = -1.0
        shift[0:n_in:2] = start[0] + end[0]
        perm[sysm.nx + np.arange(taut.size)] = sysm.nx + np.array([where[N - 1 - int(j)] for j in taut])
        self.perm, self.sign, self.shift = perm, sign, shift

    def linear(self, x: np.ndarray) -> np.ndarray:
        return self.sign * x[self.perm]

    def apply(self, z: np.ndarray) -> np.ndarray:
        return self.linear(z) + self.shift

    def antisymmetric(self, x: np.ndarray) -> np.ndarray:
        return 0.5 * (x - self.linear(x))

    def symmetric_state(self, z: np.ndarray) -> np.ndarray:
        return 0.5 * (z + self.apply(z))


class BranchPointSystem:
    """The unfolded branch-point equations plus the arclength row, for :func:`~eqopt.solvers.newton.iterate`
    (module docstring); unknowns ``u = (z, mu, a, b)``, ``pred``, ``t``, ``w`` as for a fold."""

    def __init__(self, plane: Plane, active, mirror: Mirror, B, C, pred, t, w):
        self.plane, self.active, self.mirror = plane, np.asarray(active, dtype=bool), mirror
        self.B, self.C, self.pred, self.t, self.w = B, C, pred, t, w
        base = plane.system(pred[-2], pred[-1], self.active)
        self.base = base
        self.p, self.N, self.l, self.load_ref, self.nx = base.p, base.N, base.l, base.load_ref, base.nx
        self.n = base.size
        self.size = base.size + 3
        self.phi = mirror.antisymmetric(C)        # the gradient of C.(z - S z)/2 (P^T = P)

    @staticmethod
    def fold_part(u: np.ndarray) -> np.ndarray:
        """(z, a, b): the fold system's unknowns."""
        return np.concatenate([u[:-3], u[-2:]])

    def residual(self, u: np.ndarray) -> np.ndarray:
        z, mu, a, b = u[:-3], u[-3], u[-2], u[-1]
        R = self.plane.system(a, b, self.active).residual(z) + mu * self.B
        try:
            g = fold_vectors(self.plane.jacobian(z, a, b, self.active), self.B, self.C)[2]
        except RuntimeError:
            g = np.inf
        pin = 0.5 * float(self.C @ (z - self.mirror.apply(z)))
        return np.concatenate([R, [g, pin, np.dot(self.w * self.t, u - self.pred)]])

    def jacobian(self, u: np.ndarray):
        J, Ra, Rb, grow, _v, _w, _g = fold_rows(self.plane, self.active, self.fold_part(u), self.B, self.C)
        n = self.n
        ar, ext = np.arange(n), np.arange(n + 3)
        g_full = np.concatenate([grow[:n], [0.0], grow[n:]])
        rows = np.concatenate([J.rows, ar, ar, ar, np.full(n + 3, n), np.full(n, n + 1), np.full(n + 3, n + 2)])
        cols = np.concatenate([J.cols, np.full(n, n), np.full(n, n + 1), np.full(n, n + 2), ext, ar, ext])
        vals = np.concatenate([J.vals, self.B, Ra, Rb, g_full, self.phi, self.w * self.t])
        return rows, cols, vals

    def band_order(self):
        return None  # dense border rows: sparse LU

    def max_multiplier(self, u: np.ndarray) -> float:
        return self.base.max_multiplier(u[:-3])


class _BPWalker(_Walker):
    """The fold walker on the branch-point system: u carries mu before (a, b); borders kept antisymmetric."""

    def __init__(self, plane, active, x0, signs, mirror: Mirror):
        super().__init__(plane, active, x0, signs)
        self.mirror = mirror

    def equations(self, B, C, pred, t, w):
        return BranchPointSystem(self.plane, self.active, self.mirror, B, C, pred, t, w)

    def tangent(self, u, B, C, t_prev, wts) -> np.ndarray:
        sysm = self.equations(B, C, u, t_prev, wts)
        rows, cols, vals = sysm.jacobian(u)
        rhs = np.zeros(sysm.size)
        rhs[-1] = 1.0
        t = spla.splu(sp.csc_matrix((vals, (rows, cols)), shape=(sysm.size, sysm.size))).solve(rhs)
        if not np.all(np.isfinite(t)):
            raise RuntimeError("the branch-point curve's tangent system is singular")
        return t / np.sqrt(np.sum(wts * t * t))

    def violated(self, u) -> bool:
        return super().violated(BranchPointSystem.fold_part(u))

    def point(self, u, s, B, C):
        pt, w, v = super().point(BranchPointSystem.fold_part(u), s, B, C)
        w, v = self.mirror.antisymmetric(w), self.mirror.antisymmetric(v)
        return pt, w / np.linalg.norm(w), v / np.linalg.norm(v)


def branch_point_curve(scene: Scene, parameter: str, second: str, bounds, *, branch_point: SpecialPoint | None = None,
                       search: tuple[float, float] | None = None, at=(), ds: float = 0.05,
                       ds_max: float | None = None, ds_min: float | None = None, max_points: int = 200,
                       signs: bool = True) -> FoldCurve:
    """Follow a symmetry-breaking branch point of the ``parameter`` branch in ``second`` over ``bounds``.

    As :func:`~eqopt.continuation.fold_curve` (same arguments, same result), with ``branch_point`` a branch
    point (:class:`SpecialPoint` of kind 'branch point') of ``trace(scene, parameter, ...)`` on a
    mirror-symmetric branch of a mirror-symmetric scene, else ``search`` = (start, stop) of such a trace,
    whose first branch point is taken.  The branch point must break the symmetry (an antisymmetric null
    vector) and its active set hold links only (module docstring).
    """
    lo, hi, b0 = _validate(scene, parameter, second, bounds, ds, max_points)
    targets = _targets(at, lo, hi, bounds)
    t0 = time.perf_counter()
    if branch_point is None:
        if search is None:
            raise ValueError("branch_point_curve: pass branch_point= (a branch point of a trace) or search=(start, "
                             "stop) to trace for one")
        from .arclength import trace
        tr = trace(scene, parameter, float(search[0]), float(search[1]), ds=ds, stability=False, signs=signs)
        if not tr.branch_points:
            raise ValueError(f"branch_point_curve: the {parameter} branch traced from {search[0]:g} to "
                             f"{search[1]:g} has no branch point ({tr.status}: {tr.message})")
        branch_point = tr.branch_points[0]
    if not isinstance(branch_point, SpecialPoint) or branch_point.kind != BRANCH_POINT or branch_point.state is None:
        raise ValueError(f"branch_point must be a branch point (SpecialPoint of kind 'branch point') of a trace, "
                         f"got {branch_point!r}")
    plane = Plane(scene, parameter, second, branch_point.pairs)
    z, a, active = scaled_state(scene, parameter, plane, branch_point, b0, "branch_point")
    sysm = plane.system(a, b0, active)
    mirror = Mirror(sysm)
    Ra = plane.d_residual(z, a, b0, active)[0]
    asym = float(np.max(np.abs(sysm.residual(mirror.apply(z)) - mirror.linear(sysm.residual(z)))))
    if asym > SYMMETRY_TOL * max(float(np.max(np.abs(Ra))), 1e-300):
        raise ValueError(f"branch_point_curve: the scene's equations are not mirror-symmetric at the branch point "
                         f"(|R(S z) - P R(z)| = {asym:.3g}): a load or constraint breaks the symmetry")
    z = mirror.symmetric_state(z)
    C, B = _null_pair(plane.jacobian(z, a, b0, active))
    share = float(np.linalg.norm(mirror.antisymmetric(C)) / max(np.linalg.norm(C), 1e-300))
    if share < ANTISYMMETRIC_SHARE:
        raise ValueError(f"branch_point_curve: the branch point at {parameter} = {a:.8g} does not break the mirror "
                         f"symmetry (antisymmetric share of its null vector {share:.3f} < {ANTISYMMETRIC_SHARE}); "
                         "follow a symmetric fold with fold_curve")
    C, B = mirror.antisymmetric(C), mirror.antisymmetric(B)
    C, B = C / np.max(np.abs(C)), B / np.max(np.abs(B))
    walker = _BPWalker(plane, active, scene.x0, bool(signs), mirror)
    u = walker.pinned(np.concatenate([z, [0.0, a, b0]]), b0, B, C)
    if u is None:
        raise RuntimeError(f"branch_point_curve: the branch point at {parameter} = {a:.8g} does not converge as a "
                           f"symmetry-breaking branch point at {second} = {b0:g}")
    return both_ways(walker, u, B, C, scene, parameter, second, (lo, hi), b0, targets, ds, ds_max, ds_min,
                     max_points, t0)
