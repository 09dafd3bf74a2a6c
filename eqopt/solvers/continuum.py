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
equations afresh over every link from the reported state at its first node (classical RK4, all
links at once) and measures how far it lands from the next node's reported state and from the
reported link tension, the miss at the supports, the sign of the tension and self-crossings.
"""

from __future__ import annotations

import math
import time
from typing import ClassVar

import numpy as np

from .. import tolerances as tol
from ..evidence import Evidence
from ..geometry import crossing_link_pairs
from ..result import Residuals, Status
from ..scene import Scene
from .base import DiscreteProblem, RawSolution, SolveOptions

__all__ = ["ContinuumBackend", "check_continuum"]

#: the check's RK4 starts with sub-steps of at most this fraction of the string's length and doubles them
#: (all links together) until two resolutions agree to CHECK_REFINE_RTOL times the accepted mismatch, at most
#: CHECK_MAX_SUBSTEPS sub-steps per link (measured: smooth cases settle at 4-16; the near-wedge g - 0.66h with
#: its apex between two of 11 nodes needs ~500 - a step fixed by the curvature at the nodes missed it by 2e-4)
CHECK_STEP = 2e-3
CHECK_REFINE_RTOL = 1e-2
CHECK_MAX_SUBSTEPS = 4096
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
        s_nodes = np.linspace(0.0, scene.length, N + 1)
        _, _, a_nodes, t_nodes = sol.evaluate(s_nodes)
        evidence = Evidence(start=f"continuum: {sol.method}",
                            continuum_state=(np.asarray(a_nodes, dtype=float), np.asarray(t_nodes, dtype=float)))
        return RawSolution(np.asarray(ce.nodes, dtype=float) / Lu, np.asarray(ce.tensions, dtype=float) / Tu,
                           Status.SOLVED, ce.status.value, int(sol.homotopy_steps), elapsed, "continuum",
                           message=f"smooth solution of the continuum BVP ({sol.method})", evidence=evidence)


def check_continuum(scene: Scene, nodes: np.ndarray, tension: np.ndarray, state: tuple | None) -> Residuals:
    """Independent check of a continuum answer (physical units; see the module docstring).

    ``state`` = (slopes, tensions) reported at the nodes.  Every link's stretch of the string is
    integrated afresh from its first node's reported state (x, y, alpha, T) with classical RK4 on
    sub-steps of at most CHECK_STEP * L, all links at once, and must land on the next node's reported
    state; half-way it must meet the reported link tension.  ``force`` holds the largest such mismatch
    (positions and tensions relative to x0 and the largest tension, slopes in rad), ``stretch`` the
    miss of the end nodes at the supports (relative to x0), ``compression`` the most negative tension
    relative to the largest.
    """
    r = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    N = scene.segments
    bad = Residuals(np.inf, np.inf, np.inf, np.inf, 0.0, 0, False, ("shape or non-finite values",))
    if state is None:
        return bad
    a_n, T_n = (np.asarray(v, dtype=float) for v in state)
    if r.shape != (N + 1, 2) or T.shape != (N,) or a_n.shape != (N + 1,) or T_n.shape != (N + 1,) or not (
            np.all(np.isfinite(r)) and np.all(np.isfinite(T)) and np.all(np.isfinite(a_n))
            and np.all(np.isfinite(T_n))):
        return bad
    load, L, x0 = scene.load, scene.length, scene.x0
    l = L / N
    s0 = np.arange(N) * l
    t_ref = max(float(np.max(np.abs(T))), float(np.max(np.abs(T_n))), 1e-300)

    def rhs(s, u):
        sigma = None if load.is_slope_only else s / L
        a, t = u[2], u[3]
        return np.array([np.cos(a), np.sin(a), load.f_n(a, sigma) / t, load.f_t(a, sigma)])

    def integrate(m):
        """RK4 over every link at once with m (even) sub-steps: the end states and the mid-link tensions."""
        h = l / m
        u = np.array([r[:-1, 0], r[:-1, 1], a_n[:-1], T_n[:-1]])
        s, mid = s0.copy(), None
        for k in range(m):
            k1 = rhs(s, u)
            k2 = rhs(s + 0.5 * h, u + 0.5 * h * k1)
            k3 = rhs(s + 0.5 * h, u + 0.5 * h * k2)
            k4 = rhs(s + h, u + h * k3)
            u = u + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            s = s + h
            if k + 1 == m // 2:
                mid = u[3].copy()
        return u, mid

    def gap(u, v):
        return max(float(np.max(np.hypot(u[0] - v[0], u[1] - v[1]))) / x0, float(np.max(np.abs(u[2] - v[2]))),
                   float(np.max(np.abs(u[3] - v[3]))) / t_ref)

    # step doubling: refine (all links together) until two resolutions agree far below the accepted mismatch
    m = max(2, 2 * int(math.ceil(l / (CHECK_STEP * L) / 2)))
    u, mid = integrate(m)
    while True:
        u2, mid2 = integrate(2 * m)
        settled = gap(u, u2) <= CHECK_REFINE_RTOL * CONTINUUM_ODE_RTOL
        u, mid, m = u2, mid2, 2 * m
        if settled or m >= CHECK_MAX_SUBSTEPS:
            break
    mismatch = max(float(np.max(np.hypot(u[0] - r[1:, 0], u[1] - r[1:, 1]))) / x0,
                   float(np.max(np.abs(u[2] - a_n[1:]))),
                   float(np.max(np.abs(u[3] - T_n[1:]))) / t_ref,
                   float(np.max(np.abs(mid - T))) / t_ref)
    miss = max(float(np.hypot(*r[0])), float(np.hypot(*(r[-1] - np.array(scene.span))))) / x0
    compression = float(max(-min(np.min(T), np.min(T_n)), 0.0) / t_ref)
    crossings = int(crossing_link_pairs(r).shape[0])
    failures = []
    if not mismatch <= CONTINUUM_ODE_RTOL:
        failures.append(f"the paper's equations integrated over a link miss the next node by {mismatch:.2e} "
                        f"> {CONTINUUM_ODE_RTOL:g}")
    if not miss <= CONTINUUM_ODE_RTOL:
        failures.append(f"the end nodes miss the supports by {miss:.2e} x0 > {CONTINUUM_ODE_RTOL:g}")
    if not compression <= tol.CHECK_TENSION_RTOL:
        failures.append(f"compression {compression:.2e}")
    if crossings:
        failures.append(f"{crossings} self-intersecting link pair(s)")
    return Residuals(mismatch, miss, compression, 0.0, 0.0, crossings, not failures, tuple(failures))
