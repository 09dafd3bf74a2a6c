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


def symmetric_search(problem, load: _LinkLoad | None = None, accept=None) -> ShootingReport | None:
    """Mirror-symmetric equilibria with every link taut and T > 0, as Newton starts (None: the scene is
    not mirror-symmetric).

    By symmetry the middle node (N even) has links at -a and a with equal tension, and its balance
    fixes ``T = -f_y(a) / (2 sin a)``; the middle link (N odd) is horizontal with a free tension.  Either
    way one parameter remains, shot outward to the right support, and one condition: the right half
    spans x0/2.  Its zeros are bracketed by sign changes on a grid of SHOOTING.symmetric_samples and
    bisected (robust where the map is exponentially sensitive: tensions of a nodal load over many
    links, e.g. the legs of a V at the critical slope); a bracket ending within
    SHOOTING.symmetric_close_links of the span is a start.  ``accept(nodes, tensions) -> bool`` is
    called on each start as it is found; True ends the search (its Newton converged).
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

    f0, _ = F(grid)
    best = float(np.nanmin(np.abs(f0))) if np.any(np.isfinite(f0)) else np.inf
    br = np.flatnonzero(np.isfinite(f0[:-1]) & np.isfinite(f0[1:]) & (np.sign(f0[:-1]) != np.sign(f0[1:])))
    # the brackets with the smallest end values first (a jump of the map also changes sign)
    br = br[np.argsort(np.minimum(np.abs(f0[br]), np.abs(f0[br + 1])))][:S.symmetric_brackets]
    n_br = int(br.size)
    lo, hi, flo = grid[br], grid[br + 1], f0[br]
    # a bracket over a root closes (|F| falls as it shrinks); one over a jump keeps its end values
    least = np.minimum(np.abs(f0[br]), np.abs(f0[br + 1]))
    stall = np.zeros(br.size, dtype=int)
    out = []
    for _ in range(S.symmetric_bisect_iter):
        if not lo.size:
            break
        mid = 0.5 * (lo + hi)
        fm, sh = F(mid)
        if np.any(np.isfinite(fm)):
            best = min(best, float(np.nanmin(np.abs(fm))))
        done = np.isfinite(fm) & (np.abs(fm) <= S.symmetric_close_links)
        for i in np.flatnonzero(done):
            right = sh.angles[i, k:]
            Tr = sh.tension[i, k:]
            if N % 2 == 0:
                angles = np.concatenate([-right[::-1], right])
                T = np.concatenate([Tr[::-1], Tr])
            else:
                angles = np.concatenate([-right[1:][::-1], right])
                T = np.concatenate([Tr[1:][::-1], Tr])
            out.append((_close_angles(problem, angles), np.maximum(T, 0.0)))
            if accept is not None and accept(*out[-1]):
                lo = lo[:0]
                break
        if not lo.size:
            break
        falls = np.abs(fm) < S.symmetric_fall * least
        least = np.where(falls, np.abs(fm), least)
        stall = np.where(falls, 0, stall + 1)
        keep = np.isfinite(fm) & ~done & (stall < S.symmetric_stall)
        left_side = np.sign(fm) == np.sign(flo)
        lo = np.where(left_side, mid, lo)[keep]
        flo = np.where(left_side, fm, flo)[keep]
        hi = np.where(left_side, hi, mid)[keep]
        least, stall = least[keep], stall[keep]
        if len(out) >= S.symmetric_candidates:
            break
    return ShootingReport("symmetric", tuple(out[:S.symmetric_candidates]), (), int(grid.size),
                          int(np.sum(np.isfinite(f0))), best, (float(grid[1] - grid[0]),),
                          (float(grid[0]), float(grid[-1])), n_br, time.perf_counter() - t0)
