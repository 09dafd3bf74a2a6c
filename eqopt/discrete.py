"""The discretised string: N links of length l = L/N between N+1 nodes.

This module is the single place where a load becomes nodal forces: a
:class:`LoadModel` is the discretisation of a :class:`~eqopt.loads.Load`'s terms.
Every solver and the independent residual check build on it.

Loads are lumped at the nodes, link by link (``d_j = r_{j+1} - r_j``); each term's
module documents its lumping (:mod:`eqopt.loads`):

* dead terms (gravity, weight) give the weight W_j of every link, half to each end
  node, downward (gravity: ``g l``; weight: Simpson's rule over the link);
* position-dependent ("live") terms give a force per link from d_j, half to each end
  node: pressure ``h (dy_j, -dx_j)`` (exactly ``h dA/dr`` of ``-h A``, shoelace area),
  bridge ``(0, -p |dx_j|)``, wind ``-(w / l^2) dx_j |dx_j| (-dy_j, dx_j)``, and a user
  :func:`~eqopt.loads.SlopeLoad` ``-l (f_t t_j + f_n n_j)`` at the link slope.

All functions take node arrays of shape (N+1, 2) and return per-node forces of
shape (N+1, 2) (the support rows are included; solvers ignore them).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:   # annotations only: scipy is imported where the matrices are built
    import scipy.sparse as sp

from .geometry import arc_grid
from .loads import Load, LoadTerm
from .loads.pressure import shoelace_area

__all__ = ["LoadModel", "link_vectors", "turning_angles", "shoelace_area"]


def link_vectors(nodes: np.ndarray) -> np.ndarray:
    """d_j = r_{j+1} - r_j, shape (N, 2)."""
    return np.diff(np.asarray(nodes, dtype=float), axis=0)


def link_slopes(nodes: np.ndarray) -> np.ndarray:
    """Slope angle alpha_j of each link in (-pi, pi], shape (N,)."""
    d = link_vectors(nodes)
    return np.arctan2(d[:, 1], d[:, 0])


def turning_angles(nodes: np.ndarray) -> np.ndarray:
    """Signed turning angle at the N-1 interior nodes (alpha_j - alpha_{j-1}, wrapped to (-pi, pi])."""
    a = link_slopes(nodes)
    return np.angle(np.exp(1j * np.diff(a)))


def _dead_link_weights(terms, segments: int, link_length: float) -> np.ndarray:
    sigma = arc_grid(1.0, segments + 1)
    W = np.zeros(segments)
    for t in terms:
        if t.is_dead:
            W = W + t.link_weights(link_length, sigma)
    return W


@dataclass(frozen=True, init=False, eq=False)
class LoadModel:
    """Lumped nodal forces, potential energy and force Jacobian of a load on N links of length l.

    ``terms`` are the load's terms with intensities already divided by the model's scale;
    ``link_weight`` holds the weight W_j of every link from the dead terms (gravity plus
    any non-uniform weight), computed once.  Build with :meth:`from_load`; :meth:`ramped` and
    :meth:`dead_part` give the models of a load continuation.
    """

    terms: tuple
    segments: int
    link_length: float
    link_weight: np.ndarray  # (N,)

    def __init__(self, terms=(), segments=None, link_length=None, link_weight=None):
        terms = list(terms)
        for t in terms:
            if not isinstance(t, LoadTerm):
                raise ValueError(f"LoadModel terms must be LoadTerm objects, got {t!r}")
        if segments is None or link_length is None:
            raise ValueError("LoadModel needs segments and link_length (use LoadModel.from_load)")
        terms = tuple(t for t in terms if t.intensity != 0.0)
        if link_weight is None:
            link_weight = _dead_link_weights(terms, int(segments), float(link_length))
        object.__setattr__(self, "terms", terms)
        object.__setattr__(self, "segments", int(segments))
        object.__setattr__(self, "link_length", float(link_length))
        object.__setattr__(self, "link_weight", np.asarray(link_weight, dtype=float))
        live = sorted((t for t in terms if not t.is_dead), key=lambda t: t.lump_rank)
        object.__setattr__(self, "_live", tuple(t for t in live if not getattr(t, "positional", False)))
        # terms whose link force depends on where the links are, not only on their vectors (snow with shadow
        # or drift): evaluated on the nodes, link_forces_at / link_jacobian_at / casadi_link_forces_at
        object.__setattr__(self, "_positional", tuple(t for t in live if getattr(t, "positional", False)))

    @staticmethod
    def from_load(load: Load, length: float, segments: int, scale: float = 1.0) -> "LoadModel":
        """Discretise ``load`` on a string of ``length`` with ``segments`` links.

        ``scale`` divides every intensity (used for non-dimensionalisation).
        """
        l = length / segments
        model = LoadModel(load.terms, segments, l, _dead_link_weights(load.terms, segments, l))
        return model if scale == 1.0 else model.divided(scale)

    def divided(self, scale: float) -> "LoadModel":
        """The same model with every intensity and link weight divided by ``scale`` (non-dimensionalisation)."""
        # divide (not multiply by 1/scale): the same rounding as the intensities' own scaling
        return LoadModel(tuple(replace(t, intensity=t.intensity / scale) for t in self.terms), self.segments,
                         self.link_length, self.link_weight / scale)

    # ---- flags and sizes -------------------------------------------------
    @property
    def is_conservative(self) -> bool:
        """Every term has an energy (gravity, weight, pressure, SlopeLoad with a potential)."""
        return all(t.is_conservative for t in self.terms)

    @property
    def is_dead(self) -> bool:
        """Only position-independent vertical terms: the nodal forces are :meth:`nodal_weight`."""
        return not (self._live or self._positional)

    @property
    def has_live_terms(self) -> bool:
        """Some term depends on the positions (pressure, bridge, wind, SlopeLoad, snow)."""
        return bool(self._live or self._positional)

    @property
    def is_positional(self) -> bool:
        """Some term's link force depends on where the links are (snow with shadow or drift), not only on their
        vectors: solvers that treat one link at a time (shooting) do not apply."""
        return bool(self._positional)

    @property
    def nodal_scale(self) -> float:
        """A characteristic nodal load: max over live terms of |scale| l, or the largest nodal weight."""
        vals = [t.scale() * self.link_length for t in self._live + self._positional]
        vals.append(float(np.max(np.abs(self.nodal_weight()))))
        return max(vals)

    def dead_part(self) -> "LoadModel":
        """The model of the dead terms only."""
        return LoadModel(tuple(t for t in self.terms if t.is_dead), self.segments, self.link_length,
                         self.link_weight)

    def ramped(self, t: float) -> "LoadModel":
        """Position-dependent terms scaled by ``t``, dead ones unchanged (``ramped(0)`` is :meth:`dead_part`)."""
        t = float(t)
        terms = tuple(term if term.is_dead else term.scaled(t) for term in self.terms)
        return LoadModel(terms, self.segments, self.link_length, self.link_weight)

    # ---- forces --------------------------------------------------------
    def nodal_weight(self) -> np.ndarray:
        """Vertical dead load lumped at every node (N+1,), positive downward."""
        W = self.link_weight
        out = np.zeros(W.size + 1)
        out[:-1] += 0.5 * W
        out[1:] += 0.5 * W
        return out

    def forces(self, nodes: np.ndarray) -> np.ndarray:
        """External nodal forces (N+1, 2) at the configuration ``nodes``."""
        r = np.asarray(nodes, dtype=float)
        F = np.zeros_like(r)
        w = self.__dict__.get("_weights")
        if w is None:   # the lumped weights, computed once (the model is immutable; a Newton run asks each step)
            w = self.nodal_weight()
            object.__setattr__(self, "_weights", w)
        F[:, 1] -= w
        if self._live:
            d = np.diff(r, axis=0)
            link = np.zeros_like(d)
            for t in self._live:
                link += t.link_forces(d, self.link_length)
            F[:-1] += 0.5 * link
            F[1:] += 0.5 * link
        for t in self._positional:
            link = t.link_forces_at(r, self.link_length)
            F[:-1] += 0.5 * link
            F[1:] += 0.5 * link
        return F

    def energy(self, nodes: np.ndarray) -> float:
        """Potential energy of the conservative part (dead weight and conservative live terms)."""
        r = np.asarray(nodes, dtype=float)
        e = float(np.dot(self.link_weight, 0.5 * (r[:-1, 1] + r[1:, 1])))
        for t in self._live:
            if t.is_conservative:
                e += t.energy(r, self.link_length)
        return e

    def force_jacobian(self, nodes: np.ndarray) -> sp.csr_matrix:
        """dF/dr as a sparse (2(N+1), 2(N+1)) matrix, unknowns ordered (x0, y0, x1, y1, ...)."""
        import scipy.sparse as sp      # on first use: `import eqopt` stays free of scipy
        n = np.shape(nodes)[0]
        if not self.has_live_terms:
            return sp.csr_matrix((2 * n, 2 * n))
        rows, cols, vals = self.force_jacobian_entries(nodes)
        return sp.csr_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))

    def link_jacobians(self, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The node-dependent part of :meth:`force_jacobian_entries`: each link force's derivative (m, 2, 2)
        [component, d-component] w.r.t. its link vector d_j, summed over the live and positional terms, and
        the positional terms' derivative (m, 2) w.r.t. the link midpoint's x (zeros without them)."""
        r = np.asarray(nodes, dtype=float)
        d = np.diff(r, axis=0)
        m = d.shape[0]
        # derivative of each link force (fx, fy) w.r.t. its (dx, dy): J[:, ci, cj]
        J = np.zeros((m, 2, 2))
        for t in self._live:
            J += t.link_jacobian(d, self.link_length)
        # positional terms: d/d(d_j) as above, plus d/d(x_mid_j), x_mid_j = (x_j + x_{j+1}) / 2: as a derivative
        # in d_j's x component it would be wrong, so it is added to both end nodes' x columns separately
        Jx = np.zeros((m, 2))
        for t in self._positional:
            Jd, Jm = t.link_jacobian_at(r, self.link_length)
            J += Jd
            Jx += Jm
        return J, Jx

    def force_jacobian_entries(self, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`force_jacobian` as COO triplets (rows, cols, values; duplicates add up).  The rows and
        columns depend only on N and the kinds of terms, never on ``nodes`` (the Newton core keeps its
        matrix structure across iterations; :meth:`force_jacobian_values` gives the values alone)."""
        if not self.has_live_terms:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0)
        m = np.asarray(nodes).shape[0] - 1
        j = np.arange(m)[:, None, None, None]
        ci = np.arange(2)[None, None, :, None]
        cj = np.arange(2)[None, None, None, :]
        off = np.arange(2)[None, :, None, None]   # the link force is shared half/half by nodes j and j+1
        rr = np.broadcast_to(2 * (j + off) + ci, (m, 2, 2, 2))
        # d(d_j)/d(r_{j+1}) = +1, d(d_j)/d(r_j) = -1
        rows = [rr.ravel(), rr.ravel()]
        cols = [np.broadcast_to(2 * (j + 1) + cj, (m, 2, 2, 2)).ravel(),
                np.broadcast_to(2 * j + cj, (m, 2, 2, 2)).ravel()]
        if self._positional:
            # node rows j, j+1 (half each) x component columns of nodes j, j+1 (half each): 0.25 Jx
            jj = np.arange(m)
            for a in (0, 1):
                for b in (0, 1):
                    for ci in (0, 1):
                        rows.append(2 * (jj + a) + ci)
                        cols.append(2 * (jj + b))
        return np.concatenate(rows), np.concatenate(cols), self.force_jacobian_values(nodes)

    def force_jacobian_values(self, nodes: np.ndarray) -> np.ndarray:
        """The values of :meth:`force_jacobian_entries` at ``nodes``, in its order (the only part that moves)."""
        if not self.has_live_terms:
            return np.zeros(0)
        J, Jx = self.link_jacobians(nodes)
        v = np.broadcast_to(0.5 * J[:, None, :, :], (J.shape[0], 2, 2, 2)).ravel()
        vals = [v, -v]
        if self._positional:
            for _a in (0, 1):
                for _b in (0, 1):
                    for ci in (0, 1):
                        vals.append(0.25 * Jx[:, ci])
        return np.concatenate(vals)

    # ---- CasADi --------------------------------------------------------
    def casadi_forces(self, X):
        """(Fx, Fy): CasADi columns (N+1) of :meth:`forces` for a CasADi (N+1, 2) matrix X of nodes."""
        import casadi as ca
        dx = X[1:, 0] - X[:-1, 0]
        dy = X[1:, 1] - X[:-1, 1]
        fx = ca.DM.zeros(self.segments, 1)
        fy = -ca.DM(self.link_weight)
        for t in self._live:
            ax, ay = t.casadi_link_forces(dx, dy, self.link_length)
            fx = fx + ax
            fy = fy + ay
        for t in self._positional:
            ax, ay = t.casadi_link_forces_at(X, self.link_length)
            fx = fx + ax
            fy = fy + ay
        Fx = ca.vertcat(0.5 * fx, 0) + ca.vertcat(0, 0.5 * fx)
        Fy = ca.vertcat(0.5 * fy, 0) + ca.vertcat(0, 0.5 * fy)
        return Fx, Fy

    def structure_key(self) -> tuple:
        """What :meth:`casadi_energy`'s expression depends on: N and the live terms' kinds (not values)."""
        return (self.segments, tuple(t.structure_key() for t in self._live + self._positional))

    def parameters(self) -> np.ndarray:
        """The numeric values :meth:`casadi_energy` reads: the N link weights, then each live term's values."""
        vals = [self.link_weight] + [np.asarray(t.parameters(), dtype=float) for t in self._live]
        return np.concatenate(vals)

    def casadi_energy(self, X, P):
        """:meth:`energy` as a CasADi scalar for nodes X (N+1, 2) and the symbols P (length of :meth:`parameters`).

        Raises TypeError if a live term is not conservative.
        """
        import casadi as ca
        N = self.segments
        xv, yv = X[:, 0], X[:, 1]
        e = ca.dot(P[:N], 0.5 * (yv[:-1] + yv[1:]))
        k = N
        for t in self._live:
            n = len(t.parameters())
            e = e + t.casadi_energy(xv, yv, self.link_length, P[k:k + n])
            k += n
        return e
