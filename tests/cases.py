"""The shared list of reference cases, run for every method that can solve them.

Each :class:`RefCase` names a scene factory (of the number of segments N),
the methods that can solve it, a reference function giving continuum values
of a few quantities (closed forms or a high-accuracy shooting solve of the
paper's ODEs, both written here, independent of eqopt's solvers and theory
module), a relative tolerance and the reason for it.

Use ``cases_for("nlp")`` to get the cases a method should pass, and
:func:`measure` to read the same quantities off an :class:`eqopt.Equilibrium`.

Quantities (all in physical units):

* ``sag``  - largest vertical depth below the chord;
* ``alpha0`` / ``alpha1`` - slope angle at the left / right support;
* ``T0`` / ``T1`` - tension at the left / right support.

Discrete estimators are second-order: node positions sample the curve, so the
max depth over nodes is within O(l^2) of the continuum sag; link j's slope and
tension belong to its midpoint s = (j + 1/2) l, so the support values are the
linear extrapolations ``1.5 q_0 - 0.5 q_1`` (error O(l^2)).  A first-order
mistake (e.g. reading the first link's slope as the end slope) is O(1/N) and
fails the tolerances below by a factor >= 5 at the default N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, least_squares, minimize_scalar

import eqopt
from eqopt import Gravity, Pressure, Scene, Weight

__all__ = ["RefCase", "CASES", "cases_for", "measure", "catenary", "circular_arc", "shoot_smooth",
           "shoot_smooth_solution", "catenary_tension_profile", "catenary_positions", "QUANTITIES"]

QUANTITIES = ("sag", "alpha0", "alpha1", "T0", "T1")


# ---------------------------------------------------------------------------
# closed forms
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class CatenaryRef:
    """y = a (cosh((x - xm)/a) - cosh(xm/a)) through (0, 0) and (x0, y0), weight g per length."""

    a: float
    xm: float
    g: float
    x0: float
    y0: float
    L: float

    @property
    def s_low(self) -> float:
        """Arc length from the left support to the lowest point (negative if it lies left of it)."""
        return self.a * math.sinh(self.xm / self.a)

    def tension(self, s):
        """T(s) = g sqrt(a^2 + (s - s_low)^2)."""
        s = np.asarray(s, dtype=float)
        return self.g * np.sqrt(self.a ** 2 + (s - self.s_low) ** 2)

    def slope(self, s):
        return np.arctan((np.asarray(s, dtype=float) - self.s_low) / self.a)

    def quantities(self) -> dict:
        a, xm = self.a, self.xm
        xs = xm + a * math.asinh(self.y0 / self.x0)          # where the curve is parallel to the chord
        xs = min(max(xs, 0.0), self.x0)
        ys = a * (math.cosh((xs - xm) / a) - math.cosh(xm / a))
        sag = xs * self.y0 / self.x0 - ys
        return {"sag": sag, "alpha0": float(self.slope(0.0)), "alpha1": float(self.slope(self.L)),
                "T0": float(self.tension(0.0)), "T1": float(self.tension(self.L))}


def catenary(L: float, x0: float = 1.0, y0: float = 0.0, g: float = 1.0) -> CatenaryRef:
    """The closed-form catenary: 2 a sinh(x0 / 2a) = sqrt(L^2 - y0^2), xm = x0/2 - a atanh(y0/L)."""
    S = math.sqrt(L * L - y0 * y0)
    f = lambda a: 2.0 * a * math.sinh(x0 / (2.0 * a)) - S  # noqa: E731
    a = brentq(f, x0 / 1400.0, 1e6 * x0, xtol=1e-15 * x0, rtol=4 * np.finfo(float).eps, maxiter=500)
    xm = 0.5 * x0 - a * math.atanh(y0 / L)
    return CatenaryRef(a, xm, g, x0, y0, L)


def catenary_positions(cat: CatenaryRef, s) -> np.ndarray:
    """Points (len(s), 2) of the closed-form catenary at arc lengths s from the left support."""
    s = np.asarray(s, dtype=float)
    x = cat.xm + cat.a * np.arcsinh((s - cat.s_low) / cat.a)
    y = cat.a * (np.cosh((x - cat.xm) / cat.a) - math.cosh(cat.xm / cat.a))
    return np.column_stack([x, y])


def catenary_tension_profile(scene: Scene) -> Callable[[np.ndarray], np.ndarray]:
    """T(s) of the closed-form catenary of a uniform-gravity scene."""
    return catenary(scene.length, scene.x0, scene.y0, scene.load.intensity("g")).tension


def circular_arc(L: float, h: float, x0: float = 1.0) -> dict:
    """Pressure h alone on a level span: arc of radius R, sin(t)/t = x0/L, R = L/(2t), T = |h| R."""
    t = brentq(lambda t: math.sin(t) / t - x0 / L, 1e-12, math.pi - 1e-15, xtol=1e-16)
    R = L / (2.0 * t)
    sign = 1.0 if h > 0 else -1.0   # h > 0 acts like gravity: the arc bulges below the chord
    return {"sag": sign * R * (1.0 - math.cos(t)), "alpha0": -sign * t, "alpha1": sign * t,
            "T0": abs(h) * R, "T1": abs(h) * R}


# ---------------------------------------------------------------------------
# high-accuracy shooting solve of the paper's ODEs (smooth solutions)
# ---------------------------------------------------------------------------
#: the shooting solves already done in this process, by what they depend on (the load, the length and the end
#: point, not N: the reference is the continuum's): several test files take the same reference (test_nlp,
#: test_convergence, test_accuracy, ... at the same scenes), ~0.1-0.3 s of CPU each.  The solution is shared:
#: callers read it (``.sol``, ``.y``), never change it.
_SHOT: dict = {}


def shoot_smooth_solution(scene: Scene, guess: tuple[float, float] | None = None):
    """Smooth solution of x' = cos a, y' = sin a, a' = f_n / T, T' = f_t by shooting on (a(0), T(0)).

    Loads handled: gravity g(s) (uniform or a weight profile) plus pressure h:
    f_n = g(s) cos a + h, f_t = g(s) sin a (the paper's eqs. 2-3 in eqopt's
    sign convention, written out here rather than taken from eqopt.loads).
    DOP853 with rtol 1e-12; the shooting residual is driven below 1e-11 x0.
    Starts from the catenary of the same length unless ``guess`` is given.
    Returns the dense ``solve_ivp`` solution: ``sol.sol(s)`` = (x, y, alpha, T) at arc length s.
    """
    load = scene.load
    if load.intensity("p") or load.intensity("w"):
        raise ValueError("shoot_smooth handles gravity, weight and pressure only")
    L, x0, y0, h = scene.length, scene.x0, scene.y0, load.intensity("h")
    key = ("solution", load, L, x0, y0, guess)
    if key not in _SHOT:
        _SHOT[key] = _shoot(load, L, x0, y0, h, guess)
    return _SHOT[key]


def _shoot(load, L, x0, y0, h, guess):
    def g_of(s):
        return float(load.weight_density(s / L))

    def rhs(s, u):
        x, y, a, T = u
        g = g_of(s)
        return [math.cos(a), math.sin(a), (g * math.cos(a) + h) / T, g * math.sin(a)]

    def end(p):
        sol = solve_ivp(rhs, (0.0, L), [0.0, 0.0, p[0], p[1]], method="DOP853", rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]

    if guess is None:
        gm = max(float(np.mean(load.weight_density(np.linspace(0, 1, 101)))), 1e-3)
        cat = catenary(L, x0, y0, gm)
        guess = (float(cat.slope(0.0)), float(cat.tension(0.0)))
    res = least_squares(lambda p: end(p)[:2] - [x0, y0], guess, xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        bounds=([-math.pi, 1e-9], [math.pi, np.inf]))
    if not np.all(np.abs(res.fun) < 1e-11 * x0):
        raise RuntimeError(f"shooting did not close: miss {res.fun}")
    a0, T0 = res.x
    return solve_ivp(rhs, (0.0, L), [0.0, 0.0, a0, T0], method="DOP853", rtol=1e-12, atol=1e-14,
                     dense_output=True)


def shoot_smooth(scene: Scene, guess: tuple[float, float] | None = None) -> dict:
    """The quantities of :data:`QUANTITIES` of the smooth solution (see :func:`shoot_smooth_solution`)."""
    key = ("quantities", scene.load, scene.length, scene.x0, scene.y0, guess)
    if key not in _SHOT:
        _SHOT[key] = _quantities(scene, guess)
    return dict(_SHOT[key])


def _quantities(scene: Scene, guess) -> dict:
    L, x0, y0 = scene.length, scene.x0, scene.y0
    sol = shoot_smooth_solution(scene, guess)
    depth = lambda s: -(sol.sol(s)[0] * y0 / x0 - sol.sol(s)[1])  # noqa: E731  (negative depth below chord)
    grid = np.linspace(0.0, L, 2001)
    k = int(np.argmin([depth(s) for s in grid]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best = minimize_scalar(depth, bounds=(lo, hi), method="bounded", options={"xatol": 1e-13})
    a0, T0 = sol.y[2, 0], sol.y[3, 0]
    xe, ye, ae, Te = sol.y[:, -1]
    return {"sag": -float(best.fun), "alpha0": float(a0), "alpha1": float(ae), "T0": float(T0), "T1": float(Te)}


# ---------------------------------------------------------------------------
# measuring a discrete result
# ---------------------------------------------------------------------------
def measure(result: eqopt.Equilibrium) -> dict:
    """The quantities of :data:`QUANTITIES` read off a discrete result (second-order estimators)."""
    a = result.slopes
    T = result.tension
    return {"sag": result.sag,
            "alpha0": 1.5 * a[0] - 0.5 * a[1], "alpha1": 1.5 * a[-1] - 0.5 * a[-2],
            "T0": 1.5 * T[0] - 0.5 * T[1], "T1": 1.5 * T[-1] - 0.5 * T[-2]}


def relative_errors(result: eqopt.Equilibrium, ref: dict) -> dict:
    """|measured - ref| / scale per quantity: lengths by x0, angles by 1 rad, tensions by max(|T_ref|)."""
    got = measure(result)
    x0 = result.scene.x0
    t_scale = max(abs(ref["T0"]), abs(ref["T1"]))
    scale = {"sag": x0, "alpha0": 1.0, "alpha1": 1.0, "T0": t_scale, "T1": t_scale}
    return {k: abs(got[k] - ref[k]) / scale[k] for k in ref}


# ---------------------------------------------------------------------------
# the cases
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RefCase:
    """One reference case.

    ``scene(N)`` builds the scene; ``reference(scene)`` returns the continuum
    quantities; ``tol`` bounds :func:`relative_errors` at ``segments``;
    ``reason`` says where the tolerance comes from.
    """

    id: str
    scene: Callable[[int], Scene]
    methods: tuple[str, ...]
    reference: Callable[[Scene], dict]
    tol: float
    reason: str
    segments: int = 200
    tags: tuple[str, ...] = field(default=())

    def solvable_by(self, method: str) -> bool:
        return method in self.methods


def _cat_ref(scene: Scene) -> dict:
    return catenary(scene.length, scene.x0, scene.y0, scene.load.intensity("g")).quantities()


def _arc_ref(scene: Scene) -> dict:
    return circular_arc(scene.length, scene.load.intensity("h"), scene.x0)


_DISC = ("O(1/N^2) discretisation error: measured <= 5e-5 at N = 200 for L/x0 <= 2 (all three methods "
         "agree to 1e-9); tolerance 2e-4 leaves 4x margin and is 25x below an O(1/N) = 5e-3 error")
_DISC_LONG = ("O(1/N^2) discretisation error with a constant growing with the curvature at the bottom "
              "(~(L/x0)^2): measured 1.9e-4 (sag) at N = 200 for L/x0 = 5; tolerance 1e-3")
_ALL_DEAD = ("socp", "nlp", "equations")
_CONSERVATIVE = ("nlp", "equations")

CASES: list[RefCase] = []
for _r in (1.01, 1.1, 1.5, 2.0, 3.0, 5.0):
    CASES.append(RefCase(
        id=f"catenary-L{_r:g}", scene=lambda N, r=_r: Scene(r, (1.0, 0.0), Gravity(1.0), segments=N,
                                                              name=f"catenary L/x0={r:g}"),
        methods=_ALL_DEAD, reference=_cat_ref, tol=2e-4 if _r <= 2.0 else 1e-3,
        reason=_DISC if _r <= 2.0 else _DISC_LONG, tags=("catenary",)))
CASES += [
    RefCase(id="catenary-asym-up", scene=lambda N: Scene(1.6, (1.0, 0.4), Gravity(1.0), segments=N),
            methods=_ALL_DEAD, reference=_cat_ref, tol=2e-4, reason=_DISC, tags=("catenary", "asymmetric")),
    RefCase(id="catenary-asym-down-units",
            scene=lambda N: Scene(3.2, (2.0, -0.8), Gravity(3.0), segments=N),
            methods=_ALL_DEAD, reference=_cat_ref, tol=2e-4,
            reason=_DISC + " (physical units x0 = 2, g = 3: errors are relative)", tags=("catenary", "asymmetric")),
    RefCase(id="weight-linear", scene=lambda N: Scene(1.5, (1.0, 0.2), Weight(lambda s: 1.0 + 2.0 * s),
                                                      segments=N),
            methods=_ALL_DEAD, reference=shoot_smooth, tol=2e-4,
            reason=_DISC + "; reference: shooting ODE solve with g(s) = 1 + 2 s/L", tags=("weight",)),
]
for _r in (1.2, 2.0):
    CASES.append(RefCase(
        id=f"pressure-arc-L{_r:g}", scene=lambda N, r=_r: Scene(r, (1.0, 0.0), Pressure(1.0), segments=N),
        methods=_CONSERVATIVE, reference=_arc_ref, tol=2e-4,
        reason="O(1/N^2) discretisation error of a regular polygon inscribed in the arc; " + _DISC,
        tags=("pressure",)))
_L_GH = 1.5
for _hg in (0.1, 0.3, 0.5, 0.6, 0.63):
    # x0/L = 0.667 for L/x0 = 1.5: h/g = 0.63 is 95% of the way to the downward wedge
    near = _hg > 0.55
    CASES.append(RefCase(
        id=f"gravity-pressure-h{_hg:g}",
        scene=lambda N, hg=_hg: Scene(_L_GH, (1.0, 0.0), Gravity(1.0) - Pressure(hg), segments=N),
        methods=_CONSERVATIVE, reference=shoot_smooth,
        tol=5e-4 if near else 2e-4,
        reason=("near the wedge limit h/g -> x0/L the tension at midspan drops towards 0 and the "
                "curvature there grows, so the O(1/N^2) constant grows: measured sag error 7.7e-5 at "
                "h/g = 0.63, N = 200; tolerance 5e-4" if near else _DISC)
               + "; reference: shooting ODE solve (f_n = g cos a - h, f_t = g sin a)",
        tags=("gravity-pressure",)))


def cases_for(method: str, tag: str | None = None) -> list[RefCase]:
    """The cases a method can solve (optionally only those with a tag)."""
    return [c for c in CASES if c.solvable_by(method) and (tag is None or tag in c.tags)]
