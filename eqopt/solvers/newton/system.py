"""The equations of one active set: residual, Newton matrix, band order.

Unknowns (scaled units of :class:`~eqopt.solvers.base.DiscreteProblem`): the
interior node positions, then the multipliers of the active rows of a
:class:`~eqopt.constraints.ConstraintSet` - taut links (tensions), active
self-contact pairs, active obstacle rows, each block in row order.  Equations
(one per unknown): the interior nodal force balances

    ``F_i(r) + sum_j T_j (+-e_j) + contact and obstacle forces = 0``

divided by the nodal load scale ``l``, then each active row in its Newton form
(:meth:`~eqopt.constraints.LinkRows.newton`, :meth:`~eqopt.constraints.PairRows.newton`,
the obstacles' ``contact_terms``): links ``(|d_j|^2 / l^2 - 1) / 2 = 0``, pairs
``(|r_i - r_j|^2 / D^2 - 1) / 2 = 0``, obstacles ``distance / l = 0`` (the force
``f n(r)`` along the obstacle's unit normal, whose derivative the kind gives).  Forces
act along unit directions, the independent check's form, so a converged state
satisfies the check's force balance to roundoff.

Elastic links (``problem.ea`` finite): a taut link's equation is the law
``(|d_j|^2 / l^2 - (1 + T_j / EA)^2) / 2 = 0`` (``|d_j| = l (1 + T_j / EA)``); it
depends on its own tension, a diagonal entry ``-(1 + T_j / EA) / EA`` of the
Newton matrix.  Slack links stay rows of the active-set test as before
(``|d_j| <= l``, T = 0).

Rows of user row kinds (:mod:`eqopt.constraints.rows`): their multipliers follow the obstacle forces
among the unknowns, their equations are ``g / l = 0`` and their forces ``lambda grad g`` (the block's
gradient and Hessian, by AD); with any of them active the matrix is factorised by the sparse LU.

Free points (``problem.points``, :mod:`eqopt.constraints.points`): their coordinates follow the interior
nodes among the unknowns (``nx`` counts both, ``n_in`` the nodes'), their balances (own load ``-grad E``
plus the user rows' forces on them) follow the nodal ones, with ``-Hess E`` in the matrix; the positions
the system works on are the N + 1 nodes followed by the points.
"""

from __future__ import annotations

import numpy as np

from ...cache import BoundedCache
from ...constraints import ConstraintSet, LinkRows, PairRows, RowKind
from ...constraints.points import point_loads
from ...discrete import LoadModel
from .. import settings as cfg
from .linalg import NewtonMatrix

__all__ = ["ActiveSystem", "kkt_system"]

#: Jacobian sparsity patterns of recent active sets (a sweep re-uses the same one); 8 entries each.
_PATTERN_CACHE_SIZE = 8
_PATTERNS = BoundedCache(_PATTERN_CACHE_SIZE, "newton: Jacobian patterns")
#: the links' part of the pattern ((N, P, taut links, EA) -> kept mask, rows, cols): a search's systems differ in
#: their pairs far more often than in their taut links
_LINK_PATTERNS = BoundedCache(_PATTERN_CACHE_SIZE, "newton: link patterns")
#: the load Jacobian's summing slots per (id(model), N, P), held for that model object: (model, slot of each
#: entry, slots, kept, rows, cols)
_LOAD_SLOTS = BoundedCache(_PATTERN_CACHE_SIZE, "newton: load Jacobian slots")
_EMPTY = np.zeros(0)
_EMPTY2 = np.zeros((0, 2))
_EMPTY22 = np.zeros((0, 2, 2))
_EMPTY_PAIRS = np.zeros((0, 2), dtype=int)


class ActiveSystem:
    """Index bookkeeping and residual / Newton matrix of the active rows of a constraint set."""

    def __init__(self, problem, cons: ConstraintSet, active: np.ndarray):
        act = np.asarray(active, dtype=bool)
        N = problem.N
        self.p, self.N, self.l = problem, N, problem.l
        self.ea = getattr(problem, "ea", None)    # elastic links: the law's compliance 1 / EA
        self.load_ref = problem.l  # nodal load of a unit intensity (intensities are <= 1 when scaled)
        links = np.flatnonzero(act[:N])  # links come first and in order in a ConstraintSet
        self.taut = links
        us = np.zeros(0, dtype=int)
        if cons.size > N:   # rows come in blocks: links, obstacles, pairs, user rows
            ob = N + np.flatnonzero(act[N:cons.pair_start])
            pr = cons.pair_start + np.flatnonzero(act[cons.pair_start:cons.pair_stop])
            us = cons.pair_stop + np.flatnonzero(act[cons.pair_stop:])
            #: rows of ``cons`` of the multiplier unknowns, in unknown order
            self.rows = np.concatenate([links, pr, ob, us])
            self.pairs = np.column_stack([cons.a[pr], cons.b[pr]]).reshape(-1, 2).astype(int)
            self.obs = np.column_stack([cons.a[ob], cons.b[ob]]).reshape(-1, 2).astype(int)
        else:
            self.rows, self.pairs, self.obs = links, _EMPTY_PAIRS, _EMPTY_PAIRS
        #: active user rows per block: (block, positions among the active user rows, nodes a, nodes b)
        self.user_groups = [(blk, pos, cons.a[us[pos]], cons.b[us[pos]]) for lo, hi, blk in cons.blocks
                            if blk.code == RowKind.USER and (pos := np.flatnonzero((us >= lo) & (us < hi))).size]
        self.user_key = (us.tobytes(), cons.a[us].tobytes(), cons.b[us].tobytes())   # the pattern's user part
        self.points = tuple(getattr(problem, "points", ()))
        self.P = len(self.points)
        self.n_in = 2 * (N - 1)
        self.nx = self.n_in + 2 * self.P
        self.m, self.K, self.M, self.U = self.taut.size, self.pairs.shape[0], self.obs.shape[0], us.size
        self.size = self.nx + self.m + self.K + self.M + self.U
        # full coordinate index (2 * node + c) -> reduced unknown / force-row index, -1 for supports
        fmap = np.full(2 * (N + 1 + self.P), -1, dtype=int)
        fmap[2:2 * N] = np.arange(self.n_in)
        fmap[2 * (N + 1):] = self.n_in + np.arange(2 * self.P)   # the free points follow the supports
        self.fmap = fmap
        self.c_dist = cons.contact_distance
        # active obstacle rows grouped by obstacle: (obstacle, positions among the active obstacle rows)
        self.ob_groups = [(cons.obstacles[k], np.flatnonzero(self.obs[:, 1] == k)) for k in np.unique(self.obs[:, 1])] \
            if self.M else []

    # ---- packing -------------------------------------------------------
    def pack(self, nodes, lam_rows) -> np.ndarray:
        nodes = np.asarray(nodes, dtype=float)
        return np.concatenate([nodes[1:self.N].ravel(), nodes[self.N + 1:].ravel(), lam_rows])

    def unpack(self, z):
        nodes = np.empty((self.N + 1 + self.P, 2))
        nodes[0], nodes[self.N] = self.p.start, self.p.end
        nodes[1:self.N] = z[:self.n_in].reshape(-1, 2)
        nodes[self.N + 1:] = z[self.n_in:self.nx].reshape(-1, 2)
        a = self.nx
        o = a + self.m + self.K
        return nodes, z[a:a + self.m], z[a + self.m:o], z[o:o + self.M]

    def user_forces(self, z) -> np.ndarray:
        """The multipliers of the active user rows (after the obstacle forces)."""
        return z[self.size - self.U:]

    def _user_pieces(self, nodes):
        """Per group of active user rows: (group, g, grad on a, grad on b or None, Hessian blocks)."""
        return [(grp, *grp[0].terms(nodes, grp[2], grp[3])) for grp in self.user_groups]

    def multipliers(self, z) -> np.ndarray:
        return z[self.nx:]

    # ---- geometry ------------------------------------------------------
    def _forces(self, nodes):
        """The loads on the nodes and the free points (N+1+P, 2)."""
        R = self.p.model.forces(nodes[:self.N + 1])
        if self.P:
            R = np.vstack([R, point_loads(self.points, nodes[self.N + 1:])[0]])
        return R

    def _pieces(self, nodes):
        d = np.diff(nodes[:self.N + 1], axis=0)
        if self.m < self.N:
            d = d[self.taut]
        ln, e = LinkRows.newton(d)
        if self.K:
            v = nodes[self.pairs[:, 0]] - nodes[self.pairs[:, 1]]
            rho, u = PairRows.newton(v)
        else:
            v = u = _EMPTY2
            rho = _EMPTY
        if self.M:
            dist, n_obs, dn = np.empty(self.M), np.empty((self.M, 2)), np.empty((self.M, 2, 2))
            for ob, pos in self.ob_groups:
                dist[pos], n_obs[pos], dn[pos] = ob.contact_terms(nodes[self.obs[pos, 0]])
        else:
            n_obs = _EMPTY2
            dist = _EMPTY
            dn = _EMPTY22
        return d, ln, e, v, rho, u, dist, n_obs, dn

    def residual(self, z) -> np.ndarray:
        nodes, T, f_c, f_o = self.unpack(z)
        d, ln, e, v, rho, u, dist, n_obs, _ = self._pieces(nodes)
        R = self._forces(nodes)
        j = self.taut
        Te = T[:, None] * e
        if self.m == self.N:          # every link taut: the same adds on slices
            R[:self.N] += Te
            R[1:self.N + 1] -= Te
        else:
            R[j] += Te                # taut link indices are unique: plain fancy-index add
            R[j + 1] -= Te
        if self.K:
            fu = f_c[:, None] * u
            np.add.at(R, self.pairs[:, 0], fu)
            np.subtract.at(R, self.pairs[:, 1], fu)
        if self.M:
            np.add.at(R, self.obs[:, 0], f_o[:, None] * n_obs)
        user = np.zeros(self.U)
        if self.U:
            f_u = self.user_forces(z)
            for (_blk, pos, a, b), g, vA, vB, _H in self._user_pieces(nodes):
                np.add.at(R, a, f_u[pos, None] * vA)
                if vB is not None:
                    np.add.at(R, b, f_u[pos, None] * vB)
                user[pos] = g / self.l
        links = LinkRows.newton_equation(d, self.l) if self.ea is None else \
            0.5 * ((d[:, 0] ** 2 + d[:, 1] ** 2) / self.l ** 2 - (1.0 + T / self.ea) ** 2)
        out = np.empty(self.size)
        np.divide(R[1:self.N].ravel(), self.load_ref, out=out[:self.n_in])
        if self.P:
            np.divide(R[self.N + 1:].ravel(), self.load_ref, out=out[self.n_in:self.nx])
        at = self.nx + self.m
        out[self.nx:at] = links
        if self.K:
            out[at:at + self.K] = PairRows.newton_equation(rho, self.c_dist)
        if self.M:
            np.divide(dist, self.l, out=out[at + self.K:at + self.K + self.M])
        if self.U:
            out[self.size - self.U:] = user
        return out

    def _pattern(self):
        """Row/column indices of the position-independent part of the Newton matrix (built once).

        Entry order matches :meth:`jacobian`'s value order.  Rows and columns
        are full coordinate indices (2 * node + c) for force rows / positions,
        and already-reduced indices for multiplier columns / constraint rows
        (marked by adding an offset of 2 (N + 1 + P) so one map handles both).  The links' entries come
        first and depend on N, the free points, the taut links and EA only (not on the pairs and rows after
        them): they are built once for the last few such sets (:data:`_LINK_PATTERNS`).
        """
        off = self.fmap.size    # 2 (N + 1 + P): past every full coordinate index (free points included)
        a = self.nx
        ci = np.arange(2)
        z22 = np.zeros((2, 2), dtype=int)
        gmap = np.concatenate([self.fmap, np.arange(self.size)])

        # each helper takes a list of same-length index arrays and emits their entries one list item after
        # the other (stacked: one broadcast for the list, the entries in the order of separate calls)
        def blocks(R, C, pairs_rc):
            # pairs_rc: list of (row nodes, col nodes), each (k,) -> entries (len, k, 2, 2)
            nr, nc = np.stack([p[0] for p in pairs_rc]), np.stack([p[1] for p in pairs_rc])
            R.append(2 * nr[:, :, None, None] + ci[:, None] + z22)
            C.append(2 * nc[:, :, None, None] + ci[None, :] + z22)

        def colvecs(R, C, nodes_r, col):
            nr = np.stack(nodes_r)
            R.append(2 * nr[:, :, None] + ci)
            C.append(np.broadcast_to(off + col[:, None], nr.shape + (2,)))

        def rowvecs(R, C, row, nodes_c):
            nc = np.stack(nodes_c)
            R.append(np.broadcast_to(off + row[:, None], nc.shape + (2,)))
            C.append(2 * nc[:, :, None] + ci)

        def mapped(R, C):
            """(kept mask, rows, cols): the entries mapped to reduced indices, the supports' dropped."""
            r = np.concatenate([np.ravel(x) for x in R]) if R else np.zeros(0, int)
            c = np.concatenate([np.ravel(x) for x in C]) if C else np.zeros(0, int)
            r, c = gmap[r], gmap[c]
            keep = (r >= 0) & (c >= 0)
            return keep, r[keep], c[keep]

        j = self.taut
        link_key = (self.N, self.P, j.tobytes(), self.ea is None)
        link = _LINK_PATTERNS.get(link_key)
        if link is None:
            R, C = [], []
            if self.m:
                blocks(R, C, [(j, j + 1), (j, j), (j + 1, j + 1), (j + 1, j)])
                tcol = a + np.arange(self.m)
                colvecs(R, C, [j, j + 1], tcol)
                rowvecs(R, C, tcol, [j + 1, j])
                if self.ea is not None:   # the law's own tension: one diagonal entry per taut link
                    R.append(off + tcol); C.append(off + tcol)
            link = mapped(R, C)
            _LINK_PATTERNS.put(link_key, link)
        R, C = [], []
        if self.K:
            i, k = self.pairs[:, 0], self.pairs[:, 1]
            blocks(R, C, [(i, i), (i, k), (k, i), (k, k)])
            ccol = a + self.m + np.arange(self.K)
            colvecs(R, C, [i, k], ccol)
            rowvecs(R, C, ccol, [i, k])
        if self.M:
            nd = self.obs[:, 0]
            blocks(R, C, [(nd, nd)])
            ocol = a + self.m + self.K + np.arange(self.M)
            colvecs(R, C, [nd], ocol)
            rowvecs(R, C, ocol, [nd])
        for _blk, pos, na, nb in self.user_groups:
            ucol = a + self.m + self.K + self.M + pos
            if _blk.arity == 1:
                blocks(R, C, [(na, na)])
                colvecs(R, C, [na], ucol)
                rowvecs(R, C, ucol, [na])
            else:
                blocks(R, C, [(na, na), (na, nb), (nb, na), (nb, nb)])
                colvecs(R, C, [na, nb], ucol)
                rowvecs(R, C, ucol, [na, nb])
        rest = mapped(R, C)
        self._keep, self._rows, self._cols = (np.concatenate([x, y]) for x, y in zip(link, rest))

    def jacobian(self, z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The scaled Newton matrix as COO triplets (rows, cols, values; duplicates add up)."""
        if not hasattr(self, "_rows"):
            key = (self.N, self.taut.tobytes(), self.pairs.tobytes(), self.obs.tobytes(), self.ea is None,
                   self.user_key, self.P)
            hit = _PATTERNS.get(key)
            if hit is None:
                self._pattern()
                _PATTERNS.put(key, (self._keep, self._rows, self._cols))
            else:
                self._keep, self._rows, self._cols = hit
        nodes, T, f_c, f_o = self.unpack(z)
        d, ln, e, v, rho, u, dist, n_obs, dn = self._pieces(nodes)
        s = 1.0 / self.load_ref
        eye = np.eye(2)[None]
        # the distinct value blocks (each once) and, in the order of the pattern's blocks, which block each
        # entry list is and its sign: -Kt is Kt negated exactly, so the values are gathered from [B, -B]
        B, recipe = [], []

        def add(block, *signs):
            recipe.extend((len(B), sg) for sg in signs)
            B.append(block)

        if self.m:
            Kt = (s * T / ln)[:, None, None] * (eye - e[:, :, None] * e[:, None, :])
            recipe += [(0, 1), (0, -1), (0, -1), (0, 1)]
            B.append(Kt)
            add(s * e, 1, -1)
            add(d / self.l ** 2, 1, -1)
            if self.ea is not None:
                add(-(1.0 + T / self.ea) / self.ea, 1)
        if self.K:
            Kc = (s * f_c / rho)[:, None, None] * (eye - u[:, :, None] * u[:, None, :])
            add(Kc, 1, -1, -1, 1)
            add(s * u, 1, -1)
            add(v / self.c_dist ** 2, 1, -1)
        if self.M:
            add((s * f_o)[:, None, None] * dn, 1)   # d(f n)/dr = f dn/dr
            add(s * n_obs, 1)
            add(n_obs / self.l, 1)
        if self.U:
            f_u = self.user_forces(z)
            for (blk, pos, _a, _b), _g, vA, vB, H in self._user_pieces(nodes):
                W = (s * f_u[pos])[:, None, None] * H       # d(lambda grad g)/dr = lambda Hess g
                if blk.arity == 1:
                    add(W, 1); add(s * vA, 1); add(vA / self.l, 1)
                else:
                    add(W, 1, -1, -1, 1); add(s * vA, 1); add(s * vB, 1); add(vA / self.l, 1); add(vB / self.l, 1)
        if B:
            flat = np.concatenate([x.ravel() for x in B])
            if getattr(self, "_gather", None) is None:
                sizes = np.array([x.size for x in B])
                start = np.concatenate([[0], np.cumsum(sizes)])
                idx = np.concatenate([start[k] + np.arange(sizes[k]) + (0 if sg > 0 else flat.size)
                                      for k, sg in recipe])
                self._gather = idx[self._keep]
            vals = np.concatenate([flat, -flat])[self._gather]
        else:
            vals = np.zeros(0)
        # load Jacobian (position-dependent loads only): its entries' positions depend on N and the load's
        # kinds only, so the mapped rows and columns are built once per system and the same arrays are
        # returned every iteration (NewtonMatrix keeps its factorisation structure by their identity)
        model = self.p.model
        if self.P and not hasattr(self, "_point_rc"):   # the free points' own loads: d(-grad E)/dz = -Hess E
            base = self.n_in + 2 * np.arange(self.P)
            pr = (base[:, None, None] + np.arange(2)[None, :, None]) + 0 * np.arange(2)[None, None, :]
            pc = (base[:, None, None] + np.arange(2)[None, None, :]) + 0 * np.arange(2)[None, :, None]
            self._point_rc = (pr.ravel(), pc.ravel())
        point_vals = [s * point_loads(self.points, nodes[self.N + 1:], stiffness=True)[2].ravel()] if self.P else []
        if not model.has_live_terms:
            if not self.P:
                return self._rows, self._cols, vals
            if not hasattr(self, "_rows_p"):
                self._rows_p = np.concatenate([self._rows, self._point_rc[0]])
                self._cols_p = np.concatenate([self._cols, self._point_rc[1]])
            return self._rows_p, self._cols_p, np.concatenate([vals] + point_vals)
        # a plain load model (a wrapped one - the proximal flow's - gives its own entries): the entries' values
        # only (LoadModel.force_jacobian_values), and the summing slots built once per model and N (the model
        # of a cached problem is the same object for every system)
        plain = type(model) is LoadModel and not model.is_positional
        lv = None
        if not hasattr(self, "_load_ok"):
            key = (id(model), self.N, self.P)
            hit = _LOAD_SLOTS.get(key, owner=model) if plain else None
            if hit is None:
                lr, lc, lv = model.force_jacobian_entries(nodes[:self.N + 1])   # the load acts on the string's nodes
                # the load's own duplicates are summed first, in row-major order (as its CSR form did: the same
                # sums to the last bit, before they join the rest of the matrix)
                n2 = 2 * (self.N + 1)
                keys, slot = np.unique(lr * n2 + lc, return_inverse=True)
                mr, mc = self.fmap[keys // n2], self.fmap[keys % n2]
                ok = (mr >= 0) & (mc >= 0)
                hit = (model, slot.ravel(), keys.size, ok, mr[ok], mc[ok])
                if plain:
                    _LOAD_SLOTS.put(key, hit, owner=model)
            _, self._load_slot, self._load_size, self._load_ok, mr_ok, mc_ok = hit
            pts = self._point_rc if self.P else ((), ())
            self._all_rows = np.concatenate([self._rows, mr_ok, np.asarray(pts[0], dtype=int)])
            self._all_cols = np.concatenate([self._cols, mc_ok, np.asarray(pts[1], dtype=int)])
        if lv is None:
            lv = (model.force_jacobian_values(nodes[:self.N + 1]) if plain
                  else model.force_jacobian_entries(nodes[:self.N + 1])[2])
        summed = np.bincount(self._load_slot, weights=lv, minlength=self._load_size).astype(float, copy=False)
        return self._all_rows, self._all_cols, np.concatenate([vals, s * summed[self._load_ok]] + point_vals)

    def band_order(self) -> np.ndarray | None:
        """A symmetric permutation making the Newton matrix banded (None with user rows, or self-contact
        pairs further apart than ``cfg.NEWTON.band_pair_span`` places in the node order used).

        Unknowns (and their equations) ordered along the string: x_i, y_i, the
        obstacle forces at node i, then the tension of link i, node i + 1, ...; a self-contact pair's
        force midway between its two nodes.  With self-contact pairs more than 2 nodes apart the nodes may
        instead be taken in a folded order (:func:`_fold_positions`: by distance from a fold's tip, the two
        strands of a fold or a double strand alternating, so a pair's nodes are a few places apart however
        far apart along the string), when that brings them closer; the string's order is kept otherwise (a
        fold's own tip pairs, the blunted V's (N/2 - 1, N/2 + 1): the same order, and so the same banded
        solves to the last bit, as before).  Pairs still far apart (a string folded in several places) would
        widen the band towards a dense matrix, so they use the sparse LU instead.
        """
        if self.U or self.P:
            return None
        pos = np.arange(self.N + 1)
        if self.K:
            span = int(np.max(np.abs(self.pairs[:, 1] - self.pairs[:, 0])))
            alt, alt_span = _fold_positions(self.N, self.pairs) if span > 2 else (None, span)
            if alt_span < span:
                pos, span = alt, alt_span
            if span > cfg.NEWTON.band_pair_span:
                return None
        pos = pos.astype(float)
        nodes = pos[1:self.N]
        keys = np.concatenate([np.column_stack([nodes, nodes + 0.1]).ravel(),
                               0.5 * (pos[self.taut] + pos[self.taut + 1]),
                               0.5 * (pos[self.pairs[:, 0]] + pos[self.pairs[:, 1]]) + 0.3, pos[self.obs[:, 0]] + 0.2])
        return np.argsort(keys, kind="stable")

    def max_multiplier(self, z) -> float:
        """Largest |tension| of the state (the round-off floor's scale)."""
        return float(np.max(np.abs(z[self.nx:self.nx + self.m]), initial=0.0))


def kkt_system(problem, cons: ConstraintSet, r: np.ndarray, lam: np.ndarray, active: np.ndarray,
               jacobian: bool = True):
    """Scaled residual and (optionally) Newton matrix of the active rows of ``cons``, in ``cons`` order.

    Unknowns: the interior coordinates, then the active multipliers in row
    order of ``cons``; equations: the interior force balances, then the active
    constraints in the same order (the rows Newton solves, reordered).
    Returns (residual, J (csc) or None, g (M,) of ``cons``, force residual (N+1, 2)).
    """
    sysm = ActiveSystem(problem, cons, active)
    z = sysm.pack(r, np.asarray(lam, dtype=float)[sysm.rows])
    perm = np.concatenate([np.arange(sysm.nx), sysm.nx + np.argsort(sysm.rows, kind="stable")])
    R = sysm.residual(z)
    Rf = np.zeros((problem.N + 1, 2))
    Rf[1:-1] = R[:sysm.n_in].reshape(-1, 2) * sysm.load_ref
    J = None
    if jacobian:
        J = NewtonMatrix(sysm.size, None).matrix(*sysm.jacobian(z))[perm][:, perm].tocsc()
    return R[perm], J, cons.values(np.asarray(r, dtype=float)), Rf


def _fold_positions(N: int, pairs: np.ndarray) -> tuple[np.ndarray, int]:
    """A node order folded at one node (or midway between two): each node's place (0 ... N) when the nodes are
    sorted by their distance along the string from the fold's tip ``c`` (ties: the lower index first), so the
    two strands of a fold or a double strand alternate; and its span (the largest difference of places of the
    two nodes of a link or a pair).  A link's nodes are at most 2 places apart, a pair (i, k)'s about
    2 | |i - c| - |k - c| |; the tip is the midpoint of the pair (a fold's) whose choice makes the largest of
    these smallest (the first such).  A string folded in several places has no such tip: a large span."""
    i, k = pairs[:, 0], pairs[:, 1]
    tips = np.unique(i + k) / 2.0
    off = np.abs(np.abs(i[None, :] - tips[:, None]) - np.abs(k[None, :] - tips[:, None])).max(axis=1)
    order = np.argsort(np.abs(np.arange(N + 1) - tips[int(np.argmin(off))]), kind="stable")
    place = np.empty(N + 1, dtype=int)
    place[order] = np.arange(N + 1)
    span = max(int(np.max(np.abs(place[i] - place[k]))), int(np.max(np.abs(np.diff(place)))))
    return place, span
