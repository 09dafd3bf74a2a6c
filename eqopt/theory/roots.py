"""Critical roots, invariant stripes, relevant roots and the Theorem's critical length.

Paper: Csanyi & Domokos, section 2.3 (eqs. "ansatz", "critical", "bracket", "delta")
and section 2.4 (Theorem 1, eq. "symmetry").

For a slope-only load the normal component is (eqopt's sign convention: positive
like gravity, physical ``|cos|`` forms, c = cos(alpha), P = p + w)

    f_n(alpha) = g c + P c |c| + h .

Its roots (critical solutions alpha = const, eq. "critical") therefore solve the two
quadratics in c

    c >= 0:   P c^2 + g c + h = 0,
    c <= 0:  -P c^2 + g c + h = 0,

and each admissible c in [-1, 1] gives alpha = +-arccos(c).  Consecutive roots bound
the invariant stripes of the (alpha, T) phase plane; alpha is an angle, so the last
root and the first root + 2 pi bound the wrap-around stripe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..loads import Load

__all__ = [
    "ROOT_MERGE_TOL",
    "DISCRIMINANT_TOL",
    "critical_roots",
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


def require_slope_only(load: Load) -> None:
    """Raise ValueError unless the load depends on the slope alone (paper eq. "loads")."""
    if not isinstance(load, Load):
        raise ValueError(f"expected an eqopt Load, got {load!r}")
    if not load.is_slope_only:
        raise ValueError(
            f"the paper's theory (critical roots, stripes, Theorem 1) needs a slope-only load f_n(alpha), "
            f"f_t(alpha); {load.describe()} has a non-uniform weight g(s), which makes the ODE s-dependent")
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

    Solved exactly from the two quadratics in c = cos(alpha) (module docstring).  The
    slope alpha = -pi is the same angle as +pi and is reported once, as +pi.

    Raises ValueError for a load with non-uniform weight (the paper's theory needs
    f_n = f_n(alpha)) and for the zero load (f_n identically zero).
    """
    require_slope_only(load)
    s = load.scale
    g, P, h = load.g / s, (load.p + load.w) / s, load.h / s
    cs: list[float] = []
    for sign in (+1.0, -1.0):  # c >= 0 branch: +P ; c <= 0 branch: -P
        for c in _quadratic_roots(sign * P, g, h):
            if sign > 0 and -1e-15 <= c <= 1.0 + 1e-12:
                cs.append(min(max(c, 0.0), 1.0))
            elif sign < 0 and -1.0 - 1e-12 <= c <= 1e-15:
                cs.append(max(min(c, 0.0), -1.0))
    alphas: list[float] = []
    for c in cs:
        a = math.acos(c)
        alphas.extend((a, -a))
    alphas = [math.pi if a <= -math.pi + ROOT_MERGE_TOL else a for a in alphas]
    alphas.sort()
    merged: list[float] = []
    for a in alphas:
        if not merged or a - merged[-1] > ROOT_MERGE_TOL:
            merged.append(a)
    return np.array(merged, dtype=float)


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
