"""Support hairpins: the double strand's fold hanging from a support, built and solved by Newton (issue 20).

A *support hairpin* is the tightest support curl: the string leaves the support hanging ``k`` links down,
folds back on itself and climbs ``k`` links beside the first strand, past the support, into the rest of the
string; the support node rests against the link that passes it and the two strands lie on each other
node to link, staggered by half a link (pairs (i, 2k - 1 - i), (i, 2k - i) at the left end: the mid-span double
strand's own pattern).  It is the end of the double strand's shift family at a support - a fold moved along the
string until it reaches the support - but the shift pass walked a block at most 8 links (the cap
:data:`~.search.MAX_SHIFT` had then) and the double strands the search finds hang mid-span, 16 - 17 links from the
support at N = 40: no source reached it (main found the N = 40, h/g = 1.45 one, (0, 7), (0, 8), (1, 6), ...,
E = -0.085467, only from a random bead run of a bead run, by chance).  The bead relaxation does not help here:
beads from a loop curl of 4 - 8 links (:mod:`.curls`) open it into the wide curl or slide it off the support
into a double strand.  The shape is close to the state, so :func:`support_hairpins` builds it and hands it to
Newton on the hairpin's pairs (:func:`~.starts.probe_newton`; 0.02 - 0.2 s), no beads.

Measured (tent L/x0 = 1.5, g - h, h/g = 1.45; Newton from the built shape): the support holds hairpins of a
range of depths, each a stable state - N = 30: k = 3, 4; N = 40: 3, 4, 5 (k = 6 lands one link off the
support, k = 2 and 7 fail); N = 60: 4, 5, 6; N = 100: 6, 8, 10 (12 fails).  In string lengths the depths are
0.07 - 0.13 of L at every N (the fold hangs a physical length, as the loop curls hold a physical fraction of the
string): :data:`DEPTH_FRACTIONS` builds the middle one, one start per end.  Outward hairpins (the second strand
on the far side of the support) fail Newton or return to the arch (N = 40, k = 3 - 5): only the inward one is
built.  Where the support holds none (h/g = 1.2 at N = 50 and 100, 1.3 and 1.6 at N = 30 and 40; the loop curls
of :mod:`.curls` are the support's states there) Newton fails (0.01 s), or reaches a root the equations back-end
does not converge from (0.1 - 0.4 s), and the source adds nothing; at h/g = 1.6, N = 50 it holds the
depth-5 one (docs/discovery.md, "Support hairpins").
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.model import circular_arc
from ..geometry import crossing_link_pairs
from ..scene import Scene
from .shifts import solve_root_start
from .starts import probe_newton, warm_start

__all__ = ["hairpin_shape", "hairpin_pairs", "support_hairpins", "offer_support_hairpins", "DEPTH_FRACTIONS",
           "DEPTH_STEPS", "STAGGERS"]

#: hairpin depths built, as fractions of the string's links (module docstring: the depths held at N = 30 - 100
#: span 0.07 - 0.13 of the links; 0.1 is their middle: k = 3, 4, 6, 10 at N = 30, 40, 60, 100, each a stable
#: hairpin at h/g = 1.45)
DEPTH_FRACTIONS = (0.1,)
#: the two strands' distance (link lengths): a link from the first strand's tip to the second strand, staggered
#: by half a link, spans sqrt(3)/2 of a link across (the state at N = 40: 0.88)
STRAND_GAP = 0.5 * math.sqrt(3.0)
#: the depths built about each of DEPTH_FRACTIONS (links): the hairpin and its depth neighbours, so that discover
#: returns the depth family around it and the string's claim (DiscoveryResult.string_stable) sees which way its
#: energy falls (module docstring, "the depth family"; one Newton run and back-end solve each)
DEPTH_STEPS = (-1, 0, 1)
#: the two staggers of the strands (:func:`hairpin_pairs`), both built from the same shape (Newton moves the second
#: strand the half link): measured (tent N = 40, h/g = 1.6), the coverage study's bead runs rested on a stable
#: right-support hairpin of stagger 1 (pairs (33, 40), (34, 39), (34, 40), (35, 38), (35, 39), (36, 38), E
#: -0.1185714) that no source reached - Newton from the stagger-0 shape of depth 3 with the stagger-1 pairs lands
#: on it (and at depth 4 on another, E -0.1147932), the stagger-0 pairs on none
STAGGERS = (0, 1)


def hairpin_pairs(N: int, k: int, end: str = "left", stagger: int = 0) -> np.ndarray:
    """The contact pairs of a depth-``k`` hairpin at the ``end`` support of an ``N``-link string: node i of the
    first strand against nodes 2k - 1 - i and 2k - i of the second (non-adjacent ones); with ``stagger`` 1 the
    other stagger, node i against 2k - i and 2k + 1 - i (the second strand one node farther along: its node
    2k + 1, not 2k, passes the support; :data:`STAGGERS`)."""
    if stagger not in STAGGERS:
        raise ValueError(f"stagger: must be one of {STAGGERS}, got {stagger!r}")
    P = [(i, j) for i in range(k + stagger) for j in (2 * k - 1 - i + stagger, 2 * k - i + stagger) if j - i >= 2]
    P = np.array(P, dtype=int).reshape(-1, 2)
    return np.sort(N - P, axis=1)[::-1].copy() if end == "right" else P


def hairpin_shape(scene: Scene, k: int, end: str = "left", side: float = 1.0) -> np.ndarray | None:
    """Nodes (physical units) of a depth-``k`` hairpin at the ``end`` support: the first ``k - 1`` links straight
    down from it (below the chord), two links to the fold's tip and back, the next ``k - 1`` straight up beside
    the first ones on the span's side, staggered by half a link (:data:`STRAND_GAP` apart: node 2k half a link
    above the support, node 2k - 1 half a link below it), the rest a circular arc to the other support bulging to ``side``
    (+1 above the chord).  None when the rest is too short for its chord or the string crosses itself."""
    if end not in ("right", "left"):
        raise ValueError(f"end: must be 'right' or 'left', got {end!r}")
    N, l = scene.segments, scene.link_length
    k = int(k)
    if not 1 <= k or 2 * k >= N:
        raise ValueError(f"k: a hairpin needs 1 <= k < N / 2 = {N / 2:g} links, got {k!r}")
    A, S = np.zeros(2), np.asarray(scene.span, dtype=float)
    e0 = S / float(np.hypot(*S))
    up = np.array([-e0[1], e0[0]])                 # the chord's side above (left of the chord support to support)
    sgn = math.copysign(1.0, side)
    if end == "right":   # the left hairpin of the reversed string (S -> A), reversed
        A, S, sgn = S, A, -sgn
    ex = (S - A) / float(np.hypot(*(S - A)))       # into the span from the hairpin's support
    first = [A - i * l * up for i in range(k)]                        # nodes 0 ... k - 1, straight down
    foot = A + STRAND_GAP * l * ex - (k - 1.5) * l * up              # node k + 1: one link from node k - 1
    second = [foot + j * l * up for j in range(k)]                    # nodes k + 1 ... 2k, straight up
    mid, gap = 0.5 * (first[-1] + foot), foot - first[-1]             # the tip, node k: the apex of the
    tip = mid + STRAND_GAP * l * np.array([gap[1], -gap[0]]) / l * math.copysign(1.0, float(np.dot(
        np.array([gap[1], -gap[0]]), -up)))                           # equilateral triangle below nodes k -+ 1
    P = second[-1]
    rest = N - 2 * k
    if rest * l <= float(np.hypot(*(S - P))):
        return None
    arc = circular_arc(P, S, rest * l, rest, sgn)
    X = np.vstack([np.array(first + [tip] + second), arc[1:]])
    X = X[::-1].copy() if end == "right" else X
    return None if crossing_link_pairs(X).size else X


def support_hairpins(scene: Scene, *, both_ends: bool = True) -> list[tuple[str, object]]:
    """(name, Newton root) of the hairpins of :data:`DEPTH_FRACTIONS` (each with its depth neighbours,
    :data:`DEPTH_STEPS`) at the left support (and the right one
    with ``both_ends``: a mirror-symmetric scene's right hairpin is the left one's image), the arc above the
    chord: Newton on the hairpin's pairs from :func:`hairpin_shape` (tensions from the height), the roots with
    admissible multipliers (None where Newton did not get there).  None on a scene without self-contact or slack."""
    N = scene.segments
    if scene.chord >= scene.length or not scene.self_contact or N < 8:
        return []
    out = []
    depths = sorted({k0 + d for k0 in (max(2, int(round(f * N))) for f in DEPTH_FRACTIONS) for d in DEPTH_STEPS})
    for k in (k for k in depths if 2 <= k < N / 2):
        for end in (("left", "right") if both_ends else ("left",)):
            X = hairpin_shape(scene, k, end)
            if X is None:
                continue
            w = warm_start(scene, X, "hairpin")
            for stagger in STAGGERS:
                got = probe_newton(scene, w.nodes, w.tension, pairs=hairpin_pairs(N, k, end, stagger))
                out.append((f"{end}-support hairpin of depth {k}" + (", the other stagger" if stagger else "")
                            + " (Newton from the built fold)", None if got is None else got[0]))
    return out


def offer_support_hairpins(search) -> None:
    """The hairpins of :func:`support_hairpins` offered to ``search`` (a :class:`~.search._Search`), each root
    through the equations back-end on its own active set (the independent check, stability), as the shift pass
    solves its roots; a failed Newton run is counted as a start that reached nothing."""
    scene = search.scene
    roots = support_hairpins(scene, both_ends=not search.symmetric)
    for name, root in roots:
        res = None if root is None else solve_root_start(scene, search.options, root, name)
        search.offer(res, name)

