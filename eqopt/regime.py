"""Kinks and regime classification of a discrete equilibrium, with the evidence.

A *kink* (the paper's mathematical kink) is an interior node where the
tension vanishes and the slope jumps.  On N links a kink carries a tension of
the order of one nodal load, q * L / N, while a smooth string carries O(q * L);
so a node is a kink when its tension is at most
:data:`~eqopt.tolerances.KINK_TENSION_NODAL` nodal loads and its turning angle
is at least :data:`~eqopt.tolerances.KINK_MIN_ANGLE`.
"""

from __future__ import annotations

import numpy as np

from . import tolerances as tol
from .discrete import LoadModel, turning_angles
from .result import Regime, Status

__all__ = ["detect_kinks", "classify"]


def detect_kinks(scene, nodes: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """Indices of interior nodes that are kinks (see module docstring)."""
    N = scene.segments
    model = LoadModel.from_load(scene.load, scene.length, N)
    nodal = np.hypot(*model.forces(nodes)[1:-1].T)
    T = np.asarray(tension, dtype=float)
    t_node = np.minimum(T[:-1], T[1:])
    turn = np.abs(turning_angles(nodes))
    is_kink = (t_node <= tol.KINK_TENSION_NODAL * np.maximum(nodal, 1e-300)) & (turn >= tol.KINK_MIN_ANGLE)
    idx = np.flatnonzero(is_kink) + 1
    # a kink spread over neighbouring nodes counts once: keep the sharpest node of each run
    if idx.size == 0:
        return idx
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    return np.array([run[np.argmax(turn[run - 1])] for run in runs], dtype=int)


def classify(status: Status, kinks: np.ndarray, contacts, obstacle_contacts, evidence: dict | None = None
             ) -> tuple[Regime, dict]:
    """The regime of a result and the evidence for it.

    Order of precedence: no equilibrium, degenerate (reported by the solver in
    ``evidence["degenerate"]``), self-contact, ground/obstacle contact, kinked, smooth.
    """
    evidence = dict(evidence or {})
    if status is Status.NO_EQUILIBRIUM:
        return Regime.NONE, evidence
    if not status.ok:
        return Regime.UNKNOWN, evidence
    out = {"kinks": [int(k) for k in kinks], "self_contacts": len(contacts),
           "obstacle_contacts": len(obstacle_contacts)}
    if evidence.get("degenerate"):
        out.update(evidence)
        return Regime.DEGENERATE, out
    if len(contacts):
        return Regime.SELF_CONTACT, out
    if len(obstacle_contacts):
        return Regime.GROUND_CONTACT, out
    if len(kinks):
        return Regime.KINKED, out
    return Regime.SMOOTH, out
