"""Starting shapes of the equations back-end: warm start, the SOCP of the dead-load part, arcs, the critical polygon."""

from __future__ import annotations

import numpy as np

from ..result import Status
from .base import DiscreteProblem, SolveOptions, initial_guess

__all__ = ["starts", "critical_root", "critical_polygon_guess"]


def _dead_part_guess(problem: DiscreteProblem):
    """Nodes of the SOCP solution of the scene's dead-load part (weight only), or None."""
    from ..loads import Load
    load = problem.scene.load
    if load.g <= 0 and not load.weights:
        return None
    dead = Load(g=load.g, weights=load.weights)
    if dead.is_zero:
        return None
    try:
        from . import get_backend
        socp = get_backend("socp")
        sc = problem.scene
        keep = tuple(ob for ob in sc.obstacles if ob.is_convex)
        sub = DiscreteProblem.from_scene(sc.replace(load=dead, obstacles=keep))
        raw = socp.solve(sub, SolveOptions(polish=False))
    except Exception:  # noqa: BLE001 - the conic back-end is optional here: only a starting point
        return None
    if raw.status not in (Status.SOLVED, Status.INACCURATE):
        return None
    # the dead-part problem is scaled by its own load scale; lengths are the same (x0)
    return np.asarray(raw.nodes, dtype=float)


def starts(problem: DiscreteProblem, warm: dict | None):
    """Candidate starting shapes, best first: (label, nodes, tension or None)."""
    out = []
    if warm and warm.get("nodes") is not None and np.shape(warm["nodes"]) == (problem.N + 1, 2):
        out.append(("warm start", np.asarray(warm["nodes"], dtype=float),
                    None if warm.get("tension") is None else np.asarray(warm["tension"], dtype=float)))
    # the sign of the load at the boundary slope says whether the string sags or arches
    scene = problem.scene
    fn = float(scene.load.f_n(scene.boundary_slope, 0.5 if scene.load.weights else None))
    order = (-1.0, 1.0) if fn >= 0 else (1.0, -1.0)
    dead = _dead_part_guess(problem) if fn >= 0 else None
    if dead is not None:
        out.append(("SOCP of the dead-load part", dead, None))
    for bulge in order:
        out.append(("sagging arc" if bulge < 0 else "arching arc", initial_guess(problem, bulge), None))
    poly = critical_polygon_guess(problem)
    if poly is not None:
        out.append(("vertical strands + wedge at the critical slope", poly, None))
    return out


def critical_root(load, lo: float = 1e-6, hi: float = np.pi / 2 - 1e-6) -> float | None:
    """The smallest root theta in (0, pi/2) of f_n(theta) (e.g. theta_p = arccos(g/p)), or None."""
    if load.weights:
        return None
    a = np.linspace(lo, hi, 2001)
    f = load.f_n(a)
    s = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    if s.size == 0:
        return None
    x0, x1 = a[s[0]], a[s[0] + 1]
    for _ in range(60):
        xm = 0.5 * (x0 + x1)
        if np.sign(load.f_n(xm)) == np.sign(load.f_n(x0)):
            x0 = xm
        else:
            x1 = xm
    return 0.5 * (x0 + x1)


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
