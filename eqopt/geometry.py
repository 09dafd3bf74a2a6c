"""Geometric queries on a discrete string, all in O(N log N) with k-d trees.

Used by the independent check (self-intersections) and by the lazy
self-contact loop (which pairs to constrain).  Never all O(N^2) pairs.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["close_node_pairs", "crossing_link_pairs", "segments_intersect"]


def close_node_pairs(nodes: np.ndarray, radius: float, min_gap: int = 2) -> np.ndarray:
    """Node pairs (i, j), i < j, j - i >= ``min_gap``, closer than ``radius``; shape (K, 2)."""
    r = np.asarray(nodes, dtype=float)
    pairs = cKDTree(r).query_pairs(radius, output_type="ndarray")
    if pairs.size == 0:
        return np.zeros((0, 2), dtype=int)
    pairs = np.sort(pairs, axis=1)
    return pairs[(pairs[:, 1] - pairs[:, 0]) >= min_gap]


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segments_intersect(p1, p2, q1, q2) -> np.ndarray:
    """Vectorised proper-or-touching intersection test of segments p1p2 and q1q2 (arrays (..., 2))."""
    p1, p2, q1, q2 = (np.asarray(a, dtype=float) for a in (p1, p2, q1, q2))
    d1 = _orient(q1[..., 0], q1[..., 1], q2[..., 0], q2[..., 1], p1[..., 0], p1[..., 1])
    d2 = _orient(q1[..., 0], q1[..., 1], q2[..., 0], q2[..., 1], p2[..., 0], p2[..., 1])
    d3 = _orient(p1[..., 0], p1[..., 1], p2[..., 0], p2[..., 1], q1[..., 0], q1[..., 1])
    d4 = _orient(p1[..., 0], p1[..., 1], p2[..., 0], p2[..., 1], q2[..., 0], q2[..., 1])
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def crossing_link_pairs(nodes: np.ndarray) -> np.ndarray:
    """Pairs (j, k) of non-adjacent links (k - j >= 2) that cross each other; shape (K, 2).

    Two links can only cross if their midpoints are closer than the sum of
    their half-lengths, so a k-d tree over midpoints gives the candidates.
    """
    r = np.asarray(nodes, dtype=float)
    d = np.diff(r, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    if lengths.size < 3:
        return np.zeros((0, 2), dtype=int)
    mid = 0.5 * (r[:-1] + r[1:])
    cand = cKDTree(mid).query_pairs(float(np.max(lengths)) * (1.0 + 1e-9), output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), dtype=int)
    cand = np.sort(cand, axis=1)
    cand = cand[(cand[:, 1] - cand[:, 0]) >= 2]
    if cand.size == 0:
        return np.zeros((0, 2), dtype=int)
    j, k = cand[:, 0], cand[:, 1]
    hit = segments_intersect(r[j], r[j + 1], r[k], r[k + 1])
    return cand[hit]
