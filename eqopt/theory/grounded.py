r"""The inextensible catenary resting on a frictionless ground line, in closed form.

A string of length L and uniform weight w per length hangs from (0, 0) and (x0, y0) above the line
y = h + m x (slope angle theta = atan m).  Where the plain catenary would cross the line, the string
lies on it instead: three pieces

* the **left hanging part** s in [0, s1], a catenary tangent to the line at the touchdown P1:
  tan a(s) = m + (s - s1)/c1 with c1 = H1 / w (H1 its horizontal tension), T = w c1 sec a;
* the **grounded part** s in [s1, s2], straight along the line; frictionless, so the tension changes
  only by the weight's tangential component, T(s) = T1 + w sin(theta) (s - s1), and the line presses
  with the weight's normal component, w cos(theta) per unit length;
* the **right hanging part** s in [s2, L], tangent at P2 = P1 + (s2 - s1)(cos theta, sin theta),
  c2 = T2 cos(theta) / w = c1 + (s2 - s1) sin(theta) cos(theta).

A catenary piece between tan a = u_a and u_b advances by c (asinh u_b - asinh u_a, sqrt(1 + u_b^2) -
sqrt(1 + u_a^2)) over the arc c (u_b - u_a).  The unknowns (c1, s1, r = L - s2) solve: P1 on the line,
B reached from P2 (its height above the line, and x0).  On a horizontal line c1 = c2 and the free
lengths are explicit, s1 = sqrt(h^2 - 2 c h), r = sqrt(d^2 + 2 c d) (d = y0 - h): one equation in c,
solved by Brent's method (:mod:`eqopt.theory.bracket`).  On an inclined line the three equations are solved by
Newton (scipy ``root``, imported there)
from the horizontal solution for the same heights; the height equations are written for the square
roots of the heights, which stay regular when a support lies on the line.

:func:`grounded_catenary` returns a :class:`GroundedCatenary` (``evaluate(s) -> (x, y, a, T)``,
vectorised, the touchdowns, the pressure) or a status saying why there is none: the plain catenary
does not reach the line (then the caller uses it), both supports lie on the line (the excess length
folds on the ground: no smooth state), or a hanging part would need a non-positive tension (the
string slides down a steep frictionless line).
"""

from __future__ import annotations

import math
import numpy as np

from .bracket import BRENT_RTOL, brent_root
from .record import Value

__all__ = ["GroundedCatenary", "GroundedOutcome", "grounded_catenary", "line_of"]

#: The unknowns are accepted when every equation holds to this fraction of the span (closed forms
#: evaluated in double precision: ~1e-16; Newton stops at ~1e-15).
GROUND_SOLVE_RTOL = 1e-12
#: A support lies on the line when its height above it is below this fraction of the span.
ON_LINE_RTOL = 1e-12


def line_of(obstacle) -> tuple[float, float] | None:
    """(h, m) of the line y = h + m x bounding an obstacle whose boundary is that line (its
    ``straight_line()``) and whose admissible side is above it, else None."""
    line = obstacle.straight_line()
    if line is None:
        return None
    (px, py), (nx, ny) = line
    if not ny > 0.0:
        return None
    m = -nx / ny
    return py - m * px, m


class GroundedCatenary(Value):
    """The three-piece solution (see the module docstring); physical units.  Frozen, compared by value (a plain
    class: :mod:`eqopt.theory.record`)."""

    _fields = ("length", "weight", "h", "m", "c1", "c2", "s1", "s2")

    def __init__(self, length: float, weight: float, h: float, m: float, c1: float, c2: float, s1: float,
                 s2: float):
        self._store({"length": length, "weight": weight, "h": h, "m": m, "c1": c1, "c2": c2, "s1": s1, "s2": s2})

    @property
    def theta(self) -> float:
        return math.atan(self.m)

    @property
    def grounded_length(self) -> float:
        return self.s2 - self.s1

    @property
    def pressure(self) -> float:
        """Contact force of the line per unit length of the grounded part: w cos(theta)."""
        return self.weight * math.cos(self.theta)

    @property
    def touchdown_points(self) -> tuple[tuple[float, float], tuple[float, float]]:
        p1 = self._p1()
        ct, st = math.cos(self.theta), math.sin(self.theta)
        g = self.grounded_length
        return (float(p1[0]), float(p1[1])), (float(p1[0] + g * ct), float(p1[1] + g * st))

    def _p1(self) -> tuple[float, float]:
        u0 = self.m - self.s1 / self.c1
        return _advance(self.c1, u0, self.m)

    def evaluate(self, s):
        """(x, y, a, T) at arc lengths s (vectorised)."""
        s = np.asarray(s, dtype=float)
        m, c1, c2, s1, s2, w = self.m, self.c1, self.c2, self.s1, self.s2, self.weight
        th = self.theta
        ct, st = math.cos(th), math.sin(th)
        x1, y1 = self._p1()
        g = s2 - s1
        x = np.empty_like(s)
        y = np.empty_like(s)
        a = np.empty_like(s)
        T = np.empty_like(s)
        left, right = s < s1, s > s2
        mid = ~(left | right)
        # left hanging part, measured from the support (0, 0)
        u0 = m - s1 / c1
        u = u0 + s[left] / c1
        x[left], y[left] = _advance(c1, u0, u)
        a[left], T[left] = np.arctan(u), w * c1 * np.sqrt(1.0 + u * u)
        # grounded part
        d = s[mid] - s1
        x[mid], y[mid] = x1 + d * ct, y1 + d * st
        a[mid], T[mid] = th, w * c1 / ct + w * st * d
        # right hanging part, measured from P2
        u = m + (s[right] - s2) / c2
        dx, dy = _advance(c2, m, u)
        x[right], y[right] = x1 + g * ct + dx, y1 + g * st + dy
        a[right], T[right] = np.arctan(u), w * c2 * np.sqrt(1.0 + u * u)
        return x, y, a, T


class GroundedOutcome(Value):
    """``kind``: "grounded" (``curve`` set), "free" (the plain catenary does not reach the line),
    "on line" (both supports on the line) or "slides" (no positive-tension state); ``message`` says why.
    Frozen, compared by value."""

    _fields = ("kind", "message", "curve")

    def __init__(self, kind: str, message: str, curve: GroundedCatenary | None = None):
        self._store({"kind": kind, "message": message, "curve": curve})


def _advance(c, ua, ub):
    """Displacement of a catenary piece of parameter c between tan a = ua and ub."""
    return (c * (np.arcsinh(ub) - np.arcsinh(ua)),
            c * (np.sqrt(1.0 + ub * ub) - np.sqrt(1.0 + ua * ua)))


def _horizontal(length, x0, d1, d2):
    """c, s1, r on a horizontal line d1 below the left and d2 below the right support (d1, d2 >= 0)."""
    def parts(c):
        s1 = math.sqrt(d1 * d1 + 2.0 * c * d1)
        r = math.sqrt(d2 * d2 + 2.0 * c * d2)
        return s1, r

    def span_excess(c):
        s1, r = parts(c)
        if c == 0.0:
            return length - s1 - r - x0
        return c * math.asinh(s1 / c) + (length - s1 - r) + c * math.asinh(r / c) - x0

    # span_excess grows with c (a larger c lifts less string off the line): bracket its root
    if span_excess(0.0) >= 0.0:
        return None     # longer than the vertical drops plus the span: it folds (T -> 0)
    hi = max(x0, length)
    lo = hi
    while span_excess(lo) > 0.0:
        lo *= 0.5
    while span_excess(hi) < 0.0:
        hi *= 2.0
        if hi > 1e300:
            return None
    c = brent_root(span_excess, lo, hi, xtol=1e-300, rtol=BRENT_RTOL, maxiter=200)
    s1, r = parts(c)
    if s1 + r > length:
        return None
    return c, s1, r


def _zero_tension_length(d_low, d_high, m):
    """Length of the string (x0 = 1) when its lower touchdown carries no tension, on a line of slope m > 0
    rising toward the higher support: a vertical drop d_low, a grounded part g, and a catenary of parameter
    c = g sin cos (the tension gained along the line) up to the higher support, d_high above the line.
    None when no such state closes the span."""
    th = math.atan(m)
    ct, st = math.cos(th), math.sin(th)
    sm, am = math.sqrt(1.0 + m * m), math.asinh(m)

    def free_part(c):
        """(arc, dx) of the catenary of parameter c from the tangent line up to the height d_high."""
        f = lambda v: c * (math.sqrt(1.0 + v * v) - sm - m * (math.asinh(v) - am)) - d_high  # noqa: E731
        hi = m + 1.0
        while f(hi) < 0.0:
            hi = m + 2.0 * (hi - m)
        v = brent_root(f, m, hi, xtol=1e-15, rtol=BRENT_RTOL)
        return c * (v - m), c * (math.asinh(v) - am)

    def closure(g):
        return g * ct + free_part(g * st * ct)[1] - 1.0

    gmax = 1.0 / ct
    if closure(gmax) < 0.0:
        return None
    g = brent_root(closure, 1e-12 * gmax, gmax, xtol=1e-15, rtol=BRENT_RTOL)
    arc = free_part(g * st * ct)[0]
    return d_low + g + arc, g, arc


def _free_crosses(length, x0, y0, weight, h, m) -> bool:
    """True when the plain catenary of the string dips below the line (its lowest point relative to the
    line is where tan a = m)."""
    from .closed import CatenaryCurve
    cat = CatenaryCurve(length, x0, y0, 1.0, weight, 0.0)
    return min(cat.height_above(s, h, m) for s in (0.0, length, min(max(cat.s_v + cat.c * m, 0.0), length))) < 0.0


def grounded_catenary(length: float, span: tuple[float, float], weight: float, h: float,
                      m: float = 0.0) -> GroundedOutcome:
    """The catenary of ``length`` and ``weight`` from (0, 0) to ``span`` on the line y = h + m x."""
    x0, y0 = float(span[0]), float(span[1])
    if not (weight > 0.0 and length > math.hypot(x0, y0) and x0 > 0.0):
        raise ValueError(f"grounded_catenary needs weight > 0, x0 > 0 and length > chord, got weight={weight!r}, "
                         f"length={length!r}, span={span!r}")
    out = _unit_span(length / x0, y0 / x0, h / x0, m)
    if out.curve is None:
        return out
    c = out.curve
    return GroundedOutcome(out.kind, out.message, GroundedCatenary(length, weight, h, m, c.c1 * x0, c.c2 * x0,
                                                                   c.s1 * x0, c.s2 * x0))


def _unit_span(length, y0, h, m) -> GroundedOutcome:
    """grounded_catenary for x0 = 1 (shapes do not depend on the weight; it is set to 1 here)."""
    dA, dB = -h, y0 - h - m          # heights of the supports above the line (vertical)
    tol = ON_LINE_RTOL
    if dA < -tol or dB < -tol:
        raise ValueError(f"a support lies below the ground line y = {h:g} + {m:g} x (in units of x0)")
    dA, dB = max(dA, 0.0), max(dB, 0.0)
    if not _free_crosses(length, 1.0, y0, 1.0, h, m):
        return GroundedOutcome("free", "the hanging catenary stays above the ground line")
    if dA <= tol and dB <= tol:
        return GroundedOutcome("on line", "both supports lie on the ground line: the string's excess length "
                                          "has no smooth equilibrium on it (it folds)")
    th = math.atan(m)
    ct, st = math.cos(th), math.sin(th)
    fold = GroundedOutcome("slides", "no state with positive tension: the string is longer than it can be with "
                                     "zero tension at its lower touchdown (a vertical drop to the line, then along "
                                     "it), so the excess length would fold on the ground")
    limit = None
    if m != 0.0:
        limit = _zero_tension_length(dA if m > 0 else dB, dB if m > 0 else dA, abs(m))
        if limit is not None and length >= limit[0]:
            return fold
    start = _horizontal(length, 1.0 / ct, dA * ct, dB * ct)  # m = 0: exact; else a start, the line turned flat
    if start is None:
        if m == 0.0:
            return fold
        start = (0.1, 0.5 * dA, 0.5 * dB)
    if m == 0.0:
        c, s1, r = start
        return GroundedOutcome("grounded", "resting on the ground line",
                               GroundedCatenary(length, 1.0, h, m, c, c, s1, length - r))
    from scipy.optimize import root   # the inclined line only (~0.2 s to import: not on the level seabed's path)
    ra, rb = math.sqrt(dA), math.sqrt(dB)

    def residual(v):
        c1, s1, r = math.exp(v[0]), v[1], v[2]
        g = length - s1 - r
        c2 = max(c1 + g * st * ct, 1e-300)
        xl, yl = _advance(c1, m - s1 / c1, m)
        xr, yr = _advance(c2, m, m + r / c2)
        hl, hr = m * xl - yl, yr - m * xr      # heights of A and B above the tangent line, >= 0 for s1, r >= 0
        return np.array([math.sqrt(max(hl, 0.0)) - ra, math.sqrt(max(hr, 0.0)) - rb, xl + g * ct + xr - 1.0])

    starts = [np.array([math.log(start[0]), start[1], start[2]])]
    if limit is not None:       # near the zero-tension limit: start from it (the lower end just taut)
        _, g_l, arc = limit
        c_high = g_l * abs(st) * ct
        starts.append(np.array([math.log(0.05 * c_high), dA, arc]) if m > 0 else
                      np.array([math.log(1.05 * c_high), arc, dB]))
    for v0 in starts:
        sol = root(residual, v0, method="hybr", options={"xtol": 1e-15})
        if float(np.max(np.abs(residual(sol.x)))) <= GROUND_SOLVE_RTOL:
            break
    c1, s1, r = math.exp(sol.x[0]), float(sol.x[1]), float(sol.x[2])
    g = length - s1 - r
    c2 = c1 + g * st * ct
    res = float(np.max(np.abs(residual(sol.x))))
    if not (res <= GROUND_SOLVE_RTOL and s1 >= -tol and r >= -tol and g > 0.0 and c2 > 0.0):
        return GroundedOutcome("not converged", f"Newton on the touchdowns did not converge ({sol.message.strip()} "
                                                f"residual {res:.1e}, grounded length {g:.3g} x0, c2 {c2:.3g} x0)")
    return GroundedOutcome("grounded", "resting on the ground line",
                           GroundedCatenary(length, 1.0, h, m, c1, c2, max(s1, 0.0), length - max(r, 0.0)))
