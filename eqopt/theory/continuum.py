"""The continuum solution sampled like a discrete one (for ``solve(scene, method="continuum")``).

``continuum_equilibrium(scene)`` solves the paper's BVP with :func:`eqopt.theory.smooth_solution`
and samples it at ``segments + 1`` equally spaced arc-length points (the nodes of the discrete
model) and its tension at the link midpoints, so it can be compared with / wrapped as an
``Equilibrium``.

A uniform catenary (gravity alone) above one ground line (a half-plane whose admissible side is
above it) is solved in closed form with the part resting on the line
(:mod:`eqopt.theory.grounded`); the line's pressure is lumped on the nodes like the discrete model's
contact forces (each grounded node carries the pressure times its share of the grounded length, the
first and last grounded nodes up to the touchdowns).  Other scenes with obstacles get NOT_CONVERGED
with the reason, before any solve (:func:`continuum_scope` says which scenes are covered).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from ..scene import Scene
from ..geometry import arc_grid
from .closed import identify
from .grounded import GroundedCatenary, grounded_catenary, line_of
from .record import Record
from .smooth_status import SolveStatus

if TYPE_CHECKING:   # the reference solver is imported where a free string is solved (a grounded line needs none)
    from .smooth import SmoothSolution

__all__ = ["ContinuumEquilibrium", "continuum_equilibrium", "continuum_scope"]


class ContinuumEquilibrium(Record):
    """Nodes (samples, 2) at equal arc-length spacing, link-midpoint tensions (samples - 1,), a status.

    ``evaluate``: (x, y, a, T) at arc lengths s, None when nothing was solved; ``grounded``: the closed form
    resting on the ground line (None for a free string); ``obstacle_forces``: (node, obstacle index, force) of the
    ground's pressure lumped on the grounded interior nodes; ``clear_of_ground``: True when a ground line is
    present but the string does not touch it (the plain catenary); ``node_state``: (slopes, tensions) at the
    samples (the state the independent check starts every link from).  Frozen; compared by identity (array
    fields); a plain class, not a dataclass (:mod:`eqopt.theory.record`: ~1.2 ms less to create on the route's
    first call)."""

    _fields = ("status", "message", "nodes", "tensions", "smooth", "evaluate", "method", "grounded",
               "obstacle_forces", "clear_of_ground", "node_state")
    _no_repr = frozenset({"evaluate", "node_state"})

    def __init__(self, status: SolveStatus, message: str, nodes: np.ndarray, tensions: np.ndarray,
                 smooth: SmoothSolution | None, evaluate: Callable | None = None, method: str = "",
                 grounded: GroundedCatenary | None = None, obstacle_forces: np.ndarray | None = None,
                 clear_of_ground: bool = False, node_state: tuple[np.ndarray, np.ndarray] | None = None):
        self._store({"status": status, "message": message, "nodes": nodes, "tensions": tensions, "smooth": smooth,
                     "evaluate": evaluate, "method": method, "grounded": grounded,
                     "obstacle_forces": np.zeros((0, 3)) if obstacle_forces is None else obstacle_forces,
                     "clear_of_ground": clear_of_ground, "node_state": node_state})

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.SOLVED


def continuum_scope(scene: Scene) -> str | None:
    """None if the continuum method covers ``scene``'s obstacles, else why not: a free string, or a uniform
    catenary (gravity alone) above one ground line (a half-plane with the admissible side above it)."""
    return _scope(scene)[0]


#: the last scene _scope answered and its answer: solve(method="continuum") asks twice for the same (immutable)
#: scene, once to accept it (the back-end's ``applicable``) and once to solve it (identify probes the load)
_LAST_SCOPE: list = [None, None]


def _scope(scene: Scene):
    """(continuum_scope's answer, the load's classical coefficients when a ground line is covered)."""
    last, answer = _LAST_SCOPE
    if last is scene:
        return answer
    answer = _scope_of(scene)
    _LAST_SCOPE[:] = [scene, answer]
    return answer


def _scope_of(scene: Scene):
    obstacles = scene.all_obstacles
    if any(getattr(t, "positional", False) for t in scene.load.terms):
        return ("a load term depends on where the string lies (snow shadowing or drift), which the continuum "
                "equations f_n(alpha, s) cannot express"), None
    if not obstacles:
        return None, None
    if len(obstacles) > 1 or line_of(obstacles[0]) is None:
        return ("the continuum method handles a free string, or a catenary above one ground line (a half-plane "
                "whose admissible side is above it); this scene has "
                + ", ".join(type(o).__name__ for o in obstacles)), None
    coeffs = identify(scene.load)
    if coeffs is None or coeffs.kind != "catenary" or coeffs.w != 0.0 or not coeffs.g > 0.0:
        return (f"with a ground line the continuum method handles uniform gravity alone (a catenary resting on the "
                f"line), not the load {scene.load!r}"), None
    return None, coeffs


def continuum_equilibrium(scene: Scene, samples: int | None = None, *, branch: str = "auto") -> ContinuumEquilibrium:
    """The smooth solution of ``scene`` at ``samples`` (default ``scene.segments + 1``) arc-length points."""
    if not isinstance(scene, Scene):
        raise ValueError(f"continuum_equilibrium needs an eqopt Scene, got {scene!r}")
    n = scene.segments + 1 if samples is None else samples
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"samples must be an integer >= 2, got {samples!r}")
    empty = np.empty((0, 2)), np.empty(0)
    why_not, coeffs = _scope(scene)
    if why_not:
        return ContinuumEquilibrium(SolveStatus.NOT_CONVERGED, why_not, *empty, None)
    s = arc_grid(scene.length, int(n))
    at = np.concatenate([s, 0.5 * (s[:-1] + s[1:])])      # the samples and the link midpoints, evaluated at once
    clear = False
    if scene.all_obstacles:
        h, m = line_of(scene.all_obstacles[0])
        out = grounded_catenary(scene.length, scene.span, coeffs.g, h, m)
        if out.curve is not None:
            curve = out.curve
            nodes, tensions, state = _sampled(curve.evaluate, at, s.size)
            return ContinuumEquilibrium(SolveStatus.SOLVED, out.message, nodes, tensions, None, curve.evaluate,
                                        "closed form resting on the ground line", curve,
                                        _lumped_pressure(curve, s), node_state=state)
        if out.kind != "free":
            status = SolveStatus.NOT_CONVERGED if out.kind == "not converged" else SolveStatus.NONPOSITIVE_TENSION
            return ContinuumEquilibrium(status, out.message, *empty, None)
        clear = True   # the plain catenary: the smooth solver reads the length, span and load only, never the
        # obstacles, so the scene goes as it is (a scene.replace(ground=None) re-validated it: ~30 us a call)
    from .smooth import smooth_solution
    sol = smooth_solution(scene, branch=branch)
    if sol.evaluate is None:
        return ContinuumEquilibrium(sol.status, sol.message, *empty, sol)
    nodes, tensions, state = _sampled(sol.evaluate, at, s.size)
    message = sol.message + ("; it hangs clear of the ground line" if clear else "")
    return ContinuumEquilibrium(sol.status, message, nodes, tensions, sol, sol.evaluate, sol.method, None,
                                clear_of_ground=clear, node_state=state)


def _sampled(evaluate, at, n):
    """Nodes (n, 2), midpoint tensions (n - 1,) and (slopes, tensions) at the nodes from one evaluation at
    ``at`` (the n samples, then the n - 1 midpoints)."""
    x, y, a, t = (np.asarray(v, dtype=float) for v in evaluate(at))
    nodes = np.empty((n, 2))
    nodes[:, 0], nodes[:, 1] = x[:n], y[:n]
    return nodes, t[n:], (a[:n], t[:n])


def _lumped_pressure(curve: GroundedCatenary, s: np.ndarray) -> np.ndarray:
    """(node, 0, force): the line's pressure times each grounded interior node's share of the grounded
    length (the share [s_k - l/2, s_k + l/2], from the touchdown for the first and to it for the last)."""
    inside = np.flatnonzero((s >= curve.s1) & (s <= curve.s2))
    inside = inside[(inside > 0) & (inside < s.size - 1)]
    if inside.size == 0:
        return np.zeros((0, 3))
    l = s[1] - s[0]
    lo = s[inside] - 0.5 * l
    hi = s[inside] + 0.5 * l
    if s[inside[0] - 1] < curve.s1:     # the run starts at a touchdown, not at a support
        lo[0] = curve.s1
    if s[inside[-1] + 1] > curve.s2:
        hi[-1] = curve.s2
    force = curve.pressure * (hi - lo)
    return np.column_stack([inside, np.zeros(inside.size), force])
