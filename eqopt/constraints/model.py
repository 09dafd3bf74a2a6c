"""The constraint model: every unilateral constraint of a discrete string as ``g_k(r) >= 0``.

One place for the geometry every solver uses.  With multiplier ``lambda_k >= 0``
the force a constraint puts on the nodes is ``lambda_k grad g_k``:

==============  ====================================  ========================
row kind        g_k(r) >= 0                           lambda_k is
==============  ====================================  ========================
link j          (l^2 - |d_j|^2) / (2 l)               the tension T_j
obstacle        the obstacle's ``phi(r_i)``           the contact force
                (half-plane ``n . (r_i - p)``, disk
                ``(|r_i - c|^2 - R^2) / (2 R)``; its
                ``constraint_terms``)
self-contact    (|r_i - r_j|^2 - D^2) / (2 D)         the contact force
user row kind   its ``g`` (:mod:`.rows`,              what its ``multiplier``
                ``Scene(constraints=...)``)           says
==============  ====================================  ========================

(``d_j = r_{j+1} - r_j``, ``D = CONTACT_DISTANCE * l``.)  The rows come in blocks, one
:class:`~eqopt.constraints.rows.RowBlock` each (the protocol a new row kind follows, see
:mod:`eqopt.constraints.rows` and docs/constraints.md).  Each built-in kind provides,
side by side, the forms the solvers need:

* value, gradient, Hessian (:meth:`ConstraintSet.values_and_gradients`,
  :meth:`~ConstraintSet.gradient_matrix`, :meth:`~ConstraintSet.hessian_matrix`):
  the equations back-end's active-set tests, the stability analysis;
* the Newton form (:meth:`LinkRows.newton` / ``newton_equation``, the same for pairs, the obstacles'
  ``contact_terms``): force along the *unit* gradient direction (the
  independent check's form) and an O(1) scaled equation ``g / scale``;
* CasADi rows (:meth:`ConstraintSet.casadi_rows`: ``g`` and ``lambda grad g``
  for the IPOPT least-squares fallback; :meth:`LinkRows.nlp_row` /
  :meth:`PairRows.nlp_row` / the obstacles' ``nlp_row``: the NLP's rows
  ``c_k g_k`` with positive scale ``c_k`` in the compiled structure's parameters);
* cone rows for the SOCP (:meth:`LinkRows.cone_matrix` / :meth:`LinkRows.cone_offset`:
  ``(l, d_j)`` in SOC(3); the half-planes' ``cone_row``).

``tests/test_constraints.py`` checks every form against the numpy values and
finite differences.
"""

from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:   # annotations only: scipy is imported where the matrices are built
    import scipy.sparse as sp

from .. import tolerances as tol
from .rows import LinkBlock, LinkRows, ObstacleBlock, PairBlock, PairRows, RowKind, UserBlock

__all__ = ["RowKind", "ConstraintSet", "LinkRows", "PairRows"]

def normalise_pairs(contact_pairs) -> np.ndarray:
    """Unique sorted node pairs (i, j) with j - i >= 2, shape (K, 2)."""
    if contact_pairs is None or not len(contact_pairs):
        return np.zeros((0, 2), dtype=int)
    pairs = np.sort(np.asarray(contact_pairs, dtype=np.int64).reshape(-1, 2)[:, :2], axis=1)
    base = int(pairs.max()) + 1
    key = np.unique(pairs[:, 0] * base + pairs[:, 1])   # 1-D unique: much cheaper than unique(axis=0)
    pairs = np.column_stack([key // base, key % base]).astype(int)
    return pairs[pairs[:, 1] - pairs[:, 0] >= 2]


@dataclass(frozen=True, eq=False)
class ConstraintSet:
    """All unilateral constraints of a problem as rows ``g_k(r) >= 0`` (see the module docstring).

    Rows come in blocks (:mod:`eqopt.constraints.rows`): the N links in order (so the first N
    multipliers are the tensions), then one block of the N - 1 interior nodes per obstacle, then the
    self-contact pairs, then one block per user row kind of the problem (``DiscreteProblem.rows``).
    ``kind`` holds :class:`RowKind` values; ``a``/``b`` are the link index and 0 (links), the node and
    the obstacle index (obstacles), the two nodes (pairs; two-node user rows), the node and -1 (one-node
    user rows).  ``blocks`` lists (start, stop, block) in row order.
    """

    kind: np.ndarray
    a: np.ndarray
    b: np.ndarray
    N: int
    l: float
    contact_distance: float
    obstacles: tuple
    blocks: tuple = ()
    n_pairs: int = 0
    #: rows that are equalities (bilateral user rows): always active, a multiplier of either sign
    bilateral: np.ndarray | None = None
    #: free points (Scene.points): rows refer to them as nodes N + 1 + m; the positions ``r`` the forms take
    #: are then the N + 1 nodes followed by the points (the Newton core's form; the sparse matrices below
    #: are in the string's interior coordinates only and refuse them)
    n_points: int = 0

    @staticmethod
    def build(problem, contact_pairs: np.ndarray | None = None) -> "ConstraintSet":
        """The constraint set of a :class:`~eqopt.solvers.base.DiscreteProblem` and the given pairs."""
        N = problem.N
        D = tol.CONTACT_DISTANCE * problem.l
        kinds, a, b = [np.full(N, RowKind.LINK)], [np.arange(N)], [np.zeros(N, dtype=int)]
        blocks, at = [(0, N, LinkBlock(problem.l))], N
        interior = np.arange(1, N)
        for k, ob in enumerate(problem.obstacles):
            kinds.append(np.full(N - 1, RowKind.OBSTACLE))
            a.append(interior)
            b.append(np.full(N - 1, k))
            blocks.append((at, at + N - 1, ObstacleBlock(ob)))
            at += N - 1
        pairs = normalise_pairs(contact_pairs)
        if len(pairs):
            kinds.append(np.full(len(pairs), RowKind.PAIR))
            a.append(pairs[:, 0])
            b.append(pairs[:, 1])
            blocks.append((at, at + len(pairs), PairBlock(D)))
            at += len(pairs)
        for rows in getattr(problem, "rows", ()):
            blk = UserBlock(rows, N, len(getattr(problem, "points", ())))
            kinds.append(np.full(len(blk.a), RowKind.USER))
            a.append(blk.a)
            b.append(blk.b)
            blocks.append((at, at + len(blk.a), rows))
            at += len(blk.a)
        bilateral = np.zeros(at, dtype=bool)
        for lo, hi, block in blocks:
            bilateral[lo:hi] = getattr(block, "bilateral", False)
        return ConstraintSet(np.concatenate(kinds).astype(int), np.concatenate(a).astype(int),
                             np.concatenate(b).astype(int), N, problem.l, D, tuple(problem.obstacles),
                             tuple(blocks), len(pairs), bilateral if bilateral.any() else None,
                             len(getattr(problem, "points", ())))

    @property
    def size(self) -> int:
        return self.kind.size

    @property
    def n_obstacle_rows(self) -> int:
        return len(self.obstacles) * (self.N - 1)

    @property
    def pair_start(self) -> int:
        """Index of the first self-contact row."""
        return self.N + self.n_obstacle_rows

    @property
    def pair_stop(self) -> int:
        """One past the last self-contact row (the user rows follow)."""
        return self.pair_start + self.n_pairs

    @property
    def user_spans(self) -> list[tuple[int, int]]:
        """(start, stop) of the user row blocks, in the order of ``problem.rows``."""
        return [(lo, hi) for lo, hi, block in self.blocks if block.code == RowKind.USER]

    def user_forces(self, lam: np.ndarray, active: np.ndarray) -> np.ndarray:
        """(K, 3) rows (user block, row within the block, multiplier) of the active user rows."""
        out = [(q, k - lo, lam[k]) for q, (lo, hi) in enumerate(self.user_spans)
               for k in lo + np.flatnonzero(active[lo:hi])]
        return np.array(out, dtype=float).reshape(-1, 3)

    def user_row(self, block, row) -> np.ndarray:
        """Row indices of (user block, row within the block) pairs."""
        starts = np.array([lo for lo, _hi in self.user_spans], dtype=int)
        return starts[np.asarray(block, dtype=int)] + np.asarray(row, dtype=int)

    def obstacle_row(self, node, k):
        """Row index of (interior node, obstacle k)."""
        return self.N + np.asarray(k, dtype=int) * (self.N - 1) + np.asarray(node, dtype=int) - 1

    def pair_rows(self, pairs: np.ndarray) -> np.ndarray:
        """Row indices of node pairs (any order within a pair); -1 where a pair is not in the set."""
        pairs = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
        s = self.pair_start
        base = self.N + 1
        have = self.a[s:self.pair_stop].astype(np.int64) * base + self.b[s:self.pair_stop]   # lexicographic order
        want = pairs[:, 0] * base + pairs[:, 1]
        pos = np.minimum(np.searchsorted(have, want), max(have.size - 1, 0))
        hit = (have[pos] == want) if have.size else np.zeros(len(want), dtype=bool)
        return np.where(hit, s + pos, -1).astype(int)

    def values_and_gradients(self, r: np.ndarray):
        """g (M,), and per row two (node, 2-vector) gradient entries and a Hessian coefficient.

        Returns g, nodeA, vecA, nodeB, vecB, hess where hess (M, 2, 2) holds 2 x 2 blocks ``H_k``:
        the Hessian of g_k is ``[[H_k, -H_k], [-H_k, H_k]]`` on (nodeA, nodeB) for two-node rows
        and ``H_k`` on nodeA for one-node rows (nodeB = -1; an obstacle's curvature makes it
        anisotropic).  Each block gives its own rows (:meth:`RowBlock.terms`).
        """
        M = self.size
        g = np.zeros(M)
        nA, nB = self.a.copy(), np.full(M, -1)
        vA, vB = np.zeros((M, 2)), np.zeros((M, 2))
        hess = np.zeros((M, 2, 2))
        for lo, hi, block in self.blocks:
            if hi == lo:
                continue
            a, b = self.a[lo:hi], self.b[lo:hi]
            g[lo:hi], vA[lo:hi], gB, hess[lo:hi] = block.terms(r, a, b)
            if gB is not None:
                vB[lo:hi] = gB
                nB[lo:hi] = a + 1 if block.code == RowKind.LINK else b
        return g, nA, vA, nB, vB, hess

    def values(self, r: np.ndarray) -> np.ndarray:
        """g (M,)."""
        return self.values_and_gradients(r)[0]

    def gradient_matrix(self, rows: np.ndarray, r: np.ndarray) -> sp.csr_matrix:
        """Sparse G (len(rows), 2(N-1)): gradients of the selected rows w.r.t. the interior coordinates (with free
        points (len(rows), 2(N-1+P)): their coordinates follow)."""
        _, nA, vA, nB, vB, _ = self.values_and_gradients(r)
        return _grad_matrix(self.N, np.asarray(rows, dtype=int), nA, vA, nB, vB, self.n_points)

    def hessian_matrix(self, rows: np.ndarray, lam: np.ndarray, r: np.ndarray) -> sp.csr_matrix:
        """Sparse ``sum_k lam_k Hess g_k`` over the selected rows (``lam`` aligned with ``rows``)."""
        self._string_only("hessian_matrix")
        _, nA, _, nB, _, hess = self.values_and_gradients(r)
        return _hess_matrix(self.N, np.asarray(rows, dtype=int), np.asarray(lam, dtype=float), nA, nB, hess)

    def _string_only(self, what: str) -> None:
        if self.n_points:
            raise ValueError(f"ConstraintSet.{what} has no columns for free points (Scene.points)")

    def multiplier_forces(self, r: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """``sum_k lam_k grad g_k`` as nodal forces (N+1, 2) (support rows included; with free points
        (N+1+P, 2), their rows follow)."""
        _, nA, vA, nB, vB, _ = self.values_and_gradients(r)
        F = np.zeros((self.N + 1 + self.n_points, 2))
        for node, vec in ((nA, vA), (nB, vB)):
            ok = node >= 0
            np.add.at(F, node[ok], lam[ok, None] * vec[ok])
        return F

    def casadi_rows(self, X, lam):
        """CasADi ``g`` (list of M expressions) and ``sum_k lam_k grad g_k`` per node (two lists of N+1).

        ``X`` is the (N+1, 2) CasADi matrix of node positions, ``lam`` the M multiplier symbols;
        the same formulas as :meth:`values_and_gradients` (each block's :meth:`RowBlock.casadi_terms`).
        """
        import casadi as ca
        N = self.N
        Ax = [ca.SX(0)] * (N + 1)
        Ay = [ca.SX(0)] * (N + 1)
        gexpr = []
        for lo, hi, block in self.blocks:
            for k in range(lo, hi):
                gv, terms = block.casadi_terms(X, int(self.a[k]), int(self.b[k]))
                gexpr.append(gv)
                for node, vx, vy in terms:
                    Ax[node] = Ax[node] + lam[k] * vx
                    Ay[node] = Ay[node] + lam[k] * vy
        return gexpr, Ax, Ay


def _grad_matrix(N, rows, nA, vA, nB, vB, P: int = 0) -> sp.csr_matrix:
    import scipy.sparse as sp      # on first use: `import eqopt` stays free of scipy (tests/test_lazy_import.py)
    rr, cc, vv = grad_entries(N, rows, nA, vA, nB, vB, P)
    return sp.csr_matrix((vv, (rr, cc)), shape=(len(rows), 2 * (N - 1 + P)))


def grad_entries(N, rows, nA, vA, nB, vB, P: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:meth:`ConstraintSet.gradient_matrix` as COO triplets (rows, cols, values) from
    :meth:`ConstraintSet.values_and_gradients`'s terms (the stability's sparse path builds one KKT matrix from
    them without intermediate sparse matrices)."""
    rr, cc, vv = [], [], []
    k = np.arange(len(rows))
    for node, vec in ((nA[rows], vA[rows]), (nB[rows], vB[rows])):
        ok = ((node >= 1) & (node <= N - 1)) | (node >= N + 1)     # interior nodes, then the free points
        col = np.where(node <= N - 1, node - 1, node - 2)          # point m (node N + 1 + m): column N - 1 + m
        for c in (0, 1):
            rr.append(k[ok]); cc.append(2 * col[ok] + c); vv.append(vec[ok, c])
    return np.concatenate(rr), np.concatenate(cc), np.concatenate(vv)


def _hess_matrix(N, rows, lam, nA, nB, hess) -> sp.csr_matrix:
    import scipy.sparse as sp
    rr, cc, vv = hess_entries(N, rows, lam, nA, nB, hess)
    return sp.csr_matrix((vv, (rr, cc)), shape=(2 * (N - 1), 2 * (N - 1)))


def hess_entries(N, rows, lam, nA, nB, hess) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:meth:`ConstraintSet.hessian_matrix` as COO triplets (rows, cols, values; duplicates add up)."""
    w = lam[:, None, None] * hess[rows]
    a, b = nA[rows], nB[rows]
    # the (a, a), (b, b), (a, b), (b, a) blocks at once, entries in the order (block, c, e, row): the order one
    # loop over the blocks and components gave, so the duplicates are summed in the same order
    p, q = np.stack([a, b, a, b]), np.stack([a, b, b, a])
    val = np.stack([w, w, -w, -w]).transpose(0, 2, 3, 1)        # (block, c, e, row)
    inside = (p >= 1) & (p <= N - 1) & (q >= 1) & (q <= N - 1)
    ok = inside[:, None, None, :] & (val != 0)
    comp = np.arange(2)
    rr = np.broadcast_to(2 * (p - 1)[:, None, None, :] + comp[None, :, None, None], val.shape)[ok]
    cc = np.broadcast_to(2 * (q - 1)[:, None, None, :] + comp[None, None, :, None], val.shape)[ok]
    # one-node rows have nB = -1: only their (a, a) block survives the masks
    return rr, cc, val[ok]
