"""The NLP back-end's cold starts: the circular arc on the side the load sags to, moved out of every obstacle.

Moved out of :mod:`eqopt.solvers.nlp` (which imports them back).  :data:`COLD_OBSTACLE_PROBE_ITER` caps the
first cold attempts on a scene with non-convex obstacles (see :meth:`eqopt.solvers.nlp.NLPBackend.solve`).
"""

from __future__ import annotations

import numpy as np

from .base import DiscreteProblem, initial_guess

#: a cold solve among non-convex obstacles (a disk) first tries each side's arc with at most this many IPOPT
#: iterations before the full-length runs: on Disk((0.35, -0.45), 0.15) (L = 1.5 x0, N = 100) the sagging arc
#: lies across the disk and IPOPT's run from it depended on a 1e-10 perturbation of the start (19 of 30 draws
#: ended at the 3000-iteration limit, the rest converged in 69-2320), while the arch converged in 32 for every
#: draw; converging runs from a start that respects the obstacles took 13-140 iterations on the disks measured
COLD_OBSTACLE_PROBE_ITER = 300


def cold_bulge(problem: DiscreteProblem) -> float:
    """-1 (sag below the chord) or +1 (arch above it) for the cold start.

    Sagging whenever there is weight (gravity against pressure starts sagging); for pressure
    alone the sign of h decides (h > 0 acts like gravity).  (Choosing the side by obstacle
    penetration was tried and rejected: from an inverted arch a hanging chain on the ground took
    IPOPT 3000 iterations without converging.  Instead a cold solve that ends infeasible with
    obstacles is retried from the other side, see :meth:`NLPBackend.solve`.)
    """
    has_weight = bool(np.any(problem.model.link_weight != 0.0))
    scene = problem.scene
    if not has_weight and float(scene.load.f_n(scene.boundary_slope, None if scene.load.is_slope_only
                                               else 0.5)) < 0.0:
        return 1.0
    return -1.0


#: a cold start's node inside an obstacle is moved out along the obstacle's normal to this far (units l) outside
COLD_START_CLEARANCE = 1e-2
#: rounds of that projection (a node pushed out of one obstacle into another is moved again)
COLD_START_PROJECTIONS = 3


def cold_guess(problem: DiscreteProblem, bulge: float | None = None) -> np.ndarray:
    """The cold start: the circular arc of :func:`initial_guess` on the side of :func:`cold_bulge`, with every
    node that lies inside an obstacle moved out of it along its normal (any obstacle kind: its signed distance
    and normal).  The start then respects the obstacles and only the convex link constraints are violated,
    which IPOPT restores easily; from inside a disk it had diverged (a string of 1.2 x0 hanging through
    Disk((0.5, -0.15), 0.2): 3000 iterations, 3.4 s, the last iterate 2.4 x0 below the supports; projected:
    66 iterations, 0.18 s)."""
    r = initial_guess(problem, cold_bulge(problem) if bulge is None else bulge)
    inner = r[1:-1]
    for _ in range(COLD_START_PROJECTIONS):
        moved = False
        for ob in problem.obstacles:
            d = np.asarray(ob.signed_distance(inner), dtype=float)
            bad = d < 0.0
            if bad.any():
                inner[bad] += (COLD_START_CLEARANCE * problem.l - d[bad])[:, None] * ob.normal_at(inner[bad])
                moved = True
        if not moved:
            break
    return r
