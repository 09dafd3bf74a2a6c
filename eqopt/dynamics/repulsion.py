"""The bead model's repulsion between non-neighbouring beads (:mod:`eqopt.dynamics.model`), over a neighbour list.

The force ``5 eps (0.8 l)^5 (r^-6 - rc^-6)`` (the energy ``eps (0.8 l / r)^5``, force-shifted to vanish at
the contact distance ``rc``) acts between beads ``|i - j| >= 2`` closer than ``rc``.  The pairs are looked up
in a Verlet list: a k-d tree (:class:`scipy.spatial.cKDTree`) gives the pairs within ``rc + skin``, rebuilt
only when some bead has moved more than half the skin since the last build (a pair outside the list was then
more than ``rc + skin`` apart and cannot have come within ``rc``: the list is exact, never an O(N^2) loop).

Each step works on the whole list at once, pairs beyond ``rc`` pushing with a zero, and the beads as complex
numbers ``x + iy`` (:func:`as_complex`): both components in one numpy call, with the same floating-point
operations on each as on the (x, y) columns, so the forces are those of the plain per-pair sum to the last bit.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Repulsion", "as_complex", "scatter_indices"]


def as_complex(X: np.ndarray) -> np.ndarray:
    """The (n, 2) float array X (C-contiguous) seen as n complex numbers x + iy, sharing X's memory."""
    return X.view(np.complex128)[:, 0]


class Repulsion:
    """The repulsion's constants and its neighbour list (``pairs``, (P, 2), i < j)."""

    def __init__(self, rc: float, strength: float, skin: float, l: float):
        self.rc = rc
        self.strength = strength   # 5 eps (0.8 l)^5
        self._rc_6 = rc ** -6
        self._reach = rc + skin * l
        self._half_skin = 0.5 * skin * l
        self.set_pairs(np.zeros((0, 2), dtype=int))
        self.reset()

    def reset(self) -> None:
        """Forget the list: the next evaluation rebuilds it (after the beads were placed anew)."""
        self.X_ref = None

    def build(self, X: np.ndarray) -> None:
        pairs = cKDTree(X).query_pairs(self._reach, output_type="ndarray")   # i < j
        self.set_pairs(pairs[pairs[:, 1] - pairs[:, 0] >= 2] if pairs.size else np.zeros((0, 2), int))
        self.X_ref = X.copy()
        self._Z_ref = as_complex(self.X_ref)

    def set_pairs(self, pairs: np.ndarray) -> None:
        """The list and its scatter: entry 2 b + c of the flattened forces is bead b's component c, and one
        bincount over ``scatter`` (2 j, 2 j + 1 of every pair, then 2 i, 2 i + 1) with the pushes and their
        negatives (:meth:`push`) sums both components of every bead in pair order."""
        self.pairs = pairs
        self._i, self._j = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
        self._scatter = scatter_indices(self._i, self._j)

    def add(self, X: np.ndarray, Z: np.ndarray, F: np.ndarray) -> np.ndarray:
        """Add the repulsion at X (Z: X as complex numbers) to the forces F; returns the listed pairs' distances
        (``< rc``: in contact)."""
        if self.X_ref is None or np.abs(Z - self._Z_ref).max() > self._half_skin:
            self.build(X)
        if not self.pairs.size:
            return np.zeros(0)
        return self.push(Z, self._i, self._j, self._scatter, F)

    def push(self, Z: np.ndarray, i, j, scatter, F: np.ndarray) -> np.ndarray:
        """Add the pushes of the listed pairs (bead indices ``i``, ``j`` into the flat complex positions ``Z``,
        ``scatter`` their indices into the flattened ``F``, :func:`scatter_indices`) to ``F``; returns the
        pairs' distances.  One list or several runs' lists joined (:mod:`eqopt.dynamics.batch`)."""
        d = Z[j] - Z[i]
        r = np.abs(d)
        mag = r ** -6
        mag -= self._rc_6
        # force-shifted, zero at the contact distance; listed pairs beyond it push with a zero: every bead's sum
        # of the others' pushes is the same, term by term in pair order, as the sum over the close pairs alone
        np.maximum(mag, 0.0, out=mag)
        mag *= self.strength
        mag /= r
        w = np.empty(4 * d.size)
        np.multiply(d, mag, out=w[:2 * d.size].view(np.complex128))   # push on j, away from i
        np.negative(w[:2 * d.size], out=w[2 * d.size:])                # and on i
        flat = F.reshape(-1)
        flat += np.bincount(scatter, w, flat.size)
        return r


def scatter_indices(i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Indices into flattened (.., 2) forces of pairs (i, j) as :meth:`Repulsion.push` scatters: (2 j, 2 j + 1)
    of each pair in turn, then (2 i, 2 i + 1)."""
    out = np.empty((2, i.size, 2), dtype=np.intp)
    np.multiply(j, 2, out=out[0, :, 0])
    np.multiply(i, 2, out=out[1, :, 0])
    np.add(out[:, :, 0], 1, out=out[:, :, 1])
    return out.reshape(-1)
