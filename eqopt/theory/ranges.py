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
    For y0 = 0 an asymmetric solution would need one arm to turn through more than pi
    (y non-monotone along it); such branches are NOT searched.  The symmetric arch is
    continued from large lambda (nearly a circular arc) downward by shooting from the
    apex: a(0) = 0, T(0) = T_top, integrate s in [0, L/2], solve x(L/2) = x0/2 for T_top.
    The branch ends (lambda*) where the half curve first touches the symmetry axis
    (self-contact of the two halves) or where min T reaches 0 (at the support);
    a fold of the branch is reported as such.  Exact range: the CLOSED interval
    [x0/L, lambda*]; lambda* > 1.
    Finding: for L/x0 >= 1.05 (checked on 1.05..3) the branch ends at a FOLD (saddle-node: two arches merge)
    with T > 0 and no contact (e.g. L/x0 = 1.5: lambda* = 1.29519), so the arch snaps
    through before its top becomes flat; for L/x0 close to 1 (1.01) the support tension
    goes to ~0 first (lambda* there is less certain: the near-slack ends make the
    shooting stiff).  The paper's "self-intersection near h/g = 1" is not what ends the
    smooth symmetric family.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, newton

__all__ = [
    "RangeMethod",
    "NonsmoothRange",
    "nonsmooth_range",
    "catenary_parameter",
    "ArchBranchEnd",
    "PressureArchEnd",
    "pressure_arch_end",
    "PAIR_KINDS",
]

#: The second loads of the paper's pairs (acting against gravity).
PAIR_KINDS = ("p", "w", "h")

#: Integrator tolerance for the apex-shooting of the g - h arch: lambda* is wanted
#: to ~1e-7, and each solve of x(L/2) = x0/2 amplifies integration error mildly.
ARCH_RTOL = 1e-10
ARCH_ATOL = 1e-12
#: Bisection stops when the admissible/inadmissible bracket of lambda is this narrow.
ARCH_LAMBDA_TOL = 1e-8
#: The continuation starts at this h/g (nearly a circular arc, gravity a small perturbation).
ARCH_LAMBDA_START = 40.0
#: A branch end whose last admissible solution has a margin (min T in g*x0, or distance
#: of the curl from the symmetry axis in x0) below this is a contact/zero-tension end;
#: otherwise the branch was lost at a fold.  Bisection to ARCH_LAMBDA_TOL leaves margins
#: of order sqrt(ARCH_LAMBDA_TOL) at a square-root-type end, far below this.
ARCH_END_MARGIN = 1e-3
#: Relative offset of T_top used to tell a fold (residual of one sign on both sides) from
#: a regular root; bigger than the O(sqrt(ARCH_LAMBDA_TOL)) separation of the two roots
#: that merge at a fold, small against the branch's scale.
ARCH_FOLD_PROBE = 1e-2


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
    return brentq(f, 1e-12, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)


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
    return NonsmoothRange("h", r, 1.0 / r, end.ratio, True, True, RangeMethod.CONTINUATION,
                          f"lower end Theorem 1 (exact); upper end: symmetric arch branch ends by "
                          f"{end.end.value} at h/g = {end.ratio:.8g}; asymmetric branches not searched")


# ---------------------------------------------------------------------------
# g - h: continuation of the symmetric arch from the apex
# ---------------------------------------------------------------------------
class ArchBranchEnd(str, Enum):
    SELF_CONTACT = "self-contact at the symmetry axis"
    ZERO_TENSION = "zero tension"
    FOLD = "fold of the branch"


@dataclass(frozen=True)
class PressureArchEnd:
    """Where the smooth symmetric g - h arch family ends as h/g decreases (x0 = g = 1)."""

    length_ratio: float
    ratio: float          # lambda* = h/g at the end
    apex_tension: float   # T_top / (g x0) of the last admissible arch
    end: ArchBranchEnd
    margin: float         # min(min T, axis clearance) of the last admissible arch


def _half_arch(lam: float, t_top: float, ell: float, dense: bool = False):
    """Integrate the half arch from the apex (x0 = g = 1, h = -lam g): a, T, x, y."""

    def rhs(s, u):
        a, t = u[0], u[1]
        ca, sa = math.cos(a), math.sin(a)
        return (ca - lam) / t, sa, ca, sa

    def t_zero(s, u):
        return u[1]

    t_zero.terminal = True
    return solve_ivp(rhs, (0.0, 0.5 * ell), (0.0, t_top, 0.0, 0.0), method="DOP853", rtol=ARCH_RTOL,
                     atol=ARCH_ATOL, events=t_zero, dense_output=dense)


def _arch_residual(lam, t_top, ell):
    if not t_top > 0:
        return math.nan
    sol = _half_arch(lam, t_top, ell)
    if sol.status != 0:
        return math.nan
    return sol.y[2, -1] - 0.5


def _arch_margin(lam, t_top, ell):
    """min(min T, clearance of the curled part from the axis x = 0), both in units g x0 / x0."""
    sol = _half_arch(lam, t_top, ell, dense=True)
    s = np.linspace(0.0, 0.5 * ell, 4001)
    a, t, x, _ = sol.sol(s)
    i_max = int(np.argmax(x))
    clearance = float(np.min(x[i_max:]))
    return min(float(np.min(t)), clearance), float(np.min(t)), clearance


def _solve_apex_tension(lam, guess, ell):
    """T_top solving x(L/2) = x0/2 near ``guess`` (secant), or None."""
    try:
        t = newton(lambda tt: _arch_residual(lam, tt, ell), guess, x1=guess * (1 + 1e-3), tol=1e-13,
                   maxiter=25)
    except (RuntimeError, OverflowError, ValueError):
        return None
    if not (np.isfinite(t) and t > 0):
        return None
    res = _arch_residual(lam, t, ell)
    if not (np.isfinite(res) and abs(res) < 1e-9) or abs(t - guess) > 0.5 * guess:
        return None
    return float(t)


def _circle_apex_tension(lam: float, ell: float) -> float:
    """Pressure-only guess: circular arc of length L over x0, T = h R (then minus gravity's share)."""
    phi = brentq(lambda p: math.sin(p) / p - 1.0 / ell, 1e-12, math.pi - 1e-12)
    radius = ell / (2.0 * phi)
    return lam * radius


@functools.lru_cache(maxsize=256)
def pressure_arch_end(length_ratio: float, start: float = ARCH_LAMBDA_START) -> PressureArchEnd:
    """Continue the symmetric smooth g - h arch from h/g = ``start`` downward; return its end.

    Natural-parameter continuation in lambda = h/g with a secant predictor for T_top and
    step halving; the end is bracketed between the last admissible arch (T > 0, no axis
    contact) and the first failure, then bisected to ARCH_LAMBDA_TOL.  See the module
    docstring for the method and its limits (asymmetric branches are not searched).
    Results are cached (the function is pure and costs a few seconds).
    """
    ell = _check_ratio(length_ratio)
    lam = float(start)
    guess = _circle_apex_tension(lam, ell)
    # gravity lowers the apex tension a little; search around the circle value
    t = None
    for fac in (1.0, 0.98, 0.95, 0.9, 1.02):
        t = _solve_apex_tension(lam, guess * fac, ell)
        if t is not None:
            break
    if t is None or _arch_margin(lam, t, ell)[0] <= 0:
        raise RuntimeError(f"could not start the g - h arch continuation at h/g = {lam} for L/x0 = {ell}")
    hist = [(lam, t)]
    step = 0.1 * (lam - 1.0)
    while step > ARCH_LAMBDA_TOL:
        new_lam = hist[-1][0] - step
        if len(hist) >= 2:
            (l1, t1), (l2, t2) = hist[-2], hist[-1]
            pred = t2 + (t2 - t1) / (l2 - l1) * (new_lam - l2)
        else:
            pred = hist[-1][1] * new_lam / hist[-1][0]
        if pred <= 0:
            pred = 0.5 * hist[-1][1]
        t_new = _solve_apex_tension(new_lam, pred, ell)
        ok = t_new is not None and _arch_margin(new_lam, t_new, ell)[0] > 0
        if ok:
            hist.append((new_lam, t_new))
            step = min(step * 1.5, 0.25 * max(new_lam - 1.0, 1e-3), 2.0)
        else:
            step *= 0.5
    last_lam, last_t = hist[-1]
    margin, min_t, clearance = _arch_margin(last_lam, last_t, ell)
    # A fold (saddle-node) shows as a near-double root: the residual has the same sign on
    # both sides of T_top; at a regular root it changes sign.
    lo = _arch_residual(last_lam, last_t * (1 - ARCH_FOLD_PROBE), ell)
    hi = _arch_residual(last_lam, last_t * (1 + ARCH_FOLD_PROBE), ell)
    if np.isfinite(lo) and np.isfinite(hi) and lo * hi > 0 and margin > ARCH_END_MARGIN:
        end = ArchBranchEnd.FOLD
    elif min_t <= clearance:
        end = ArchBranchEnd.ZERO_TENSION
    else:
        end = ArchBranchEnd.SELF_CONTACT
    return PressureArchEnd(ell, float(last_lam), float(last_t), end, float(margin))
