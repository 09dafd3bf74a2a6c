"""Early-warning indicators along an accumulation path (:func:`eqopt.snow.accumulate`).

For every stable point: the slope at midspan and at quarter span (degrees, the link through that x), the
curvature at midspan (turning angle per length, averaged over the links within ``MID_WINDOW`` of the span
around x0/2), the smallest eigenvalue of the stability problem (the trace's), and an estimate of the collapse
load from how that eigenvalue approaches zero through the last two points:

* near a fold the eigenvalue goes like ``c sqrt(s_c - s)``: ``lam^2`` is linear in s, so
  ``s_c ~ s_i - lam_i^2 (s_i - s_{i-1}) / (lam_i^2 - lam_{i-1}^2)``;
* near a branch point like ``c (s_c - s)``: ``s_c ~ s_i - lam_i (s_i - s_{i-1}) / (lam_i - lam_{i-1})``.

``remaining`` is ``s_c estimate - s`` with the law of the collapse's kind.  :func:`warning_onset` measures how
early an estimate becomes usable: the smallest s/s_c from which it stays within a fraction of the true s_c.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Indicators", "indicators", "remaining_snow", "midspan_measures", "warning_onset", "MID_WINDOW"]

#: the midspan curvature averages the turning over links whose midpoints lie within +-5 % of the span of
#: x0/2 (one link's turning at N = 50 is noisy at the 1e-3 level of the lumping)
MID_WINDOW = 0.05


@dataclass(frozen=True, eq=False)
class Indicators:
    s: np.ndarray                    # s/g of the stable points
    ratio: np.ndarray                # s / s_c
    midspan_slope: np.ndarray        # degrees
    quarter_slope: np.ndarray        # degrees, at x0/4 (positive: rising towards the middle)
    midspan_curvature: np.ndarray    # 1/x0
    smallest_eigenvalue: np.ndarray
    s_c_fold: np.ndarray             # the square-root law's estimate (nan at the first point)
    s_c_branch: np.ndarray           # the linear law's estimate
    remaining: np.ndarray            # estimate of s_c - s with the law of the collapse's kind
    s_c: float                       # the first loss of stability (the collapse's onset)
    kind: str


def _slope_at(nodes: np.ndarray, x: float) -> float:
    """The slope (degrees) at abscissa ``x``: the link slopes interpolated linearly between link midpoints
    (a node at x0/2 between two mirror links gives 0, not either link's slope)."""
    r = np.asarray(nodes, dtype=float)
    d = np.diff(r, axis=0)
    a = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    xm = 0.5 * (r[:-1, 0] + r[1:, 0])
    j = int(np.argmin(np.abs(xm - x)))
    k = j + 1 if (xm[j] < x and j + 1 < len(xm)) else j - 1 if j > 0 else j
    if k == j or xm[k] == xm[j]:
        return float(a[j])
    w = (x - xm[j]) / (xm[k] - xm[j])
    return float(a[j] + w * (a[k] - a[j]))


def midspan_measures(nodes: np.ndarray, span: float) -> tuple[float, float, float]:
    """(slope at x0/2 in degrees, slope at x0/4 in degrees, curvature at x0/2 in 1/length) of a state whose
    left support is at x = 0 (curvature positive when the roof is convex upward, like an arch's crown)."""
    r = np.asarray(nodes, dtype=float)
    d = np.diff(r, axis=0)
    a = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    length = np.hypot(d[:, 0], d[:, 1])
    xm = 0.5 * (r[:-1, 0] + r[1:, 0])
    near = np.flatnonzero(np.abs(xm - 0.5 * span) <= MID_WINDOW * span)
    if near.size < 2:
        j = int(np.argmin(np.abs(xm - 0.5 * span)))
        near = np.array([max(j - 1, 0), min(j + 1, len(a) - 1)])
    i0, i1 = near.min(), near.max()
    kappa = -(a[i1] - a[i0]) / max(np.sum(length[i0 + 1:i1 + 1]), 1e-300)
    return _slope_at(r, 0.5 * span), _slope_at(r, 0.25 * span), float(kappa)


def remaining_snow(s, lam) -> tuple[np.ndarray, np.ndarray]:
    """(s_c estimates by the square-root law, by the linear law) from consecutive (s, smallest eigenvalue)."""
    s, lam = np.asarray(s, dtype=float), np.asarray(lam, dtype=float)
    fold = np.full(s.shape, np.nan)
    branch = np.full(s.shape, np.nan)
    ds = np.diff(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        d2 = np.diff(lam ** 2)
        d1 = np.diff(lam)
        fold[1:] = np.where(d2 < 0, s[1:] - lam[1:] ** 2 * ds / d2, np.nan)
        branch[1:] = np.where(d1 < 0, s[1:] - lam[1:] * ds / d1, np.nan)
    return fold, branch


def indicators(acc) -> Indicators:
    """The indicators of the stable part of an :class:`~eqopt.snow.Accumulation`."""
    pts = acc.onset_points
    s = np.array([p.value for p in pts])
    lam = np.array([p.row.smallest_eigenvalue for p in pts])
    m = np.array([midspan_measures(p.nodes, acc.scene.x0) for p in pts]).reshape(-1, 3)
    fold, branch = remaining_snow(s, lam)
    c = acc.collapse
    est = fold if c.onset_kind.value == "fold" else branch
    return Indicators(s, s / c.onset, m[:, 0], m[:, 1], m[:, 2], lam, fold, branch, est - s, c.onset,
                      c.onset_kind.value)


def warning_onset(ratio, estimate, s_c: float, within: float = 0.1) -> float:
    """The smallest s/s_c from which ``estimate`` of s_c stays within ``within`` s_c (nan if never)."""
    est, ratio = np.asarray(estimate, dtype=float), np.asarray(ratio, dtype=float)
    keep = ~np.isnan(est)   # no estimate at a point (the first; an eigenvalue that rose: another mode) is skipped
    est, ratio = est[keep], ratio[keep]
    ok = np.abs(est - s_c) <= within * s_c
    if not ok.size or not ok[-1]:
        return float("nan")
    bad = np.flatnonzero(~ok)
    return float(ratio[0 if bad.size == 0 else bad[-1] + 1])
