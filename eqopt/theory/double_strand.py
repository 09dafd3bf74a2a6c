r"""The continuum g - h self-contact state: two arcs joined by a vertical double strand at mid-span.

For gravity g against a pressure h (ratio lambda = h/g), level supports (0, 0) and (x0, 0), the string's
self-contact state inside the exact range (x0/L < h/g < upper end) is symmetric: from each support an arc
descends to the junction (x0/2, y_j), where it turns vertical and continues as one strand of a double
strand of length d hanging down to the fold at (x0/2, y_j - d).  Derivation (docs/nlp.md, "The cold g - h start"):

* the pressure has no tangential part, so T' = g sin(alpha) and T = g eta everywhere, eta = y - y_b the
  height above the fold (T = 0 there; each strand carries its own weight, T = g d at the junction);
* the pressure on the two strands in contact cancels through the contact force (h per length), so the
  strands are straight and vertical;
* on an arc, with beta the descending slope angle, T beta' = h - g cos(beta) and d eta / ds = -sin(beta)
  integrate to eta (cos(beta) - lambda) = const = -lambda d (beta = pi/2 at the junction):
  u := d / eta = 1 - cos(beta) / lambda;
* with beta as the parameter (du = sin(beta) d(beta) / lambda): dx = d cos(beta) / (lambda u^2) d(beta),
  ds = d / (lambda u^2) d(beta), smooth on [beta0, pi/2] (beta0 the slope at the support).  The span and the
  length give d X(beta0) = x0 / 2 and d (S(beta0) + 1) = L / 2, one equation X / (S + 1) = x0 / L for beta0.

At h/g -> x0/L the strand vanishes (beta0 -> arccos(lambda), d -> 0: the downward wedge).  The root is
bracketed between arccos(lambda) (lambda < 1; u -> 0 there) or -pi/2 (lambda >= 1: the arc may rise above the
supports first) and pi/2; where the span equation changes no sign there (far above the range) there is none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import tolerances as tol
from .bracket import brent_root

__all__ = ["DoubleStrand", "double_strand", "staggered_nodes"]

#: Gauss-Legendre points of the beta integrals: the integrands are smooth (analytic) on the closed interval,
#: so a fixed high-order rule on the graded variable is exact to round-off (measured: the span and length
#: identities to 1e-12 at h/g = 0.8 ... 1.4, an independent ODE solve's end point to 1e-9)
QUADRATURE_POINTS = 200
#: the quadrature's grading towards the support (beta - beta0 ~ tau^GRADING): resolves the peak of 1 / u^2 of
#: width ~ u(beta0) down to u(beta0) ~ 1e-8 (a strand of 1e-8 x0) with the same points
GRADING = 4
#: the root of X / (S + 1) = x0 / L in beta0 to this absolute width (radians; far below a link's resolution)
BETA_XTOL = 1e-12
#: the lower end of the beta0 bracket stops this far above arccos(lambda) (where u -> 0 at the support and
#: the integrals diverge; lambda < 1), or this far above -pi/2 (lambda >= 1)
BRACKET_GAP = 1e-9


@dataclass(frozen=True)
class DoubleStrand:
    """The continuum state (lengths in the units of x0 and L given): ``beta0`` the descending slope at
    the supports, ``strand`` the double strand's length d, ``fold`` the fold's depth below the supports,
    ``junction`` the junction's depth."""

    ratio: float
    x0: float
    length: float
    beta0: float
    strand: float
    fold: float
    junction: float

    def half(self, samples: int = 400) -> np.ndarray:
        """(samples + 2, 2) points of the left half from the support to the fold: the arc (in beta,
        ``samples`` points), then the fold."""
        lam = self.ratio
        tau = np.linspace(0.0, 1.0, samples)
        span = 0.5 * math.pi - self.beta0
        b = self.beta0 + span * tau ** GRADING      # graded as in the quadrature (points crowd at the support)
        u = 1.0 - np.cos(b) / lam
        eta = self.strand / u
        x = _cumulative(tau, self.strand * np.cos(b) / (lam * u * u) * span * GRADING * tau ** (GRADING - 1))
        arc = np.column_stack([x, eta - self.fold])
        return np.vstack([arc, [[arc[-1, 0], -self.fold]]])


def _cumulative(b: np.ndarray, f: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(b))])


@lru_cache(maxsize=1)
def _rule() -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(QUADRATURE_POINTS)   # an eigenvalue problem (60 ms): once


def _integrals(beta0: float, lam: float) -> tuple[float, float]:
    t, w = _rule()
    # beta = beta0 + (pi/2 - beta0) tau^GRADING, tau in (0, 1): the points crowd towards the support, where
    # 1 / u^2 peaks (u(beta0) -> 0 towards the wedge h/g -> x0/L)
    tau = 0.5 * (t + 1.0)
    span = 0.5 * math.pi - beta0
    b = beta0 + span * tau ** GRADING
    u = 1.0 - np.cos(b) / lam
    g = 0.5 * w * span * GRADING * tau ** (GRADING - 1) / (lam * u * u)
    return float(np.sum(g * np.cos(b))), float(np.sum(g))


def double_strand(ratio: float, x0: float, length: float) -> DoubleStrand | None:
    """The continuum double-strand state of g - h at h/g = ``ratio`` (see the module docstring), or None
    where it does not exist (h/g <= x0/L: no strand; no root of the span equation: above the range)."""
    lam, rho = float(ratio), float(x0) / float(length)
    if not (math.isfinite(lam) and lam > rho and 0.0 < rho < 1.0):
        return None
    lo = (math.acos(lam) if lam < 1.0 else -0.5 * math.pi) + BRACKET_GAP
    hi = 0.5 * math.pi - BRACKET_GAP

    def f(b):
        X, S = _integrals(b, lam)
        return X / (S + 1.0) - rho

    flo, fhi = f(lo), f(hi)
    if not (np.isfinite(flo) and np.isfinite(fhi)) or flo * fhi > 0.0:
        return None
    beta0 = brent_root(f, lo, hi, xtol=BETA_XTOL)
    X, S = _integrals(beta0, lam)
    d = 0.5 * x0 / X
    u0 = 1.0 - math.cos(beta0) / lam
    fold = d / u0
    return DoubleStrand(lam, float(x0), float(length), beta0, d, fold, fold - d)


def staggered_nodes(half: np.ndarray, N: int, l: float) -> np.ndarray:
    """The N + 1 nodes of the double strand whose left half follows ``half`` (support to fold, x0 = 1): the
    strands (sqrt(3)/2) l apart with the right one's nodes half a link higher than the left one's, each node
    a contact distance from two of the other strand's (the closest packing two strands of links reach; the
    lumped state the pressure ramp ends on: measured 0.866 l at N = 100 and 400), the fold node at the bottom of
    the left strand.  The offsets are tapered along the arcs (zero at the supports).  For odd N the left half
    takes the extra link (the fold one node right of the middle; its arc's links half a link short in all).
    Laid so, the two strands are not a knife-edge start: the lumped double strand's broken symmetry (which
    strand is the higher) is chosen by the layout, not by round-off (eqopt.solvers.strand_start, and the theory's
    candidate start of g - h, eqopt.families.candidate_starts)."""
    c = tol.CONTACT_DISTANCE * l
    sep = 0.5 * math.sqrt(3.0) * c
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(half, axis=0).T))])
    taper = np.minimum(s / s[-2], 1.0)        # 0 at the support, 1 from the junction down
    left = half.copy()
    left[:, 0] -= 0.5 * sep * taper
    right = half.copy()
    right[:, 0] = 1.0 - right[:, 0] + 0.5 * sep * taper
    right[:, 1] += 0.5 * c * taper            # the right strand's nodes half a link above the left one's ...
    strand = s[-1] - s[-2]
    left_nodes = _along(left, N - N // 2, strand, l)
    # ... its first node a link from the fold node, level with the middle of the left strand's first link
    right[-1] = left_nodes[-1] + (sep, 0.5 * c)
    right_nodes = _along(right, N // 2 - 1, strand - 0.5 * c, l)
    return np.vstack([left_nodes, right_nodes[::-1]])


def _along(poly: np.ndarray, links: int, tail: float, l: float) -> np.ndarray:
    """``links + 1`` nodes along the polyline ``poly``: a link length ``l`` apart over its last ``tail`` of
    length (the strand: its nodes then face the other strand's at exact half-link offsets), evenly spaced
    over the rest (the arc takes up the difference, a fraction of a link over the whole arc)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    m = min(int(max(tail, 0.0) // l), links - 1)
    head = cum[-1] - m * l
    s = np.concatenate([np.linspace(0.0, head, links - m + 1), head + l * np.arange(1, m + 1)])
    return np.column_stack([np.interp(s, cum, poly[:, 0]), np.interp(s, cum, poly[:, 1])])
