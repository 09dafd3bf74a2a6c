"""Critical roots, invariant stripes, relevant roots and the Theorem's critical length.

Paper: Csanyi & Domokos, section 2.3 (eqs. "ansatz", "critical", "bracket", "delta")
and section 2.4 (Theorem 1, eq. "symmetry").

For a slope-only load made of the built-in terms the normal component is (eqopt's sign convention: positive
like gravity, physical ``|cos|`` forms, c = cos(alpha), P = p + w)

    f_n(alpha) = g c + P c |c| + h .

Its roots (critical solutions alpha = const, eq. "critical") therefore solve the two
quadratics in c

    c >= 0:   P c^2 + g c + h = 0,
    c <= 0:  -P c^2 + g c + h = 0,

and each admissible c in [-1, 1] gives alpha = +-arccos(c).  Consecutive roots bound
the invariant stripes of the (alpha, T) phase plane; alpha is an angle, so the last
root and the first root + 2 pi bound the wrap-around stripe.  A load with a term that has no such data (a user
:func:`~eqopt.loads.SlopeLoad`) gets its roots from a robust numeric scan
(:func:`numeric_roots`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..loads import Load
from .bracket import BRENT_RTOL as BRACKET_RTOL, brent_root

__all__ = [
    "ROOT_MERGE_TOL",
    "DISCRIMINANT_TOL",
    "critical_roots",
    "numeric_roots",
    "Stripe",
    "stripes",
    "RelevantRoots",
    "relevant_roots",
    "critical_length",
    "require_slope_only",
]

#: Two roots closer than this (radians) are one root: alpha = 0 from c = 1, alpha = pi
#: from c = -1, alpha = +-pi/2 found by both quadratics, and tangential (double) roots.
#: arccos near c = +-1 turns an O(eps) error in c into O(sqrt(eps)) ~ 1e-8 in alpha,
#: so the tolerance sits well above that and far below any physically distinct pair.
ROOT_MERGE_TOL = 1e-7
#: A discriminant within this (relative to the squared coefficients) of zero is a
#: double root; the quadratic coefficients are O(1) after scaling by load.scale.
DISCRIMINANT_TOL = 1e-13
#: steps on (-pi, pi] of the numeric root finder's scan (loads without closed-form data):
#: roots closer than ~2 pi / NUMERIC_SAMPLES are still found by the local-minimum search
NUMERIC_SAMPLES = 4096
#: brentq / bounded-minimiser tolerances of the numeric root finder (absolute in radians,
#: relative): at machine precision, simple roots then agree with closed forms to ~1e-15
BRENT_XTOL = 1e-15
BRENT_RTOL = BRACKET_RTOL    # 4 eps, eqopt.theory.bracket's (the smallest that means anything)
#: a local minimum of |f_n| / load.scale below this is a tangential (double) root; the
#: minimiser locates a double root only to ~sqrt(eps) ~ 1e-8 in alpha (f_n is flat there),
#: where |f_n| / scale is ~1e-16, so this keeps far from rejecting it while a genuine
#: near-miss of the axis (no root) is O(1e-10) or larger only for contrived loads
TANGENT_ROOT_TOL = 1e-10


def require_slope_only(load: Load) -> None:
    """Raise ValueError unless the load depends on the slope alone (paper eq. "loads")."""
    if not isinstance(load, Load):
        raise ValueError(f"expected an eqopt Load, got {load!r}")
    if not load.is_slope_only:
        raise ValueError(
            f"the paper's theory (critical roots, stripes, Theorem 1) needs a slope-only load f_n(alpha), "
            f"f_t(alpha); {load.describe()} has a non-uniform weight g(s) or a load varying along x (a snow drift), which makes the ODE "
            f"s-dependent")
    if load.is_zero:
        raise ValueError("f_n is identically zero for the zero load: every slope is critical")


def _quadratic_roots(a: float, b: float, c: float) -> list[float]:
    """Real roots of a x^2 + b x + c (coefficients already scaled to O(1))."""
    if a == 0.0:
        if b == 0.0:
            return []  # constant c != 0 (the all-zero case is rejected before)
        return [-c / b]
    disc = b * b - 4.0 * a * c
    scale = b * b + abs(4.0 * a * c)
    if disc < -DISCRIMINANT_TOL * scale:
        return []
    if disc <= DISCRIMINANT_TOL * scale:
        return [-b / (2.0 * a)]
    sq = math.sqrt(disc)
    # numerically stable pair
    q = -0.5 * (b + math.copysign(sq, b))
    out = [q / a]
    if q != 0.0:
        out.append(c / q)
    else:
        out.append(-b / a - q / a)
    return out


def critical_roots(load: Load) -> np.ndarray:
    """All roots of f_n(alpha) = 0 in (-pi, pi], sorted, each (also a double root) once.

    Solved exactly from the two quadratics in c = cos(alpha) (module docstring) when every
    term of the load has polynomial data (:meth:`eqopt.loads.Load.cos_poly`: the built-in
    terms), otherwise numerically (:func:`numeric_roots`, e.g. for a SlopeLoad).  The
    slope alpha = -pi is the same angle as +pi and is reported once, as +pi.

    Raises ValueError for a load with non-uniform weight (the paper's theory needs
    f_n = f_n(alpha)) and for the zero load (f_n identically zero).
    """
    require_slope_only(load)
    poly = load.cos_poly()
    if poly is None:
        return numeric_roots(load)
    s = load.scale
    cs: list[float] = []
    for sign, (a0, a1, a2) in ((+1.0, poly[0]), (-1.0, poly[1])):  # c >= 0 branch, c <= 0 branch
        for c in _quadratic_roots(a2 / s, a1 / s, a0 / s):
            if sign > 0 and -1e-15 <= c <= 1.0 + 1e-12:
                cs.append(min(max(c, 0.0), 1.0))
            elif sign < 0 and -1.0 - 1e-12 <= c <= 1e-15:
                cs.append(max(min(c, 0.0), -1.0))
    alphas: list[float] = []
    for c in cs:
        a = math.acos(c)
        alphas.extend((a, -a))
    return _merge_angles(alphas)


def _merge_angles(alphas) -> np.ndarray:
    """Wrap into (-pi, pi], sort and merge angles closer than ROOT_MERGE_TOL (-pi counts as +pi)."""
    wrapped = []
    for a in alphas:
        a = float(a)
        while a > math.pi + ROOT_MERGE_TOL:
            a -= 2.0 * math.pi
        while a <= -math.pi - ROOT_MERGE_TOL:
            a += 2.0 * math.pi
        wrapped.append(math.pi if a <= -math.pi + ROOT_MERGE_TOL or a > math.pi else a)
    wrapped.sort()
    merged: list[float] = []
    for a in wrapped:
        if not merged or a - merged[-1] > ROOT_MERGE_TOL:
            merged.append(a)
    return np.array(merged, dtype=float)


def numeric_roots(load: Load) -> np.ndarray:
    """Roots of f_n in (-pi, pi] without closed-form data: dense sampling, bracketing, brentq.

    The grid (NUMERIC_SAMPLES steps, plus alpha = 0 and +-pi/2 where |cos| terms are not
    smooth, and two steps of overlap beyond +-pi so that a root at the wrap is bracketed)
    is scanned for exact zeros and sign changes (refined by brentq).  At every local minimum
    of |f_n| without a sign change, |f_n| is minimised on the two neighbouring steps: a
    negative value of sign*f_n means two close simple roots (refined by brentq on each
    side), a value below TANGENT_ROOT_TOL * scale a tangential (double) root.
    """
    from scipy.optimize import minimize_scalar  # only loads without closed-form data (SlopeLoad) come here
    s = load.scale

    def f(a):
        return float(load.f_n(np.array([a]))[0]) / s

    step = 2.0 * math.pi / NUMERIC_SAMPLES
    grid = np.union1d(np.linspace(-math.pi - 2 * step, math.pi + 2 * step, NUMERIC_SAMPLES + 5),
                      [-math.pi / 2, 0.0, math.pi / 2])
    vals = np.asarray(load.f_n(grid), dtype=float) / s
    roots = list(grid[vals == 0.0])
    for i in np.flatnonzero(vals[:-1] * vals[1:] < 0.0):
        roots.append(brent_root(f, grid[i], grid[i + 1], xtol=BRENT_XTOL, rtol=BRENT_RTOL))
    av = np.abs(vals)
    same_sign = (vals[:-2] * vals[1:-1] > 0.0) & (vals[1:-1] * vals[2:] > 0.0)
    # a local minimum strictly below at least one neighbour: on a flat stretch (pressure alone: f_n constant)
    # every sample would otherwise count and be minimised (4101 bounded minimisations, ~1 s)
    local_min = ((av[1:-1] <= av[:-2]) & (av[1:-1] <= av[2:]) & ((av[1:-1] < av[:-2]) | (av[1:-1] < av[2:]))
                 & same_sign)
    for i in np.flatnonzero(local_min) + 1:
        sg = math.copysign(1.0, vals[i])
        lo, hi = grid[i - 1], grid[i + 1]
        res = minimize_scalar(lambda a: sg * f(a), bounds=(lo, hi), method="bounded",
                                       options={"xatol": BRENT_XTOL})
        x, v = float(res.x), float(res.fun)
        if v < 0.0:
            roots += [brent_root(f, lo, x, xtol=BRENT_XTOL, rtol=BRENT_RTOL),
                      brent_root(f, x, hi, xtol=BRENT_XTOL, rtol=BRENT_RTOL)]
        elif v <= TANGENT_ROOT_TOL:
            roots.append(x)
    return _merge_angles(roots)


@dataclass(frozen=True)
class Stripe:
    """An invariant stripe (lower, upper) x (T > 0) of the (alpha, T) phase plane.

    ``upper`` may exceed pi for the wrap-around stripe (last root, first root + 2 pi).
    """

    lower: float
    upper: float

    @property
    def width(self) -> float:
        """delta_k = alpha*_{k+1} - alpha*_k (paper eq. "delta")."""
        return self.upper - self.lower

    @property
    def center(self) -> float:
        """phi = (alpha*_k + alpha*_{k+1}) / 2, the rotation of eq. "symmetry"."""
        return 0.5 * (self.lower + self.upper)

    def contains(self, angle: float) -> bool:
        """Bracket condition alpha*_k <= angle <= alpha*_{k+1}, angle taken modulo 2 pi."""
        for m in (-1, 0, 1):
            a = angle + 2.0 * math.pi * m
            if self.lower - ROOT_MERGE_TOL <= a <= self.upper + ROOT_MERGE_TOL:
                return True
        return False


def stripes(load: Load) -> tuple[Stripe, ...]:
    """The invariant stripes between consecutive critical roots, wrap-around stripe last.

    No roots: no stripes (the whole plane is one domain, slopes unbounded).  One root:
    one stripe of width 2 pi.
    """
    r = critical_roots(load)
    if r.size == 0:
        return ()
    out = [Stripe(float(a), float(b)) for a, b in zip(r[:-1], r[1:])]
    out.append(Stripe(float(r[-1]), float(r[0] + 2.0 * math.pi)))
    return tuple(out)


@dataclass(frozen=True)
class RelevantRoots(Stripe):
    """The relevant roots alpha*_k = ``lower``, alpha*_{k+1} = ``upper`` for a boundary slope
    (eqs. "bracket", "delta"): the stripe that brackets it, with width below pi."""

    boundary_slope: float = 0.0

    @property
    def rotation(self) -> float:
        """phi of eq. "symmetry"; in the rotated frame the roots are -+delta/2."""
        return self.center

    @property
    def half_width(self) -> float:
        """|alpha_bar*_k| = delta / 2."""
        return 0.5 * self.width


def relevant_roots(load: Load, boundary_slope: float) -> RelevantRoots | None:
    """The relevant roots for ``boundary_slope`` = alpha_0 = atan(y0/x0), or None.

    Relevant means: a stripe brackets alpha_0 (eq. "bracket", alpha taken modulo 2 pi)
    and its width is below pi (eq. "delta").  If alpha_0 is itself a root, two stripes
    bracket it; the narrower one (which gives the smaller, i.e. sharper, bound of
    Theorem 1) is returned.
    """
    a0 = float(boundary_slope)
    cands = [st for st in stripes(load) if st.contains(a0) and st.width < math.pi - ROOT_MERGE_TOL]
    if not cands:
        return None
    st = min(cands, key=lambda s: s.width)
    return RelevantRoots(st.lower, st.upper, a0)


def critical_length(load: Load, span) -> float:
    """Theorem 1's bound L_crit = x_bar_0 / cos(alpha_bar*_k); ``math.inf`` without relevant roots.

    In the frame rotated by phi = (alpha*_k + alpha*_{k+1})/2 the chord's projection is
    x_bar_0 = x0 cos(phi) + y0 sin(phi) and every smooth, non-self-intersecting solution
    has cos(alpha_bar) > cos(delta/2), so L = int dx_bar / cos(alpha_bar) < L_crit.
    For L > L_crit no smooth, non-self-intersecting solution exists.
    """
    x0, y0 = (float(v) for v in span)
    if x0 <= 0:
        raise ValueError(f"span x0 must be positive, got {x0!r}")
    rr = relevant_roots(load, math.atan2(y0, x0))
    if rr is None:
        return math.inf
    phi = rr.rotation
    xbar = x0 * math.cos(phi) + y0 * math.sin(phi)
    return xbar / math.cos(rr.half_width)
