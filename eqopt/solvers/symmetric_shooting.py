"""Symmetric shooting: mirror-symmetric equilibria of a level string as the zeros of a scalar function.

With level supports and a mirror-symmetric load (f(-a) = (-f_x(a), f_y(a)) for every link: gravity,
bridge, wind, pressure), a mirror-symmetric state is fixed by one parameter at the middle, shot outward
along the exact recursion of :mod:`eqopt.solvers.shooting`, and one condition (the right half spans
x0/2).  A 1-D sign-change search is robust where the 2-D scan is not: tensions of about a nodal load
over many links (the legs of a V at a critical slope) make the shooting map exponentially sensitive,
its roots' basins far narrower than any 2-D grid cell, while a sign change is bracketed at any width.
"""

from __future__ import annotations

import time

import numpy as np

from . import settings as cfg
from .shooting import ShootingReport, _close_angles, _LinkLoad, shoot

__all__ = ["symmetric_search"]


def _symmetric(problem, load: _LinkLoad) -> bool:
    """The scene is mirror-symmetric: level supports, weights symmetric along the string, and a live
    load with f(-a) = (-f_x(a), f_y(a)) (checked on 16 angles; true of bridge, wind and pressure)."""
    if problem.end[1] != 0.0 or not np.allclose(load.W, load.W[::-1], rtol=1e-14, atol=0.0):
        return False
    a = np.linspace(-3.0, 3.0, 16)
    fx, fy, _, _ = load(np.cos(a), np.sin(a), 0, derivative=False)
    gx, gy, _, _ = load(np.cos(-a), np.sin(-a), 0, derivative=False)
    scale = 1e-12 * (1.0 + float(np.max(np.abs(fx))) + float(np.max(np.abs(fy))))
    return bool(np.all(np.abs(gx + fx) <= scale) and np.all(np.abs(gy - fy) <= scale))


def symmetric_search(problem, load: _LinkLoad | None = None, accept=None,
                     prefer: float | None = None) -> ShootingReport | None:
    """Mirror-symmetric equilibria with every link taut and T > 0, as Newton starts (None: the scene is
    not mirror-symmetric).

    By symmetry the middle node (N even) has links at -a and a with equal tension, and its balance
    fixes ``T = -f_y(a) / (2 sin a)``; the middle link (N odd) is horizontal with a free tension.  Either
    way one parameter remains, shot outward to the right support, and one condition: the right half
    spans x0/2.  Its zeros are bracketed by sign changes on a grid of SHOOTING.symmetric_samples and
    bisected (robust where the map is exponentially sensitive: tensions of a nodal load over many
    links, e.g. the legs of a V at the critical slope); a bracket ending within
    SHOOTING.symmetric_close_links of the span is a start.  ``accept(nodes, tensions) -> bool`` is
    called on each start as it is found; True ends the search (its Newton converged).  ``prefer`` (N even:
    a middle slope the theory expects, e.g. the kinked V's side angle theta_w) is searched first in a window of
    +-SHOOTING.symmetric_theory_halfwidth / N around it (SHOOTING.symmetric_theory_samples samples, its sign
    changes' halvings shot at once); without an accepted start there, the grid and its zoom levels follow as
    without the window, each bisecting the sign change nearest ``prefer`` first, alone, before the others.
    """
    t0 = time.perf_counter()
    S = cfg.SHOOTING
    load = load or _LinkLoad(problem)
    N, l = problem.N, problem.l
    if N < 4 or not _symmetric(problem, load):
        return None
    half = 0.5 * (problem.end[0] - problem.start[0]) / l
    if N % 2 == 0:
        k = N // 2
        lo_a, hi_a = -np.pi, np.pi
        grid = np.linspace(lo_a, hi_a, S.symmetric_samples + 2)[1:-1]

        def params(a):
            _, fy, _, _ = load(np.cos(a), np.sin(a), k, derivative=False)
            with np.errstate(divide="ignore", invalid="ignore"):
                return -fy / (2.0 * np.sin(a)), a
        offset = 0.0
    else:
        k = (N - 1) // 2
        grid = np.linspace(np.log(S.tension_min_nodal * l), np.log(S.tension_max_length * problem.length),
                           S.symmetric_samples)

        def params(q):
            return np.exp(q), np.zeros_like(q)
        offset = 0.5   # the middle link's right half

    def F(q):
        T, a = params(q)
        sh = shoot(problem, T, a, load, first=k)
        val = np.cos(sh.angles[:, k:]).sum(axis=1) - offset - half
        return np.where(sh.alive, val, np.nan), sh

    def start(sh, i):
        right, Tr = sh.angles[i, k:], sh.tension[i, k:]
        if N % 2 == 0:
            angles, T = np.concatenate([-right[::-1], right]), np.concatenate([Tr[::-1], Tr])
        else:
            angles, T = np.concatenate([-right[1:][::-1], right]), np.concatenate([Tr[1:][::-1], Tr])
        return _close_angles(problem, angles), np.maximum(T, 0.0)

    out, state = [], {"best": np.inf, "brackets": 0, "samples": 0, "alive": 0, "stop": False,
                  "accepted": False}

    def report():
        return ShootingReport("symmetric", tuple(out[:S.symmetric_candidates]), (), state["samples"], state["alive"],
                              state["best"], (float(grid[1] - grid[0]),), (float(grid[0]), float(grid[-1])),
                              state["brackets"], time.perf_counter() - t0)

    def lookahead(lo, hi, table, samples):
        """F at every midpoint the next few halvings of each bracket can visit, in one shoot: the shooting's
        per-link loop costs about the same for one shot as for a few hundred (measured at N = 400: 24 ms for
        1, 53 ms for 720), so the bisection below replays its halvings from ``table`` (midpoint -> (F, shots,
        row)) and shoots again only when it leaves it.  The midpoints are formed as the bisection forms them
        (``0.5 * (lo + hi)``, correctly rounded), so it visits exactly the points and values it would shoot."""
        depth = max(1, int(np.log2(samples / lo.size + 1.0)))
        xs, segs = [], list(zip(lo, hi))
        for _ in range(depth):
            nxt = []
            for a, b in segs:
                m = 0.5 * (a + b)
                xs.append(m)
                nxt += [(a, m), (m, b)]
            segs = nxt
        xs = np.array(xs)
        fs, sh = F(xs)
        table.update((float(x), (fs[i], sh, i)) for i, x in enumerate(xs))

    def changes(fs, cuts):
        return np.isfinite(fs[:-1]) & np.isfinite(fs[1:]) & (np.sign(fs[:-1]) != np.sign(fs[1:])) & ~cuts

    def brackets(xs, fs, cuts):
        """The sign changes between consecutive samples (not across a window's cut) to bisect, those with the
        smallest end values first (a jump of the map also changes sign)."""
        br = np.flatnonzero(changes(fs, cuts))
        return br[np.argsort(np.minimum(np.abs(fs[br]), np.abs(fs[br + 1])))][:S.symmetric_brackets]

    def bisect(xs, fs, cuts, samples=S.symmetric_lookahead_samples, table=None):
        """Bisect the sign changes between consecutive samples (not across a window's cut), up to ``samples``
        midpoints per look-ahead shoot into ``table`` (a fresh one unless given)."""
        br = brackets(xs, fs, cuts)
        state["brackets"] += int(br.size)
        lo, hi, flo = xs[br], xs[br + 1], fs[br]
        # a bracket over a root closes (|F| falls as it shrinks); one over a jump keeps its end values
        least = np.minimum(np.abs(fs[br]), np.abs(fs[br + 1]))
        stall = np.zeros(br.size, dtype=int)
        table = {} if table is None else table
        for _ in range(S.symmetric_bisect_iter):
            if not lo.size or state["stop"]:
                return
            mid = 0.5 * (lo + hi)
            if not all(float(x) in table for x in mid):
                lookahead(lo, hi, table, samples)
            fm = np.array([table[float(x)][0] for x in mid])
            if np.any(np.isfinite(fm)):
                state["best"] = min(state["best"], float(np.nanmin(np.abs(fm))))
            done = np.isfinite(fm) & (np.abs(fm) <= S.symmetric_close_links)
            for i in np.flatnonzero(done):
                out.append(start(*table[float(mid[i])][1:]))
                state["accepted"] = accept is not None and accept(*out[-1])
                if state["accepted"] or len(out) >= S.symmetric_candidates:
                    state["stop"] = True
                    return
            falls = np.abs(fm) < S.symmetric_fall * least
            least = np.where(falls, np.abs(fm), least)
            stall = np.where(falls, 0, stall + 1)
            keep = np.isfinite(fm) & ~done & (stall < S.symmetric_stall)
            left_side = np.sign(fm) == np.sign(flo)
            lo = np.where(left_side, mid, lo)[keep]
            flo = np.where(left_side, fm, flo)[keep]
            hi = np.where(left_side, hi, mid)[keep]
            least, stall = least[keep], stall[keep]

    def level_search(xs, cuts, samples=S.symmetric_lookahead_samples, shared=False):
        """Shoot the samples ``xs`` and bisect their sign changes (the one nearest ``prefer`` first, alone);
        ``shared``: the first look-ahead shoot covers every bracket's halvings, for both bisections."""
        fs, _ = F(xs)
        state["samples"] += int(xs.size)
        state["alive"] += int(np.sum(np.isfinite(fs)))
        if np.any(np.isfinite(fs)):
            state["best"] = min(state["best"], float(np.nanmin(np.abs(fs))))
        ok = changes(fs, cuts)
        if prefer is not None and N % 2 == 0 and ok.any():
            # the theory's bracket first, alone (its cuts mask the rest), then the others
            near = np.zeros_like(ok)
            near[np.flatnonzero(ok)[np.argmin(np.abs(0.5 * (xs[:-1] + xs[1:])[ok] - prefer))]] = True
            table: dict = {}
            if shared:
                br = np.concatenate([brackets(xs, fs, cuts | ~near), brackets(xs, fs, cuts | near)])
                lookahead(xs[br], xs[br + 1], table, samples)
            bisect(xs, fs, cuts | ~near, samples, table)
            if not state["stop"]:
                bisect(xs, fs, cuts | near, samples, table if shared else None)
        else:
            bisect(xs, fs, cuts, samples)
        return fs

    if prefer is not None and N % 2 == 0 and S.symmetric_theory_samples > 1:
        # the theory's window first: the discrete kinked V's middle slope lies within ~1.3 / N rad of theta_w
        # (measured on g - w at L/x0 = 1.5, N = 100 and 400), where the grid's step (2 pi / 721) is too coarse
        # for the spike of the map (at N = 400 it missed the V at w/g = 1.882 and 2.409 until the zoom); its
        # starts are tried first and do not count against the grid's SHOOTING.symmetric_candidates
        width = S.symmetric_theory_halfwidth / N
        window = np.linspace(prefer - width, prefer + width, S.symmetric_theory_samples)
        level_search(window, np.zeros(window.size - 1, dtype=bool), S.symmetric_theory_lookahead, shared=True)
        if state["accepted"]:
            return report()
        tried_first = out[:]
        out.clear()
        state["stop"] = False
    else:
        tried_first = []

    # the grid, then windows zoomed around the smallest |miss| (the map of a long low-tension leg is a
    # spike far narrower than a grid step at N >~ 300: measured, 720 samples found the kinked V of
    # g - w at w/g = 1.355 at N = 200 but not at 400 or 1000)
    xs = grid
    cuts = np.zeros(grid.size - 1, dtype=bool)
    for level in range(1 + S.symmetric_zoom_levels):
        fs = level_search(xs, cuts)
        if state["stop"] or level == S.symmetric_zoom_levels:
            break
        a = np.where(np.isfinite(fs), np.abs(fs), np.inf)
        inner = np.arange(1, xs.size - 1)
        low = inner[(a[inner] <= a[inner - 1]) & (a[inner] <= a[inner + 1]) & np.isfinite(a[inner])]
        low = low[np.argsort(a[low])][:S.symmetric_zoom_windows]
        if not low.size:
            break
        n = S.symmetric_zoom_samples
        xs = np.concatenate([np.linspace(xs[i - 1], xs[i + 1], n) for i in low])
        cuts = np.zeros(xs.size - 1, dtype=bool)
        cuts[n - 1::n] = True
    out[:0] = tried_first
    return report()
