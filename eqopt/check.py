"""The independent residual check: trusts nothing a solver says.

Given a scene and a reported state (nodes, link tensions, contact forces),
it recomputes the nodal loads from :mod:`eqopt.discrete` and measures force
balance, inextensibility (or, with a finite ``Scene.ea``, the elastic law
``T = EA max(0, |d|/l - 1)``), complementarity, the tension sign, obstacle
penetration and self-intersection, and the rows of the scene's user row kinds
(:mod:`eqopt.constraints.rows`: their forces in the balance, their sign,
feasibility and complementarity, and the kind's own ``check_state``), and the
force balance of every free point (``Scene.points``: its own load, from its kind's
energy by AD, plus the forces of the rows on it).  A result that fails this check is
never reported as SOLVED.
"""

from __future__ import annotations

import numpy as np

from . import tolerances as tol
from .discrete import LoadModel
from .constraints.points import point_loads
from .constraints.rows import user_row_measures
from .geometry import contact_depth, crossing_link_pairs
from .result import Contact, ObstacleContact, Residuals, obstacle_contact_arrays
from .scene import Scene

__all__ = ["check_equilibrium", "check_limits", "force_residual", "link_measures", "user_row_forces"]


def force_residual(scene: Scene, nodes: np.ndarray, tension: np.ndarray,
                   contacts=(), obstacle_contacts=(), model: LoadModel | None = None) -> np.ndarray:
    """Nodal force imbalance (N+1, 2) in physical units; the support rows are zeroed (reactions)."""
    r = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    model = model or LoadModel.from_load(scene.load, scene.length, scene.segments)
    d = np.diff(r, axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    e = np.divide(d, ln[:, None], out=np.zeros_like(d), where=ln[:, None] > 0)
    R = model.forces(r)
    R[:-1] += T[:, None] * e   # link j pulls node j towards node j+1
    R[1:] -= T[:, None] * e    # and node j+1 towards node j
    for c in contacts:
        u = np.asarray(c.direction)
        R[c.i] += c.force * u
        R[c.j] -= c.force * u
    if len(obstacle_contacts):
        node, _, force, direction = obstacle_contact_arrays(obstacle_contacts)
        np.add.at(R, node, force[:, None] * direction)
    R[0] = 0.0
    R[-1] = 0.0
    return R


def link_measures(nodes: np.ndarray, tension: np.ndarray, l: float, t_ref: float,
                  ea: float | None = None) -> tuple[float, float]:
    """(stretch, complementarity) of the links: max(|d_j|/l - 1, 0) and max T_j (l - |d_j|) / (t_ref l).

    With a finite axial stiffness ``ea`` the stretch is the elastic law's residual in strain,
    ``max_j |max(|d_j|/l - 1, 0) - max(T_j, 0) / EA|`` (0 for a stretched link carrying EA times its strain,
    and for a slack link without tension; ``ea`` None is the inextensible limit)."""
    ln = np.hypot(*np.diff(np.asarray(nodes, dtype=float), axis=0).T)
    if ea is None:
        stretch = float(max(np.max(ln / l - 1.0), 0.0))
    else:
        stretch = float(np.max(np.abs(np.maximum(ln / l - 1.0, 0.0) - np.maximum(tension, 0.0) / ea)))
    compl = float(np.max(np.maximum(tension, 0.0) * np.maximum(l - ln, 0.0)) / (t_ref * l))
    return stretch, compl


def check_limits(scene: Scene, nodes: np.ndarray, t_ref: float) -> tuple[float, float, float]:
    """(force, stretch, complementarity) limits of the check for this scene and state.

    The absolute limits CHECK_FORCE_RTOL, CHECK_STRETCH_RTOL and CHECK_COMPLEMENTARITY_RTOL, with
    stretch and complementarity also at most CHECK_SLACK_FRACTION of the relative slack
    (L - chord) / L, and none below CHECK_ROUNDOFF_FACTOR times the round-off floor of N links
    (force: eps T X / (q l^2) nodal loads, links: eps X / l; X the size of the coordinates).
    """
    l = scene.link_length
    r = np.asarray(nodes, dtype=float)
    X = max(float(np.max(np.abs(r))) if r.size else 0.0, scene.chord, l)
    eps = np.finfo(float).eps
    link_floor = tol.CHECK_ROUNDOFF_FACTOR * eps * X / l
    force_floor = link_floor * t_ref / max(scene.load.scale * l, 1e-300)
    # an elastic line's link lengths follow from its tensions, not from the slack: no slack-based limit
    slack = max(scene.length - scene.chord, 0.0) / scene.length if scene.ea is None else 1.0
    stretch = max(min(tol.CHECK_STRETCH_RTOL, tol.CHECK_SLACK_FRACTION * slack), link_floor)
    compl = max(min(tol.CHECK_COMPLEMENTARITY_RTOL, tol.CHECK_SLACK_FRACTION * slack), link_floor)
    return max(tol.CHECK_FORCE_RTOL, force_floor), stretch, compl


def user_row_forces(scene: Scene, nodes: np.ndarray, points, row_forces, t_ref: float):
    """The user rows' forces ``lambda grad g`` on the nodes and the free points (N+1+P, 2), and per block the
    measures of :func:`~eqopt.constraints.rows.user_row_measures` (physical units)."""
    N, P = scene.segments, len(scene.points)
    pos = np.vstack([nodes, np.asarray(points, dtype=float).reshape(P, 2)])
    F = np.zeros_like(pos)
    measures = []
    for q, rows in enumerate(scene.constraints):
        lam = np.zeros(len(rows.nodes(N)))
        for rf in row_forces:
            if rf.constraint == q:
                lam[rf.row] += rf.force
        Fq, *rest = user_row_measures(rows, pos, lam, scene.link_length, t_ref, P)
        F += Fq
        measures.append(rest)
    return F, measures


def check_equilibrium(scene: Scene, nodes: np.ndarray, tension: np.ndarray,
                      contacts: tuple[Contact, ...] = (), obstacle_contacts: tuple[ObstacleContact, ...] = (),
                      row_forces=(), points=None) -> Residuals:
    """Measure how well a reported state satisfies the discrete equilibrium conditions.

    ``row_forces``: the :class:`~eqopt.result.RowForce` multipliers of the scene's user rows (rows not
    listed have none); ``points``: the positions (P, 2) of the scene's free points (``Scene.points``)."""
    r = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    N, P = scene.segments, len(scene.points)
    z = np.asarray(points if points is not None else np.full((P, 2), np.nan), dtype=float)
    failures = []
    if r.shape != (N + 1, 2) or T.shape != (N,) or z.shape != (P, 2) \
            or not (np.all(np.isfinite(r)) and np.all(np.isfinite(T)) and np.all(np.isfinite(z))):
        return Residuals(np.inf, np.inf, np.inf, np.inf, np.inf, 0, False, ("shape or non-finite values",))
    l = scene.link_length
    model = LoadModel.from_load(scene.load, scene.length, N)
    R = force_residual(scene, r, T, contacts, obstacle_contacts, model)
    # the nodal load of the discrete model itself (not of the load probed elsewhere: a narrow spike of a
    # weight profile between the sample points would otherwise inflate the reference and pass anything)
    load_ref = max(model.nodal_scale, 1e-300)
    t_ref = max(float(np.max(np.abs(T))), load_ref)
    rows_depth, rows_compl = 0.0, 0.0
    F, measures = user_row_forces(scene, r, z, row_forces, t_ref)
    R[1:-1] += F[1:N]             # the support rows are reactions
    point_force = 0.0
    if P:   # each free point's balance: its own load plus the rows' forces, relative to its load or a nodal load
        own, _ = point_loads(scene.points, z)
        Rz = own + F[N + 1:]
        ref = np.maximum(np.hypot(own[:, 0], own[:, 1]), load_ref)
        point_force = float(np.max(np.hypot(Rz[:, 0], Rz[:, 1]) / ref))
    for q, (rows, (depth, c, negative, own_failures)) in enumerate(zip(scene.constraints, measures)):
        rows_depth, rows_compl = max(rows_depth, depth), max(rows_compl, c)
        if not negative <= tol.CHECK_TENSION_RTOL:
            failures.append(f"negative multiplier of constraints[{q}] ({rows.kind}: {rows.multiplier}) "
                            f"{-negative:.2e}")
        failures += [f"constraints[{q}] ({rows.kind}): {text}" for text in own_failures]
        if not depth <= tol.CHECK_PENETRATION_RTOL:
            failures.append(f"constraints[{q}] ({rows.kind}) violated by {depth:.2e} l")
    force = float(np.max(np.hypot(R[:, 0], R[:, 1])) / load_ref)
    stretch, compl = link_measures(r, T, l, t_ref, scene.ea)
    compl = max(compl, rows_compl)
    compression = float(max(-np.min(T), 0.0) / t_ref)
    # contact forces are complementary to their gaps too: a push is only allowed where the node touches
    # the obstacle (or the pair is at the contact distance); otherwise it is a force acting at a distance
    o_node, o_k, o_force, _ = obstacle_contact_arrays(obstacle_contacts)
    for k in np.unique(o_k):      # every obstacle's gaps at once
        on = o_k == k
        gap = np.asarray(scene.all_obstacles[int(k)].signed_distance(r[o_node[on]]), dtype=float)
        compl = max(compl, float(np.max(np.maximum(o_force[on], 0.0) * np.maximum(gap, 0.0))) / (t_ref * l))
    for c in contacts:
        gap = float(np.hypot(*(r[c.i] - r[c.j]))) - tol.CONTACT_DISTANCE * l
        compl = max(compl, max(c.force, 0.0) * max(gap, 0.0) / (t_ref * l))
    pen = 0.0
    for ob in scene.all_obstacles:
        pen = max(pen, float(max(-np.min(ob.signed_distance(r)), 0.0)) / l)
    # a crossing shallower than the penetration tolerance (of a link) is a touch: two arms lying on one line (a
    # zero-thickness doubled strand on a slope) have orientations at round-off, either sign
    crossings = int(crossing_link_pairs(r, tol.CHECK_PENETRATION_RTOL).shape[0])
    # the self-contact model keeps non-adjacent nodes CONTACT_DISTANCE l apart: a state closer than that
    # (e.g. a back-end that cannot express the pairs) is not an equilibrium of the scene asked for
    closest = contact_depth(r, tol.CONTACT_DISTANCE * l) / l if scene.self_contact else 0.0
    lim_force, lim_stretch, lim_compl = check_limits(scene, r, t_ref)
    if not force <= lim_force:
        failures.append(f"force balance {force:.2e} > {lim_force:.3g}")
    if not point_force <= lim_force:
        failures.append(f"force balance at the free points {point_force:.2e} > {lim_force:.3g}")
    if not stretch <= lim_stretch:
        failures.append(f"stretch {stretch:.2e} > {lim_stretch:.3g}")
    if not compression <= tol.CHECK_TENSION_RTOL:
        failures.append(f"compression {compression:.2e} > {tol.CHECK_TENSION_RTOL:g}")
    if not compl <= lim_compl:
        failures.append(f"complementarity {compl:.2e} > {lim_compl:.3g}")
    if not pen <= tol.CHECK_PENETRATION_RTOL:
        failures.append(f"obstacle penetration {pen:.2e} l")
    if crossings:
        failures.append(f"{crossings} self-intersecting link pair(s)")
    if not closest <= tol.CHECK_PENETRATION_RTOL:
        failures.append(f"self-contact distance violated by {closest:.2e} l (non-adjacent nodes closer than "
                        f"{tol.CONTACT_DISTANCE:g} l)")
    for c in contacts:
        if c.force < -tol.CHECK_TENSION_RTOL * t_ref:
            failures.append(f"tensile self-contact force at nodes {c.i},{c.j}")
            break
    adhesive = np.flatnonzero(o_force < -tol.CHECK_TENSION_RTOL * t_ref)
    if adhesive.size:
        failures.append(f"adhesive obstacle force at node {int(o_node[adhesive[0]])}")
    return Residuals(force, stretch, compression, compl, pen, crossings, not failures, tuple(failures), closest,
                     point_force)

