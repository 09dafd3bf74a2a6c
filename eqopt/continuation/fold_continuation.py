"""Two-parameter continuation of a fold: :func:`fold_curve`, the boundary curves of regime diagrams.

``fold_curve(scene, "h", "L", (1.05, 2.5), search=(2.5, 1.0))`` finds the first fold of the branch traced in
``h`` from 2.5 towards 1.0 (:func:`~eqopt.continuation.trace`, or pass ``fold=`` a fold of an earlier trace),
and follows it in L/x0 both ways from the scene's own L/x0 to the ends of ``bounds``: a curve of points
(h/g of the fold, L/x0).  The equations are the minimally augmented fold system of
:mod:`eqopt.continuation.fold_system` (residual, bordered test function, arclength row), solved by the
project's damped Newton with pseudo-arclength steps in (z, a, b) - through turning points of the curve
in either parameter.

Each point carries, besides the two parameter values, its shape, its smallest tension, and two numbers that
say whether it is still a simple fold: ``transversality`` = |w.R_a| / (|w| |R_a|) (0 where the load
direction enters J's range: the fold meets a branch point) and ``curvature`` = w.J_z[v] v / (|w| |v|^2)
(0 at a cusp, where two folds meet).  The walk stops, with a status that says why, at the bounds, where an
active row's sign condition fails (a link goes slack, a contact closes: the fold meets an active-set event
and the curve continues on another active set, not followed here), at ``max_points``, or where the step
falls below ``ds_min``.  ``at=`` values of the second parameter get the fold located exactly there (the
curve's step brackets them; Newton with b pinned), e.g. to compare with a theory.

The active set is the fold's: with ``scene.self_contact`` the trace's self-contact rows come along, but a
pair that closes along the curve is an event that stops it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..scene import Scene
from ..constraints.validation import SceneError
from ..solvers.newton import NewtonOptions, iterate
from ..solvers.newton.iteration import NewtonRun
from .bordered import Family
from .branches import FOLD, SpecialPoint
from .events import row_values
from .fold_system import FoldSystem, Plane, fold_rows, fold_tangent
from .sweeps import PARAMETERS, parameter_value

__all__ = ["fold_curve", "FoldCurve", "FoldPoint", "FoldLeg", "FoldCurveStatus"]

#: largest angle (rad) between consecutive unit tangents before a step is halved (as :data:`arclength.MAX_TURN`)
MAX_TURN = 0.3
#: step growth after an easy corrector (at most EASY_ITERATIONS Newton steps)
GROWTH = 1.5
EASY_ITERATIONS = 3
#: ds_min = ds * MIN_STEP_FACTOR unless given
MIN_STEP_FACTOR = 1e-4
#: corrector: the Newton core's tolerance, a short iteration limit (a good predictor converges in 2-4; a
#: corrector still unconverged after 8 steps is better retried with half the step)
_CORRECTOR = NewtonOptions(max_iter=8)
#: inverse-iteration sweeps for the start's null vectors (J is singular to ~1e-8 at a located fold: two
#: sweeps already give the null directions to round-off; the bordering only has to be nearly right)
_INVERSE_SWEEPS = 4


class FoldCurveStatus(str, Enum):
    STOP = "bound reached"
    ACTIVE_SET = "active-set change"
    STEP_TOO_SMALL = "step too small"
    MAX_POINTS = "max points"


@dataclass(frozen=True, eq=False)
class FoldPoint:
    """One fold on the curve: the parameters (``first`` = a, ``second`` = b), its state and fold indicators."""

    first: float
    second: float
    arclength: float
    sag: float
    rise: float
    min_tension: float
    transversality: float
    curvature: float
    nodes: np.ndarray = field(repr=False)
    mode: np.ndarray = field(repr=False)
    #: (u, active) in the plane's scaled units
    state: tuple = field(default=None, repr=False)


@dataclass(frozen=True)
class FoldLeg:
    """How the walk in one sense of the second parameter ended."""

    sense: int
    status: FoldCurveStatus
    message: str
    points: int


@dataclass(frozen=True, eq=False)
class FoldCurve:
    """A fold followed in a second parameter: points ordered along the curve (from the ``lo`` leg's end)."""

    scene: Scene
    parameter: str
    second: str
    bounds: tuple[float, float]
    points: tuple[FoldPoint, ...]
    located: tuple[FoldPoint, ...]
    legs: tuple[FoldLeg, ...]
    start: FoldPoint
    elapsed: float
    newton_steps: int

    def __len__(self) -> int:
        return len(self.points)

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(p, name) for p in self.points])

    @property
    def first_values(self) -> np.ndarray:
        return self.column("first")

    @property
    def second_values(self) -> np.ndarray:
        return self.column("second")

    def table(self) -> list[dict]:
        keys = ("first", "second", "arclength", "sag", "rise", "min_tension", "transversality", "curvature")
        return [{k: getattr(p, k) for k in keys} for p in self.points]


class _Slice:
    """The plane at one value of the second parameter, with the interface of :class:`Family` that
    :func:`~eqopt.continuation.events.row_values` uses (``u`` = (z, a))."""

    def __init__(self, plane: Plane, b: float):
        self.plane, self.b = plane, b

    def at(self, a):
        return self.plane.at(a, self.b)

    def system(self, a, active):
        return self.plane.system(a, self.b, active)


def _weights(size: int) -> np.ndarray:
    """Arclength weights: the state shares weight 1, each parameter has 1."""
    w = np.full(size, 1.0 / max(size - 2, 1))
    w[-2:] = 1.0
    return w


def _null_pair(J) -> tuple[np.ndarray, np.ndarray]:
    """(right, left) null-vector estimates of a nearly singular J (Triplets) by inverse iteration, unit max norm."""
    n = J.n
    rng = np.random.default_rng(0)
    x, y = rng.standard_normal(n), rng.standard_normal(n)
    lu = spla.splu(sp.csc_matrix((J.vals, (J.rows, J.cols)), shape=(n, n)))
    for _ in range(_INVERSE_SWEEPS):
        x, y = lu.solve(x), lu.solve(y, trans="T")
        x, y = x / np.max(np.abs(x)), y / np.max(np.abs(y))
    return x, y


class _Walker:
    def __init__(self, plane: Plane, active: np.ndarray, x0: float, signs: bool):
        self.plane, self.active, self.x0, self.signs = plane, active, x0, signs
        self.newton_steps = 0

    def equations(self, B, C, pred, t, w):
        """The system the corrector solves (a subclass follows another special point)."""
        return FoldSystem(self.plane, self.active, B, C, pred, t, w)

    def tangent(self, u, B, C, t_prev, wts) -> np.ndarray:
        return fold_tangent(self.plane, self.active, u, B, C, t_prev, wts)

    def correct(self, pred, t, w, B, C) -> NewtonRun | None:
        """Newton on the fold system from ``pred``; None where it fails or an iterate leaves the scenes that
        exist (e.g. L below the chord)."""
        try:
            run = iterate(self.equations(B, C, pred, t, w), pred, _CORRECTOR)
        except SceneError:
            return None
        self.newton_steps += run.iterations
        return run if run.converged else None

    def pinned(self, guess, b, B, C):
        """The fold at second parameter ``b`` from ``guess`` (the arclength row replaced by b = b*)."""
        pred = guess.copy()
        pred[-1] = b
        e = np.zeros(pred.size)
        e[-1] = 1.0
        run = self.correct(pred, e, np.ones(pred.size), B, C)
        return None if run is None else run.z

    def violated(self, u) -> bool:
        return self.signs and bool(np.any(row_values(_Slice(self.plane, u[-1]), u[:-1], self.active) < 0))

    def point(self, u, s, B, C) -> tuple[FoldPoint, np.ndarray, np.ndarray]:
        """The record of ``u`` and the bordering vectors for the next step (its null vectors)."""
        J, Ra, _Rb, _grow, v, w, _g = fold_rows(self.plane, self.active, u, B, C)
        z, a, b = u[:-2], u[-2], u[-1]
        sysm = self.plane.system(a, b, self.active)
        nodes = sysm.unpack(z)[0] * self.x0
        y = nodes[:, 1] - nodes[:, 0] * (self.plane.scene.span[1] / self.plane.scene.span[0])
        T = z[sysm.nx:sysm.nx + sysm.m] * self.plane.q * self.x0
        e = 1e-6 / max(float(np.max(np.abs(v))), 1e-300)  # the fold_system HESSIAN_STEP difference along v
        jv = (self.plane.jacobian(z + e * v, a, b, self.active).matvec(v)
              - self.plane.jacobian(z - e * v, a, b, self.active).matvec(v)) / (2 * e)
        nw, nv = float(np.linalg.norm(w)), float(np.linalg.norm(v))
        trans = abs(float(w @ Ra)) / max(nw * float(np.linalg.norm(Ra)), 1e-300)
        curv = float(w @ jv) / max(nw * nv * nv, 1e-300)
        m = v[:sysm.nx].reshape(-1, 2)
        mode = m / max(float(np.max(np.hypot(m[:, 0], m[:, 1]))), 1e-300)
        pt = FoldPoint(float(a), float(b), float(s), float(np.max(-y)), float(np.max(y)),
                       float(np.min(T, initial=np.inf)), trans, curv, nodes, mode, (u.copy(), self.active.copy()))
        return pt, w / max(nw, 1e-300), v / max(nv, 1e-300)

    def walk(self, u, B, C, sense, lo, hi, ds, ds_max, ds_min, max_points, targets, located):
        w = _weights(u.size)
        guess = np.zeros(u.size)
        guess[-1] = sense
        t = self.tangent(u, B, C, guess, w)
        pts, s_total, h = [], 0.0, ds
        status, message = FoldCurveStatus.MAX_POINTS, f"{max_points} points reached"
        while len(pts) < max_points:
            step = None
            while h >= ds_min:
                run = self.correct(u + h * t, t, w, B, C)
                if run is not None:
                    try:
                        t1 = self.tangent(run.z, B, C, t, w)
                    except RuntimeError:
                        t1 = None
                    if t1 is not None and (np.dot(w * t, t1) >= np.cos(MAX_TURN) or h <= 2 * ds_min):
                        step = (run.z, t1, run.iterations)
                        break
                h *= 0.5
            if step is None:
                status = FoldCurveStatus.STEP_TOO_SMALL
                message = (f"the corrector failed down to ds_min = {ds_min:g} at {self.plane.first} = {u[-2]:.8g}, "
                           f"{self.plane.second} = {u[-1]:.8g}")
                break
            u1, t1, its = step
            if self.violated(u1):
                status = FoldCurveStatus.ACTIVE_SET
                message = (f"a row's sign condition fails between {self.plane.second} = {u[-1]:.8g} and {u1[-1]:.8g} "
                           "(a link goes slack or a contact closes): the fold continues on another active set")
                break
            b0, b1 = u[-1], u1[-1]
            for b in targets:
                if min(b0, b1) < b <= max(b0, b1) and b not in located:
                    z = self.pinned(u + (b - b0) / (b1 - b0) * (u1 - u) if b1 != b0 else u, b, B, C)
                    if z is not None:
                        located[b] = self.point(z, np.nan, B, C)[0]
            s_total += h
            if not lo <= b1 <= hi:
                end = hi if b1 > hi else lo
                z = self.pinned(u + (end - b0) / (b1 - b0) * (u1 - u), end, B, C)
                if z is not None:
                    u1 = z
                pts.append(self.point(u1, s_total, B, C)[0])
                status, message = FoldCurveStatus.STOP, f"reached {self.plane.second} = {end:g}"
                break
            pt, B, C = self.point(u1, s_total, B, C)
            pts.append(pt)
            u, t = u1, t1
            h = min(h * GROWTH, ds_max) if its <= EASY_ITERATIONS else h
        return pts, FoldLeg(int(sense), status, message, len(pts))


def _validate(scene, parameter, second, bounds, ds, max_points):
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt.Scene, got {type(scene).__name__}")
    for name, p in (("parameter", parameter), ("second", second)):
        if p not in PARAMETERS:
            raise ValueError(f"{name} must be one of {sorted(PARAMETERS)}, got {p!r}")
    if parameter == second:
        raise ValueError(f"parameter and second must differ, got {parameter!r} twice")
    try:
        lo, hi = (float(x) for x in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"bounds must be two numbers (lo, hi), got {bounds!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"bounds must be finite with lo < hi, got {bounds!r}")
    b0 = parameter_value(scene, second)
    if not lo <= b0 <= hi:
        raise ValueError(f"bounds {bounds!r} must contain the scene's own {second} = {b0:g} (the curve starts there)")
    if second == "L" and lo * scene.x0 <= scene.chord:
        raise ValueError(f"bounds: L/x0 must stay above the chord ratio {scene.chord / scene.x0:g}, got {lo!r}")
    if not (np.isfinite(ds) and ds > 0):
        raise ValueError(f"ds must be a positive number, got {ds!r}")
    if int(max_points) < 1:
        raise ValueError(f"max_points must be >= 1, got {max_points!r}")
    return lo, hi, b0


def fold_curve(scene: Scene, parameter: str, second: str, bounds, *, fold: SpecialPoint | None = None,
               search: tuple[float, float] | None = None, at=(), ds: float = 0.05, ds_max: float | None = None,
               ds_min: float | None = None, max_points: int = 200, signs: bool = True) -> FoldCurve:
    """Follow a fold of the ``parameter`` branch in ``second`` over ``bounds`` (see the module docstring).

    ``fold``: a fold (:class:`SpecialPoint`) of ``trace(scene, parameter, ...)``; else ``search`` = (start, stop)
    of such a trace, whose first fold is taken.  ``at``: values of ``second`` where the fold is located exactly
    (``FoldCurve.located``, in increasing order of value).  ``ds``: first step (weighted arclength in (z, a, b):
    the state counts 1, each parameter 1), up to ``ds_max`` (default 5 ds), down to ``ds_min``;
    ``max_points`` per leg.  ``signs=False`` follows the fold of the active set's equations whatever the
    multipliers' signs (as ``trace(signs=False)``); by default a sign change ends the walk (``ACTIVE_SET``).
    """
    lo, hi, b0 = _validate(scene, parameter, second, bounds, ds, max_points)
    targets = _targets(at, lo, hi, bounds)
    t0 = time.perf_counter()
    if fold is None:
        if search is None:
            raise ValueError("fold_curve: pass fold= (a fold of a trace) or search=(start, stop) to trace for one")
        from .arclength import trace
        tr = trace(scene, parameter, float(search[0]), float(search[1]), ds=ds, max_folds=1, stability=False,
                   signs=signs)
        if not tr.folds:
            raise ValueError(f"fold_curve: the {parameter} branch traced from {search[0]:g} to {search[1]:g} has no "
                             f"fold ({tr.status}: {tr.message})")
        fold = tr.folds[0]
    if not isinstance(fold, SpecialPoint) or fold.kind != FOLD or fold.state is None:
        raise ValueError(f"fold must be a fold (SpecialPoint of kind 'fold') of a trace, got {fold!r}")
    plane = Plane(scene, parameter, second, fold.pairs)
    z, a, active = scaled_state(scene, parameter, plane, fold, b0, "fold")
    walker = _Walker(plane, active, scene.x0, bool(signs))
    C, B = _null_pair(plane.jacobian(z, a, b0, walker.active))
    u = walker.pinned(np.append(z, [a, b0]), b0, B, C)
    if u is None:
        raise RuntimeError(f"fold_curve: the fold at {parameter} = {a:.8g} does not converge as a fold at "
                           f"{second} = {b0:g} (the trace's fold may be a branch point or not simple)")
    return both_ways(walker, u, B, C, scene, parameter, second, (lo, hi), b0, targets, ds, ds_max, ds_min,
                     max_points, t0)


def _targets(at, lo, hi, bounds) -> list[float]:
    try:
        targets = sorted(float(b) for b in at)
    except (TypeError, ValueError):
        raise ValueError(f"at must be a sequence of numbers, got {at!r}") from None
    outside = [b for b in targets if not lo <= b <= hi]
    if outside:
        raise ValueError(f"at: {outside} lie outside bounds {bounds!r} (the curve is only followed inside them)")
    return targets


def scaled_state(scene, parameter, plane, special: SpecialPoint, b0, what: str):
    """(z, a, active) of a trace's special point in the plane's units (the trace's load unit -> the plane's)."""
    u_t, _t, active = (np.array(x) for x in special.state)
    sysm = plane.system(u_t[-1], b0, active)
    z = u_t[:-1].copy()
    if z.size != sysm.size:
        raise ValueError(f"{what}: its state does not belong to this scene (a different N or constraint set)")
    z[sysm.nx:] *= Family(scene, parameter, special.pairs).q / plane.q
    return z, float(u_t[-1]), active.astype(bool)


def both_ways(walker, u, B, C, scene, parameter, second, bounds, b0, targets, ds, ds_max, ds_min, max_points,
              t0) -> FoldCurve:
    """Walk from the located start ``u`` in both senses of ``second`` and assemble the curve."""
    lo, hi = bounds
    start, B, C = walker.point(u, 0.0, B, C)
    ds_max = 5 * ds if ds_max is None else ds_max
    ds_min = ds * MIN_STEP_FACTOR if ds_min is None else ds_min
    located = {b0: start} if b0 in targets else {}
    up, leg_up = walker.walk(u, B, C, +1, lo, hi, ds, ds_max, ds_min, int(max_points), targets, located)
    down, leg_down = walker.walk(u, B, C, -1, lo, hi, ds, ds_max, ds_min, int(max_points), targets, located)
    pts = tuple(reversed(down)) + (start,) + tuple(up)
    return FoldCurve(scene, parameter, second, (lo, hi), pts, tuple(located[b] for b in sorted(located)),
                     (leg_down, leg_up), start, time.perf_counter() - t0, walker.newton_steps)
