"""What engineers read off an equilibrium: support reactions, touchdown points, tension along the string.

The link tensions of the discrete model sit at the link midpoints ``s = (j + 1/2) l``; read at the
end links they are first-order (O(l)) approximations of the tension at the supports.  The
quantities here are second order (O(l^2)) in the link length:

* **reactions** from the nodal force balance at each support: the support holds the end link's
  pull *and* the share of the load lumped at the support node (half of the end link's load), so
  ``R_0 = -(F_0 + T_0 e_0)`` and ``R_N = -(F_N - T_{N-1} e_{N-1})`` — the continuum balance of the
  half link ``T(0) t(0) = T(l/2) t(l/2) + int_0^{l/2} f ds`` to O(l^2);
* **a support lying on an obstacle** (an anchor on the seabed): in the string the obstacle, not the
  support, carries the half link next to it, ``T(0) t(0) = T(l/2) t(l/2) + int_0^{l/2} (f + p n) ds``,
  and the string leaves the support along the surface, so the continuum reaction ``-T(0) t(0)`` has no
  normal component.  The discrete support holds that half link's pressure (the lumped node 0 has no
  contact row): the read-out hands the normal component of the nodal balance to the obstacle.  With
  the neighbour node in contact that is all of it (the reaction is the tangential part; on flat ground
  under a normal load exactly ``-T_0 e_0``, the first link's tension: no lumping error at all); with the
  neighbour free (the touchdown within the first link), at most the half link's pressing load
  ``-F_0 . n`` (the rest is the support's).  :func:`nodal_reactions` keeps the plain nodal balance;
* **tension as a function of arc length**: piecewise linear through the link-midpoint tensions,
  closed at both ends by the support tensions ``|R|``;
* **touchdown points** on obstacles (a string resting on the ground): the free part leaves the
  obstacle tangentially, so its gap grows like ``kappa (s - s_td)^2 / 2``; the square root of the
  gap of the first two free nodes is linear in s and its zero is the touchdown ``s_td`` (exact for a
  parabolic lift-off, O(l^2) otherwise).  The grounded length is the arc length between touchdowns.

A continuum answer (``method="continuum"``) has no lumping error to correct: it passes its exact
state (the slopes and tensions at the nodes, and its :class:`GroundedRun` on the ground line) and the
reactions are then ``-T(0) t(0)`` and ``T(L) t(L)``, the touchdowns those of the closed form.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .discrete import LoadModel
from .evidence import GroundedRun   # defined with the evidence that carries it, re-exported here
from .scene import Scene

#: A support counts as lying on an obstacle when its gap is below this fraction of a link length
#: (the supports are given by the user, so only round-off separates them from the surface).
_ON_OBSTACLE = 1e-9

__all__ = ["Reactions", "Touchdown", "GroundedRun", "nodal_reactions", "support_reactions", "tension_at",
           "touchdowns"]


@dataclass(frozen=True)
class Reactions:
    """Forces of the supports on the string (physical units), and the string's tension at them.

    ``left`` / ``right``: (Fx, Fy) exerted by the support at s = 0 / s = L on the string;
    ``tension``: (|R_left|, |R_right|), the continuum tension T(0), T(L) to O(l^2).  The string pulls
    each support with the opposite vector (the fairlead / anchor load).
    """

    left: tuple[float, float]
    right: tuple[float, float]
    tension: tuple[float, float]

    def as_dict(self) -> dict:
        return {"left": list(self.left), "right": list(self.right), "tension": list(self.tension)}


@dataclass(frozen=True)
class Touchdown:
    """Where the string leaves an obstacle: arc length ``s``, point ``(x, y)``, the obstacle index and
    the last node in contact; ``interpolated`` is False when there were too few free nodes to
    interpolate (then the contact node itself is reported)."""

    obstacle: int
    s: float
    point: tuple[float, float]
    node: int
    interpolated: bool

    def as_dict(self) -> dict:
        return {"obstacle": self.obstacle, "s": self.s, "point": list(self.point), "node": self.node,
                "interpolated": self.interpolated}


def support_reactions(scene: Scene, nodes: np.ndarray, tension: np.ndarray, contacts=(),
                      state: tuple | None = None, obstacle_contacts=()) -> Reactions:
    """Support reactions, O(l^2) (see the module docstring): the nodal balance at both supports, with the
    half link next to a support that lies on an obstacle handed to the obstacle (``obstacle_contacts``: the
    result's :class:`~eqopt.result.ObstacleContact` s), or a continuum answer's exact ``state`` (slopes,
    tensions at the nodes[, grounded runs])."""
    if state is not None:
        a, t = np.asarray(state[0], dtype=float), np.asarray(state[1], dtype=float)
        R0 = -t[0] * np.array([np.cos(a[0]), np.sin(a[0])])
        RN = t[-1] * np.array([np.cos(a[-1]), np.sin(a[-1])])
        return Reactions((float(R0[0]), float(R0[1])), (float(RN[0]), float(RN[1])), (float(t[0]), float(t[-1])))
    r = np.asarray(nodes, dtype=float)
    R0, RN, F = _nodal(scene, r, tension, contacts)
    if scene.all_obstacles:
        touching = {(int(oc.node), int(oc.obstacle)) for oc in obstacle_contacts}
        N = r.shape[0] - 1
        R0 = _on_obstacle(scene, r, R0, F[0], 0, 1, touching)
        RN = _on_obstacle(scene, r, RN, F[-1], N, N - 1, touching)
    return _reactions(R0, RN)


def nodal_reactions(scene: Scene, nodes: np.ndarray, tension: np.ndarray, contacts=()) -> Reactions:
    """The N-link model's own support forces: minus the nodal balance at each support, the whole load lumped
    on the support node included (what the discrete equilibrium's supports hold; a support on an obstacle
    then holds the half link the obstacle carries in the string, an O(l) difference)."""
    R0, RN, _ = _nodal(scene, np.asarray(nodes, dtype=float), tension, contacts)
    return _reactions(R0, RN)


def _reactions(R0, RN) -> Reactions:
    return Reactions((float(R0[0]), float(R0[1])), (float(RN[0]), float(RN[1])),
                     (float(np.hypot(*R0)), float(np.hypot(*RN))))


def _nodal(scene: Scene, r: np.ndarray, tension, contacts):
    """Minus the nodal balance at both supports (R_0, R_N) and the nodal loads F."""
    T = np.asarray(tension, dtype=float)
    F = LoadModel.from_load(scene.load, scene.length, scene.segments).forces(r)
    d = np.diff(r[[0, 1, -2, -1]], axis=0)[[0, 2]]
    ln = np.hypot(d[:, 0], d[:, 1])
    e = np.divide(d, ln[:, None], out=np.zeros_like(d), where=ln[:, None] > 0)
    at0 = F[0] + T[0] * e[0]
    atN = F[-1] - T[-1] * e[1]
    last = r.shape[0] - 1
    for c in contacts:  # a self-contact pair may include a support node
        u = np.asarray(c.direction, dtype=float)
        for node, sign in ((c.i, 1.0), (c.j, -1.0)):
            if node == 0:
                at0 = at0 + sign * c.force * u
            elif node == last:
                atN = atN + sign * c.force * u
    return -at0, -atN, F


def _on_obstacle(scene: Scene, r: np.ndarray, R: np.ndarray, F: np.ndarray, support: int, neighbour: int,
                 touching: set) -> np.ndarray:
    """``R`` with the normal push the obstacle under ``support`` carries in the string taken off (see the
    module docstring); ``R`` itself where the support lies on no obstacle or the string pulls it off."""
    l = scene.length / scene.segments
    for k, ob in enumerate(scene.all_obstacles):
        if abs(float(ob.signed_distance(r[support][None, :])[0])) > _ON_OBSTACLE * l:
            continue
        n = np.asarray(ob.normal_at(r[support][None, :]), dtype=float).reshape(2)
        push = float(R @ n)                  # > 0: the support pushes the string off the obstacle
        if (neighbour, k) not in touching:   # the touchdown within the first link: at most its pressing load
            push = min(push, max(-float(F @ n), 0.0))
        if push > 0.0:
            return R - push * n
    return R


def tension_at(scene: Scene, tension: np.ndarray, reactions: Reactions, s) -> np.ndarray:
    """Tension at arc lengths ``s`` (scalar or array in [0, L]): linear through the link midpoints,
    ends at the support tensions."""
    s = np.asarray(s, dtype=float)
    L, N = scene.length, scene.segments
    if np.any(~np.isfinite(s)) or np.any(s < 0.0) or np.any(s > L * (1.0 + 1e-12)):
        raise ValueError(f"s must lie in [0, L] = [0, {L:g}], got {s!r}")
    l = L / N
    grid = np.concatenate([[0.0], (np.arange(N) + 0.5) * l, [L]])
    vals = np.concatenate([[reactions.tension[0]], np.asarray(tension, dtype=float), [reactions.tension[1]]])
    return np.interp(s, grid, vals)


def touchdowns(scene: Scene, nodes: np.ndarray, obstacle_contacts,
               state: tuple | None = None) -> tuple[tuple[Touchdown, ...], float]:
    """Touchdown points at the ends of every run of obstacle contacts, and the total grounded length
    (a continuum ``state`` with grounded runs gives them exactly).

    At the last contact node k of a run the obstacle carries only part of the load lumped there:
    the free link next to it carries the rest, ``V = q_n l - f_k`` across the surface (q_n l: the
    nodal load pressing on the obstacle, f_k: the contact force).  In the continuum that normal
    force grows from zero at the touchdown at the rate q_n, so the touchdown lies ``V / q_n`` before
    the free link's midpoint: ``s_td = s_k + step l (f_k / (q_n l) - 1/2)``, inside node k's share
    of the string.
    """
    r = np.asarray(nodes, dtype=float)
    N = scene.segments
    l = scene.length / N
    if state is not None and len(state) > 2:
        return _exact_touchdowns(state[2], N, l)
    F = LoadModel.from_load(scene.load, scene.length, N).forces(r)
    out, grounded = [], 0.0
    by_obstacle: dict[int, dict[int, tuple[float, np.ndarray]]] = {}
    for oc in obstacle_contacts:
        by_obstacle.setdefault(int(oc.obstacle), {})[int(oc.node)] = (float(oc.force),
                                                                      np.asarray(oc.direction, dtype=float))
    for k, touching in sorted(by_obstacle.items()):
        gap = np.asarray(scene.all_obstacles[k].signed_distance(r), dtype=float)
        idx = np.array(sorted(touching))
        for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
            ends = []
            for node, step in ((int(run[0]), -1), (int(run[-1]), 1)):
                nxt = node + step
                force, normal = touching[node]
                pressing = -float(F[node] @ normal)    # the nodal load pressing on the obstacle
                if nxt in (0, N) and abs(gap[nxt]) <= _ON_OBSTACLE * l:
                    # the run reaches a support lying on the obstacle: grounded up to the support
                    ends.append(Touchdown(k, nxt * l, (float(r[nxt, 0]), float(r[nxt, 1])), nxt, False))
                elif pressing > 0.0:
                    t = float(np.clip(force / pressing, 0.0, 1.0)) - 0.5     # in link lengths from the node
                    toward = node + step if t > 0 else node - step        # the free or the grounded neighbour
                    p = r[node] + abs(t) * (r[toward] - r[node])
                    p = p - float(scene.all_obstacles[k].signed_distance(p[None, :])[0]) * normal  # onto the surface
                    ends.append(Touchdown(k, float((node + step * t) * l), (float(p[0]), float(p[1])), node, True))
                else:
                    ends.append(Touchdown(k, node * l, (float(r[node, 0]), float(r[node, 1])), node, False))
            grounded += ends[1].s - ends[0].s
            out.extend(e for e in ends if e.node not in (0, N))
    return tuple(out), float(grounded)


def _exact_touchdowns(runs, N: int, l: float) -> tuple[tuple[Touchdown, ...], float]:
    """Touchdowns of a continuum answer's grounded runs; ``node``: the grounded node nearest each one."""
    out, grounded = [], 0.0
    for run in runs:
        grounded += run.s_end - run.s_start
        for s, point, node in ((run.s_start, run.start, int(np.ceil(run.s_start / l - 1e-9))),
                               (run.s_end, run.end, int(np.floor(run.s_end / l + 1e-9)))):
            if 0.0 < s < N * l:
                out.append(Touchdown(run.obstacle, float(s), (float(point[0]), float(point[1])), node, True))
    return tuple(out), float(grounded)
