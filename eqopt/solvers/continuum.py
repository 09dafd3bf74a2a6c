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

The independent check of a continuum answer (:func:`eqopt.solvers.continuum_check.check_continuum`)
integrates the paper's equations afresh over every link from the reported state at its first node: for
a dead load (gravity, non-uniform weight) the force balance in closed form and Gauss quadrature of the
tangent, for every other load classical RK4; it measures how far that lands from the next node's
reported state and from the reported link tension, the miss at the supports, the sign of the tension,
self-crossings, and for a grounded answer the nodes' distance from the line, their slope and the
pressure's sign.
"""

from __future__ import annotations

import time
from typing import ClassVar

import numpy as np

from ..evidence import Evidence, GroundedRun
from ..result import Status
from ..warm import WarmState
from .base import DiscreteProblem, RawSolution, SolveOptions
from .continuum_check import check_continuum

__all__ = ["ContinuumBackend", "check_continuum"]

#: the warm data of every continuum answer: none besides the method (frozen and empty: one object serves)
_WARM = WarmState(method="continuum")


class ContinuumBackend:
    """``method="continuum"``: the smooth solution of the paper's BVP (see the module docstring)."""

    name: ClassVar[str] = "continuum"
    supports_self_contact: ClassVar[bool] = False

    def applicable(self, problem: DiscreteProblem) -> str | None:
        from .base import beyond_scope
        beyond = beyond_scope(problem, "continuum")
        if beyond:
            return beyond
        from ..theory.continuum import continuum_scope
        why_not = continuum_scope(problem.scene)
        return None if why_not is None else why_not + ": use a discrete method (method='auto')"

    def exact_for(self, problem: DiscreteProblem) -> str | None:
        return None  # opt-in only: auto keeps one (discrete) model for every regime

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm=None,
              contact_pairs: np.ndarray | None = None) -> RawSolution:
        from ..theory.continuum import continuum_equilibrium
        t0 = time.perf_counter()
        scene = problem.scene
        N = problem.N
        # gravity alone (any sign) has the critical roots +-pi/2 only, whose stripes are pi wide: no relevant
        # roots, Theorem 1 never applies (its critical length is infinite) - the mooring lines' case, decided
        # here without the theory's root machinery
        theorem = scene.load.is_slope_only and (not scene.load.terms or any(t.kind != "g" for t in scene.load.terms))
        if theorem:
            from ..theory.roots import critical_length
        if theorem and scene.length > critical_length(scene.load, scene.span):
            # the paper's Theorem 1 decides at once: no smooth, non-self-intersecting solution exists
            return RawSolution(np.full((N + 1, 2), np.nan), np.full(N, np.nan), Status.NOT_SMOOTH, "theorem 1",
                               0, time.perf_counter() - t0, "continuum",
                               message=(f"no smooth equilibrium: the load has relevant critical roots and "
                                        f"L = {scene.length:g} exceeds Theorem 1's critical length "
                                        f"{critical_length(scene.load, scene.span):.6g}; the string kinks or "
                                        "touches itself - use a discrete method (method='auto')"))
        pair = None
        if scene.y0 == 0.0 and not scene.all_obstacles:
            from ..theory.pairs import identify_pair
            pair = identify_pair(scene.load)
        if pair is not None and scene.length_ratio > 1.0:
            from ..theory.ranges import nonsmooth_range   # imported for the paper's pairs only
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
        state = ce.node_state
        forces = np.zeros((0, 3))
        if ce.grounded is not None:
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
        evidence = Evidence(start=f"continuum: {ce.method}", continuum_state=state, continuum_curve=ce.evaluate)
        steps = int(ce.smooth.homotopy_steps) if ce.smooth is not None else 0
        return RawSolution(np.asarray(ce.nodes, dtype=float) / Lu, np.asarray(ce.tensions, dtype=float) / Tu,
                           Status.SOLVED, ce.status.value, steps, elapsed, "continuum", obstacle_forces=forces,
                           message=message, evidence=evidence, warm=_WARM)
