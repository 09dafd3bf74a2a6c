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

__all__ = ["Repulsion", "as_complex"]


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
        self._half_skin_sq = (0.5 * skin * l) ** 2
        self.set_pairs(np.zeros((0, 2), dtype=int))
        self.reset()

    def reset(self) -> None:
        """Forget the list: the next evaluation rebuilds it (after the beads were placed anew)."""
        self.X_ref = None

    def build(self, X: np.ndarray) -> None:
        pairs = cKDTree(X).query_pairs(self._reach, output_type="ndarray")
        self.set_pairs(pairs[np.abs(pairs[:, 0] - pairs[:, 1]) >= 2] if pairs.size else np.zeros((0, 2), int))
        self.X_ref = X.copy()
        self._Z_ref = as_complex(self.X_ref)

    def set_pairs(self, pairs: np.ndarray) -> None:
        """The list and its scatter indices: entry 2 b + c of the flattened forces is bead b's component c, so
        one bincount over (2 i, 2 i + 1) of every pair sums both components in pair order."""
        self.pairs = pairs
        self._i, self._j = pairs[:, 0], pairs[:, 1]
        comp = np.arange(2)
        self._ii = (2 * self._i[:, None] + comp).ravel()
        self._jj = (2 * self._j[:, None] + comp).ravel()

    def add(self, X: np.ndarray, Z: np.ndarray, F: np.ndarray) -> int:
        """Add the repulsion at X (Z: X as complex numbers) to the forces F; returns the pairs in contact."""
        if self.X_ref is None:
            self.build(X)
        else:
            moved = Z - self._Z_ref
            if (moved.real * moved.real + moved.imag * moved.imag).max() > self._half_skin_sq:
                self.build(X)
        if not self.pairs.size:
            return 0
        return int(np.count_nonzero(self.push(Z, self._i, self._j, self._ii, self._jj, F)))

    def push(self, Z: np.ndarray, i, j, ii, jj, F: np.ndarray) -> np.ndarray:
        """Add the pushes of the listed pairs (bead indices ``i``, ``j`` into the flat complex positions ``Z``,
        ``ii``, ``jj`` their scatter indices into the flattened ``F``, :meth:`set_pairs`) to ``F``; returns
        which pairs are in contact.  One list or several runs' lists joined (:mod:`eqopt.dynamics.batch`)."""
        d = Z[j] - Z[i]
        r = np.hypot(d.real, d.imag)
        close = r < self.rc
        mag = self.strength * (r ** -6 - self._rc_6)  # force-shifted: zero at the contact distance
        # listed pairs beyond the contact distance push with a zero: every bead's sum of the others' pushes is
        # the same, term by term in pair order, as the sum over the close pairs alone
        mag *= close
        f = ((mag / r) * d).view(np.float64)  # push on j, away from i: (fx, fy) of each pair in turn
        m = F.size
        F += (np.bincount(jj, f, m) - np.bincount(ii, f, m)).reshape(F.shape)
        return close
