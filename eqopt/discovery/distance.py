"""When two states are one: a resolution-aware distance, the mirror image, the symmetry of a state.

The distance of two states of one scene is the largest node distance divided by the span x0 (nodes are
matched by index: two strings with the same nodes in another order are different states).  Two states are
the same equilibrium when they lie within :func:`duplicate_distance` of each other: a fraction
:data:`DUPLICATE_LINK_FRACTION` of a link length.  Why a fraction of a link: distinct equilibria of the
lumped string differ by a shift of contact pattern, which moves nodes by about half a link (the offset
double strand lies half a link along the symmetric one: l/2 = 0.0075 x0 at N = 100), while two solves of the
same state agree to the solver tolerance (below 1e-8 x0); a fixed distance would merge distinct contact
states at high N or split one state at low N.

A mirror-symmetric scene (level supports, a load and obstacles equal to their mirror images) maps every
equilibrium to an equilibrium by x -> x0 - x with the node order reversed; an asymmetric state and its image
are reported once, as a pair.
"""

from __future__ import annotations

import numpy as np

from .. import geometry
from ..scene import Scene

__all__ = ["state_distance", "mirror_nodes", "scene_is_mirror_symmetric", "duplicate_distance",
           "DUPLICATE_LINK_FRACTION"]

#: two states closer than this fraction of a link length (largest node distance) are one equilibrium (see the
#: module docstring: distinct contact states differ by ~l/2, repeated solves of one state by < 1e-8 x0)
DUPLICATE_LINK_FRACTION = 0.1


def duplicate_distance(scene: Scene) -> float:
    """The distance (units x0) below which two states of ``scene`` are one equilibrium."""
    return DUPLICATE_LINK_FRACTION * scene.link_length / scene.x0


def mirror_nodes(scene: Scene, nodes: np.ndarray) -> np.ndarray:
    """The mirror image of a state of a level scene: x -> x0 - x, the node order reversed
    (:func:`eqopt.geometry.mirror_nodes`)."""
    return geometry.mirror_nodes(nodes, 0.0, scene.x0)


def scene_is_mirror_symmetric(scene: Scene) -> bool:
    """Level supports, and the load and obstacles equal to their mirror images."""
    if scene.y0 != 0.0:
        return False
    try:
        other = scene.mirrored()
    except (ValueError, TypeError, NotImplementedError):
        return False
    return (repr(other.load) == repr(scene.load) and repr(other.ground) == repr(scene.ground)
            and sorted(map(repr, other.obstacles)) == sorted(map(repr, scene.obstacles)))


def state_distance(scene: Scene, a: np.ndarray, b: np.ndarray, *, mirror: bool = False) -> float:
    """Largest node distance between two states, in x0; with ``mirror`` also against the mirror image of
    ``b`` (the smaller of the two)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"states of different sizes: {a.shape} and {b.shape}")
    d = float(np.max(np.hypot(*(a - b).T)))
    if mirror:
        m = mirror_nodes(scene, b)
        d = min(d, float(np.max(np.hypot(*(a - m).T))))
    return d / scene.x0
