r"""Reference smooth solver of the paper's boundary value problem (eqs. 2-8).

    dalpha/ds = f_n(alpha, s)/T,   dT/ds = f_t(alpha, s),   dx/ds = cos alpha,   dy/ds = sin alpha,
    x(0) = y(0) = 0,   x(L) = x0,   y(L) = y0,

for any eqopt load exposing ``f_n(alpha, sigma)``, ``f_t(alpha, sigma)``, ``is_slope_only`` and
``scale`` (sigma = s/L; non-uniform weight makes the ODE s-dependent).

Engines, fastest first:

1. **Closed forms** (eqopt.theory.closed) when f_n, f_t are exactly a classical combination with
   one: the catenary shape of g - w (including gravity and wind alone), the parabola of a bridge
   load, the circular arc of pressure.  Exact to rounding.
2. **Spectral collocation** (eqopt.theory.collocation) with Newton's method on the exact Jacobian,
   from the closed-form catenary of a uniform weight ``gamma`` (exact at t = 0) along the load path
   (1 - t) Gravity(gamma) + t load, full step first, halved when Newton fails or the end slopes jump
   by more than MAX_BRANCH_JUMP (another branch).  ``gamma = f_n(alpha_0)/cos(alpha_0)`` (averaged
   over s for non-uniform weight) makes the start curve like the target at the chord direction
   alpha_0, where Lemma 1 says every admissible solution has its tangent.  For the paper's pairs
   this path moves the load ratio monotonically from 0 (sag) or from +-infinity (arch) to the target
   value, so it stays inside the family that exists at the target.
3. **Shooting** (eqopt.theory.shooting, DOP853 + MINPACK) along the same path, when collocation
   cannot resolve the curve (non-analytic loads past vertical), and for a user's ``initial`` guess.

Honest statuses: a converged solution with T <= 0 somewhere is NONPOSITIVE_TENSION, one
whose curve crosses itself is SELF_INTERSECTING; failure to converge is NOT_CONVERGED with
what the theory predicts in the message.  ``throw=True`` raises ``SmoothSolveError``
instead of returning a non-SOLVED status.
"""

from __future__ import annotations

import math
from functools import cached_property, partial
from enum import Enum
from typing import Callable

import numpy as np

from ..scene import Scene
from .bracket import brent_root
from ..geometry import arc_grid
from .closed import catenary_curve, closed_form, identify
from .record import Record
from .smooth_status import TURNING_MARGIN, SolveStatus   # defined there, re-exported (see that module)

__all__ = ["SolveStatus", "SmoothSolution", "SmoothSolveError", "smooth_solution", "Branch",
           "SHOOT_RTOL", "BVP_RESIDUAL_TOL", "TENSION_FLOOR", "self_intersects"]

#: min T below TENSION_FLOOR * (load scale * L) counts as non-positive tension: the ODE
#: alpha' = f_n/T is singular there, and a converged solution that close to 0 is a kink limit.
TENSION_FLOOR = 1e-9
#: Largest accepted change of an end slope in one homotopy step (radians): a bigger jump means
#: the solve switched to another branch (e.g. a looped one), so the step is halved.
MAX_BRANCH_JUMP = 0.3
#: First homotopy step of the shooting fallback (fraction of the load path); collocation tries
#: the whole path first.
FIRST_HOMOTOPY_STEP = 0.25
#: Homotopy steps only guide the path: their curves need not be resolved to rounding (the
#: target curve is then refined to collocation.TAIL_TOL from the coarse one).
HOMOTOPY_TAIL_TOL = 1e-6
#: Smallest homotopy step before giving up.
MIN_HOMOTOPY_STEP = 1.0 / 256
#: Points on which the converged curve is sampled, checked for self-intersection and T > 0.
CHECK_POINTS = 1201
#: Collocation condition estimate above which the message warns that the solution is less
#: accurate than usual (rounding 1e-16 times this exceeds the 1e-10 the solver otherwise meets).
ILL_CONDITIONED = 1e6
#: Segments per chunk of the self-intersection test (bounding-box pruning between chunks).
INTERSECT_CHUNK = 32


#: names this module re-exported from its engines (loaded on first use: the closed forms need neither)
_ENGINE_NAMES = {"SHOOT_RTOL": "shooting", "BVP_RESIDUAL_TOL": "shooting", "ShootingProblem": "shooting",
                 "shoot": "shooting", "TAIL_TOL": "collocation", "Collocated": "collocation",
                 "collocate": "collocation"}


def __getattr__(name: str):
    if name in _ENGINE_NAMES:
        import importlib
        return getattr(importlib.import_module(f"{__package__}.{_ENGINE_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class Branch(str, Enum):
    SAG = "sag"
    ARCH = "arch"
    AUTO = "auto"


class SmoothSolveError(RuntimeError):
    """Raised by ``smooth_solution(..., throw=True)`` for any status but SOLVED."""

    def __init__(self, solution: "SmoothSolution"):
        self.solution = solution
        super().__init__(f"{solution.status.value}: {solution.message}")


class SmoothSolution(Record):
    """Result of :func:`smooth_solution`.  Arrays are sampled at ``s`` (CHECK_POINTS points).

    ``sag`` is the largest perpendicular distance of the curve below the chord line
    (from (0,0) to (x0,y0)), ``rise`` the largest distance above it; for y0 = 0 they are
    -min y and max y.  ``evaluate(s)`` returns (x, y, alpha, T) at any s in [0, L]
    (the closed form, the spectral interpolant or the integrator's dense output); it is None
    when nothing converged.  ``method`` names the engine: "closed form", "collocation" or
    "shooting".  ``extrema``: () -> (sag, rise), refined by root finding on first access only (sampling
    callers never need it).  Frozen; compared by identity (array fields); a plain class, not a dataclass
    (:mod:`eqopt.theory.record`: ~1.2 ms less to create on the continuum route's first call).
    """

    _fields = ("status", "message", "branch", "s", "x", "y", "alpha", "T", "end_slopes", "end_tensions",
               "min_tension", "residual", "homotopy_steps", "evaluate", "method", "extrema")
    _no_repr = frozenset({"evaluate", "extrema"})

    def __init__(self, status: SolveStatus, message: str, branch: Branch, s: np.ndarray, x: np.ndarray,
                 y: np.ndarray, alpha: np.ndarray, T: np.ndarray, end_slopes: tuple[float, float],
                 end_tensions: tuple[float, float], min_tension: float, residual: float, homotopy_steps: int,
                 evaluate: Callable | None = None, method: str = "", extrema: Callable | None = None):
        self._store({"status": status, "message": message, "branch": branch, "s": s, "x": x, "y": y,
                     "alpha": alpha, "T": T, "end_slopes": end_slopes, "end_tensions": end_tensions,
                     "min_tension": min_tension, "residual": residual, "homotopy_steps": homotopy_steps,
                     "evaluate": evaluate, "method": method, "extrema": extrema})

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED

    @cached_property
    def _sag_rise(self) -> tuple[float, float]:
        return self.extrema() if self.extrema is not None else (math.nan, math.nan)

    @property
    def sag(self) -> float:
        """Largest distance below the chord line (see the class docstring)."""
        return self._sag_rise[0]

    @property
    def rise(self) -> float:
        """Largest distance above the chord line."""
        return self._sag_rise[1]

    @property
    def nodes(self) -> np.ndarray:
        """(n, 2) array of the sampled curve."""
        return np.column_stack([self.x, self.y])



# ---------------------------------------------------------------------------
def _orient(u, v, w):
    return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])


def _segments_intersect(xy: np.ndarray) -> bool:
    """True if two non-adjacent segments of the polyline xy (n, 2) properly cross or touch.

    Segments are grouped in chunks of INTERSECT_CHUNK; only chunk pairs whose bounding boxes
    overlap are tested, all their segment pairs at once.
    """
    p, q = xy[:-1], xy[1:]
    n = p.shape[0]
    closed = bool(np.allclose(xy[0], xy[-1]))
    lo, hi = np.minimum(p, q), np.maximum(p, q)
    starts = np.arange(0, n, INTERSECT_CHUNK)
    clo = np.minimum.reduceat(lo, starts, axis=0)
    chi = np.maximum.reduceat(hi, starts, axis=0)
    for bi, i0 in enumerate(starts):
        over = np.all((clo[bi:] <= chi[bi]) & (chi[bi:] >= clo[bi]), axis=1)
        for bj in np.nonzero(over)[0] + bi:
            i = np.arange(i0, min(i0 + INTERSECT_CHUNK, n))[:, None]
            j = np.arange(starts[bj], min(starts[bj] + INTERSECT_CHUNK, n))[None, :]
            pair = j >= i + 2
            if closed:
                pair &= ~((i == 0) & (j == n - 1))
            pair &= (lo[j, 0] <= hi[i, 0]) & (hi[j, 0] >= lo[i, 0]) & (lo[j, 1] <= hi[i, 1]) & (hi[j, 1] >= lo[i, 1])
            if not np.any(pair):
                continue
            ii, jj = np.broadcast_to(i, pair.shape)[pair], np.broadcast_to(j, pair.shape)[pair]
            a, b, c, d = p[ii], q[ii], p[jj], q[jj]
            if np.any((_orient(a, b, c) * _orient(a, b, d) <= 0) & (_orient(c, d, a) * _orient(c, d, b) <= 0)):
                return True
    return False


def self_intersects(x: np.ndarray, y: np.ndarray, alpha: np.ndarray) -> bool:
    """True if the sampled curve crosses or touches itself (non-adjacent segments)."""
    if float(np.ptp(alpha)) < math.pi - TURNING_MARGIN:
        return False  # directions within an open half plane: a monotone projection, simple curve
    return _segments_intersect(np.column_stack([x, y]))


def _empty(status, message, branch, steps):
    e = np.empty(0)
    nan = math.nan
    return SmoothSolution(status, message, branch, e, e, e, e, e, (nan, nan), (nan, nan), nan, nan, steps)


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


def _load_functions(load):
    """Vectorised fn(alpha, sigma), ft(alpha, sigma) of ``load`` (sigma ignored for slope-only loads)."""
    if load.is_slope_only:
        return (lambda a, sig: np.asarray(load.f_n(a), dtype=float),
                lambda a, sig: np.asarray(load.f_t(a), dtype=float))
    return (lambda a, sig: np.asarray(load.f_n(a, sigma=np.broadcast_to(sig, np.shape(a))), dtype=float),
            lambda a, sig: np.asarray(load.f_t(a, sigma=np.broadcast_to(sig, np.shape(a))), dtype=float))


def _mean_fn(fn, alpha, slope_only: bool = False) -> float:
    if slope_only:
        return float(fn(np.array([alpha]), None)[0])
    sig = np.linspace(0.0, 1.0, 201)
    return float(np.mean(fn(np.full(sig.shape, alpha), sig)))


def _path(fn, ft, gamma, t):
    """The load (1 - t) Gravity(gamma) + t load as callables."""
    if t >= 1.0:
        return fn, ft
    return (lambda a, sig: (1.0 - t) * gamma * np.cos(a) + t * fn(a, sig),
            lambda a, sig: (1.0 - t) * gamma * np.sin(a) + t * ft(a, sig))


def _collocation_homotopy(fn, ft, length, x0, y0, start, gamma, t_scale, breaks0=None, max_steps=None):
    """Follow the load path by collocation with a secant predictor; (solution, steps, t reached).

    A step is accepted when Newton converges and the end slopes stay within MAX_BRANCH_JUMP of
    the predicted ones (farther means another branch); otherwise the step is halved.
    """
    from .collocation import Collocated, collocate
    hist = [(0.0, start)]
    t_done, dt, steps = 0.0, 1.0, 0
    while dt >= MIN_HOMOTOPY_STEP and (max_steps is None or steps < max_steps):
        t_try = min(1.0, t_done + dt)
        fn_t, ft_t = _path(fn, ft, gamma, t_try)
        steps += 1
        prev = hist[-1][1]
        breaks = prev.breaks if isinstance(prev, Collocated) else breaks0
        if len(hist) >= 2:
            (t1, c1), (t2, c2) = hist[-2], hist[-1]
            k = (t_try - t2) / (t2 - t1)

            def guess(s, _c1=c1, _c2=c2, _k=k):
                a1, v1 = _c1.evaluate(s)[2:4]
                a2, v2 = _c2.evaluate(s)[2:4]
                a, v = a2 + _k * (a2 - a1), v2 + _k * (v2 - v1)
                return a, np.where(v * v2 > 0, v, 0.5 * v2)  # the predictor must not flip sign(T)
        else:
            def guess(s, _c=prev):
                return _c.evaluate(s)[2:4]
        predicted = guess(np.array([0.0, length]))[0]
        final = t_try >= 1.0
        sol = None
        if final:   # the target itself: resolve it to rounding at once (no coarse solve to refine)
            sol = collocate(fn, ft, length, x0, y0, guess, t_scale, breaks=breaks)
        resolved = sol is not None
        if not resolved:
            sol = collocate(fn_t, ft_t, length, x0, y0, guess, t_scale, breaks=breaks, tail_tol=HOMOTOPY_TAIL_TOL)
        if sol is not None:
            ends = (float(sol.alpha[0, 0]), float(sol.alpha[-1, -1]))
            if max(abs(ends[0] - predicted[0]), abs(ends[1] - predicted[1])) > MAX_BRANCH_JUMP:
                sol = None  # jumped to another branch
        if sol is None:
            dt *= 0.5
            continue
        t_done = t_try
        hist = [hist[-1], (t_done, sol)]
        if resolved:
            return sol, steps, 1.0
        if t_done >= 1.0:  # resolve the target curve to rounding, from the converged coarse one
            fine = collocate(fn, ft, length, x0, y0, lambda s, _c=sol: _c.evaluate(s)[2:4], t_scale,
                             breaks=sol.breaks)
            return fine, steps, 1.0 if fine is not None else t_done
        dt = min(2.0 * dt, 1.0 - t_done)
    return None, steps, t_done


class _DenseCurve:
    """A shooting solution with the integrator's dense output."""

    def __init__(self, sol, residual):
        self.sol, self.residual = sol, residual

    def evaluate(self, s):
        a, t, x, y = self.sol(np.asarray(s, dtype=float))
        return x, y, a, t


def _shooting_curve(fn, ft, length, x0, y0, t_scale, guess):
    """Shoot from the end values ``guess``; a _DenseCurve or None."""
    from .shooting import ShootingProblem, shoot
    fs = lambda a, sig: float(fn(np.array([a]), np.array([sig]))[0])  # noqa: E731
    gs = lambda a, sig: float(ft(np.array([a]), np.array([sig]))[0])  # noqa: E731
    problem = ShootingProblem(fs, gs, length, t_scale)
    shot = shoot(problem, x0, y0, guess)
    if shot is None:
        return None
    ivp = problem.integrate(shot[0], shot[1], dense=True)
    return _DenseCurve(ivp.sol, shot[4])


def _shooting_homotopy(fn, ft, length, x0, y0, start, gamma, t_scale):
    """The slow fallback: the same load path, each step a two-sided shooting; (curve, steps, t)."""
    def end_values(curve):
        _, _, a, t = curve.evaluate(np.array([0.0, length]))
        return float(a[0]), float(t[0]), float(a[1]), float(t[1])

    prev = end_values(start)
    t_done, dt, steps, curve = 0.0, FIRST_HOMOTOPY_STEP, 0, None
    while dt >= MIN_HOMOTOPY_STEP:
        t_try = min(1.0, t_done + dt)
        fn_t, ft_t = _path(fn, ft, gamma, t_try)
        steps += 1
        c = _shooting_curve(fn_t, ft_t, length, x0, y0, t_scale, prev)
        if c is not None:
            ends = end_values(c)
            if abs(ends[0] - prev[0]) > MAX_BRANCH_JUMP or abs(ends[2] - prev[2]) > MAX_BRANCH_JUMP:
                c = None
        if c is None:
            dt *= 0.5
            continue
        t_done, prev, curve = t_try, ends, c
        if t_done >= 1.0:
            return curve, steps, 1.0
        dt = min(2.0 * dt, FIRST_HOMOTOPY_STEP)
    return None, steps, t_done


def _extremum(curve, s, depth, i, a_chord, sign):
    """Refine max(sign * depth) near sample i: d depth/ds = sin(a_chord - alpha) vanishes there."""
    if i == 0 or i == s.size - 1:
        return float(sign * depth[i])
    ex, ey = math.cos(a_chord), math.sin(a_chord)

    def slope(ss):
        return math.sin(a_chord - float(curve.evaluate(np.array([ss]))[2][0]))

    lo, hi = s[i - 1], s[i + 1]
    if slope(lo) * slope(hi) >= 0.0:
        return float(sign * depth[i])
    root = brent_root(slope, lo, hi, xtol=1e-15 * max(1.0, s[-1]))
    xr, yr, _, _ = curve.evaluate(np.array([root]))
    return max(float(sign * (xr[0] * ey - yr[0] * ex)), float(sign * depth[i]))


def _sag_and_rise(curve, s, x, y, a_chord):
    """(sag, rise) of the curve sampled at s: the sampled extremes of the distance below the chord, refined."""
    depth = x * math.sin(a_chord) - y * math.cos(a_chord)  # distance below the chord line
    return (_extremum(curve, s, depth, int(np.argmax(depth)), a_chord, 1.0),
            _extremum(curve, s, depth, int(np.argmin(depth)), a_chord, -1.0))


def _finish(scene, curve, used, steps, method):
    length, x0, y0 = scene.length, scene.x0, scene.y0
    s = arc_grid(length, CHECK_POINTS)
    x, y, a, t = curve.evaluate(s)
    res = max(abs(float(x[-1]) - x0), abs(float(y[-1]) - y0)) / length    # s[-1] is exactly L
    extrema = partial(_sag_and_rise, curve, s, x, y, math.atan2(y0, x0))
    min_t = float(np.min(t))
    if method == "collocation":     # the node values too (a Collocated curve)
        min_t = min(min_t, float(np.min(curve.T)))
    status, message = SolveStatus.SOLVED, "smooth, tension-positive, non-self-intersecting solution"
    if min_t <= TENSION_FLOOR * scene.load.scale * length:
        status = SolveStatus.NONPOSITIVE_TENSION
        message = (f"the converged curve has min T = {min_t:.3g} <= 0: a string cannot carry compression."
                   + _theory_hint(scene))
    elif self_intersects(x, y, a):
        status = SolveStatus.SELF_INTERSECTING
        message = "the converged curve crosses itself: physically inadmissible." + _theory_hint(scene)
    cond = getattr(curve, "condition", math.nan)
    if cond > ILL_CONDITIONED:
        message += (f" The collocation system is ill-conditioned (condition ~{cond:.1e}: a bifurcation point is "
                    f"near, e.g. g - h at h/g = L/x0); expect errors up to ~{cond * 1e-16:.0e} instead of 1e-12.")
    return SmoothSolution(status, message, used, s, x, y, a, t, (float(a[0]), float(a[-1])),
                          (float(t[0]), float(t[-1])), min_t, res, steps, curve.evaluate, method, extrema)


def smooth_solution(scene: Scene, *, branch: str | Branch = "auto", throw: bool = False,
                    initial: tuple[float, float, float, float] | None = None,
                    max_steps: int | None = None) -> SmoothSolution:
    """Solve the paper's BVP for ``scene`` (length, span, load): closed form, collocation or shooting.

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
    max_steps : int, optional
        At most this many collocation homotopy steps and no shooting fallback: NOT_CONVERGED past them (a quick
        look: inside a critical range the full homotopies can take tens of seconds to fail).
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"smooth_solution needs an eqopt Scene, got {scene!r}")
    br = Branch(branch)
    length, x0, y0 = scene.length, scene.x0, scene.y0
    load = scene.load
    fn, ft = _load_functions(load)
    a_chord = scene.boundary_slope
    fn0 = _mean_fn(fn, a_chord, load.is_slope_only)
    scale = load.scale
    t_scale = scale * length

    def fail(message, used, steps):
        sol = _empty(SolveStatus.NOT_CONVERGED, message + _theory_hint(scene), used, steps)
        if throw:
            raise SmoothSolveError(sol)
        return sol

    if br is Branch.AUTO:
        if abs(fn0) <= 1e-12 * scale:
            return fail("the chord direction is a critical slope (f_n(alpha_0) = 0): only the straight critical "
                        "solution passes through it, and L exceeds the chord.", br, 0)
        sigma = 1.0 if fn0 > 0 else -1.0
    else:
        sigma = 1.0 if br is Branch.SAG else -1.0
    used = Branch.SAG if sigma > 0 else Branch.ARCH

    steps, curve, method = 0, None, ""
    if initial is not None:
        curve = _shooting_curve(fn, ft, length, x0, y0, t_scale, tuple(float(v) for v in initial))
        if curve is None:
            return fail("shooting from the given initial guess did not converge.", used, 0)
        method = "shooting"
    else:
        coeffs = identify(load)
        if coeffs is not None:
            curve = closed_form(coeffs, length, x0, y0, sigma)
            method = "closed form"
    if curve is None:
        gamma = fn0 / math.cos(a_chord) if abs(fn0) > 1e-12 * scale else scale
        start = catenary_curve(length, x0, y0, sigma, gamma)
        # elements end where the load has corners along the string (an array weight profile's samples):
        # inside an element the solution is then smooth and Chebyshev converges spectrally (across a
        # corner it converges only algebraically: Weight([1, 3, 1, 2]) took 6.6 s of element halving)
        breaks0 = np.unique(np.concatenate([np.linspace(0.0, length, 5),
                                            np.asarray(load.sigma_kinks, dtype=float) * length]))
        curve, steps, t_done = _collocation_homotopy(fn, ft, length, x0, y0, start, gamma, t_scale, breaks0,
                                                     max_steps)
        method = "collocation"
        if curve is None and max_steps is None:
            curve, more, t_done = _shooting_homotopy(fn, ft, length, x0, y0, start, gamma, t_scale)
            steps += more
            method = "shooting"
        if curve is None:
            return fail(f"the {used.value} family could not be continued to the target load (reached t = "
                        f"{t_done:.4g} of the homotopy from Gravity({gamma:.4g})).", used, steps)
    sol = _finish(scene, curve, used, steps, method)
    if throw and sol.status is not SolveStatus.SOLVED:
        raise SmoothSolveError(sol)
    return sol
