"""Geometric queries on a discrete string, all in O(N log N) with a uniform cell grid.

Used by the independent check (self-intersections) and by the lazy
self-contact loop (which pairs to constrain).  Never all O(N^2) pairs.
"""

from __future__ import annotations

import numpy as np

from .cache import BoundedCache

__all__ = ["arc_grid", "close_node_pairs", "crossing_link_pairs", "segments_intersect", "pairs_within", "mirror_nodes"]

#: the cells of :func:`pairs_within` that a point's partners may lie in besides its own: half of the 8
#: neighbours (the other half sees the pair from the partner's side), so every pair is found once
_HALF_NEIGHBOURS = ((1, -1), (1, 0), (1, 1), (0, 1))


def arc_grid(length: float, n: int) -> np.ndarray:
    """``np.linspace(0.0, length, n)`` bit for bit (numpy's own formula: arange times the step, the last point
    the length exactly) without its argument handling, ~10 us a call on the shared machine: the continuum route
    took four grids a solve (issue 24 goal 4)."""
    s = np.arange(n, dtype=float)
    if n > 1:
        s *= length / (n - 1)
        s[-1] = length
    return s


def mirror_nodes(nodes: np.ndarray, x_start: float, x_end: float) -> np.ndarray:
    """The mirror image of a polyline between supports at the same height, ``x_start`` and ``x_end`` apart:
    each point reflected in the vertical line midway between them (x -> x_start + x_end - x), the order
    reversed, so that node k of the image is the reflection of node N - k (a new array)."""
    out = np.asarray(nodes, dtype=float)[::-1].copy()
    out[:, 0] = (x_start + x_end) - out[:, 0]
    return out


def pairs_within(points: np.ndarray, radius: float) -> np.ndarray:
    """Index pairs (i, j), i < j, of points at most ``radius`` apart; shape (K, 2), K = number of pairs.

    The points are binned into square cells of side ``radius``; two points that close lie in the same
    or in adjacent cells, so only those are compared (sorted cell keys and ``searchsorted``: O(N log N)
    plus the output, vectorised).  The same pairs as ``scipy.spatial.cKDTree.query_pairs`` (whose
    import alone costs ~0.1 s, paid by every run of the CLI); non-finite coordinates are refused.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if not np.all(np.isfinite(p)):
        raise ValueError("pairs_within: the points must have finite coordinates")
    n, r = p.shape[0], float(radius)
    if n < 2 or not r >= 0.0:
        return np.zeros((0, 2), dtype=np.intp)
    low = p.min(axis=0)
    # cells at least as large as the radius (correct for any larger size); never so small that the
    # integer keys overflow, and of side 1 for radius 0 (only coincident points, in one cell)
    size = max(r, float(np.max(p.max(axis=0) - low)) * 1e-9, 1e-300) if r > 0.0 else 1.0
    cell = np.floor((p - low) / size).astype(np.int64)
    rows = int(cell[:, 1].max()) + 3  # a key's y part never wraps into the next column (cy + dy in -1 .. rows - 2)
    key = cell[:, 0] * rows + cell[:, 1]
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    # all five cells (own + half the neighbours) at once: one searchsorted over 5 n targets
    shift = np.array([0] + [dx * rows + dy for dx, dy in _HALF_NEIGHBOURS], dtype=np.int64)
    target = (key[None, :] + shift[:, None]).ravel()
    lo = np.searchsorted(sorted_key, target, "left")
    count = np.searchsorted(sorted_key, target, "right") - lo
    total = int(count.sum())
    if total == 0:
        return np.zeros((0, 2), dtype=np.intp)
    src = np.repeat(np.tile(np.arange(n), shift.size), count)
    own = np.repeat(np.arange(target.size) < n, count)  # candidates from the point's own cell
    j = order[np.repeat(lo, count) + np.arange(total) - np.repeat(np.cumsum(count) - count, count)]
    keep = ~own | (src < j)
    i, j = src[keep], j[keep]
    d = p[i] - p[j]
    near = d[:, 0] ** 2 + d[:, 1] ** 2 <= r * r
    return np.column_stack([np.minimum(i, j)[near], np.maximum(i, j)[near]])


#: the last few answers of :func:`close_node_pairs` and :func:`crossing_link_pairs`, keyed by the query and the
#: nodes' bytes: one state is asked about several times (the contact loop's violations, the Newton polish's
#: before/after comparison, the independent check): 1500 queries in the quick start, a third of them repeats
_RECENT = BoundedCache(16, "geometry: recent pair queries")


def _remembered(name: str, r: np.ndarray, args: tuple, compute):
    return _RECENT.get_or_build((name, r.shape, r.tobytes(), args), compute).copy()


def close_node_pairs(nodes: np.ndarray, radius: float, min_gap: int = 2) -> np.ndarray:
    """Node pairs (i, j), i < j, j - i >= ``min_gap``, closer than ``radius``; shape (K, 2)."""
    r = np.asarray(nodes, dtype=float)
    return _remembered("close", r, (float(radius), int(min_gap)), lambda: _close_node_pairs(r, radius, min_gap))


def _close_node_pairs(r: np.ndarray, radius: float, min_gap: int) -> np.ndarray:
    pairs = pairs_within(r, radius)  # rows (i, j) with i < j
    if pairs.size == 0:
        return np.zeros((0, 2), dtype=int)
    return pairs[(pairs[:, 1] - pairs[:, 0]) >= min_gap]


def contact_depth(nodes: np.ndarray, distance: float) -> float:
    """How far the closest pair of non-adjacent nodes (|i - j| >= 2) lies inside ``distance`` (0 if none does)."""
    r = np.asarray(nodes, dtype=float)
    pairs = close_node_pairs(r, distance)
    if not len(pairs):
        return 0.0
    return max(distance - float(np.min(np.hypot(*(r[pairs[:, 0]] - r[pairs[:, 1]]).T))), 0.0)


def _orient(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segments_intersect(p1, p2, q1, q2, rtol: float = 0.0) -> np.ndarray:
    """Vectorised crossing test of segments p1p2 and q1q2 (arrays (..., 2)): each segment's end points lie
    strictly on opposite sides of the other's line, farther from it than ``rtol`` times its own length.

    With ``rtol = 0`` any sign change counts; a positive ``rtol`` keeps collinear or touching segments
    (orientations at round-off, e.g. two arms of a string lying on one line) from counting as crossing."""
    p1, p2, q1, q2 = (np.asarray(a, dtype=float) for a in (p1, p2, q1, q2))
    d1 = _orient(q1[..., 0], q1[..., 1], q2[..., 0], q2[..., 1], p1[..., 0], p1[..., 1])
    d2 = _orient(q1[..., 0], q1[..., 1], q2[..., 0], q2[..., 1], p2[..., 0], p2[..., 1])
    d3 = _orient(p1[..., 0], p1[..., 1], p2[..., 0], p2[..., 1], q1[..., 0], q1[..., 1])
    d4 = _orient(p1[..., 0], p1[..., 1], p2[..., 0], p2[..., 1], q2[..., 0], q2[..., 1])
    # orient(q1, q2, p) = |q2 - q1| x (distance of p from the line q1q2): a distance above rtol |p2 - p1| is an
    # orientation above rtol |p2 - p1| |q2 - q1|, the same threshold for all four tests
    tol = rtol * np.hypot(*np.moveaxis(p2 - p1, -1, 0)) * np.hypot(*np.moveaxis(q2 - q1, -1, 0))
    return (((d1 < -tol) & (d2 > tol)) | ((d1 > tol) & (d2 < -tol))) & \
        (((d3 < -tol) & (d4 > tol)) | ((d3 > tol) & (d4 < -tol)))


def crossing_link_pairs(nodes: np.ndarray, rtol: float = 0.0) -> np.ndarray:
    """Pairs (j, k) of non-adjacent links (k - j >= 2) that cross each other; shape (K, 2).

    Two links can only cross if their midpoints are closer than the sum of
    their half-lengths, so the midpoints closer than the longest link give the candidates.
    ``rtol`` (of a link, :func:`segments_intersect`): 0 counts any sign change, also round-off across a line
    (what the contact loops want: a crossing in the making); the independent check passes
    :data:`~eqopt.tolerances.CHECK_PENETRATION_RTOL`, so that two arms lying on one line are a touch.
    """
    r = np.asarray(nodes, dtype=float)
    return _remembered("crossing", r, (float(rtol),), lambda: _crossing_link_pairs(r, float(rtol)))


def _crossing_link_pairs(r: np.ndarray, rtol: float) -> np.ndarray:
    d = np.diff(r, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    if lengths.size < 3:
        return np.zeros((0, 2), dtype=int)
    mid = 0.5 * (r[:-1] + r[1:])
    cand = pairs_within(mid, float(np.max(lengths)) * (1.0 + 1e-9))  # rows (j, k) with j < k
    if cand.size == 0:
        return np.zeros((0, 2), dtype=int)
    cand = cand[(cand[:, 1] - cand[:, 0]) >= 2]
    if cand.size == 0:
        return np.zeros((0, 2), dtype=int)
    j, k = cand[:, 0], cand[:, 1]
    hit = segments_intersect(r[j], r[j + 1], r[k], r[k + 1], rtol=rtol)
    return cand[hit]


def path_around_disk(a, b, center, radius: float) -> float:
    """Length of the shortest path from ``a`` to ``b`` that stays outside the open disk (both points outside
    it): the chord if it misses the disk, else the two tangent segments and the shorter arc between their
    touching points."""
    a, b, c = (np.asarray(v, dtype=float) for v in (a, b, center))
    ab = b - a
    span = float(np.hypot(*ab))
    t = 0.0 if span == 0.0 else float(np.clip(np.dot(c - a, ab) / (span * span), 0.0, 1.0))
    if float(np.hypot(*(a + t * ab - c))) >= radius:
        return span
    da, db = float(np.hypot(*(a - c))), float(np.hypot(*(b - c)))
    ta, tb = np.sqrt(max(da * da - radius * radius, 0.0)), np.sqrt(max(db * db - radius * radius, 0.0))
    # the angle at the centre between a and b, less the two tangent angles, is the arc's angle
    cos_ab = float(np.clip(np.dot(a - c, b - c) / (da * db), -1.0, 1.0))
    arc = np.arccos(cos_ab) - np.arccos(min(radius / da, 1.0)) - np.arccos(min(radius / db, 1.0))
    return float(ta + tb + radius * max(arc, 0.0))
