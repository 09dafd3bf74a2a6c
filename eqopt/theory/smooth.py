r"""Reference smooth solver of the paper's boundary value problem (eqs. 2-8).

    dalpha/ds = f_n(alpha, s)/T,   dT/ds = f_t(alpha, s),   dx/ds = cos alpha,   dy/ds = sin alpha,
    x(0) = y(0) = 0,   x(L) = x0,   y(L) = y0,

for any eqopt Load, including non-uniform weight g(s) (then the ODE is s-dependent).

Method: two-sided shooting to the midpoint on the unknowns alpha(0), T(0), alpha(L), T(L)
(T = sign * exp(u), so the sign of the tension cannot flip during the Newton iteration),
integrated with DOP853 at rtol = ``SHOOT_RTOL``, solved with MINPACK's hybrid method.  Initial guesses come from
the closed-form catenary of a uniform weight ``gamma`` (exact at t = 0) and a homotopy in
t in [0, 1] along the load path (1 - t) Gravity(gamma) + t load, with step halving.
``gamma = f_n(alpha_0)/cos(alpha_0)`` (averaged over s for non-uniform weight) makes the
start problem curve like the target at the chord direction alpha_0, where Lemma 1 says
every admissible solution has its tangent.  For the paper's pairs this path moves the
load ratio monotonically from 0 (sag) or from +-infinity (arch) to the target value, so
it stays inside the family that exists at the target.

Honest statuses: a converged solution with T <= 0 somewhere is NONPOSITIVE_TENSION, one
whose curve crosses itself is SELF_INTERSECTING; failure to converge is NOT_CONVERGED with
what the theory predicts in the message.  ``throw=True`` raises ``SmoothSolveError``
instead of returning a non-SOLVED status.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, root

from ..loads import Gravity, Load
from ..scene import Scene

__all__ = ["SolveStatus", "SmoothSolution", "SmoothSolveError", "smooth_solution", "Branch",
           "SHOOT_RTOL", "BVP_RESIDUAL_TOL", "TENSION_FLOOR"]

#: Integrator relative tolerance: the closed-form checks ask for 1e-8 relative; DOP853 at
#: 1e-12 leaves integration errors ~1e-11 that the Newton shooting does not amplify much
#: for the well-conditioned (taut) cases the reference solver is used for.
SHOOT_RTOL = 1e-12
#: Absolute integrator tolerance, relative to the length scale L (and T scale).
SHOOT_ATOL_REL = 1e-14
#: Boundary residual |r(L) - (x0, y0)| / L below which the shooting counts as converged.
BVP_RESIDUAL_TOL = 1e-10
#: min T below TENSION_FLOOR * (load scale * L) counts as non-positive tension: the ODE
#: alpha' = f_n/T is singular there, and a converged shot that close to 0 is a kink limit.
TENSION_FLOOR = 1e-9
#: A shot stops when |T| falls below this fraction of |T(0)| (the ODE becomes stiff near
#: T = 0 and the integrator would crawl); such a shot counts as failed.
SHOOT_T_STOP = 1e-7
#: A shot stops when alpha has turned by more than this (radians): two full turns.
MAX_TURNING = 4.0 * math.pi
#: During one shooting solve T(0) may change by at most this factor in the log, alpha(0) by
#: at most pi; beyond that the Newton iterate has left the basin (and would integrate
#: absurdly stiff or spiralling curves).
MAX_LOG_T_CHANGE = 8.0
#: Largest accepted change of alpha(0) in one homotopy step (radians): a bigger jump means
#: the shooting switched to another branch (e.g. a looped one), so the step is halved.
MAX_BRANCH_JUMP = 0.3
#: First homotopy step (fraction of the load path).
FIRST_HOMOTOPY_STEP = 0.25
#: Smallest homotopy step before giving up.
MIN_HOMOTOPY_STEP = 1.0 / 256
#: Points on which the converged curve is checked for self-intersection and T > 0.
CHECK_POINTS = 1201


class SolveStatus(str, Enum):
    SOLVED = "solved"
    SELF_INTERSECTING = "self-intersecting"
    NONPOSITIVE_TENSION = "non-positive tension"
    NOT_CONVERGED = "not converged"


class Branch(str, Enum):
    SAG = "sag"
    ARCH = "arch"
    AUTO = "auto"


class SmoothSolveError(RuntimeError):
    """Raised by ``smooth_solution(..., throw=True)`` for any status but SOLVED."""

    def __init__(self, solution: "SmoothSolution"):
        self.solution = solution
        super().__init__(f"{solution.status.value}: {solution.message}")


@dataclass(frozen=True)
class SmoothSolution:
    """Result of :func:`smooth_solution`.  Arrays are sampled at ``s`` (CHECK_POINTS points).

    ``sag`` is the largest perpendicular distance of the curve below the chord line
    (from (0,0) to (x0,y0)), ``rise`` the largest distance above it; for y0 = 0 they are
    -min y and max y.  ``evaluate(s)`` returns (x, y, alpha, T) at any s in [0, L]
    (dense output of the integrator); it is None when nothing converged.
    """

    status: SolveStatus
    message: str
    branch: Branch
    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    alpha: np.ndarray
    T: np.ndarray
    sag: float
    rise: float
    end_slopes: tuple[float, float]
    end_tensions: tuple[float, float]
    min_tension: float
    residual: float
    homotopy_steps: int
    evaluate: Callable | None = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED

    @property
    def nodes(self) -> np.ndarray:
        """(n, 2) array of the sampled curve."""
        return np.column_stack([self.x, self.y])


# ---------------------------------------------------------------------------
def _catenary_start(length, x0, y0, gamma, sigma):
    """alpha(0), T(0), alpha(L), T(L) of the exact catenary of Gravity(gamma) on branch sigma (+1 sag, -1 arch).

    Sag over (x0, yy): sqrt(L^2 - yy^2) = 2 a sinh(z), z = x0/(2a), tanh(u) = yy/L,
    slope at 0: sinh(u - z), tension at 0: |gamma| a cosh(u - z).  The arch is the mirror
    y -> -y of the sag over (x0, -y0); its tension carries the sign gamma * sigma.
    """
    yy = y0 if sigma > 0 else -y0
    ratio = math.sqrt(length * length - yy * yy) / x0
    f = lambda z: math.sinh(z) / z - ratio  # noqa: E731
    hi = 1.0
    while f(hi) < 0:
        hi *= 2.0
    z = brentq(f, 1e-12, hi, xtol=1e-15)
    a = x0 / (2.0 * z)
    u = math.atanh(yy / length)
    alpha0 = sigma * math.atan(math.sinh(u - z))
    t0 = gamma * sigma * a * math.cosh(u - z)
    alpha1 = sigma * math.atan(math.sinh(u + z))
    t1 = gamma * sigma * a * math.cosh(u + z)
    return alpha0, t0, alpha1, t1


class _Problem:
    """RHS of the ODE for one load (coefficients unpacked for speed)."""

    def __init__(self, load: Load, length: float):
        self.length = length
        self.g, self.p, self.P, self.h = load.g, load.p, load.p + load.w, load.h
        self.weights = load.weights
        self.load = load
        self.t_scale = load.scale * length  # tension scale g L

    def g_at(self, s):
        if not self.weights:
            return self.g
        return float(self.load.weight_density(s / self.length))

    def rhs(self, s, u):
        a, t = u[0], u[1]
        c, sn = math.cos(a), math.sin(a)
        g = self.g_at(s)
        fn = g * c + self.P * c * abs(c) + self.h
        ft = g * sn + self.p * abs(c) * sn
        return (fn / t, ft, c, sn)

    def integrate(self, alpha0, t0, dense=False, s_span=None, xy0=(0.0, 0.0)):
        """Integrate from s_span[0] (default 0) with alpha, T = alpha0, t0 at the point xy0."""
        scale = max(abs(t0), self.t_scale)
        floor = SHOOT_T_STOP * self.t_scale * (1.0 if t0 > 0 else -1.0)

        def t_zero(s, u):  # T about to vanish: alpha' = f_n/T turns stiff, the shot is lost
            return u[1] - floor

        def spiral(s, u):  # turned more than MAX_TURNING: a spiral, self-intersecting anyway
            return MAX_TURNING - abs(u[0] - alpha0)

        t_zero.terminal = True
        spiral.terminal = True
        atol = np.array([SHOOT_ATOL_REL, SHOOT_ATOL_REL * scale, SHOOT_ATOL_REL * self.length,
                         SHOOT_ATOL_REL * self.length])
        span = (0.0, self.length) if s_span is None else s_span
        return solve_ivp(self.rhs, span, (alpha0, t0, xy0[0], xy0[1]), method="DOP853",
                         rtol=SHOOT_RTOL, atol=atol, events=(t_zero, spiral), dense_output=dense)


def _shoot(problem: _Problem, x0, y0, guess):
    """Two-sided shooting to the midpoint s = L/2.

    Unknowns alpha(0), log|T(0)|, alpha(L), log|T(L)| (tension signs fixed by the guess);
    equations: continuity of alpha, T, x, y at L/2 between the forward pass from (0, 0)
    and the backward pass from (x0, y0).  Matching in the middle keeps the conditioning
    good when the tension is small at one end.  Returns (alpha(0), T(0), alpha(L), T(L),
    residual) or None.
    """
    a0, t0, a1, t1 = guess
    sign0 = 1.0 if t0 > 0 else -1.0
    sign1 = 1.0 if t1 > 0 else -1.0
    length = problem.length
    half = 0.5 * length
    tsc = problem.t_scale
    ref = np.array([a0, math.log(abs(t0)), a1, math.log(abs(t1))])

    def resid(v):
        if not (np.all(np.isfinite(v)) and abs(v[1] - ref[1]) < MAX_LOG_T_CHANGE
                and abs(v[3] - ref[3]) < MAX_LOG_T_CHANGE and abs(v[0] - ref[0]) < math.pi
                and abs(v[2] - ref[2]) < math.pi):
            return np.full(4, 10.0)  # far outside the basin: do not integrate
        fw = problem.integrate(v[0], sign0 * math.exp(v[1]), s_span=(0.0, half))
        bw = problem.integrate(v[2], sign1 * math.exp(v[3]), s_span=(length, half), xy0=(x0, y0))
        if fw.status != 0 or bw.status != 0:
            lost = (half - fw.t[-1]) + (bw.t[-1] - half)
            return np.full(4, 1.0 + lost / length)
        d = fw.y[:, -1] - bw.y[:, -1]
        return np.array([d[0], d[1] / tsc, d[2] / length, d[3] / length])

    try:
        out = root(resid, ref, method="hybr", options={"xtol": 1e-14, "maxfev": 200})
    except (ValueError, OverflowError, FloatingPointError):
        return None
    if not np.all(np.isfinite(out.x)):
        return None
    res = float(np.max(np.abs(resid(out.x))))
    if res > BVP_RESIDUAL_TOL:
        return None
    v = out.x
    return float(v[0]), sign0 * math.exp(v[1]), float(v[2]), sign1 * math.exp(v[3]), res


def _mean_fn(load: Load, alpha, length) -> float:
    if load.is_slope_only:
        return float(load.f_n(alpha))
    sig = np.linspace(0.0, 1.0, 201)
    return float(np.mean(load.f_n(np.full(sig.shape, alpha), sigma=sig)))


def _segments_intersect(xy: np.ndarray) -> bool:
    """True if two non-adjacent segments of the polyline xy (n, 2) properly cross or touch."""
    p = xy[:-1]
    q = xy[1:]
    n = p.shape[0]
    lo = np.minimum(p, q)
    hi = np.maximum(p, q)
    for i in range(n - 2):
        j = np.arange(i + 2, n)
        if i == 0 and np.allclose(xy[0], xy[-1]):
            j = j[:-1]
        box = (lo[j, 0] <= hi[i, 0]) & (hi[j, 0] >= lo[i, 0]) & (lo[j, 1] <= hi[i, 1]) & (hi[j, 1] >= lo[i, 1])
        j = j[box]
        if j.size == 0:
            continue
        a, b = p[i], q[i]
        c, d = p[j], q[j]

        def orient(u, v, w):
            return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

        o1 = orient(a, b, c)
        o2 = orient(a, b, d)
        o3 = orient(c, d, a)
        o4 = orient(c, d, b)
        if np.any((o1 * o2 <= 0) & (o3 * o4 <= 0)):
            return True
    return False


def _empty(status, message, branch, steps):
    e = np.empty(0)
    nan = math.nan
    return SmoothSolution(status, message, branch, e, e, e, e, e, nan, nan, (nan, nan), (nan, nan), nan, nan,
                          steps)


def _theory_hint(scene: Scene) -> str:
    load = scene.load
    if not load.is_slope_only:
        return ""
    from .roots import critical_length  # local import: roots is light, avoids a cycle at import
    lc = critical_length(load, scene.span)
    if math.isfinite(lc) and scene.length > lc:
        return (f" Theorem 1 predicts no smooth non-self-intersecting solution: L = {scene.length:g} > "
                f"critical length {lc:.6g}.")
    return ""


def smooth_solution(scene: Scene, *, branch: str | Branch = "auto", throw: bool = False,
                    initial: tuple[float, float] | None = None) -> SmoothSolution:
    """Solve the paper's BVP for ``scene`` (length, span, load) by homotopy + shooting.

    Parameters
    ----------
    branch : "sag", "arch" or "auto"
        Which family to start from: "sag" curves like a hanging chain (convex from below),
        "arch" like an arch; "auto" picks the one whose curvature f_n(alpha_0)/T has the
        right sign for T > 0 at the chord direction alpha_0 (paper eq. 9).
    throw : bool
        Raise :class:`SmoothSolveError` instead of returning a non-SOLVED status.
    initial : (alpha(0), T(0), alpha(L), T(L)), optional
        Skip the homotopy and shoot from this guess.
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"smooth_solution needs an eqopt Scene, got {scene!r}")
    br = Branch(branch)
    length, x0, y0 = scene.length, scene.x0, scene.y0
    load = scene.load
    a_chord = scene.boundary_slope
    fn0 = _mean_fn(load, a_chord, length)
    scale = load.scale
    steps = 0
    if br is Branch.AUTO:
        if abs(fn0) <= 1e-12 * scale:
            sol = _empty(SolveStatus.NOT_CONVERGED, "the chord direction is a critical slope (f_n(alpha_0) = 0): "
                         "only the straight critical solution passes through it, and L exceeds the chord."
                         + _theory_hint(scene), br, 0)
            if throw:
                raise SmoothSolveError(sol)
            return sol
        sigma = 1.0 if fn0 > 0 else -1.0
    else:
        sigma = 1.0 if br is Branch.SAG else -1.0
    used = Branch.SAG if sigma > 0 else Branch.ARCH

    target = _Problem(load, length)
    if initial is not None:
        shot = _shoot(target, x0, y0, tuple(float(v) for v in initial))
    else:
        gamma = fn0 / math.cos(a_chord) if abs(fn0) > 1e-12 * scale else scale
        start = Gravity(gamma)
        guess = _catenary_start(length, x0, y0, gamma, sigma)
        t_done, dt = 0.0, FIRST_HOMOTOPY_STEP
        shot = None
        prev = guess
        while True:
            t_try = min(1.0, t_done + dt)
            lt = (1.0 - t_try) * start + t_try * load if t_try < 1.0 else load
            steps += 1
            shot_try = _shoot(_Problem(lt, length), x0, y0, prev)
            if shot_try is not None and (abs(shot_try[0] - prev[0]) > MAX_BRANCH_JUMP
                                         or abs(shot_try[2] - prev[2]) > MAX_BRANCH_JUMP):
                shot_try = None  # jumped to another branch
            if shot_try is not None:
                t_done, prev = t_try, shot_try[:4]
                if t_done >= 1.0:
                    shot = shot_try
                    break
                dt = min(2.0 * dt, FIRST_HOMOTOPY_STEP)
            else:
                dt *= 0.5
                if dt < MIN_HOMOTOPY_STEP:
                    break
        if shot is None:
            sol = _empty(SolveStatus.NOT_CONVERGED,
                         f"the {used.value} family could not be continued to the target load "
                         f"(reached t = {t_done:.4g} of the homotopy from Gravity({gamma:.4g}))."
                         + _theory_hint(scene), used, steps)
            if throw:
                raise SmoothSolveError(sol)
            return sol
    if shot is None:
        sol = _empty(SolveStatus.NOT_CONVERGED, "shooting from the given initial guess did not converge."
                     + _theory_hint(scene), used, steps)
        if throw:
            raise SmoothSolveError(sol)
        return sol
    alpha0, t0, _, _, res = shot
    ivp = target.integrate(alpha0, t0, dense=True)
    s = np.union1d(np.linspace(0.0, length, CHECK_POINTS), ivp.t)
    a, t, x, y = ivp.sol(s)
    dense = ivp.sol

    def evaluate(ss, _f=dense):
        aa, tt, xx, yy = _f(np.asarray(ss, dtype=float))
        return xx, yy, aa, tt

    chord = math.hypot(x0, y0)
    ex, ey = x0 / chord, y0 / chord
    depth = x * ey - y * ex  # distance below the chord line (normal (ey, -ex))
    min_t = float(np.min(t))
    status, message = SolveStatus.SOLVED, "smooth, tension-positive, non-self-intersecting solution"
    if min_t <= TENSION_FLOOR * scale * length:
        status = SolveStatus.NONPOSITIVE_TENSION
        message = (f"the converged curve has min T = {min_t:.3g} <= 0: a string cannot carry compression."
                   + _theory_hint(scene))
    elif _segments_intersect(np.column_stack([x, y])):
        status = SolveStatus.SELF_INTERSECTING
        message = "the converged curve crosses itself: physically inadmissible." + _theory_hint(scene)
    sol = SmoothSolution(status, message, used, s, x, y, a, t, float(np.max(depth)), float(np.max(-depth)),
                         (float(a[0]), float(a[-1])), (float(t[0]), float(t[-1])), min_t, res, steps, evaluate)
    if throw and status is not SolveStatus.SOLVED:
        raise SmoothSolveError(sol)
    return sol
