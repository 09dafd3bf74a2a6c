"""Kinks and regime classification of a discrete equilibrium, with the evidence.

A *kink* (the paper's mathematical kink) is an interior node where the
tension vanishes and the slope jumps.  On N links a kink carries a tension of
the order of one nodal load, q * L / N, while a smooth string carries O(q * L);
so a node is a kink when its tension is at most
:data:`~eqopt.tolerances.KINK_TENSION_NODAL` nodal loads and its turning angle
is at least :data:`~eqopt.tolerances.KINK_MIN_ANGLE` (on a nearly straight string:
:data:`~eqopt.tolerances.KINK_MIN_TURN_FRACTION` of its whole turning) and
:data:`~eqopt.tolerances.KINK_SHARPNESS` times that of the nodes two and
three links away (a slope jump, not the discrete turning of a tight curve).

Regimes (:class:`~eqopt.result.Regime`), in order of precedence, and the
multipliers that decide them:

=================  ==========================================================
no_equilibrium     the solver proved (locally) that no state with T >= 0
                   balances: evidence = best reachable force residual and the
                   links that would need compression
degenerate         a continuum of equilibria: the active-set Jacobian has a
                   null space (``family_dimension`` > 0), typically links at
                   zero tension (gravity against bridge load: straight
                   zero-tension pieces at slope +-theta_p)
self_contact       some self-contact multiplier is positive (which pairs, force)
ground_contact     some obstacle multiplier is positive (which nodes, force,
                   first/last touchdown node per obstacle)
kinked             some interior node has (near-)vanishing tension and a finite
                   turning angle (node, tension, angle); ``zigzag_kinks`` counts
                   adjacent kinks of opposite sense (a sub-grid sawtooth)
smooth             every link taut with tension well above a nodal load, no
                   active contact
=================  ==========================================================
"""

from __future__ import annotations

import numpy as np

from . import tolerances as tol
from .discrete import LoadModel, turning_angles
from .evidence import Evidence
from .result import KinkDetail, Regime, RegimeEvidence, Status, obstacle_contact_arrays

__all__ = ["detect_kinks", "classify", "kink_evidence"]


def _nodal_loads(scene, nodes) -> np.ndarray:
    model = LoadModel.from_load(scene.load, scene.length, scene.segments)
    return np.hypot(*model.forces(nodes)[1:-1].T)


def _neighbour_turn(turn: np.ndarray) -> np.ndarray:
    """Mean |turning angle| of the interior nodes at distance 2 and 3 on both sides (those that exist)."""
    n = turn.size
    acc, cnt = np.zeros(n), np.zeros(n)
    for off in (-3, -2, 2, 3):
        idx = np.arange(n) + off
        ok = (idx >= 0) & (idx < n)
        acc[ok] += turn[idx[ok]]
        cnt[ok] += 1
    return acc / np.maximum(cnt, 1)


def _collapsed_groups(scene, nodes: np.ndarray) -> list[np.ndarray] | None:
    """Runs of nodes joined by collapsed links (shorter than :data:`~eqopt.tolerances.COLLAPSED_LINK_RTOL` link
    lengths: a slack link folded to a point, e.g. at the tip of a double strand), or None if there are none.

    The nodes of such a run are one point of the string; the direction of a link ~1e-15 l long is round-off, so
    the turning angle at either of its ends is too, and round-off decides whether one node, the other or both
    look kinked (the main job at h/g = 1.76 and 1.80 up: kinks [51], [50, 51]).  The string has one point there."""
    lengths = np.hypot(*np.diff(nodes, axis=0).T)
    collapsed = lengths < tol.COLLAPSED_LINK_RTOL * scene.length / scene.segments
    if not collapsed.any():
        return None
    starts = np.flatnonzero(np.r_[True, ~collapsed])     # node j starts a run unless link j - 1 collapsed
    return np.split(np.arange(nodes.shape[0]), starts[1:])


def detect_kinks(scene, nodes: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """Indices of interior nodes that are kinks (see module docstring).

    Nodes joined by collapsed links count as one point (:func:`_collapsed_groups`): its turning angle is between
    the links on either side of the run, its tension the smallest of the links touching the run, and a kink there
    is reported at the run's first node (a support, where the run holds one)."""
    nodes = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    groups = _collapsed_groups(scene, nodes)
    if groups is None:
        return _kinks(nodes, _nodal_loads(scene, nodes), np.minimum(T[:-1], T[1:]))
    N = nodes.shape[0] - 1
    rep = np.array([0 if g[0] == 0 else (N if g[-1] == N else g[0]) for g in groups])
    if rep.size < 3:
        return np.zeros(0, dtype=int)
    nodal_all = np.r_[0.0, _nodal_loads(scene, nodes), 0.0]
    inner = groups[1:-1]
    nodal = np.array([nodal_all[g].max() for g in inner])
    t_node = np.array([T[g[0] - 1:g[-1] + 1].min() for g in inner])
    return rep[_kinks(nodes[rep], nodal, t_node)]


def _kinks(nodes: np.ndarray, nodal: np.ndarray, t_node: np.ndarray) -> np.ndarray:
    """:func:`detect_kinks` on a polyline without collapsed links: interior nodal loads and node tensions given."""
    # the load scale of a node: the largest nodal load of it and its neighbours (a kink's own nodal load can
    # cancel: at the taut wedge's apex, L/x0 = 1 + 1e-8, gravity and the two arms' pressure balance to 2e-10
    # while one link away the nodal load is 1.4e-6 and the apex tension 7e-7)
    nodal = np.maximum(nodal, np.maximum(np.r_[nodal[1:], 0.0], np.r_[0.0, nodal[:-1]]))
    turn = np.abs(turning_angles(nodes))
    floor = max(tol.KINK_NOISE_ANGLE, min(tol.KINK_MIN_ANGLE, tol.KINK_MIN_TURN_FRACTION * float(np.sum(turn))))
    is_kink = (t_node <= tol.KINK_TENSION_NODAL * np.maximum(nodal, 1e-300)) & (turn >= floor)
    signed = turning_angles(nodes)
    is_kink &= (turn >= tol.KINK_SHARPNESS * _neighbour_turn(turn)) | _alternating(signed)
    idx = np.flatnonzero(is_kink) + 1
    # a kink spread over neighbouring nodes (same turning sense) counts once: keep the sharpest node
    # of each run; a zigzag (alternating sense) is a chain of separate kinks
    if idx.size == 0:
        return idx
    sgn = np.sign(signed[idx - 1])
    cut = (np.diff(idx) > 1) | (sgn[1:] != sgn[:-1])
    runs = np.split(idx, np.flatnonzero(cut) + 1)
    return np.array([run[np.argmax(turn[run - 1])] for run in runs], dtype=int)


def _alternating(signed: np.ndarray) -> np.ndarray:
    """Nodes whose turning sense is opposite to an adjacent node's, both turning by >= KINK_MIN_ANGLE.

    A string under a classical load has no inflection point (the paper), so a
    finite turn followed by a finite opposite turn is a zigzag of kinks.
    """
    big = np.abs(signed) >= tol.KINK_MIN_ANGLE
    out = np.zeros(signed.size, dtype=bool)
    opp = big[:-1] & big[1:] & (np.sign(signed[:-1]) != np.sign(signed[1:]))
    out[:-1] |= opp
    out[1:] |= opp
    return out


def kink_evidence(nodes: np.ndarray, tension: np.ndarray, kinks) -> list[KinkDetail]:
    """Per kink: node, the smaller adjacent tension, and the turning angle (rad)."""
    T = np.asarray(tension, dtype=float)
    turn = turning_angles(nodes)
    return [KinkDetail(int(k), float(min(T[k - 1], T[k])), float(turn[k - 1])) for k in kinks]


def classify(status: Status, kinks: np.ndarray, contacts, obstacle_contacts, evidence: Evidence | None = None, *,
             nodes: np.ndarray | None = None, tension: np.ndarray | None = None,
             force_floor: float = 0.0) -> tuple[Regime, RegimeEvidence]:
    """The regime of a result and the evidence for it (see the module docstring).

    ``contacts`` / ``obstacle_contacts`` are :class:`~eqopt.result.Contact` /
    :class:`~eqopt.result.ObstacleContact` objects; only those with a force
    above ``force_floor`` count as active.  ``nodes`` and ``tension`` (optional)
    add per-kink tensions and angles to the evidence.  The solver's
    ``evidence.degeneracy`` (family dimension, zero-tension links) marks DEGENERATE.
    """
    evidence = evidence or Evidence()
    if status is Status.NO_EQUILIBRIUM:
        out = {}
        ne = evidence.no_equilibrium
        if ne is not None:
            out = {k: getattr(ne, k) for k in ("best_force_residual", "compressive_links", "min_sign_free_tension",
                                               "ipopt_status", "sign_free_converged", "certificate")}
        out["reason"] = "no state with tension >= 0 balances the loads (see best_force_residual)"
        return Regime.NONE, RegimeEvidence(**out)
    if not status.ok:
        return Regime.UNKNOWN, RegimeEvidence()
    active_c = [c for c in contacts if c.force > force_floor]
    o_node, o_k, o_force, _ = obstacle_contact_arrays(obstacle_contacts)
    on = o_force > force_floor
    active_o = bool(on.any())
    out = {"kinks": [int(k) for k in kinks], "self_contacts": len(active_c),
           "obstacle_contacts": int(on.sum())}
    if nodes is not None and tension is not None and len(kinks):
        out["kink_details"] = kink_evidence(nodes, tension, kinks)
        signs = np.sign([d["turning_angle"] for d in out["kink_details"]])
        adjacent = np.diff(np.asarray(kinks)) == 1
        out["zigzag_kinks"] = int(np.sum(adjacent & (signs[1:] != signs[:-1])))
    if active_c:
        out["contact_pairs"] = [(int(c.i), int(c.j), float(c.force)) for c in active_c]
    if active_o:
        o_node, o_k, o_force = o_node[on], o_k[on], o_force[on]
        out["obstacle_nodes"] = list(zip(o_node.tolist(), o_k.tolist(), o_force.tolist()))
        out["touchdown"] = {int(k): (int(o_node[o_k == k].min()), int(o_node[o_k == k].max()))
                            for k in dict.fromkeys(o_k.tolist())}
    deg = evidence.degeneracy
    if deg is not None:
        out.update(zero_tension_links=list(deg.zero_tension_links), family_dimension=deg.family_dimension,
                   null_space_dimension=deg.null_space_dimension)
    if evidence.slack_links:
        out["slack_links"] = list(evidence.slack_links)
    if evidence.degenerate:
        out["degenerate"] = True
        return Regime.DEGENERATE, RegimeEvidence(**out)
    ev = RegimeEvidence(**out)
    if active_c:
        return Regime.SELF_CONTACT, ev
    if active_o:
        return Regime.GROUND_CONTACT, ev
    if len(kinks):
        return Regime.KINKED, ev
    return Regime.SMOOTH, ev
