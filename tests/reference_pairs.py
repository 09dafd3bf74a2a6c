"""Continuum references for the g - p and g - w pairs (level span x0 = 1, g = 1), independent of eqopt.

* :func:`catenary_depth`: sag of the hanging catenary of length L (= rise of the inverted one):
  ``(cosh z - 1) / (2 z)`` with ``sinh z / z = L/x0``; for g - w every smooth state has this shape.
* :func:`wedge_rise`: the upward wedge of length L, the g - p arch's limit at p/g = L/x0 (Section 3).
* :func:`kinked_v`: the kinked V of g - w at w/g > 1 (docs/regimes.md, "Non-smooth families"): each half
  is a catenary arc (tan a = sinh sigma, sigma linear in x) from the support to the kink, where T = 0
  and the slope is -theta_w (cos theta_w = g/w): sigma_k = -acosh(w/g).  The half's length and span give
  (sinh sigma_k - sinh sigma_0) / (sigma_k - sigma_0) = L/x0 (the mean of cosh sigma over the half) for
  the support's sigma_0: the root below sigma_k (hanging arcs, w/g < L/x0) or the first one above it
  (inverted arcs, w/g > L/x0); none when that mean cannot reach L/x0 (large w/g: the family has ended).
  Then u = (sigma_k - sigma_0) / (x0/2) and y = (cosh sigma - cosh sigma_0) / u.  One scipy root each
  (the sign changes of G located on a grid of 4001 points first).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def catenary_z(ratio: float) -> float:
    return brentq(lambda z: math.sinh(z) / z - ratio, 1e-9, 50.0, xtol=1e-15, rtol=1e-15)


def catenary_depth(ell: float) -> float:
    z = catenary_z(ell)
    return (math.cosh(z) - 1.0) / (2.0 * z)


def wedge_rise(ell: float) -> float:
    return math.sqrt(ell ** 2 - 1.0) / 2.0


def kinked_v(ell: float, w: float, upper: bool = False) -> tuple[float, float]:
    """(sag, rise) of the continuum kinked V at w/g > 1 (see the module docstring); (nan, nan) if none.

    ``upper``: the SECOND root above sigma_k (w/g > L/x0 only): the other half of the family beyond its
    fold (:func:`kinked_v_fold`), which at w/g = cosh z is two half-size inverted catenaries side by side
    (sigma_0 = z, sigma_k = -z: the mean of cosh over [-z, z] is sinh z / z = L/x0), tensionless at the
    supports and at the kink."""
    sk = -math.acosh(w)
    if upper and w <= ell:
        return math.nan, math.nan
    if abs(w - ell) < 1e-12 and not upper:
        return wedge_rise(ell), 0.0
    G = lambda s0: (math.sinh(sk) - math.sinh(s0)) / (sk - s0) - ell  # noqa: E731
    if w < ell:    # hanging arcs, steeper at the support
        lo = sk - 1.0
        while G(lo) < 0:
            lo -= 1.0
        s0 = brentq(G, lo, sk - 1e-14, xtol=1e-14)
    else:          # inverted arcs: the first sign change above sigma_k
        grid = sk + np.linspace(1e-9, 2 * abs(sk) + 4.0, 4001)
        vals = np.array([G(s) for s in grid])
        neg = np.flatnonzero(vals < 0)
        if not neg.size:
            return math.nan, math.nan
        k = neg[0] if not upper else neg[-1] + 1
        if k >= grid.size:
            return math.nan, math.nan
        s0 = brentq(G, grid[k - 1], grid[k], xtol=1e-14)
    u = (sk - s0) / 0.5
    ys = [(math.cosh(s) - math.cosh(s0)) / u for s in (s0, sk) + ((0.0,) if min(s0, sk) < 0 < max(s0, sk) else ())]
    return -min(min(ys), 0.0), max(max(ys), 0.0)


def kinked_v_fold(ell: float) -> float:
    """w/g where the two roots of the kinked V merge (the family's fold): the largest w/g with a root,
    by bisection on its existence (1e-10)."""
    lo, hi = ell + 1e-9, ell + 1.0
    while not math.isnan(kinked_v(ell, hi)[0]):
        lo, hi = hi, hi + 1.0
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if not math.isnan(kinked_v(ell, mid)[0]) else (lo, mid)
    return 0.5 * (lo + hi)
