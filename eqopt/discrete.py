"""The discretised string: N links of length l = L/N between N+1 nodes.

This module is the single definition of the discrete load model.  Every
solver and the independent residual check build on it, so there is exactly
one place where a load becomes nodal forces.

Loads are lumped at the nodes, link by link (``d_j = r_{j+1} - r_j``):

* weight: link j carries ``W_j = int_{s_j}^{s_{j+1}} g(s) ds`` (Simpson's rule),
  half to each end node, downward;
* pressure h: link j carries ``h`` times its chord rotated clockwise,
  ``h (dy_j, -dx_j)``, half to each end node; at interior nodes this is exactly
  ``h dA/dr_i`` of the potential ``-h A`` with the shoelace area
  ``A = 1/2 sum_j (x_j y_{j+1} - x_{j+1} y_j)`` (the closing chord adds nothing
  because one support is the origin);
* bridge p: vertical load ``p |dx_j|`` per link (a load per horizontal
  projection), half to each end node;
* wind w: normal load ``w cos a |cos a|`` per unit arc length; with the taut
  link ``cos a = dx/l`` the link force is ``-(w / l^2) dx |dx| (-dy, dx)``,
  half to each end node.

All functions take node arrays of shape (N+1, 2) and return per-node forces of
shape (N+1, 2) (the support rows are included; solvers ignore them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .loads import Load

__all__ = ["LoadModel", "link_vectors", "link_lengths", "turning_angles", "shoelace_area"]


def link_vectors(nodes: np.ndarray) -> np.ndarray:
    """d_j = r_{j+1} - r_j, shape (N, 2)."""
    return np.diff(np.asarray(nodes, dtype=float), axis=0)


def link_lengths(nodes: np.ndarray) -> np.ndarray:
    """|d_j|, shape (N,)."""
    d = link_vectors(nodes)
    return np.hypot(d[:, 0], d[:, 1])


def link_slopes(nodes: np.ndarray) -> np.ndarray:
    """Slope angle alpha_j of each link in (-pi, pi], shape (N,)."""
    d = link_vectors(nodes)
    return np.arctan2(d[:, 1], d[:, 0])


def turning_angles(nodes: np.ndarray) -> np.ndarray:
    """Signed turning angle at the N-1 interior nodes (alpha_j - alpha_{j-1}, wrapped to (-pi, pi])."""
    a = link_slopes(nodes)
    return np.angle(np.exp(1j * np.diff(a)))


def shoelace_area(nodes: np.ndarray) -> float:
    """Signed area between the string and its chord (positive when the string sags below the chord)."""
    r = np.asarray(nodes, dtype=float)
    x, y = r[:, 0], r[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


@dataclass(frozen=True)
class LoadModel:
    """Lumped nodal forces, potential energy and force Jacobian of a load on N links of length l.

    ``link_weight`` holds the weight W_j of every link (uniform gravity plus
    any non-uniform weight terms).
    """

    load_p: float
    load_w: float
    load_h: float
    link_weight: np.ndarray  # (N,)
    link_length: float

    @staticmethod
    def from_load(load: Load, length: float, segments: int, scale: float = 1.0) -> "LoadModel":
        """Discretise ``load`` on a string of ``length`` with ``segments`` links.

        ``scale`` divides every intensity (used for non-dimensionalisation).
        """
        l = length / segments
        sigma = np.linspace(0.0, 1.0, segments + 1)
        mid = 0.5 * (sigma[:-1] + sigma[1:])
        if load.weights:
            g0, gm, g1 = load.weight_density(sigma[:-1]), load.weight_density(mid), load.weight_density(sigma[1:])
            W = l * (g0 + 4.0 * gm + g1) / 6.0
        else:
            W = np.full(segments, load.g * l)
        return LoadModel(load.p / scale, load.w / scale, load.h / scale, W / scale, l)

    @property
    def segments(self) -> int:
        return self.link_weight.size

    @property
    def is_conservative(self) -> bool:
        return self.load_p == 0.0 and self.load_w == 0.0

    @property
    def is_dead(self) -> bool:
        return self.is_conservative and self.load_h == 0.0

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
        F[:, 1] -= self.nodal_weight()
        if self.load_h or self.load_p or self.load_w:
            d = np.diff(r, axis=0)
            dx, dy = d[:, 0], d[:, 1]
            link = np.zeros_like(d)
            if self.load_h:  # h times the link chord rotated clockwise: equals h * dA/dr at interior nodes
                link[:, 0] += self.load_h * dy
                link[:, 1] -= self.load_h * dx
            if self.load_p:
                link[:, 1] -= self.load_p * np.abs(dx)
            if self.load_w:
                c = self.load_w / self.link_length ** 2
                link[:, 0] += c * dx * np.abs(dx) * dy
                link[:, 1] -= c * dx * np.abs(dx) * dx
            F[:-1] += 0.5 * link
            F[1:] += 0.5 * link
        return F

    def energy(self, nodes: np.ndarray) -> float:
        """Potential energy of the conservative part (weight and pressure)."""
        r = np.asarray(nodes, dtype=float)
        e = float(np.dot(self.link_weight, 0.5 * (r[:-1, 1] + r[1:, 1])))
        if self.load_h:
            e -= self.load_h * shoelace_area(r)
        return e

    def force_jacobian(self, nodes: np.ndarray) -> sp.csr_matrix:
        """dF/dr as a sparse (2(N+1), 2(N+1)) matrix, unknowns ordered (x0, y0, x1, y1, ...)."""
        r = np.asarray(nodes, dtype=float)
        n = r.shape[0]
        rows, cols, vals = [], [], []
        if self.load_h or self.load_p or self.load_w:
            d = np.diff(r, axis=0)
            a, b = d[:, 0], d[:, 1]
            m = d.shape[0]
            # derivative of each link force (fx, fy) w.r.t. its (dx, dy): J[:, ci, cj]
            J = np.zeros((m, 2, 2))
            J[:, 0, 1] += self.load_h
            J[:, 1, 0] -= self.load_h
            if self.load_p:
                J[:, 1, 0] -= self.load_p * np.sign(a)
            if self.load_w:
                c = self.load_w / self.link_length ** 2
                J[:, 0, 0] += c * 2.0 * np.abs(a) * b
                J[:, 0, 1] += c * a * np.abs(a)
                J[:, 1, 0] -= c * 3.0 * a * np.abs(a)
            j = np.arange(m)
            for node_off in (0, 1):  # the link force is shared half/half by nodes j and j+1
                for ci in range(2):
                    for cj in range(2):
                        v = 0.5 * J[:, ci, cj]
                        # d(d_j)/d(r_{j+1}) = +1, d(d_j)/d(r_j) = -1
                        rows += list(2 * (j + node_off) + ci) * 2
                        cols += list(2 * (j + 1) + cj) + list(2 * j + cj)
                        vals += list(v) + list(-v)
        return sp.csr_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
