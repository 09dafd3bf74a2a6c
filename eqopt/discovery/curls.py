"""Constructed support curls: an end of the string wound into a loop that the support holds.

A curl held by a support is a contact state in which the string, arriving over the support, winds its last
``m`` links into a loop that comes back into the support node from the other side; the support node then rests
on the link that passes over it (contact pairs (N - m, N), (N - m + 1, N) at the right end).  No smooth start
reaches it: the arcs relax to the arch, the tilted arc's tucked end and the V to the double strands, and the
random bead runs reach it only by chance.  :func:`curl_shape` builds it: the first N - m links on a circular arc
from the far support to a point P one link from the support, the loop a spiral from P, tangent to the arc
there and turning on in the arc's sense, its radius shrinking by one link over one turn so that it ends on the
support (a circle of the loop's length through P would miss it by that link).  The shape is a seed like the
contact seeds: a short bead run carries it into the curl's basin and Newton on the contact pairs the beads
hold finishes it.  (Newton straight from the shape, with the pair (P, support) and tensions from its height,
measured at N = 40, h/g = 1.45, loops of 4 - 18 links: failed or reached the unstable arch; the beads from
every one of them settled on the curl.)
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.model import circular_arc
from ..scene import Scene
from ..theory.limiting import polyline_nodes

__all__ = ["curl_shape", "curl_shapes", "LOOP_FRACTIONS", "TANGENT_ITERATIONS"]

#: loop sizes built, as fractions of the string's links (a curl's loop has a physical length: the same
#: fraction at every N).  Measured (tent L/x0 = 1.5, g - h, h/g = 1.45): the curl the down sweep lands on holds
#: 10 of 40 links in its loop; beads from the constructed curl with loops of 0.15, 0.2, 0.25, 0.3, 0.35 of the
#: links all settled on that curl at N = 30 and 40 (at N = 60 and 100 on it or its neighbour one contact shift
#: away); at h/g = 1.3 and 1.48 (N = 40) all five on the curl there.  0.25 lies mid-basin: one start per end
LOOP_FRACTIONS = (0.25,)
#: fixed-point passes placing P (one link from the support, on the loop's inward normal, which follows from the
#: arc's tangent at P, which follows from P): the tangent's change falls by ~l / L a pass; 4 passes leave it
#: far below what Newton corrects
TANGENT_ITERATIONS = 4
#: points per link of the spiral before it is resampled into m equal links (equal angle steps would give links
#: from r dphi to (r - l) dphi: 0.7 - 1.3 l for a 10-link loop)
SPIRAL_POINTS = 16


def curl_shape(scene: Scene, links: int, side: float = 1.0, end: str = "right") -> np.ndarray:
    """Nodes (physical units) of a support curl: the last (``end`` "right") or first ("left") ``links`` links
    wound into a loop held by that end's support, the rest on an arc bulging to ``side`` (+1 above the chord,
    -1 below) that the loop continues in the same turning sense (module docstring)."""
    if end not in ("right", "left"):
        raise ValueError(f"end: must be 'right' or 'left', got {end!r}")
    N, l = scene.segments, scene.link_length
    m = int(links)
    if not 3 <= m <= N - 2:
        raise ValueError(f"links: a loop needs 3 to N - 2 = {N - 2} links, got {links!r}")
    A, S = np.zeros(2), np.asarray(scene.span, dtype=float)
    sgn = math.copysign(1.0, side)
    if end == "left":   # build the right-end curl of the reversed string (S -> A) and reverse it
        A, S, sgn = S, A, -sgn
    K = N - m
    ex = (S - A) / float(np.hypot(*(S - A)))
    normal = sgn * np.array([-ex[1], ex[0]])       # the arc's bulge side
    P = S + l * normal
    for _ in range(TANGENT_ITERATIONS):
        arc = circular_arc(A, P, K * l, K, sgn)
        t = arc[-1] - arc[-2]
        t = t / float(np.hypot(*t))
        # the arc turns clockwise for sgn > 0 (left of A -> S is up: the arc above turns right): the loop's
        # centre lies on that side of the tangent
        u = sgn * np.array([t[1], -t[0]])
        P = S - l * u
    arc = circular_arc(A, P, K * l, K, sgn)
    radius = m * l / (2.0 * math.pi) + 0.5 * l     # the mean radius r - l/2 over one turn gives m links
    centre = P + radius * u
    phi0 = math.atan2(*(P - centre)[::-1])
    frac = np.linspace(0.0, 1.0, SPIRAL_POINTS * m + 1)
    phi = phi0 - sgn * 2.0 * math.pi * frac       # clockwise for sgn > 0
    r = radius - l * frac
    loop = centre + np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    loop[-1] = S
    loop = polyline_nodes(loop, m)                # m links equally spaced along the spiral
    nodes = np.vstack([arc[:-1], loop])
    return nodes[::-1].copy() if end == "left" else nodes


def curl_shapes(scene: Scene, *, both_ends: bool = True) -> list[tuple[str, np.ndarray]]:
    """(name, nodes) of the constructed curls, a seed source of :func:`eqopt.discover` (relaxed by the beads
    like the contact seeds): each loop size of :data:`LOOP_FRACTIONS` at the right end, and at the left one
    with ``both_ends`` (a mirror-symmetric scene's left curl is the right one's image), the arc above the
    chord.  None on a scene whose string less the loop does not reach across the chord (no slack to curl) or
    without self-contact (nothing holds a loop)."""
    N = scene.segments
    if scene.chord >= scene.length or not scene.self_contact or N < 8:
        return []
    out = []
    for frac in LOOP_FRACTIONS:
        m = max(3, min(N - 2, int(round(frac * N))))
        if (N - m) * scene.link_length <= scene.chord:   # the rest cannot reach the support: no slack for a loop
            continue
        for end in (("right", "left") if both_ends else ("right",)):
            out.append((f"{end}-end curl held by the support ({m}-link loop)", curl_shape(scene, m, 1.0, end)))
    return out
