"""Half the resolution as a start, before the equations back-end answers NO_EQUILIBRIUM.

The shooting starts of :mod:`eqopt.solvers.shooting` and the least squares can miss an equilibrium at
one N that they find at N/2: the shooting map is exponentially sensitive where the tension stays near a
nodal load over many links, so its resolution decides (measured: gravity against wind at w/g = 2.145 and
2.3, L/x0 = 1.5, found at N = 50 and 200 but not at N = 100, where every shooting state crossed itself).
Before the back-end claims that no equilibrium exists, :func:`coarse_seed` solves the same scene at N/2
(one level: that solve does not seed from N/4), resamples its nodes and link tensions at the N + 1 equally
spaced arc lengths and hands them to Newton (with the blunting of :mod:`eqopt.solvers.blunting`).  The
answer is checked like any other; only the claim of non-existence costs the extra solve.
"""

from __future__ import annotations

import threading

import numpy as np

from ..constraints import RowKind
from ..result import Status
from .base import DiscreteProblem

__all__ = ["coarse_seed", "MIN_COARSE_SEGMENTS"]

#: the coarse model keeps at least this many links (below, its states say little about the fine ones)
MIN_COARSE_SEGMENTS = 20

_ACTIVE = threading.local()  # set while the coarse solve runs: it does not seed from a coarser one


def coarse_seed(backend, problem: DiscreteProblem, cons, options, tried: list):
    """((Newton's outcome, its constraint set) from the N/2 solution resampled, or None; iterations)."""
    N, Nc = problem.N, problem.N // 2
    if Nc < MIN_COARSE_SEGMENTS or getattr(_ACTIVE, "on", False):
        return None, 0
    coarse = DiscreteProblem.from_scene(problem.scene.replace(segments=Nc))
    _ACTIVE.on = True
    try:
        raw = backend.solve(coarse, options)
    finally:
        _ACTIVE.on = False
    tried.append(f"the scene at N/2 = {Nc} as a start: {raw.status.value} ({raw.iterations} it)")
    if raw.status is not Status.SOLVED:
        return None, raw.iterations
    # both problems are in units of x0 (positions); tensions are converted between their load units
    s_c, s_f = np.linspace(0.0, 1.0, Nc + 1), np.linspace(0.0, 1.0, N + 1)
    r0 = np.column_stack([np.interp(s_f, s_c, raw.nodes[:, 0] * coarse.length_unit),
                          np.interp(s_f, s_c, raw.nodes[:, 1] * coarse.length_unit)]) / problem.length_unit
    mid_c, mid_f = 0.5 * (s_c[:-1] + s_c[1:]), 0.5 * (s_f[:-1] + s_f[1:])
    T0 = np.interp(mid_f, mid_c, raw.tension) * coarse.tension_unit / problem.tension_unit
    got, it = backend._newton_from(problem, cons, f"the N/2 = {Nc} solution resampled", r0, T0,
                                   cons.kind == RowKind.LINK, tried)
    return got, raw.iterations + it
