"""A start for strands stacked on a straight ground: the zero-thickness cone answer with its upper strand lifted.

On a frictionless ground line that slopes, surplus length runs down the slope as a doubled strand (issue 19: a
line anchored on a seabed rising towards the fairlead, or anchored above a sloping seabed with much slack).  The
SOCP of the scene without self-contact is convex, so its answer is the global minimum of the zero-thickness
string: the doubled strand with both arms on the ground line, one on top of the other at distance 0.  That
breaks the self-contact distance l, so ``auto`` re-solves with the NLP; from a cold start IPOPT builds a heap of
zigzagging slack links in self-contact instead (34-300 s, or its iteration limit, and a higher energy).

:func:`stacked_start` turns the cone answer into a start that keeps the contact distance: every node that lies
closer than l to a non-adjacent node resting on the ground, and higher than it (the upper arm of a doubled
strand; where both rest on the ground, the later one) is lifted by l along the ground's normal.  The NLP then solves the user's scene (self-contact on, nothing added)
from there in about a second, to the stacked strand of the N-link model.  Only for a straight ground
(:class:`~eqopt.constraints.obstacles.HalfPlane`) that is the scene's only obstacle and where every stacked pair
rests on it; anything else keeps the cold re-solve.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import tolerances as tol
from ..constraints.obstacles import HalfPlane
from ..geometry import close_node_pairs
from ..result import Equilibrium
from ..warm import WarmState

__all__ = ["stacked_start", "STACKED_START"]

#: the result's ``evidence.start`` when the NLP ran from :func:`stacked_start`
STACKED_START = ("stacked strands: the zero-thickness cone answer (SOCP without self-contact, the global minimum "
                 "of the convex relaxation) with the upper strand lifted by the contact distance")


def stacked_start(relaxed: Equilibrium) -> Equilibrium | None:
    """The NLP warm start built from ``relaxed`` (the SOCP answer for a scene with self-contact that breaks it),
    or None when the pattern is not strands stacked on a straight ground (module docstring)."""
    scene = relaxed.scene
    ground = scene.ground
    if not isinstance(ground, HalfPlane) or len(scene.all_obstacles) != 1 or scene.points or scene.constraints:
        return None
    P = np.asarray(relaxed.nodes, dtype=float)
    if P.shape != (scene.segments + 1, 2) or not np.all(np.isfinite(P)):
        return None
    l = scene.link_length
    n = np.asarray(ground.normal, dtype=float)
    gap = (P - np.asarray(ground.point, dtype=float)) @ n
    pairs = close_node_pairs(P, l * (1.0 - tol.STACKED_CLOSE_RTOL))
    if not len(pairs):
        return None
    i, j = pairs[:, 0], pairs[:, 1]
    # the node of each pair nearer the ground rests on it and stays; the other is on top (both on the ground: the
    # later one, which passes over the earlier arm, e.g. over an anchor on the ground)
    upper = np.where(gap[i] > gap[j], i, j)
    lower = np.where(gap[i] > gap[j], j, i)
    if not np.all(gap[lower] <= tol.STACKED_ON_GROUND_RTOL * l):
        return None          # a pair off the ground (a loop in the air, a pile on something): not this pattern
    lift = np.zeros(len(P), dtype=bool)
    lift[upper] = True
    lift[[0, -1]] = False    # the supports stay where they are
    P = P.copy()
    P[lift] += l * n
    return replace(relaxed, nodes=P, warm=WarmState())
