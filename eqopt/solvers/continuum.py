"""The continuum method: the paper's equations (2)-(3) solved for the string itself, no lumping.

``solve(scene, method="continuum")`` returns the smooth solution of the boundary-value problem
(:func:`eqopt.theory.continuum.continuum_equilibrium`: closed forms for the catenary, parabola,
circular arc and the g - w catenary, Chebyshev collocation with Newton otherwise), sampled at the
``segments + 1`` equally spaced arc-length points of the discrete model, with the tension at the
link midpoints - the same :class:`~eqopt.result.Equilibrium` as a discrete answer, but without the
O(1/N^2) discretisation error.

It is exact only where the equilibrium is smooth: a free string (no ground, no obstacles) whose
smooth solution has T > 0 and does not cross itself.  Otherwise the status is NOT_SMOOTH and says
why: inside the paper's critical ranges the string kinks or touches itself, which only the
discrete methods represent.  ``auto`` never picks it (the discrete methods describe every regime;
use this method when a smooth answer is wanted at full accuracy).

The independent check of a continuum answer (:func:`check_continuum`) integrates the paper's
equations afresh from the reported start (slope and tension at s = 0) with scipy's DOP853 and
measures how far the reported nodes are from that curve, the miss at the far support, the
sign of the tension and self-crossings.
"""

from __future__ import annotations

import math
import time
from typing import ClassVar

import numpy as np
from scipy.integrate import solve_ivp

from .. import tolerances as tol
from ..evidence import Evidence
from ..geometry import crossing_link_pairs
from ..result import Residuals, Status
from ..scene import Scene
from .base import DiscreteProblem, RawSolution, SolveOptions

__all__ = ["ContinuumBackend", "check_continuum"]

#: relative tolerance of the check's fresh DOP853 integration (far below the accepted deviation)
CHECK_RTOL = 1e-12
#: the accepted deviation of the nodes from the freshly integrated curve (see eqopt.tolerances)
CONTINUUM_ODE_RTOL = tol.CONTINUUM_CHECK_RTOL


class ContinuumBackend:
    """``method="continuum"``: the smooth solution of the paper's BVP (see the module docstring)."""

    name: ClassVar[str] = "continuum"
    supports_self_contact: ClassVar[bool] = False

    def applicable(self, problem: DiscreteProblem) -> str | None:
        if problem.obstacles:
            return ("the continuum method handles free strings only (no ground, no obstacles): use a discrete "
                    "method (method='auto')")
        return None

    def exact_for(self, problem: DiscreteProblem) -> str | None:
        return None  # opt-in only: auto keeps one (discrete) model for every regime

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm=None,
              contact_pairs: np.ndarray | None = None) -> RawSolution:
        from ..theory.continuum import continuum_equilibrium
        from ..theory import identify_pair, nonsmooth_range
        from ..theory.roots import critical_length
        t0 = time.perf_counter()
        scene = problem.scene
        N = problem.N
        if scene.load.is_slope_only and scene.length > critical_length(scene.load, scene.span):
            # the paper's Theorem 1 decides at once: no smooth, non-self-intersecting solution exists
            return RawSolution(np.full((N + 1, 2), np.nan), np.full(N, np.nan), Status.NOT_SMOOTH, "theorem 1",
                               0, time.perf_counter() - t0, "continuum",
                               message=(f"no smooth equilibrium: the load has relevant critical roots and "
                                        f"L = {scene.length:g} exceeds Theorem 1's critical length "
                                        f"{critical_length(scene.load, scene.span):.6g}; the string kinks or "
                                        "touches itself - use a discrete method (method='auto')"))
        pair = identify_pair(scene.load) if scene.y0 == 0.0 else None
        if pair is not None and scene.length_ratio > 1.0:
            exact = nonsmooth_range(pair.kind, scene.length_ratio, exact=True)
            if exact is not None and exact.contains(pair.ratio):
                # the exact range (eqopt.theory.ranges) decides: no smooth solution for this load ratio
                return RawSolution(np.full((N + 1, 2), np.nan), np.full(N, np.nan), Status.NOT_SMOOTH,
                                   "exact range", 0, time.perf_counter() - t0, "continuum",
                                   message=(f"no smooth equilibrium: {pair.kind}/g = {pair.ratio:g} lies in the "
                                            f"exact range {exact} without smooth solutions; the string kinks or "
                                            "touches itself - use a discrete method (method='auto')"))
        ce = continuum_equilibrium(scene)
        elapsed = time.perf_counter() - t0
        if not ce.ok:
            return RawSolution(np.full((N + 1, 2), np.nan), np.full(N, np.nan), Status.NOT_SMOOTH, ce.status.value,
                               0, elapsed, "continuum",
                               message=(f"no smooth equilibrium ({ce.status.value}: {ce.message}); inside the "
                                        "critical ranges the string kinks or touches itself - use a discrete "
                                        "method (method='auto')"))
        sol = ce.smooth
        Lu, Tu = problem.length_unit, problem.tension_unit
        evidence = Evidence(start=f"continuum: {sol.method}",
                            continuum_start=(float(sol.end_slopes[0]), float(sol.end_tensions[0])))
        return RawSolution(np.asarray(ce.nodes, dtype=float) / Lu, np.asarray(ce.tensions, dtype=float) / Tu,
                           Status.SOLVED, ce.status.value, int(sol.homotopy_steps), elapsed, "continuum",
                           message=f"smooth solution of the continuum BVP ({sol.method})", evidence=evidence)


def check_continuum(scene: Scene, nodes: np.ndarray, tension: np.ndarray, start: tuple[float, float] | None
                    ) -> Residuals:
    """Independent check of a continuum answer (physical units; see the module docstring).

    ``force`` holds the largest distance of the nodes from the freshly integrated curve, relative to
    x0 (the ODE residual of the answer); ``stretch`` the miss of that curve at the far support
    relative to x0; ``compression`` the most negative tension relative to the largest.
    """
    r = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    N = scene.segments
    bad = Residuals(np.inf, np.inf, np.inf, np.inf, 0.0, 0, False, ("shape or non-finite values",))
    if r.shape != (N + 1, 2) or T.shape != (N,) or start is None or not (np.all(np.isfinite(r))
                                                                      and np.all(np.isfinite(T))):
        return bad
    load, L, x0 = scene.load, scene.length, scene.x0
    slope_only = load.is_slope_only

    def rhs(s, u):
        a, t = u[2], u[3]
        sigma = None if slope_only else np.array([s / L])
        fn = float(np.asarray(load.f_n(np.array([a]), sigma)).ravel()[0])
        ft = float(np.asarray(load.f_t(np.array([a]), sigma)).ravel()[0])
        return [math.cos(a), math.sin(a), fn / t, ft]

    s = np.linspace(0.0, L, N + 1)
    sol = solve_ivp(rhs, (0.0, L), [0.0, 0.0, start[0], start[1]], method="DOP853", rtol=CHECK_RTOL,
                    atol=CHECK_RTOL * max(x0, abs(start[1])), t_eval=s)
    if not sol.success or sol.y.shape[1] != N + 1:
        return Residuals(np.inf, np.inf, 0.0, 0.0, 0.0, 0, False, (f"independent integration failed: {sol.message}",))
    curve = sol.y[:2].T
    deviation = float(np.max(np.hypot(*(curve - r).T))) / x0
    miss = float(np.hypot(*(curve[-1] - np.array(scene.span)))) / x0
    compression = float(max(-np.min(T), 0.0) / max(float(np.max(np.abs(T))), 1e-300))
    crossings = int(crossing_link_pairs(r).shape[0])
    failures = []
    if not deviation <= CONTINUUM_ODE_RTOL:
        failures.append(f"nodes off the integrated curve by {deviation:.2e} x0 > {CONTINUUM_ODE_RTOL:g}")
    if not miss <= CONTINUUM_ODE_RTOL:
        failures.append(f"integrated curve misses the support by {miss:.2e} x0 > {CONTINUUM_ODE_RTOL:g}")
    if not compression <= tol.CHECK_TENSION_RTOL:
        failures.append(f"compression {compression:.2e}")
    if crossings:
        failures.append(f"{crossings} self-intersecting link pair(s)")
    return Residuals(deviation, miss, compression, 0.0, 0.0, crossings, not failures, tuple(failures))

