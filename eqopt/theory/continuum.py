"""The continuum solution sampled like a discrete one (for ``solve(scene, method="continuum")``).

``continuum_equilibrium(scene)`` solves the paper's BVP with :func:`eqopt.theory.smooth_solution`
and samples it at ``segments + 1`` equally spaced arc-length points (the nodes of the discrete
model) and its tension at the link midpoints, so it can be compared with / wrapped as an
``Equilibrium``.  The continuum ignores obstacles and the ground: such scenes get NOT_CONVERGED
with the reason, before any solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scene import Scene
from .smooth import SmoothSolution, SolveStatus, smooth_solution

__all__ = ["ContinuumEquilibrium", "continuum_equilibrium"]


@dataclass(frozen=True)
class ContinuumEquilibrium:
    """Nodes (samples, 2) at equal arc-length spacing, link-midpoint tensions (samples - 1,), a status."""

    status: SolveStatus
    message: str
    nodes: np.ndarray
    tensions: np.ndarray
    smooth: SmoothSolution | None

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED


def continuum_equilibrium(scene: Scene, samples: int | None = None, *, branch: str = "auto") -> ContinuumEquilibrium:
    """The smooth solution of ``scene`` at ``samples`` (default ``scene.segments + 1``) arc-length points."""
    if not isinstance(scene, Scene):
        raise ValueError(f"continuum_equilibrium needs an eqopt Scene, got {scene!r}")
    n = scene.segments + 1 if samples is None else samples
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    empty = np.empty((0, 2)), np.empty(0)
    if scene.all_obstacles:
        return ContinuumEquilibrium(SolveStatus.NOT_CONVERGED, "the continuum method handles free strings only: "
                                    "this scene has a ground or obstacles", *empty, None)
    sol = smooth_solution(scene, branch=branch)
    if sol.evaluate is None:
        return ContinuumEquilibrium(sol.status, sol.message, *empty, sol)
    s = np.linspace(0.0, scene.length, int(n))
    x, y, _, _ = sol.evaluate(s)
    mids = 0.5 * (s[:-1] + s[1:])
    tensions = np.asarray(sol.evaluate(mids)[3], dtype=float)
    return ContinuumEquilibrium(sol.status, sol.message, np.column_stack([x, y]), tensions, sol)
