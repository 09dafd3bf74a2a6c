"""Starting shapes of the equations back-end: warm start, the SOCP of the dead-load part, arcs, the critical polygon.

Each start is a :class:`Start` with a typed :class:`StartKind`; its ``label`` is only for the messages
(``evidence.start``, ``evidence.attempts``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..result import Status
from .base import DiscreteProblem, initial_guess

__all__ = ["Start", "StartKind", "starts", "warm_start", "cold_starts", "critical_root", "critical_polygon_guess"]


class StartKind(enum.Enum):
    """Where a starting shape comes from."""

    WARM = "warm start"                                   #: the nodes (and tensions) of a previous solution
    DEAD_LOAD_SOCP = "SOCP of the dead-load part"         #: the cone programme's equilibrium under the weight alone
    ARC = "arc"                                           #: a sagging or arching circular arc
    CRITICAL_POLYGON = "critical polygon"                 #: vertical strands + a V at the critical slopes


@dataclass(frozen=True, eq=False)
class Start:
    """A starting shape: its kind, the label the messages use, nodes (scaled) and link tensions or None."""

    kind: StartKind
    label: str
    nodes: np.ndarray
    tension: np.ndarray | None = None


def _dead_part_guess(problem: DiscreteProblem):
    """Nodes (scaled) of the equilibrium of the scene's dead-load part (weight only), or None.

    Solved by the SOCP back-end (exact for a dead load with the convex obstacles only), un-polished: only
    a start, so an interior-point answer of reduced accuracy (at N >= 10^4 its force balance is ~0.2
    nodal loads) is still a shape Newton converges from.
    """
    from ..options import SolveOptions
    from . import get_backend
    sc = problem.scene
    dead = sc.load.dead_part()
    if dead.is_zero or float(np.mean(dead.weight_density(np.linspace(0.0, 1.0, 9)))) <= 0.0:
        return None  # no weight, or weight acting upward: nothing to hang from
    keep = tuple(ob for ob in sc.obstacles if ob.is_convex)
    dead_problem = DiscreteProblem.from_scene(sc.replace(load=dead, obstacles=keep, self_contact=False))
    # free points (Scene.points) need their own start: the NLP (which takes them and the rows tying them) solves
    # the dead-load part, and the start is the nodes followed by the points
    raw = get_backend("nlp" if problem.points else "socp").solve(dead_problem, SolveOptions(polish=False), None)
    if raw.status not in (Status.SOLVED, Status.INACCURATE) or not np.all(np.isfinite(raw.nodes)):
        return None
    nodes = np.vstack([raw.nodes, raw.points]) if problem.points else raw.nodes
    return np.asarray(nodes, dtype=float) * dead_problem.length_unit / problem.length_unit


def warm_start(problem: DiscreteProblem, warm) -> Start | None:
    """The warm start (nodes of the right size, tensions when stored), or None."""
    if warm is None or warm.nodes is None or np.shape(warm.nodes) != (problem.N + 1, 2):
        return None
    return Start(StartKind.WARM, "warm start", np.asarray(warm.nodes, dtype=float),
                 None if warm.tension is None else np.asarray(warm.tension, dtype=float))


def cold_starts(problem: DiscreteProblem) -> tuple[Start, ...]:
    """The cold starting shapes, best first: the SOCP of the dead-load part (where the load at the boundary
    slope makes the string sag and there is weight to hang from), the arcs (sagging or arching first as
    that load says) and, where f_n has a critical root and the supports are level, the critical polygon."""
    out = []
    # the sign of the load at the boundary slope says whether the string sags or arches
    scene = problem.scene
    fn = float(scene.load.f_n(scene.boundary_slope, None if scene.load.is_slope_only else 0.5))
    order = (-1.0, 1.0) if fn >= 0 else (1.0, -1.0)
    dead = _dead_part_guess(problem) if fn >= 0 else None
    if dead is not None:
        out.append(Start(StartKind.DEAD_LOAD_SOCP, ("NLP" if problem.points else "SOCP") + " of the dead-load part",
                         dead))
    for bulge in order:
        out.append(Start(StartKind.ARC, "sagging arc" if bulge < 0 else "arching arc", initial_guess(problem, bulge)))
    poly = critical_polygon_guess(problem)
    if poly is not None:
        out.append(Start(StartKind.CRITICAL_POLYGON, "vertical strands + wedge at the critical slope", poly))
    return tuple(out)


def starts(problem: DiscreteProblem, warm) -> list[Start]:
    """Candidate starting shapes, best first: the warm start (when it fits), then :func:`cold_starts`."""
    first = warm_start(problem, warm)
    return ([first] if first is not None else []) + list(cold_starts(problem))


def critical_root(load) -> float | None:
    """The smallest critical root theta in (0, pi/2) of f_n (e.g. theta_p = arccos(g/p)), or None."""
    from ..theory.roots import critical_roots
    if not load.is_slope_only:
        return None
    inside = [float(a) for a in critical_roots(load) if 0.0 < a < 0.5 * np.pi - 1e-9]
    return min(inside) if inside else None


def critical_polygon_guess(problem: DiscreteProblem) -> np.ndarray | None:
    """Vertical strands hanging from both supports joined by a V at the critical slopes +-theta.

    This is the non-smooth equilibrium of gravity against bridge load inside
    the critical range (the V carries no tension: its load resultant vanishes
    at slope +-theta_p), used as a start when f_n has a root in (0, pi/2).
    """
    theta = critical_root(problem.scene.load)
    if theta is None or abs(problem.end[1]) > 1e-12:
        return None
    N, l = problem.N, problem.l
    n = int(round(1.0 / (l * np.cos(theta))))
    if (N - n) % 2:
        n += 1 if n < N else -1
    if n < 2 or n > N or n * l <= 1.0:
        return None
    th = float(np.arccos(1.0 / (n * l)))
    m = (N - n) // 2
    steps = [(0.0, -l)] * m + [(l * np.cos(th), -l * np.sin(th))] * (n // 2)
    steps += [(l * np.cos(th), l * np.sin(th))] * (n - n // 2) + [(0.0, l)] * m
    r = np.vstack([[0.0, 0.0], np.cumsum(np.array(steps), axis=0)])
    r[-1] = problem.end
    # a vertical link has dx = 0 where the bridge/wind load is not differentiable: tilt by a hair
    r[1:m + 1, 0] += 1e-6 * l * np.arange(1, m + 1)
    r[N - m:N, 0] -= 1e-6 * l * np.arange(m, 0, -1)
    return r
