"""The continuum method: the paper's equations (2)-(3) solved for the string itself, no lumping.

``solve(scene, method="continuum")`` returns the smooth solution of the boundary-value problem
(:func:`eqopt.theory.continuum.continuum_equilibrium`: closed forms for the catenary, parabola,
circular arc and the g - w catenary, Chebyshev collocation with Newton otherwise), sampled at the
``segments + 1`` equally spaced arc-length points of the discrete model, with the tension at the
link midpoints - the same :class:`~eqopt.result.Equilibrium` as a discrete answer, but without the
O(1/N^2) discretisation error.

It is exact only where the equilibrium is smooth: a free string (no ground, no obstacles) whose
smooth solution has T > 0 and does not cross itself, or a uniform catenary (gravity alone) resting
on one frictionless ground line, horizontal or inclined (:mod:`eqopt.theory.grounded`: hanging
catenaries tangent to the line at exact touchdowns, the grounded part straight along it; the line's
pressure lumped on the grounded nodes as obstacle contacts, the exact touchdowns and reactions in
the result).  Otherwise the status is NOT_SMOOTH and says why: inside the paper's critical ranges
the string kinks or touches itself; on the ground both supports may lie on the line or the string
may slide down a steep line, which only the discrete methods represent.  Other obstacles are
refused before solving.  ``auto`` never picks it (the discrete methods describe every regime; use
this method when a smooth answer is wanted at full accuracy).

The independent check of a continuum answer (:func:`check_continuum`) integrates the paper's
equations afresh over every link from the reported state at its first node (classical RK4, all
links at once; on a grounded run the equations of a string lying on the line, links holding a
touchdown split there) and measures how far it lands from the next node's reported state and from
the reported link tension, the miss at the supports, the sign of the tension, self-crossings, and
for a grounded answer the nodes' distance from the line, their slope and the pressure's sign.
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
#: (all links together) until the finer of two resolutions is within CHECK_REFINE_RTOL times the accepted
#: mismatch, at most CHECK_MAX_SUBSTEPS sub-steps per link (measured: smooth cases settle at 4-16; the
#: near-wedge g - 0.66h with its apex between two of 11 nodes needs ~500 - a step fixed by the curvature at
#: the nodes missed it by 2e-4)
CHECK_STEP = 2e-3
CHECK_REFINE_RTOL = 1e-2
CHECK_MAX_SUBSTEPS = 4096
#: RK4's error falls 16-fold when the step halves, so the finer of two resolutions is off by about
#: their difference / 15 (Richardson): that estimate, not the difference itself, must meet the target
RK4_DOUBLING_GAIN = 15.0
#: the accepted deviation of the nodes from the freshly integrated curve (see eqopt.tolerances)
CONTINUUM_ODE_RTOL = tol.CONTINUUM_CHECK_RTOL


class ContinuumBackend:
    """``method="continuum"``: the smooth solution of the paper's BVP (see the module docstring)."""

    name: ClassVar[str] = "continuum"
    supports_self_contact: ClassVar[bool] = False

    def applicable(self, problem: DiscreteProblem) -> str | None:
        from ..theory.continuum import continuum_scope
        why_not = continuum_scope(problem.scene)
        return None if why_not is None else why_not + ": use a discrete method (method='auto')"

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
        pair = identify_pair(scene.load) if scene.y0 == 0.0 and not scene.all_obstacles else None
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
            why = ("the string cannot rest smoothly on the ground line" if scene.all_obstacles else
                   "inside the critical ranges the string kinks or touches itself")
            return RawSolution(np.full((N + 1, 2), np.nan), np.full(N, np.nan), Status.NOT_SMOOTH, ce.status.value,
                               0, elapsed, "continuum",
                               message=(f"no smooth equilibrium ({ce.status.value}: {ce.message}); {why} - use a "
                                        "discrete method (method='auto')"))
        Lu, Tu = problem.length_unit, problem.tension_unit
        s_nodes = np.linspace(0.0, scene.length, N + 1)
        _, _, a_nodes, t_nodes = ce.evaluate(s_nodes)
        state = (np.asarray(a_nodes, dtype=float), np.asarray(t_nodes, dtype=float))
        forces = np.zeros((0, 3))
        if ce.grounded is not None:
            from ..readout import GroundedRun
            c = ce.grounded
            p1, p2 = c.touchdown_points
            state = state + ((GroundedRun(0, c.s1, c.s2, p1, p2, c.pressure),),)
            forces = ce.obstacle_forces.copy()
            forces[:, 2] /= Tu
            message = (f"catenary resting on the ground line (closed form): touchdowns at s = {c.s1:.10g} and "
                       f"{c.s2:.10g}, grounded length {c.grounded_length:.10g}, ground pressure {c.pressure:.6g} "
                       "per unit length")
        else:
            message = f"smooth solution of the continuum BVP ({ce.method})" + (
                "; it hangs clear of the ground line" if ce.clear_of_ground else "")
        evidence = Evidence(start=f"continuum: {ce.method}", continuum_state=state)
        steps = int(ce.smooth.homotopy_steps) if ce.smooth is not None else 0
        return RawSolution(np.asarray(ce.nodes, dtype=float) / Lu, np.asarray(ce.tensions, dtype=float) / Tu,
                           Status.SOLVED, ce.status.value, steps, elapsed, "continuum", obstacle_forces=forces,
                           message=message, evidence=evidence)


def check_continuum(scene: Scene, nodes: np.ndarray, tension: np.ndarray, state: tuple | None) -> Residuals:
    """Independent check of a continuum answer (physical units; see the module docstring).

    ``state`` = (slopes, tensions) reported at the nodes, and for a string resting on an obstacle its
    grounded runs (:class:`eqopt.readout.GroundedRun`).  Every link's stretch of the string is
    integrated afresh from its first node's reported state (x, y, alpha, T) with classical RK4, all
    links at once, step doubling until two resolutions agree, and must land on the next node's
    reported state; half-way it must meet the reported link tension.  On a grounded run the equations
    are those of a string lying on the line: straight (alpha' = 0), T' = f_t; a link holding a
    touchdown is integrated in two pieces split there.  ``force`` holds the largest mismatch
    (positions and tensions relative to x0 and the largest tension, slopes in rad), ``stretch`` the
    miss of the end nodes at the supports (relative to x0), ``compression`` the most negative tension
    relative to the largest, ``penetration`` the deepest node below an obstacle and the largest
    distance of a grounded node from its line or of its slope from the line's (relative to x0 / rad);
    a grounded run must be pressed onto the line (f_n <= 0 along it would lift it).
    """
    r = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    N = scene.segments
    bad = Residuals(np.inf, np.inf, np.inf, np.inf, 0.0, 0, False, ("shape or non-finite values",))
    if state is None:
        return bad
    runs = tuple(state[2]) if len(state) > 2 else ()
    a_n, T_n = (np.asarray(v, dtype=float) for v in state[:2])
    if r.shape != (N + 1, 2) or T.shape != (N,) or a_n.shape != (N + 1,) or T_n.shape != (N + 1,) or not (
            np.all(np.isfinite(r)) and np.all(np.isfinite(T)) and np.all(np.isfinite(a_n))
            and np.all(np.isfinite(T_n))):
        return bad
    load, L, x0 = scene.load, scene.length, scene.x0
    l = L / N
    s0 = np.arange(N) * l
    t_ref = max(float(np.max(np.abs(T))), float(np.max(np.abs(T_n))), 1e-300)
    pieces, mid_after = _link_pieces(s0, l, runs)

    def rhs(s, u, grounded):
        sigma = None if load.is_slope_only else s / L
        a, t = u[2], u[3]
        bend = load.f_n(a, sigma) / t
        if grounded is not None:
            bend = np.where(grounded, 0.0, bend)
        return np.array([np.cos(a), np.sin(a), bend, load.f_t(a, sigma)])

    def integrate(m):
        """RK4 over every link at once, m sub-steps per piece: the end states and the mid-link tensions."""
        u = np.array([r[:-1, 0], r[:-1, 1], a_n[:-1], T_n[:-1]])
        s, mids = s0.copy(), []
        for length, grounded in pieces:
            share = float(np.max(length)) / l        # sub-steps in proportion to the longest piece
            if share == 0.0:
                mids.append(u[3].copy())
                continue
            n = max(1, int(math.ceil(m * share - 1e-9)))
            h = float(length[0]) / n if np.ptp(length) == 0.0 else length / n   # a scalar is cheaper
            for _ in range(n):
                k1 = rhs(s, u, grounded)
                k2 = rhs(s + 0.5 * h, u + 0.5 * h * k1, grounded)
                k3 = rhs(s + 0.5 * h, u + 0.5 * h * k2, grounded)
                k4 = rhs(s + h, u + h * k3, grounded)
                u = u + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                s = s + h
            mids.append(u[3].copy())
        return u, np.choose(mid_after, mids)

    def gap(u, v):
        return max(float(np.max(np.hypot(u[0] - v[0], u[1] - v[1]))) / x0, float(np.max(np.abs(u[2] - v[2]))),
                   float(np.max(np.abs(u[3] - v[3]))) / t_ref)

    # step doubling: refine (all links together) until two resolutions agree far below the accepted mismatch
    m = max(2, 2 * int(math.ceil(l / (CHECK_STEP * L) / 2)))
    u, mid = integrate(m)
    while True:
        u2, mid2 = integrate(2 * m)
        settled = gap(u, u2) / RK4_DOUBLING_GAIN <= CHECK_REFINE_RTOL * CONTINUUM_ODE_RTOL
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
    penetration = _contact_defects(scene, r, a_n, runs, failures)
    if not mismatch <= CONTINUUM_ODE_RTOL:
        failures.append(f"the paper's equations integrated over a link miss the next node by {mismatch:.2e} "
                        f"> {CONTINUUM_ODE_RTOL:g}")
    if not miss <= CONTINUUM_ODE_RTOL:
        failures.append(f"the end nodes miss the supports by {miss:.2e} x0 > {CONTINUUM_ODE_RTOL:g}")
    if not compression <= tol.CHECK_TENSION_RTOL:
        failures.append(f"compression {compression:.2e}")
    if crossings:
        failures.append(f"{crossings} self-intersecting link pair(s)")
    return Residuals(mismatch, miss, compression, 0.0, penetration, crossings, not failures, tuple(failures))


def _link_pieces(s0: np.ndarray, l: float, runs) -> tuple[list, np.ndarray]:
    """Split every link [s0, s0 + l] at its midpoint and at the touchdowns inside it (up to two: a short
    run may lie inside one link): four pieces per link (lengths, grounded? or None) and which piece
    ends at the midpoint."""
    mid = s0 + 0.5 * l
    extra = [mid.copy(), mid.copy()]
    filled = np.zeros(s0.shape, dtype=int)
    for run in runs:
        for s_td in (run.s_start, run.s_end):
            for k in np.flatnonzero((s0 < s_td) & (s_td < s0 + l)):
                extra[min(filled[k], 1)][k] = s_td
                filled[k] += 1
    b = np.sort(np.array([s0, mid, extra[0], extra[1], s0 + l]), axis=0)
    centre = 0.5 * (b[:-1] + b[1:])
    grounded = np.zeros(centre.shape, dtype=bool)
    for run in runs:
        grounded |= (centre > run.s_start) & (centre < run.s_end)
    pieces = [(b[j + 1] - b[j], grounded[j] if grounded[j].any() else None) for j in range(4)]
    return pieces, np.argmax(b[1:] == mid[None, :], axis=0)


def _contact_defects(scene: Scene, r: np.ndarray, a_n: np.ndarray, runs, failures: list) -> float:
    """Nodes below an obstacle, grounded nodes off their line or not along it, a run not pressed onto it."""
    x0, L = scene.x0, scene.length
    s = np.linspace(0.0, L, r.shape[0])
    worst = 0.0
    for ob in scene.all_obstacles:
        worst = max(worst, float(max(-np.min(ob.signed_distance(r)), 0.0)) / x0)
    for run in runs:
        ob = scene.all_obstacles[run.obstacle]
        n = np.asarray(ob.normal, dtype=float)
        theta = math.atan2(-n[0], n[1])
        on = (s >= run.s_start) & (s <= run.s_end)
        worst = max(worst, float(np.max(np.abs(ob.signed_distance(r[on])), initial=0.0)) / x0,
                    float(np.max(np.abs(a_n[on] - theta), initial=0.0)))
        if not float(scene.load.f_n(np.array([theta]))[0]) > 0.0:
            failures.append(f"the load does not press the run s = {run.s_start:.6g}..{run.s_end:.6g} onto the "
                            "obstacle (f_n <= 0 along it)")
    if not worst <= CONTINUUM_ODE_RTOL:
        failures.append(f"obstacle contact off by {worst:.2e} (a node below an obstacle, or a grounded node off "
                        f"its line or its slope) > {CONTINUUM_ODE_RTOL:g}")
    return worst
