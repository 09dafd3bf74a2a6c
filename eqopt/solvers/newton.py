"""THE active-set Newton core: constraints, equations, damped Newton, polish.

Every Newton solve of eqopt runs here: :func:`polish` (every method), the
SOCP warm path (:mod:`eqopt.solvers.conic`) and the equations back-end
(:mod:`eqopt.solvers.equations`, through :func:`solve_constraints`).

Constraints are described by :class:`ConstraintSet` (links, half-planes,
disks, self-contact pairs as ``g_k(r) >= 0`` with multipliers ``lambda_k``);
a back-end picks an active subset, and :func:`solve_constraints` solves its
equations.  :func:`solve_active_set` is the same solve with the active set
given as taut links / contact pairs / obstacle rows.

:func:`solve_active_set` solves the discrete equilibrium equations for a given
active set, for **any** load (it uses :meth:`LoadModel.forces` and
:meth:`LoadModel.force_jacobian`, so gravity, pressure, bridge and wind all
work).  Unknowns (scaled units of :class:`~eqopt.solvers.base.DiscreteProblem`):

* the interior node positions r_1 .. r_{N-1};
* the tension T_j of every *taut* link (slack links carry T = 0);
* the force f_k of every active self-contact pair (i, j) (pushes the nodes apart);
* the force f_m of every active obstacle contact (node, obstacle) (along the
  obstacle's outward normal).

Equations (one per unknown, so the Newton matrix is square):

* nodal force balance at every interior node,
  ``F_i(r) + sum_j T_j (+-e_j) + contact and obstacle forces = 0``, divided by
  the nodal load scale ``l`` (intensities are O(1) in scaled units);
* taut links ``(|d_j|^2 / l^2 - 1) / 2 = 0`` (scaled: O(1) Jacobian entries);
* active contacts ``(|r_i - r_j|^2 / (c l)^2 - 1) / 2 = 0`` with
  ``c = CONTACT_DISTANCE``;
* active obstacle contacts ``signed_distance / l = 0``.

The direction e_j = d_j / |d_j| is the one used by the independent check, so a
converged Newton state satisfies the check's force balance to roundoff.

Linear algebra: with the unknowns ordered along the string the Newton matrix
is banded (bandwidth ~6), solved by LAPACK's banded LU
(``scipy.linalg.solve_banded``); self-contact pairs couple distant nodes, and
then the sparse LU (``scipy.sparse.linalg.splu``) is used.  When the matrix is
singular (slack regions whose nodes are not determined, zero-tension families)
(or the LU step is non-finite or absurdly long,
:data:`~eqopt.tolerances.NEWTON_SINGULAR_STEP_RATIO`), or the LU step does not
reduce the residual, the regularised least-squares (Levenberg-Marquardt) step
``(J^T J + mu I) dz = -J^T R`` with ``mu = NEWTON_LM_REG * max diag(J^T J)``
is used instead: on a degenerate family it is the minimum-norm least-squares
step and moves along the family to a member.  Every step is damped by a
backtracking line search on the residual 2-norm, optionally after capping the
node displacement (``max_step`` link lengths); the iteration stops as
stagnating when the residual has not halved in
:data:`~eqopt.tolerances.NEWTON_STAGNATION_STEPS` steps.  Nothing here raises on a bad system: non-convergence is
reported in :class:`NewtonResult` (``converged=False`` and a message).

:func:`polish` wraps this for :func:`eqopt.solve`: it reads the active set off
a back-end's :class:`~eqopt.solvers.base.RawSolution`, runs the Newton
iteration, and accepts the polished state only if it converged and keeps every
sign condition (T >= 0, contact forces >= 0, slack links not stretched,
obstacles not penetrated); otherwise the raw solution is returned unchanged
with the reason in ``evidence["polish"]``.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from .. import tolerances as tol
from ..result import Status
from ..scene import HalfPlane
from .base import DiscreteProblem, RawSolution, SolveOptions

__all__ = ["NewtonResult", "solve_active_set", "solve_constraints", "polish", "sign_violations",
           "active_set_rounds", "RoundsOutcome", "ConstraintSet", "kkt_system", "LINK", "HALFPLANE", "DISK", "PAIR"]

#: ``RawSolution.evidence`` key a back-end sets when its state already comes from
#: :func:`active_set_rounds` (converged and sign-checked): polish then has nothing to do.
NEWTON_STATE_KEY = "newton_state"
tol_mod = tol  # the module, shadowed by the ``tol`` keyword inside solve_active_set
_EPS = np.finfo(float).eps
_EMPTY = np.zeros(0)
#: Jacobian sparsity patterns of recent active sets (a sweep re-uses the same one); small FIFO.
_PATTERNS: dict = {}
_PATTERN_CACHE_SIZE = 8
_PATTERNS_LOCK = threading.Lock()
_EMPTY2 = np.zeros((0, 2))
#: Armijo sufficient-decrease constant of the line search (standard textbook value).
_ARMIJO = 1e-4


@dataclass(frozen=True, eq=False)
class NewtonResult:
    """Outcome of :func:`solve_active_set` (scaled units).

    ``tension`` (N,) is zero on slack links; ``contact_forces`` (K, 3) rows
    (i, j, force); ``obstacle_forces`` (M, 3) rows (node, obstacle index, force);
    ``residual`` is the final max-norm of the scaled residual (force rows
    relative to the nodal load, constraint rows relative to l).
    """

    nodes: np.ndarray
    tension: np.ndarray
    contact_forces: np.ndarray
    obstacle_forces: np.ndarray
    converged: bool
    iterations: int
    residual: float
    message: str


# constraint kinds
LINK, HALFPLANE, DISK, PAIR = 0, 1, 2, 3


@dataclass(frozen=True, eq=False)
class ConstraintSet:
    """All unilateral constraints of a problem, as flat arrays (one row per constraint).

    ``a``/``b``: link index and unused (LINK); node and obstacle index
    (HALFPLANE, DISK); the two nodes (PAIR).  Links come first, in order, so
    the first N multipliers are the tensions.
    """

    kind: np.ndarray
    a: np.ndarray
    b: np.ndarray
    N: int
    l: float
    contact_distance: float
    obstacles: tuple

    @staticmethod
    def build(problem: DiscreteProblem, contact_pairs: np.ndarray | None = None) -> "ConstraintSet":
        N = problem.N
        kinds, a, b = [np.full(N, LINK)], [np.arange(N)], [np.zeros(N, dtype=int)]
        interior = np.arange(1, N)
        for k, ob in enumerate(problem.obstacles):
            kinds.append(np.full(N - 1, HALFPLANE if isinstance(ob, HalfPlane) else DISK))
            a.append(interior)
            b.append(np.full(N - 1, k))
        if contact_pairs is not None and len(contact_pairs):
            pairs = np.asarray(contact_pairs, dtype=int).reshape(-1, 2)[:, :2]
            pairs = np.unique(np.sort(pairs, axis=1), axis=0)
            pairs = pairs[pairs[:, 1] - pairs[:, 0] >= 2]
            kinds.append(np.full(len(pairs), PAIR))
            a.append(pairs[:, 0])
            b.append(pairs[:, 1])
        return ConstraintSet(np.concatenate(kinds), np.concatenate(a).astype(int), np.concatenate(b).astype(int),
                             N, problem.l, tol.CONTACT_DISTANCE * problem.l, tuple(problem.obstacles))

    @property
    def size(self) -> int:
        return self.kind.size

    def values_and_gradients(self, r: np.ndarray):
        """g (M,), and per constraint two (node, 2-vector) gradient entries and a Hessian coefficient.

        Returns g, nodeA, vecA, nodeB, vecB, hess where the Hessian of g_k is
        ``hess_k * [[I, -I], [-I, I]]`` on (nodeA, nodeB) for two-node
        constraints and ``hess_k * I`` on nodeA for one-node ones (nodeB = -1).
        """
        M = self.size
        g = np.zeros(M)
        nA, nB = self.a.copy(), np.full(M, -1)
        vA, vB = np.zeros((M, 2)), np.zeros((M, 2))
        hess = np.zeros(M)
        l, D = self.l, self.contact_distance
        m = self.kind == LINK
        j = self.a[m]
        d = r[j + 1] - r[j]
        g[m] = (l * l - np.sum(d * d, axis=1)) / (2 * l)
        nA[m], nB[m] = j, j + 1
        vA[m], vB[m] = d / l, -d / l
        hess[m] = -1.0 / l
        m = self.kind == PAIR
        if np.any(m):
            i, k = self.a[m], self.b[m]
            u = r[i] - r[k]
            g[m] = (np.sum(u * u, axis=1) - D * D) / (2 * D)
            nB[m] = k
            vA[m], vB[m] = u / D, -u / D
            hess[m] = 1.0 / D
        for kind in (HALFPLANE, DISK):
            m = self.kind == kind
            if not np.any(m):
                continue
            idx = np.flatnonzero(m)
            for ob_k in np.unique(self.b[m]):
                sel = idx[self.b[idx] == ob_k]
                ob = self.obstacles[ob_k]
                rr = r[self.a[sel]]
                if kind == HALFPLANE:
                    n = np.asarray(ob.normal, dtype=float)
                    g[sel] = (rr - np.asarray(ob.point)) @ n
                    vA[sel] = n
                else:
                    u = rr - np.asarray(ob.center)
                    R = ob.radius
                    g[sel] = (np.sum(u * u, axis=1) - R * R) / (2 * R)
                    vA[sel] = u / R
                    hess[sel] = 1.0 / R
        return g, nA, vA, nB, vB, hess


def _grad_matrix(N, rows, nA, vA, nB, vB) -> sp.csr_matrix:
    """Sparse G (len(rows), 2(N-1)): gradients of the selected constraints w.r.t. interior coordinates."""
    rr, cc, vv = [], [], []
    k = np.arange(len(rows))
    for node, vec in ((nA[rows], vA[rows]), (nB[rows], vB[rows])):
        ok = (node >= 1) & (node <= N - 1)
        for c in (0, 1):
            rr.append(k[ok]); cc.append(2 * (node[ok] - 1) + c); vv.append(vec[ok, c])
    return sp.csr_matrix((np.concatenate(vv), (np.concatenate(rr), np.concatenate(cc))),
                         shape=(len(rows), 2 * (N - 1)))


def _hess_matrix(N, rows, lam, nA, nB, hess) -> sp.csr_matrix:
    """Sparse sum_k lam_k * Hessian(g_k) on interior coordinates."""
    rr, cc, vv = [], [], []
    w = lam * hess[rows]
    a, b = nA[rows], nB[rows]
    pairs = [(a, a, w), (b, b, w), (a, b, -w), (b, a, -w)]
    for p, q, val in pairs:
        ok = (p >= 1) & (p <= N - 1) & (q >= 1) & (q <= N - 1) & (val != 0)
        for c in (0, 1):
            rr.append(2 * (p[ok] - 1) + c); cc.append(2 * (q[ok] - 1) + c); vv.append(val[ok])
    # one-node constraints have nB = -1: only their (a, a) block survives the masks
    return sp.csr_matrix((np.concatenate(vv), (np.concatenate(rr), np.concatenate(cc))),
                         shape=(2 * (N - 1), 2 * (N - 1)))


class _System:
    """Index bookkeeping and residual/Jacobian evaluation for one active set."""

    def __init__(self, problem: DiscreteProblem, taut: np.ndarray, pairs: np.ndarray, obs: np.ndarray):
        self.p = problem
        N = problem.N
        self.N = N
        self.l = problem.l
        self.load_ref = problem.l  # nodal load of a unit intensity (intensities are <= 1 when scaled)
        self.taut = np.flatnonzero(taut)
        self.pairs = pairs.reshape(-1, 2).astype(int)
        self.obs = obs.reshape(-1, 2).astype(int)
        self.nx = 2 * (N - 1)
        self.m, self.K, self.M = self.taut.size, self.pairs.shape[0], self.obs.shape[0]
        self.size = self.nx + self.m + self.K + self.M
        # full coordinate index (2 * node + c) -> reduced unknown / force-row index, -1 for supports
        fmap = np.full(2 * (N + 1), -1, dtype=int)
        fmap[2:2 * N] = np.arange(self.nx)
        self.fmap = fmap
        self.c_dist = tol.CONTACT_DISTANCE * self.l
        # obstacle geometry per active contact
        self.ob_is_plane = np.array([isinstance(problem.obstacles[k], HalfPlane) for k in self.obs[:, 1]], bool)
        self.ob_normal = np.array([problem.obstacles[k].normal if isinstance(problem.obstacles[k], HalfPlane)
                                   else (0.0, 0.0) for k in self.obs[:, 1]], float).reshape(-1, 2)
        self.ob_point = np.array([problem.obstacles[k].point if isinstance(problem.obstacles[k], HalfPlane)
                                  else problem.obstacles[k].center for k in self.obs[:, 1]], float).reshape(-1, 2)
        self.ob_radius = np.array([0.0 if isinstance(problem.obstacles[k], HalfPlane)
                                   else problem.obstacles[k].radius for k in self.obs[:, 1]], float)

    @classmethod
    def from_constraints(cls, problem: DiscreteProblem, cons: ConstraintSet, active: np.ndarray) -> "_System":
        """The system of the active rows of ``cons``; ``rows`` maps its multipliers to rows of ``cons``."""
        act = np.asarray(active, dtype=bool)
        links = np.flatnonzero(act & (cons.kind == LINK))  # links come first and in order in a ConstraintSet
        taut = np.zeros(problem.N, dtype=bool)
        taut[cons.a[links]] = True
        pr = np.flatnonzero(act & (cons.kind == PAIR))
        ob = np.flatnonzero(act & ((cons.kind == HALFPLANE) | (cons.kind == DISK)))
        sysm = cls(problem, taut, np.column_stack([cons.a[pr], cons.b[pr]]), np.column_stack([cons.a[ob], cons.b[ob]]))
        sysm.rows = np.concatenate([links, pr, ob])
        return sysm

    # ---- packing -------------------------------------------------------
    def pack(self, nodes, T_taut, f_c, f_o) -> np.ndarray:
        return np.concatenate([nodes[1:-1].ravel(), T_taut, f_c, f_o])

    def unpack(self, z):
        nodes = np.empty((self.N + 1, 2))
        nodes[0], nodes[-1] = self.p.start, self.p.end
        nodes[1:-1] = z[:self.nx].reshape(-1, 2)
        a = self.nx
        T = z[a:a + self.m]
        f_c = z[a + self.m:a + self.m + self.K]
        f_o = z[a + self.m + self.K:]
        return nodes, T, f_c, f_o

    # ---- geometry ------------------------------------------------------
    def _pieces(self, nodes):
        d = np.diff(nodes, axis=0)
        if self.m < self.N:
            d = d[self.taut]
        ln = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)
        e = d / ln[:, None]
        if self.K:
            v = nodes[self.pairs[:, 0]] - nodes[self.pairs[:, 1]]
            rho = np.maximum(np.hypot(v[:, 0], v[:, 1]), 1e-300)
            u = v / rho[:, None]
        else:
            v = u = _EMPTY2
            rho = _EMPTY
        if self.M:
            w = nodes[self.obs[:, 0]] - self.ob_point
            wr = np.maximum(np.hypot(w[:, 0], w[:, 1]), 1e-300)
            n_obs = np.where(self.ob_is_plane[:, None], self.ob_normal, w / wr[:, None])
        else:
            w = n_obs = _EMPTY2
            wr = _EMPTY
        return d, ln, e, v, rho, u, w, wr, n_obs

    def residual(self, z) -> np.ndarray:
        nodes, T, f_c, f_o = self.unpack(z)
        d, ln, e, v, rho, u, w, wr, n_obs = self._pieces(nodes)
        R = self.p.model.forces(nodes)
        j = self.taut
        R[j] += T[:, None] * e        # taut link indices are unique: plain fancy-index add
        R[j + 1] -= T[:, None] * e
        if self.K:
            np.add.at(R, self.pairs[:, 0], f_c[:, None] * u)
            np.add.at(R, self.pairs[:, 1], -f_c[:, None] * u)
        if self.M:
            np.add.at(R, self.obs[:, 0], f_o[:, None] * n_obs)
        g_t = 0.5 * ((d[:, 0] ** 2 + d[:, 1] ** 2) / self.l ** 2 - 1.0)
        g_c = 0.5 * (rho ** 2 / self.c_dist ** 2 - 1.0)
        sd = np.where(self.ob_is_plane, (w[:, 0] * self.ob_normal[:, 0] + w[:, 1] * self.ob_normal[:, 1]), wr - self.ob_radius)
        g_o = sd / self.l
        return np.concatenate([R[1:-1].ravel() / self.load_ref, g_t, g_c, g_o])

    def _pattern(self):
        """Row/column indices of the position-independent part of the Newton matrix (built once).

        Entry order matches :meth:`jacobian`'s value order.  Rows and columns
        are full coordinate indices (2 * node + c) for force rows / positions,
        and already-reduced indices for multiplier columns / constraint rows
        (marked by adding an offset of 2 (N + 1) so one map handles both).
        """
        off = 2 * (self.N + 1)
        a = self.nx
        ci = np.arange(2)
        R, C = [], []

        def blocks(pairs_rc):
            # pairs_rc: list of (row nodes, col nodes), each (k,) -> entries (len, k, 2, 2)
            for nr, nc in pairs_rc:
                R.append((2 * nr[:, None, None] + ci[None, :, None]) + 0 * ci[None, None, :])
                C.append((2 * nc[:, None, None] + ci[None, None, :]) + 0 * ci[None, :, None])

        def colvecs(nodes_r, col):
            R.append(2 * nodes_r[:, None] + ci[None, :])
            C.append(np.broadcast_to(off + col[:, None], (col.size, 2)))

        def rowvecs(row, nodes_c):
            R.append(np.broadcast_to(off + row[:, None], (row.size, 2)))
            C.append(2 * nodes_c[:, None] + ci[None, :])

        j = self.taut
        if self.m:
            blocks([(j, j + 1), (j, j), (j + 1, j + 1), (j + 1, j)])
            tcol = a + np.arange(self.m)
            colvecs(j, tcol); colvecs(j + 1, tcol)
            rowvecs(tcol, j + 1); rowvecs(tcol, j)
        if self.K:
            i, k = self.pairs[:, 0], self.pairs[:, 1]
            blocks([(i, i), (i, k), (k, i), (k, k)])
            ccol = a + self.m + np.arange(self.K)
            colvecs(i, ccol); colvecs(k, ccol)
            rowvecs(ccol, i); rowvecs(ccol, k)
        if self.M:
            nd = self.obs[:, 0]
            blocks([(nd, nd)])
            ocol = a + self.m + self.K + np.arange(self.M)
            colvecs(nd, ocol)
            rowvecs(ocol, nd)
        r = np.concatenate([np.ravel(x) for x in R]) if R else np.zeros(0, int)
        c = np.concatenate([np.ravel(x) for x in C]) if C else np.zeros(0, int)
        gmap = np.concatenate([self.fmap, np.arange(self.size)])
        r, c = gmap[r], gmap[c]
        self._keep = (r >= 0) & (c >= 0)
        self._rows, self._cols = r[self._keep], c[self._keep]

    def jacobian(self, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scaled Newton matrix as COO triplets (rows, cols, values; duplicates add up)."""
        if not hasattr(self, "_rows"):
            key = (self.N, self.taut.tobytes(), self.pairs.tobytes(), self.obs.tobytes())
            hit = _PATTERNS.get(key)
            if hit is None:
                self._pattern()
                with _PATTERNS_LOCK:  # threads may share the cache
                    if len(_PATTERNS) >= _PATTERN_CACHE_SIZE:
                        _PATTERNS.pop(next(iter(_PATTERNS)))
                    _PATTERNS[key] = (self._keep, self._rows, self._cols)
            else:
                self._keep, self._rows, self._cols = hit
        nodes, T, f_c, f_o = self.unpack(z)
        d, ln, e, v, rho, u, w, wr, n_obs = self._pieces(nodes)
        s = 1.0 / self.load_ref
        eye = np.eye(2)[None]
        V = []
        if self.m:
            Kt = (s * T / ln)[:, None, None] * (eye - e[:, :, None] * e[:, None, :])
            V += [Kt, -Kt, -Kt, Kt, s * e, -s * e, d / self.l ** 2, -d / self.l ** 2]
        if self.K:
            Kc = (s * f_c / rho)[:, None, None] * (eye - u[:, :, None] * u[:, None, :])
            V += [Kc, -Kc, -Kc, Kc, s * u, -s * u, v / self.c_dist ** 2, -v / self.c_dist ** 2]
        if self.M:
            disk = (~self.ob_is_plane).astype(float)
            Ko = (s * disk * f_o / wr)[:, None, None] * (eye - n_obs[:, :, None] * n_obs[:, None, :])
            V += [Ko, s * n_obs, n_obs / self.l]
        vals = np.concatenate([np.ravel(x) for x in V])[self._keep] if V else np.zeros(0)
        rows, cols = self._rows, self._cols
        # load Jacobian (position-dependent loads only)
        model = self.p.model
        Jl = model.force_jacobian(nodes).tocoo() if (model.load_h or model.load_p or model.load_w) else None
        if Jl is not None and Jl.nnz:
            lr, lc = self.fmap[Jl.row], self.fmap[Jl.col]
            ok = (lr >= 0) & (lc >= 0)
            rows = np.concatenate([rows, lr[ok]])
            cols = np.concatenate([cols, lc[ok]])
            vals = np.concatenate([vals, s * Jl.data[ok]])
        return rows, cols, vals

    def band_order(self) -> np.ndarray | None:
        """A symmetric permutation making the Newton matrix banded (None with self-contacts).

        Unknowns (and their equations) ordered along the string: x_i, y_i, the
        obstacle forces at node i, then the tension of link i, node i + 1, ...
        Self-contact pairs couple distant nodes, so they use the sparse LU instead.
        """
        if self.K:
            return None
        nodes = np.arange(1, self.N, dtype=float)
        keys = np.concatenate([np.column_stack([nodes, nodes + 0.1]).ravel(), self.taut + 0.5,
                               self.obs[:, 0] + 0.2])
        return np.argsort(keys, kind="stable")


class _Linear:
    """Newton-matrix solves: LAPACK banded LU when the system is banded, sparse LU otherwise."""

    def __init__(self, sysm: _System):
        self.n = sysm.size
        order = sysm.band_order()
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


def _norm(v: np.ndarray) -> float:
    """Euclidean norm without BLAS (BLAS threads contend on a shared machine: 10 ms for 12k entries)."""
    return float(np.sqrt(np.sum(v * v)))


def _lm_step(J: sp.csc_matrix, R: np.ndarray) -> np.ndarray:
    """Regularised least-squares step (J^T J + mu I) dz = -J^T R."""
    JtJ = (J.T @ J).tocsc()
    mu = tol.NEWTON_LM_REG * max(float(JtJ.diagonal().max(initial=0.0)), 1.0)
    A = JtJ + mu * sp.identity(J.shape[1], format="csc")
    try:
        return spla.spsolve(A, -(J.T @ R))
    except (RuntimeError, ValueError):
        return np.full(J.shape[1], np.nan)


@dataclass(frozen=True, eq=False)
class _Run:
    """Outcome of :func:`_iterate` on one system."""

    z: np.ndarray
    converged: bool
    iterations: int
    residual: float
    message: str


def _step_cap(sysm: _System, dz: np.ndarray, max_step: float | None) -> float:
    """Largest step fraction <= 1 that moves no node by more than ``max_step`` link lengths."""
    if max_step is None or not sysm.nx:
        return 1.0
    dx = dz[:sysm.nx].reshape(-1, 2)
    big = float(np.max(np.hypot(dx[:, 0], dx[:, 1])))
    return min(1.0, max_step * sysm.l / big) if big > 0 else 1.0


def _iterate(sysm: _System, z: np.ndarray, *, tol: float, max_iter: int, max_step: float | None = None,
             roundoff_floor: bool = True) -> _Run:
    """Damped Newton on one active-set system (see the module docstring); never raises on a bad system.

    ``roundoff_floor`` raises ``tol`` to the roundoff floor
    (:data:`~eqopt.tolerances.NEWTON_ROUNDOFF_FACTOR`); ``max_step`` caps the node
    displacement of a step, in link lengths.
    """
    lin = _Linear(sysm)

    def floor(zv):
        if not roundoff_floor:
            return tol
        _, T, _, _ = sysm.unpack(zv)
        tmax = float(np.max(np.abs(T), initial=0.0))
        return max(tol, tol_mod.NEWTON_ROUNDOFF_FACTOR * _EPS * max(1.0, tmax) / (sysm.load_ref * sysm.l))

    R = sysm.residual(z)
    res = float(np.max(np.abs(R), initial=0.0)) if np.all(np.isfinite(R)) else np.inf
    history = [_norm(R)]
    it, message, converged, used_lm = 0, "", False, False
    while True:
        if not np.isfinite(res):
            message = "non-finite residual"
            break
        if res <= floor(z):
            converged = True
            break
        if it >= max_iter:
            message = f"iteration limit {max_iter} reached (residual {res:.2e})"
            break
        it += 1
        J = sysm.jacobian(z)
        norm0 = history[-1]
        accepted = False
        for kind in ("lu", "lm"):
            if kind == "lu":
                try:
                    dz = lin.solve(*J, -R)
                except (RuntimeError, np.linalg.LinAlgError, ValueError):  # singular (undetermined slack nodes)
                    continue
                if not np.all(np.isfinite(dz)) or _norm(dz) > tol_mod.NEWTON_SINGULAR_STEP_RATIO * (1.0 + norm0):
                    continue  # numerically singular (a degenerate family): least squares instead
            else:
                dz = _lm_step(lin.matrix(*J), R)
                used_lm = True
            if not np.all(np.isfinite(dz)):
                continue
            alpha = _step_cap(sysm, dz, max_step)
            for _ in range(tol_mod.NEWTON_MAX_HALVINGS):
                z_new = z + alpha * dz
                R_new = sysm.residual(z_new)
                if np.all(np.isfinite(R_new)) and _norm(R_new) <= (1.0 - _ARMIJO * alpha) * norm0:
                    accepted = True
                    break
                alpha *= 0.5
            if accepted:
                break
        if not accepted:
            message = f"line search failed at iteration {it} (residual {res:.2e}); the active set may be wrong " \
                      "or the system degenerate"
            break
        z, R = z_new, R_new
        res = float(np.max(np.abs(R)))
        history.append(_norm(R))
        w = tol_mod.NEWTON_STAGNATION_STEPS
        if len(history) > w and history[-1] > 0.5 * history[-w] and res > floor(z):
            message = f"Newton stagnates (residual halved less than once in {w} steps, residual {res:.2e})"
            break
    if converged:
        message = f"converged in {it} Newton step(s), residual {res:.1e}" + \
                  (" (regularised least-squares steps used)" if used_lm else "")
    return _Run(z, converged, it, res, message)


def solve_active_set(problem: DiscreteProblem, nodes: np.ndarray, tension: np.ndarray, *,
                     taut=None, contact_pairs=None, contact_forces=None, obstacle_active=None,
                     obstacle_forces=None, tol: float = tol.NEWTON_TOL,
                     max_iter: int = tol.NEWTON_MAX_ITER) -> NewtonResult:
    """Damped Newton on the equilibrium equations of a fixed active set (see module docstring).

    Parameters
    ----------
    problem : the scaled problem.
    nodes, tension : starting state (N+1, 2) and (N,), scaled units.
    taut : boolean mask (N,) or index array of taut links; default all links.
    contact_pairs : (K, 2) node pairs (i, j), |i - j| >= 2, held at distance CONTACT_DISTANCE * l.
    contact_forces : (K,) starting contact forces (default 0).
    obstacle_active : (M, 2) rows (node, obstacle index into ``problem.obstacles``) held on the obstacle.
    obstacle_forces : (M,) starting obstacle forces (default 0).
    tol : convergence threshold on the max-norm of the scaled residual (raised
        to the roundoff floor, see :data:`~eqopt.tolerances.NEWTON_ROUNDOFF_FACTOR`).
    max_iter : Newton iteration limit.
    """
    N = problem.N
    r0 = np.array(nodes, dtype=float).reshape(N + 1, 2)
    T0 = np.array(tension, dtype=float).reshape(N)
    if taut is None:
        mask = np.ones(N, dtype=bool)
    else:
        taut = np.asarray(taut)
        mask = taut.astype(bool) if taut.dtype == bool else np.isin(np.arange(N), taut)
    pairs = np.zeros((0, 2), int) if contact_pairs is None else np.asarray(contact_pairs, int).reshape(-1, 2)
    obs = np.zeros((0, 2), int) if obstacle_active is None else np.asarray(obstacle_active, int).reshape(-1, 2)
    fc0 = np.zeros(pairs.shape[0]) if contact_forces is None else np.asarray(contact_forces, float).ravel()
    fo0 = np.zeros(obs.shape[0]) if obstacle_forces is None else np.asarray(obstacle_forces, float).ravel()
    sysm = _System(problem, mask, pairs, obs)
    run = _iterate(sysm, sysm.pack(r0, T0[mask], fc0, fo0), tol=tol, max_iter=max_iter)
    nodes_out, T, f_c, f_o = sysm.unpack(run.z)
    T_full = np.zeros(N)
    T_full[mask] = T
    return NewtonResult(nodes=nodes_out, tension=T_full,
                        contact_forces=np.column_stack([pairs.astype(float), f_c]) if pairs.size else np.zeros((0, 3)),
                        obstacle_forces=np.column_stack([obs.astype(float), f_o]) if obs.size else np.zeros((0, 3)),
                        converged=run.converged, iterations=run.iterations, residual=run.residual,
                        message=run.message)


def solve_constraints(problem: DiscreteProblem, cons: ConstraintSet, nodes: np.ndarray, lam: np.ndarray,
                      active: np.ndarray, *, tol: float, max_iter: int, max_step: float | None = None,
                      roundoff_floor: bool = False) -> tuple[np.ndarray, np.ndarray, _Run]:
    """Damped Newton on the active rows of ``cons`` (multipliers ``lam`` (M,) in ``cons`` order).

    The same equations and iteration as :func:`solve_active_set` (links pull
    with ``T_j e_j``, the independent check's form).  Returns the nodes, the
    multipliers (M,) (zero on inactive rows) and the run (converged,
    iterations, residual = max-norm of the scaled residual, message).  No
    roundoff floor by default: ``tol`` is taken as it is.
    """
    sysm = _System.from_constraints(problem, cons, active)
    r = np.array(nodes, dtype=float)
    z0 = np.concatenate([r[1:-1].ravel(), np.asarray(lam, dtype=float)[sysm.rows]])
    run = _iterate(sysm, z0, tol=tol, max_iter=max_iter, max_step=max_step, roundoff_floor=roundoff_floor)
    lam_out = np.zeros(cons.size)
    lam_out[sysm.rows] = run.z[sysm.nx:]
    return sysm.unpack(run.z)[0], lam_out, run


def kkt_system(problem: DiscreteProblem, cons: ConstraintSet, r: np.ndarray, lam: np.ndarray,
               active: np.ndarray, jacobian: bool = True):
    """Scaled residual and (optionally) Newton matrix of the active rows of ``cons``, in ``cons`` order.

    Unknowns: the interior coordinates, then the active multipliers in row
    order of ``cons``; equations: the interior force balances, then the active
    constraints in the same order (the rows Newton solves, reordered).
    Returns (residual, J (csc) or None, g (M,) of ``cons``, force residual (N+1, 2)).
    """
    sysm = _System.from_constraints(problem, cons, active)
    z = np.concatenate([np.asarray(r, dtype=float)[1:-1].ravel(), np.asarray(lam, dtype=float)[sysm.rows]])
    perm = np.concatenate([np.arange(sysm.nx), sysm.nx + np.argsort(sysm.rows, kind="stable")])
    R = sysm.residual(z)
    Rf = np.zeros((problem.N + 1, 2))
    Rf[1:-1] = R[:sysm.nx].reshape(-1, 2) * sysm.load_ref
    J = None
    if jacobian:
        J = _Linear(sysm).matrix(*sysm.jacobian(z))[perm][:, perm].tocsc()
    return R[perm], J, cons.values_and_gradients(np.asarray(r, dtype=float))[0], Rf


def sign_violations(problem: DiscreteProblem, res: NewtonResult, taut: np.ndarray) -> dict:
    """Sign conditions a Newton state breaks (empty dict: none).

    For a converged Newton state, none broken means every KKT condition holds.
    """
    l = problem.l
    T = res.tension
    t_ref = max(float(np.max(np.abs(T), initial=0.0)), l)
    out = {}
    neg = np.flatnonzero(taut & (T < -tol_mod.CHECK_TENSION_RTOL * t_ref))
    if neg.size:
        out["negative_tension"] = neg
    ln = np.hypot(*np.diff(res.nodes, axis=0).T)
    stretched = np.flatnonzero(~taut & (ln > l * (1.0 + tol_mod.CHECK_STRETCH_RTOL)))
    if stretched.size:
        out["stretched_slack"] = stretched
    if res.contact_forces.size:
        bad = np.flatnonzero(res.contact_forces[:, 2] < -tol_mod.CHECK_TENSION_RTOL * t_ref)
        if bad.size:
            out["negative_contact"] = bad
    if res.obstacle_forces.size:
        bad = np.flatnonzero(res.obstacle_forces[:, 2] < -tol_mod.CHECK_TENSION_RTOL * t_ref)
        if bad.size:
            out["negative_obstacle"] = bad
    pen = []
    for k, ob in enumerate(problem.obstacles):
        sd = ob.signed_distance(res.nodes)
        for i in np.flatnonzero(sd < -tol_mod.CHECK_PENETRATION_RTOL * l):
            pen.append((int(i), k))
    if pen:
        out["penetration"] = np.array(pen, int)
    return out


def polish(problem: DiscreteProblem, raw: RawSolution, options: SolveOptions) -> RawSolution:
    """Refine a back-end's answer with Newton steps on its active set.

    Active set read from ``raw``: a link is taut when its tension exceeds
    :data:`~eqopt.tolerances.POLISH_TAUT_TENSION_RTOL` times the largest
    tension or its length is within :data:`~eqopt.tolerances.SLACK_RTOL` of l;
    a contact / obstacle row is active when its force exceeds
    :data:`~eqopt.tolerances.POLISH_ACTIVE_FORCE_RTOL` nodal loads *and* its
    force in nodal loads exceeds its gap in link lengths (on the interior-point
    path force x gap = mu, so active rows have force >> gap and inactive ones
    gap >> force; near a tangential touchdown both are small and the
    correction rounds below settle the last nodes).  If the
    polished state breaks a sign condition, the active set is corrected (drop
    negative multipliers, add stretched links and penetrating nodes) and Newton
    re-run, at most :data:`~eqopt.tolerances.POLISH_MAX_ROUNDS` times.

    The polished state replaces ``raw`` only if Newton converged and every sign
    condition holds; an INACCURATE raw status then becomes SOLVED (the state is
    an equilibrium to roundoff; the independent check still has the last word).
    Otherwise ``raw`` is returned with ``evidence["polish"]`` saying why.
    A state flagged with ``evidence[NEWTON_STATE_KEY]`` is returned as it is.
    """
    N, l = problem.N, problem.l
    nodes = np.asarray(raw.nodes, dtype=float)
    T = np.asarray(raw.tension, dtype=float)
    evidence = dict(raw.evidence)
    if evidence.get(NEWTON_STATE_KEY):
        # the back-end already returned a converged, sign-checked active-set Newton state
        evidence["polish"] = {"accepted": True, "rounds": 0, "iterations": 0,
                              "note": "back-end state is already a converged active-set Newton solution"}
        return raw.with_(evidence=evidence)
    if nodes.shape != (N + 1, 2) or T.shape != (N,) or not (np.all(np.isfinite(nodes)) and np.all(np.isfinite(T))):
        evidence["polish"] = {"accepted": False, "reason": "raw solution has a bad shape or non-finite values"}
        return raw.with_(evidence=evidence)
    tmax = max(float(T.max(initial=0.0)), 0.0)
    ln = np.hypot(*np.diff(nodes, axis=0).T)
    taut = (T > tol.POLISH_TAUT_TENSION_RTOL * tmax) | (ln >= l * (1.0 - tol.SLACK_RTOL))
    f_min = tol.POLISH_ACTIVE_FORCE_RTOL * l
    C = np.asarray(raw.contacts, dtype=float).reshape(-1, 3)
    gap_c = np.hypot(*(nodes[C[:, 0].astype(int)] - nodes[C[:, 1].astype(int)]).T) - tol.CONTACT_DISTANCE * l
    C = C[(C[:, 2] > f_min) & (C[:, 2] > gap_c)]
    O = np.asarray(raw.obstacle_forces, dtype=float).reshape(-1, 3)
    gap_o = np.array([problem.obstacles[int(k)].signed_distance(nodes[int(i)]) for i, k, _ in O]).reshape(-1)
    O = O[(O[:, 2] > f_min) & (O[:, 2] > gap_o)]
    outcome = active_set_rounds(problem, nodes, T, taut, C, O)
    evidence["polish"] = outcome.summary()
    res = outcome.result
    if outcome.accepted:
        energy = problem.model.energy(res.nodes) if problem.model.is_conservative else raw.energy
        status, message = raw.status, raw.message
        if status is Status.INACCURATE:
            status = Status.SOLVED
            message = (message + "; " if message else "") + "Newton polish restored full accuracy"
        return raw.with_(nodes=res.nodes, tension=res.tension, contacts=res.contact_forces,
                         obstacle_forces=res.obstacle_forces, energy=energy, status=status, message=message,
                         polish_iterations=outcome.iterations, evidence=evidence)
    return raw.with_(polish_iterations=outcome.iterations, evidence=evidence)


@dataclass(frozen=True, eq=False)
class RoundsOutcome:
    """Result of :func:`active_set_rounds`: the last Newton result and whether it was accepted."""

    accepted: bool
    result: NewtonResult | None
    rounds: int
    iterations: int
    reason: str
    taut: np.ndarray

    def summary(self) -> dict:
        out = {"accepted": self.accepted, "rounds": self.rounds, "iterations": self.iterations}
        if self.accepted:
            out.update(residual=self.result.residual, taut_links=int(self.taut.sum()))
        else:
            out["reason"] = self.reason
        return out


def active_set_rounds(problem: DiscreteProblem, nodes: np.ndarray, tension: np.ndarray, taut: np.ndarray,
                      contacts: np.ndarray, obstacles: np.ndarray, *, max_iter: int = tol.NEWTON_MAX_ITER,
                      max_rounds: int = tol.POLISH_MAX_ROUNDS) -> RoundsOutcome:
    """Newton on an active set, corrected until every sign condition holds (or ``max_rounds``).

    ``contacts`` (K, 3) and ``obstacles`` (M, 3) rows (i, j | obstacle, starting force).  After
    each converged Newton solve, links with T < 0 become slack, stretched slack links taut,
    negative contact / obstacle rows are dropped and penetrating nodes added; each round
    restarts from the given state.
    """
    C = np.asarray(contacts, dtype=float).reshape(-1, 3)
    O = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    taut = np.asarray(taut, dtype=bool).copy()
    total_it, reason, res = 0, "", None
    rounds = 0
    for rounds in range(1, max_rounds + 1):
        res = solve_active_set(problem, nodes, tension, taut=taut, contact_pairs=C[:, :2].astype(int),
                               contact_forces=C[:, 2], obstacle_active=O[:, :2].astype(int),
                               obstacle_forces=O[:, 2], max_iter=max_iter)
        total_it += res.iterations
        if not res.converged:
            reason = f"Newton did not converge: {res.message}"
            break
        bad = sign_violations(problem, res, taut)
        if not bad:
            return RoundsOutcome(True, res, rounds, total_it, "", taut)
        reason = "Newton state broke " + ", ".join(sorted(bad))
        if "negative_tension" in bad:
            taut[bad["negative_tension"]] = False
        if "stretched_slack" in bad:
            taut[bad["stretched_slack"]] = True
        if "negative_contact" in bad:
            C = np.delete(C, bad["negative_contact"], axis=0)
        if "negative_obstacle" in bad:
            O = np.delete(O, bad["negative_obstacle"], axis=0)
        if "penetration" in bad:
            new = bad["penetration"]
            O = np.vstack([O, np.column_stack([new.astype(float), np.zeros(len(new))])])
    return RoundsOutcome(False, res, rounds, total_it, reason, taut)
