"""The pieces the continuum check integrates over (:mod:`eqopt.solvers.continuum_check`).

Every link of the reported answer is one piece unless a grounded run's touchdown or an array weight profile's
sample lies inside it (the equations are not smooth there): such a link is cut there.  With no cut anywhere the
piece arrays are built only when a route reads them (the closed form of a uniform load reads none); otherwise
they are built from the few cuts per link.
"""

from __future__ import annotations

from collections import Counter
from functools import cached_property

import numpy as np

__all__ = ["Links"]


class Links:
    """Every link [s_i, s_i + l] cut at the touchdowns inside it (a short run may lie inside one link) and at
    the sample points of a weight profile given as an array (linearly interpolated: not smooth there), so that
    every piece's equations are smooth.  ``bounds`` (K + 2, N): the piece ends for up to K cuts per link
    (pieces of zero length where a link has fewer; the first piece of every link is not empty, the cuts lie
    strictly inside; built on first read, for the RK4 route).  The non-empty pieces, flat
    and piece number by piece number (the first N are the links' first pieces, in order): ``link``, start
    ``s_a``, length ``d``, ``on`` a run, ``here`` holding the link's midpoint, and ``levels`` the slices of
    each piece number.  And the reported start states."""

    def __init__(self, scene, r, a_n, T_n, runs):
        N = scene.segments
        self.L, self.l, self.load, self.N = scene.length, scene.length / N, scene.load, N
        self.start = (r[:-1, 0], r[:-1, 1], a_n[:-1], T_n[:-1])
        self.runs = runs
        kinks = _weight_kinks(scene)
        cuts = sorted({s for run in runs for s in (run.s_start, run.s_end)} | set(kinks)) if runs or kinks else ()
        #: one free piece per link (no touchdown, no weight-profile sample inside any): the piece arrays below
        #: are then built only when a route reads them (the closed form of a uniform load reads none)
        self.single = not cuts
        if self.single:
            self.any_on, self.levels = False, [slice(0, N)]
            return
        s0 = self.s0 = np.arange(N) * self.l
        self.s_mid = s0 + 0.5 * self.l
        end = s0 + self.l
        # the few cuts strictly inside each link (s0 < c < end; a cut on a link's end does not split it)
        j_of = np.searchsorted(s0, cuts, side="left").tolist()
        s0_, end_ = s0.tolist(), end.tolist()
        by_link: dict[int, list[float]] = {}
        for c, j in zip(cuts, j_of):
            for k in (j - 2, j - 1):  # the link starting below c (and the one before, should rounding overlap them)
                if 0 <= k < N and s0_[k] < c < end_[k]:
                    by_link.setdefault(k, []).append(c)
        self._cut = by_link
        # piece number by piece number, links in order: the first pieces of all links, then the second pieces of
        # the links with a cut, ...; lo / hi their ends, as the cut matrix (``bounds``) holds them
        lo, hi = s0, end.copy()
        for k, cs in by_link.items():
            hi[k] = cs[0]
        extra = [(k, cs[i], cs[i + 1] if i + 1 < len(cs) else end_[k], i + 1)
                 for k, cs in sorted(by_link.items()) for i in range(len(cs))]
        extra.sort(key=lambda e: (e[3], e[0]))
        depth = [e[3] for e in extra]
        self.link = np.concatenate((np.arange(N), np.array([e[0] for e in extra], dtype=int)))
        lo = np.concatenate((lo, np.array([e[1] for e in extra], dtype=float)))
        hi = np.concatenate((hi, np.array([e[2] for e in extra], dtype=float)))
        centre = 0.5 * (lo + hi)
        self.on = np.zeros(lo.shape, dtype=bool)
        for run in runs:
            self.on |= (centre > run.s_start) & (centre < run.s_end)
        mid = self.s_mid[self.link]
        here = (lo <= mid) & (mid <= hi)
        held = here[:N].copy()
        for i in range(N, here.size):     # the first piece holding the midpoint (few pieces beyond the first)
            k = int(self.link[i])
            here[i] = bool(here[i]) and not held[k]
            held[k] |= here[i]
        self.s_a, self.d, self.here = lo, hi - lo, here
        self.any_on = bool(self.on.any())
        self.levels, at = [slice(0, N)], N
        for count in Counter(depth).values():   # depth ascending (the sort above)
            self.levels.append(slice(at, at + count))
            at += count

    # the piece arrays of one free piece per link (set in __init__ otherwise), on first read
    @cached_property
    def s0(self) -> np.ndarray:
        return np.arange(self.N) * self.l

    @cached_property
    def s_mid(self) -> np.ndarray:
        return self.s0 + 0.5 * self.l

    @cached_property
    def bounds(self) -> np.ndarray:
        """(K + 2, N) the piece ends of every link (column) for up to K cuts per link, padded with the link's end
        (for the RK4 route)."""
        cut = getattr(self, "_cut", {})
        b = np.empty((2 + max(map(len, cut.values()), default=0), self.N))
        b[0], b[1:] = self.s0, self.s0 + self.l
        for k, cs in cut.items():
            b[1:1 + len(cs), k] = cs
        return b

    @cached_property
    def link(self) -> np.ndarray:
        return np.arange(self.N)

    @cached_property
    def s_a(self) -> np.ndarray:
        return self.s0

    @cached_property
    def d(self) -> np.ndarray:
        return np.full(self.N, self.l)

    @cached_property
    def on(self) -> np.ndarray:
        return np.zeros(self.N, dtype=bool)

    @cached_property
    def here(self) -> np.ndarray:
        return np.ones(self.N, dtype=bool)


def _weight_kinks(scene) -> list[float]:
    """Arc lengths of the inner sample points of the load's array weight profiles (where g(s) has kinks)."""
    return [k * scene.length for k in scene.load.sigma_kinks]
