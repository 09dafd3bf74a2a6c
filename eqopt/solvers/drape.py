"""The continuum draped catenary on one disk: a start for the fine Newton that needs no coarse solve.

A string of uniform weight q per length with one frictionless disk in contact lies as catenary - arc -
catenary.  The contact force is normal, so along the whole string dT/ds = q sin(alpha) and T = q (y + a) with
one constant a; each free piece is a catenary tangent to the disk where it leaves it.  With the arc's end
angles theta1, theta2 (polar angles about the centre) and the free lengths s1, s2 the five equations

    left catenary from the tangency at theta1, followed back by s1, ends at the left support   (x, y)
    right catenary from the tangency at theta2, followed on by s2, ends at the right support   (x, y)
    s1 + R |theta1 - theta2| + s2 = L

fix (a, theta1, theta2, s1, s2); a small damped Newton (:func:`_newton`, closed-form Jacobian) solves them from the free catenary's crossings of the disk
(5-8 damped Newton steps on closed forms, about a millisecond).  The arc is traversed clockwise over the top of
the disk (the disk lifts the string: its centre lies below the free catenary) or anticlockwise under it
(the disk pushes the string down).  On the arc the pressure is p = T / R + q sin(theta) >= 0.

:func:`drape_start` lays the N nodes on that curve at their arc lengths, the tensions at the link midpoints
and the nodes on the arc as the active obstacle rows: O(1/N^2) from the discrete equilibrium, so the
coarse-to-fine route's Newton (:func:`eqopt.solvers.multilevel.coarse_to_fine`) converges from it in a few
iterations at any N, where the route otherwise solved a coarser level by IPOPT (90 iterations at N = 100).
Only a start: the Newton decides, and any doubt (a load that is not uniform gravity, more than one obstacle,
a curve that leaves the disk's outside, negative tension or pressure) returns None and the caller goes on
as before.  :func:`drape` is also the high-accuracy reference of the disk's reactions (tests, studies).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Drape", "drape", "drape_start", "DRAPE_RTOL"]

#: the continuum equations' residual (units x0) accepted as solved: far below the O(l^2) discretisation
#: error the start carries anyway (l^2 = 2e-6 at N = 1000), and above the closed forms' round-off floor (~1e-15)
DRAPE_RTOL = 1e-10
#: a free piece may come this close (units x0) inside the disk and still count as outside (round-off of the
#: closed forms near the tangency, where the catenary and the circle agree to second order)
_OUTSIDE_ATOL = 1e-9
#: samples per free piece for the outside / positive-tension checks (the pieces are single catenary arcs)
_SAMPLES = 400


@dataclass(frozen=True)
class Drape:
    """A solved continuum drape in the problem's units (lengths by x0, forces by q x0, q = weight / length)."""

    q: float
    a: float
    theta1: float
    theta2: float
    s1: float
    s2: float
    center: tuple[float, float]
    radius: float
    turn: float           # -1: clockwise over the top of the disk; +1: anticlockwise under it
    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def arc(self) -> float:
        return self.radius * abs(self.theta1 - self.theta2)

    @property
    def length(self) -> float:
        return self.s1 + self.arc + self.s2

    @property
    def touchdowns(self) -> tuple[float, float]:
        """The arc lengths where the string meets and leaves the disk."""
        return self.s1, self.s1 + self.arc

    def tangency(self, theta: float) -> tuple[float, float, float, float]:
        """(x, y, H, V) at polar angle ``theta`` on the disk, moving along the string."""
        (cx, cy), R, e = self.center, self.radius, self.turn
        x, y = cx + R * math.cos(theta), cy + R * math.sin(theta)
        T = self.q * (y + self.a)
        return x, y, -e * T * math.sin(theta), e * T * math.cos(theta)

    def points(self, s) -> tuple[np.ndarray, np.ndarray]:
        """Positions (x, y) at arc lengths ``s`` from the left support."""
        s = np.asarray(s, dtype=float)
        q, (cx, cy), R = self.q, self.center, self.radius
        x1, y1, H1, V1 = self.tangency(self.theta1)
        x2, y2, H2, V2 = self.tangency(self.theta2)
        b1, b2 = self.touchdowns
        x, y = np.empty_like(s), np.empty_like(s)
        m = s < b1
        V = V1 - q * (b1 - s[m])
        x[m] = x1 - H1 / q * (math.asinh(V1 / H1) - np.arcsinh(V / H1))
        y[m] = y1 - H1 / q * (math.hypot(1.0, V1 / H1) - np.hypot(1.0, V / H1))
        m2 = s > b2
        V = V2 + q * (s[m2] - b2)
        x[m2] = x2 + H2 / q * (np.arcsinh(V / H2) - math.asinh(V2 / H2))
        y[m2] = y2 + H2 / q * (np.hypot(1.0, V / H2) - math.hypot(1.0, V2 / H2))
        on = ~(m | m2)
        th = self.theta1 + self.turn * (s[on] - b1) / R
        x[on], y[on] = cx + R * np.cos(th), cy + R * np.sin(th)
        return x, y

    def tension(self, s) -> np.ndarray:
        return self.q * (self.points(s)[1] + self.a)

    def energy(self, samples: int = 4001) -> float:
        """The potential energy q * integral of y ds (Simpson's rule over the whole string; the kinks of the
        curvature at the touchdowns leave ~1e-13)."""
        s = np.linspace(0.0, self.length, samples | 1)
        y = self.points(s)[1]
        h = s[1] - s[0]
        return float(self.q * h / 3.0 * (y[0] + y[-1] + 4.0 * np.sum(y[1:-1:2]) + 2.0 * np.sum(y[2:-1:2])))

    def reactions(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The forces the supports exert on the string (left, right), as :attr:`Equilibrium.reactions` reports."""
        q = self.q
        _x1, _y1, H1, V1 = self.tangency(self.theta1)
        _x2, _y2, H2, V2 = self.tangency(self.theta2)
        return (-H1, -(V1 - q * self.s1)), (H2, V2 + q * self.s2)

    def residual(self) -> np.ndarray:
        x, y = self.points(np.array([0.0, self.length]))
        return np.array([x[0] - self.start[0], y[0] - self.start[1], x[1] - self.end[0], y[1] - self.end[1]])

    def valid(self, length: float) -> bool:
        """Every condition of a drape: lengths and arc positive, H > 0 at both tangencies, T > 0 along the
        string, pressure >= 0 on the arc, free pieces outside the disk, equations solved."""
        (cx, cy), R, q = self.center, self.radius, self.q
        if not (self.s1 > 0.0 and self.s2 > 0.0 and 0.0 < abs(self.theta1 - self.theta2) < 2.0 * math.pi):
            return False
        if self.turn * (self.theta2 - self.theta1) <= 0.0:
            return False
        if self.tangency(self.theta1)[2] <= 0.0 or self.tangency(self.theta2)[2] <= 0.0:
            return False
        if abs(self.length - length) > DRAPE_RTOL or np.max(np.abs(self.residual())) > DRAPE_RTOL:
            return False
        s = np.concatenate([np.linspace(0.0, self.s1, _SAMPLES), np.linspace(self.s1 + self.arc, length, _SAMPLES)])
        x, y = self.points(s)
        if np.any(np.hypot(x - cx, y - cy) - R < -_OUTSIDE_ATOL) or np.any(y + self.a <= 0.0):
            return False
        th = np.linspace(self.theta1, self.theta2, _SAMPLES)
        return bool(np.all(q * (cy + R * np.sin(th) + self.a) / R + q * np.sin(th) >= 0.0))


def _free_catenary(q: float, length: float, end: np.ndarray):
    """The free catenary from (0, 0) to ``end``: (x(s), y(s) function, a) with T = q (y + a)."""
    from ..theory.bracket import brent_root
    x0, y0 = float(end[0]), float(end[1])
    ratio = math.sqrt(length * length - y0 * y0) / x0
    hi = 1.0
    while math.sinh(hi) / hi < ratio:
        hi *= 2.0
    z = brent_root(lambda z: math.sinh(z) / z - ratio, 1e-12, hi, xtol=1e-15)
    c = x0 / (2.0 * z)
    s_v = -c * math.sinh(math.atanh(y0 / length) - z)        # the vertex's arc length from the left support

    def at(s):
        r = (np.asarray(s, dtype=float) - s_v) / c
        return c * (np.arcsinh(r) - math.asinh(-s_v / c)), c * (np.hypot(1.0, r) - math.hypot(1.0, s_v / c))
    T_a = q * c * math.hypot(1.0, s_v / c)
    return at, T_a / q


def drape(q: float, length: float, end, center, radius: float, turn: float | None = None) -> Drape | None:
    """The drape of a string of weight ``q`` per length and ``length`` from (0, 0) to ``end`` on the disk
    (``center``, ``radius``), or None (the free catenary clears the disk, or no valid drape was found).  Both
    sides are tried (``turn`` -1 over the top, +1 under), each from every arc of :data:`_ARC_GUESSES`; of the
    valid drapes the one of least potential energy, None when two tie (:data:`_TIE_ATOL`)."""
    end = np.asarray(end, dtype=float)
    cx, cy = map(float, center)
    R = float(radius)
    at, a0 = _free_catenary(q, length, end)
    s = np.linspace(0.0, length, 2001)
    x, y = at(s)
    if not np.any(np.hypot(x - cx, y - cy) < R) or math.hypot(cx, cy) <= R \
            or math.hypot(end[0] - cx, end[1] - cy) <= R:
        return None            # no contact, or a support inside the disk

    def make(v, e):
        return Drape(q, float(v[0]), float(v[1]), float(v[2]), float(v[3]), float(v[4]), (cx, cy), R, e,
                     (0.0, 0.0), (float(end[0]), float(end[1])))

    def eqs(v, e):
        return _equations(q, length, ex, ey, cx, cy, R, e, *v.tolist())

    ex, ey = float(end[0]), float(end[1])
    found = []
    for e in ((-1.0, 1.0) if turn is None else (float(turn),)):
        for mid, half in _ARC_GUESSES:
            top = -e * math.pi / 2.0 + mid                  # the disk's top (over) or bottom (under), leaning
            t1, t2 = top - e * half, top + e * half          # the arc runs from t1 to t2 in the turn's sense
            p1 = np.array([cx + R * math.cos(t1), cy + R * math.sin(t1)])
            p2 = np.array([cx + R * math.cos(t2), cy + R * math.sin(t2)])
            d1, d2 = math.hypot(*p1), math.hypot(*(end - p2))
            free = length - R * 2.0 * half
            if free <= 0.0:
                continue
            guess = np.array([a0, t1, t2, free * d1 / (d1 + d2), free * d2 / (d1 + d2)])
            with np.errstate(all="ignore"):
                v, ok = _newton(lambda v: eqs(v, e), guess)
                dr = make(v, e)
                if ok and all(max(abs(dr.s1 - o.s1), abs(dr.s2 - o.s2)) > _SAME_ATOL for _E, o in found) \
                        and dr.valid(length):
                    found.append((dr.energy(), dr))
    if not found:
        return None
    found.sort(key=lambda item: item[0])
    if len(found) > 1 and found[1][0] - found[0][0] <= _TIE_ATOL * q * length:
        return None     # two drapes of one energy (mirror images on a centred disk): no choice to make here
    return found[0][1]


#: two solved drapes are one when their free lengths agree to this (units x0; Newton solves them to ~1e-12)
_SAME_ATOL = 1e-8
#: two drapes whose energies agree to this (units q L x0; Simpson's rule on 4000 intervals is exact to ~1e-13)
#: are a tie: on a centred disk the symmetric drape is unstable and the string slides off to either side,
#: two mirror drapes of equal energy; which one a solve returns is round-off's choice, not the drape's
_TIE_ATOL = 1e-9
#: (offset of the arc's middle from the disk's top or bottom, half-angle) of the starts Newton is tried from
#: (rad): a short arc near the top / bottom first, then wider and leaning ones
_ARC_GUESSES = ((0.0, 0.3), (0.0, 0.6), (0.3, 0.4), (-0.3, 0.4), (0.0, 1.0), (0.6, 0.6), (-0.6, 0.6))


def _newton(f, v: np.ndarray) -> tuple[np.ndarray, bool]:
    """Damped Newton on the five drape equations ``f(v) -> (F, J) | None`` (None: outside the domain, where the
    line search shortens the step); (v, converged).  (scipy.optimize's hybrd would do, but importing it costs
    ~0.3 s, more than a disk solve at N = 10^3.)"""
    out = f(v)
    if out is None:
        return v, False
    F, J = np.asarray(out[0]), np.asarray(out[1])
    for _ in range(_NEWTON_ITER):
        norm = float(np.max(np.abs(F)))
        if norm <= _NEWTON_RTOL:
            return v, True
        try:
            step = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return v, False
        t = 1.0
        while t > _MIN_DAMPING:
            w = v + t * step
            got = f(w)
            if got is not None and float(np.max(np.abs(got[0]))) < norm:
                v, F, J = w, np.asarray(got[0]), np.asarray(got[1])
                break
            t *= 0.5
        else:
            return v, False
    return v, float(np.max(np.abs(F))) <= _NEWTON_RTOL


#: Newton iterations for the drape (quadratic from a start inside the basin: 5-8 measured; more means the start
#: is outside it)
_NEWTON_ITER = 15
#: converged: the equations' residual (units x0), a hundredth of DRAPE_RTOL (the check's margin)
_NEWTON_RTOL = 1e-2 * DRAPE_RTOL
#: the line search halves the step down to this fraction, then gives up (the start is outside the basin: a
#: failing start then costs ~100 evaluations, not ~600)
_MIN_DAMPING = 1.0 / 64.0


def _equations(q, length, ex, ey, cx, cy, R, e, a, t1, t2, s1, s2):
    """The five drape equations (see the module docstring) and their Jacobian in (a, theta1, theta2, s1, s2),
    in scalar arithmetic (Newton calls them ~10 times a start; numpy's small arrays cost 10x).  Each free piece
    from its tangency (x_t, y_t; H, V; T = q (y_t + a) = |(H, V)|) to its support, followed by s in the sense
    sgn (-1: back to the left support), ends at x_t + H / q (asinh(Ve / H) - asinh(V / H)) and
    |(H, Ve)| / q - a, Ve = V + sgn q s.  None where a horizontal force or a free length is not positive."""
    F = [0.0] * 5
    J = [[0.0] * 5 for _ in range(5)]
    for row, col, th, sgn, sl in ((0, 1, t1, -1.0, s1), (2, 2, t2, 1.0, s2)):
        c, s = math.cos(th), math.sin(th)
        T = q * (cy + R * s + a)
        H, V = -e * T * s, e * T * c
        if H <= 0.0 or sl <= 0.0:
            return None
        Ve = V + sgn * q * sl
        S = math.hypot(H, Ve)
        A = math.asinh(Ve / H) - math.asinh(V / H)
        F[row] = cx + R * c + H / q * A
        F[row + 1] = S / q - a
        T_th = q * R * c
        # d(H, V) / d(a, theta); Ve moves with V and with s
        dH = (-e * q * s, -e * (T_th * s + T * c))
        dV = (e * q * c, e * (T_th * c - T * s))
        for k, (h, v, dx) in enumerate(((dH[0], dV[0], 0.0), (dH[1], dV[1], -R * s))):
            j = 0 if k == 0 else col
            J[row][j] = dx + h * A / q + (v * H - Ve * h) / (q * S) - (v * H - V * h) / (q * T)
            J[row + 1][j] = (H * h + Ve * v) / (q * S) - (1.0 if k == 0 else 0.0)
        J[row][col + 2] = sgn * H / S            # d/ds: dVe = sgn q ds
        J[row + 1][col + 2] = sgn * Ve / S
    F[2] -= ex
    F[3] -= ey
    F[4] = s1 + s2 + R * abs(t1 - t2) - length
    sign = 1.0 if t1 >= t2 else -1.0
    J[4] = [0.0, R * sign, -R * sign, 1.0, 1.0]
    return F, J


def drape_start(problem) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(nodes, link tensions, obstacle rows) of the continuum drape at ``problem``'s N, in its units, or None
    when the problem is not uniform gravity on exactly one disk (with inextensible links, no points or user
    rows) or no valid drape exists (see the module docstring)."""
    from ..constraints.obstacles import Disk
    sc = problem.scene
    if problem.ea is not None or problem.rows or problem.points or len(problem.obstacles) != 1:
        return None
    ob = problem.obstacles[0]
    W = np.asarray(problem.model.link_weight, dtype=float)
    if not isinstance(ob, Disk) or not all(t.is_dead for t in problem.model.terms) or not sc.load.is_dead \
            or W.size != problem.N or W[0] <= 0.0 or np.ptp(W) > 1e-12 * W[0]:
        return None
    q, N = float(W[0]) / problem.l, problem.N
    dr = drape(q, problem.length, problem.end, ob.center, ob.radius)
    if dr is None:
        return None
    s = np.arange(N + 1) * problem.l
    x, y = dr.points(s)
    nodes = np.column_stack([x, y])
    nodes[0], nodes[-1] = problem.start, problem.end
    T = dr.tension(0.5 * (s[:-1] + s[1:]))
    b1, b2 = dr.touchdowns
    # the discrete run: the nodes nearest the touchdowns and all between (a run's end node carries the
    # touchdown within its half links; measured at N = 10^3 ... 10^5, each end node is the nearest one, where
    # the nodes strictly inside the arc missed one at N >= 10^4 and cost the Newton a second round)
    on = np.arange(max(int(np.floor(b1 / problem.l + 0.5)), 1), min(int(np.floor(b2 / problem.l + 0.5)), N - 1) + 1)
    th = np.arctan2(y[on] - ob.center[1], x[on] - ob.center[0])
    force = (T[np.minimum(on, N - 1)] / ob.radius + q * np.sin(th)) * problem.l   # pressure x the node's share
    rows = np.column_stack([on, np.zeros(on.size), force]).astype(float)
    return nodes, T, rows
