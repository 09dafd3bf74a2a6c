r"""Corollaries 1-3 and the exact ranges of load ratios without smooth equilibria.

Everything here is for the paper's symmetric setting y0 = 0, lengths in units of the
span x0 (``length_ratio`` = L/x0 > 1) and loads as ratios lambda to gravity g > 0, the
second load acting *against* gravity (eqopt's loads ``Gravity(1) - Bridge(lam)``,
``Gravity(1) - Wind(lam)``, ``Gravity(1) - Pressure(lam)``).

Corollary ranges (Theorem 1 with Table 1, all open intervals)::

    p:  1 < p/g < L/x0        w:  1 < w/g < L/x0        h:  x0/L < h/g < 1

Exact ranges: the set of lambda for which NO smooth (C^1 slope), tension-positive
(T > 0 everywhere), non-self-intersecting solution of the BVP (paper eqs. 2-8) exists.

g - w  (closed form)
    Two first integrals: T' = g sin(a) = g y'  gives  T - g y = const, and
    d/ds [T cos(a) / (g - w cos(a))] = 0 (direct differentiation with
    T' = g sin a, a' = cos a (g - w cos a)/T), i.e. T cos a = K (g - w cos a).
    (Equivalently dH/ds = f_t cos a - f_n sin a = w sin a cos^2 a for H = T cos a.)
    K = 0 would force cos a = 0 everywhere (a vertical line), so K != 0, cos a never
    vanishes and |a| < pi/2: the solution is a graph.  Eliminating T gives
    y = K sec(a) + C, i.e. y - C = K sqrt(1 + y'^2): the shape is ALWAYS a catenary
    (hanging for K > 0, inverted for K < 0) whatever lambda = w/g; lambda only enters
    the tension  T = K g (sec a - lambda).
    Hanging (K > 0): T > 0  <=>  lambda < min sec a = 1 (vertex inside the span, always
    for y0 = 0).  Inverted (K < 0): T > 0  <=>  lambda > max sec a = sec a_end = cosh z,
    z solving sinh(z)/z = L/x0 (the catenary of length L over x0).  Hence the exact
    range is the CLOSED interval [1, cosh z]; since tanh z < z, cosh z > sinh(z)/z = L/x0:
    wider than Corollary 2.  At the upper end the limit is the inverted catenary with
    T -> 0 at both supports, not the paper's upward wedge: the paper's statement that
    bridge and wind have identical limiting geometries fails there.

g - p  (closed form; Corollary 1 is exact)
    The resultant load is vertical: H = T cos a is constant (> 0 for T > 0).  With
    a_H = H/g and v = y':  a_H v' = sqrt(1 + v^2) - lambda  (paper eq. "xy1").
    lambda < 1: the right side is positive, a sagging family exists for every L/x0 > 1.
    lambda >= 1: by Lemma 1 a non-self-intersecting solution has a horizontal tangent,
    so it lies in the stripe |a| < theta, cos theta = 1/lambda, where v' < 0 (an arch)
    and   L/x0 = int sec(a) dx / x0  is a weighted mean of sec a < lambda.  Conversely for
    V -> tan theta the ratio of the integrals  int sqrt(1+v^2)/(lambda - sqrt(1+v^2)) dv
    and  int dv/(lambda - sqrt(1+v^2))  tends to lambda (log-divergent at v = tan theta),
    so arches exist exactly for L/x0 < lambda (H -> 0: the wedge of length lambda x0).
    lambda = 1: alpha0 = 0 is a double critical root; only the straight chord passes
    through it.  Exact range: the CLOSED interval [1, L/x0].

g - h  (lower end closed form, upper end by continuation)
    Lower end: Theorem 1 (relevant roots +-theta_h, cos theta_h = lambda) excludes
    lambda > x0/L; below it the sag family exists (checked numerically in the tests);
    at lambda = x0/L its limit is the downward wedge.  lambda = 1: alpha = 0 is a double
    root and only the chord passes through it.  lambda > 1: f_n = g (cos a - lambda) < 0
    has no roots, every solution is an arch (a' < 0) and may curl past vertical.
    Every admissible solution has an apex (a = 0, Lemma 1); the ODE is reversible
    (f_n even, f_t odd in a), so the solution is mirror-symmetric about its apex.
    Symmetric arches (apex at s = L/2): eqopt.theory.arch follows them by collocation in
    the apex tension tau from a nearly circular arch down through the FOLD (smallest
    lambda of the family, d lambda / d tau = 0), and checks every member for T > 0 and
    self-intersection (arm against itself, and against its mirror image = reaching the
    axis).  Near the fold the arms are curled through ~310 degrees and cross themselves,
    so the admissible part ends earlier, at the SELF-INTERSECTION END on the upper branch
    (a self-contact, itself inadmissible: closed end); the branch beyond the fold curls
    further and is scanned down to half the fold's apex tension.  If the fold itself is
    admissible the range ends there, open.  Near L/x0 = 1 the supports become nearly
    slack before any fold (ZERO_TENSION end at the last member followed).
    Asymmetric solutions (apex not at L/2) are windows [-u, L - u] of an apex-symmetric
    curve with x(u) + x(L - u) = x0 and y(u) = y(L - u) (x, y along one arm).
    tests/test_exact_ranges_independent.py searches them with scipy alone on a grid of
    (tau, u): at L/x0 = 1.5 none exists for h/g up to the upper end; they appear only
    above h/g ~ 1.35, near h/g = L/x0 where the symmetric arch has horizontal end
    tangents and its collocation Jacobian is singular (a symmetry-breaking bifurcation).
    Exact range: [x0/L, upper] with upper = self-intersection end (closed; L/x0 = 1.05 ...
    1.6 on the studied grid, e.g. 1.5: fold 1.2951941, self-intersection end 1.2966537)
    or the fold itself (open; L/x0 = 1.7 ... 3).  The paper's "self-intersection near h/g = 1" is not what ends the
    smooth symmetric family: it is lost to self-crossing just above its fold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from .arch import ArchBranchEnd, ArchFamilyEnd, pressure_arch_end
from .bracket import BRENT_RTOL, brent_root
from .pairs import PAIR_KINDS

#: The name before the fold / self-intersection split (same type).
PressureArchEnd = ArchFamilyEnd

__all__ = [
    "RangeMethod",
    "NonsmoothRange",
    "nonsmooth_range",
    "catenary_parameter",
    "ArchBranchEnd",
    "ArchFamilyEnd",
    "PressureArchEnd",
    "pressure_arch_end",
    "PAIR_KINDS",
]


class RangeMethod(str, Enum):
    COROLLARY = "corollary"
    CLOSED_FORM = "closed form"
    CONTINUATION = "continuation"


@dataclass(frozen=True)
class NonsmoothRange:
    """An interval of load ratios lambda (p/g, w/g or h/g) without smooth equilibria."""

    kind: str
    length_ratio: float
    lower: float
    upper: float
    lower_closed: bool
    upper_closed: bool
    method: RangeMethod
    note: str = ""

    def contains(self, ratio: float) -> bool:
        lo = ratio >= self.lower if self.lower_closed else ratio > self.lower
        hi = ratio <= self.upper if self.upper_closed else ratio < self.upper
        return bool(lo and hi)

    def __str__(self) -> str:
        lb = "[" if self.lower_closed else "("
        rb = "]" if self.upper_closed else ")"
        return f"{self.kind}/g in {lb}{self.lower:.10g}, {self.upper:.10g}{rb} ({self.method.value})"


def _check_ratio(length_ratio) -> float:
    r = float(length_ratio)
    if not math.isfinite(r) or r <= 1.0:
        raise ValueError(f"length_ratio L/x0 must be a finite number > 1, got {length_ratio!r}")
    return r


def catenary_parameter(length_ratio: float) -> float:
    """z > 0 solving sinh(z)/z = L/x0 (catenary of length L over a level span x0, a = x0/(2z))."""
    r = _check_ratio(length_ratio)
    f = lambda z: math.sinh(z) / z - r  # noqa: E731
    hi = 1.0
    while f(hi) < 0:
        hi *= 2.0
    return brent_root(f, 1e-12, hi, xtol=1e-15, rtol=BRENT_RTOL)


def nonsmooth_range(kind: str, length_ratio: float, exact: bool = False) -> NonsmoothRange:
    """Load-ratio interval without smooth solutions for gravity against ``kind`` (y0 = 0).

    ``exact=False``: Corollaries 1-3 (open intervals).  ``exact=True``: the exact set of
    lambda with no smooth, tension-positive, non-self-intersecting solution (module
    docstring has the derivations).
    """
    if kind not in PAIR_KINDS:
        raise ValueError(f"kind must be one of {PAIR_KINDS} (the load acting against gravity), got {kind!r}")
    r = _check_ratio(length_ratio)
    if not exact:
        if kind in ("p", "w"):
            return NonsmoothRange(kind, r, 1.0, r, False, False, RangeMethod.COROLLARY,
                                  f"Corollary {1 if kind == 'p' else 2}: L/x0 > {kind}/g > 1")
        return NonsmoothRange(kind, r, 1.0 / r, 1.0, False, False, RangeMethod.COROLLARY,
                              "Corollary 3: x0/L < h/g < 1")
    if kind == "p":
        return NonsmoothRange("p", r, 1.0, r, True, True, RangeMethod.CLOSED_FORM,
                              "Corollary 1 is exact; both ends belong to the range (lambda = 1: only the "
                              "straight chord; lambda = L/x0: arches need L/x0 < lambda strictly)")
    if kind == "w":
        z = catenary_parameter(r)
        return NonsmoothRange("w", r, 1.0, math.cosh(z), True, True, RangeMethod.CLOSED_FORM,
                              "the shape is always a catenary; the inverted one is tension-positive only for "
                              "w/g > cosh z, sinh(z)/z = L/x0 (wider than Corollary 2)")
    end = pressure_arch_end(r)
    if end.self_intersection_end is not None:
        how = (f"the symmetric arches cross themselves from their fold at h/g = {end.fold:.8g} up to "
               f"h/g = {end.self_intersection_end:.8g}")
    elif end.end is ArchBranchEnd.FOLD:
        how = f"the symmetric arch family ends at its fold h/g = {end.fold:.8g} (admissible there: open end)"
    else:
        how = f"the symmetric arch family ends by {end.end.value} at h/g = {end.upper:.8g}"
    return NonsmoothRange("h", r, 1.0 / r, end.upper, True, end.upper_closed, RangeMethod.CONTINUATION,
                          f"lower end Theorem 1 (exact); upper end: {how}; asymmetric solutions (windows of "
                          f"apex-symmetric curves) were searched at L/x0 = 1.5 only, none below the upper "
                          f"end (docs/theory.md)")


# ---------------------------------------------------------------------------
def _arch_residual(lam, t_top, ell):
    """x(L/2) - x0/2 of the half arch from the apex (a = 0, T = t_top; x0 = g = 1, h = lam g), DOP853.

    A plain scipy shot, kept as an independent probe of the apex family for the tests.
    """
    if not t_top > 0:
        return math.nan

    def rhs(s, u):
        return (math.cos(u[0]) - lam) / u[1], math.sin(u[0]), math.cos(u[0]), math.sin(u[0])

    def t_zero(s, u):
        return u[1]

    t_zero.terminal = True
    from scipy.integrate import solve_ivp  # the tests' independent probe only
    sol = solve_ivp(rhs, (0.0, 0.5 * ell), (0.0, t_top, 0.0, 0.0), method="DOP853", rtol=1e-10, atol=1e-12,
                    events=t_zero)
    if sol.status != 0:
        return math.nan
    return sol.y[2, -1] - 0.5
