"""The cold self-contact start of g - h: the continuum double strand laid on the N links, with its contact pairs.

A cold g - h solve inside the self-contact range used to try a direct solve from the sag (which crosses
itself) and then ramp the pressure from 0 in ~14 solves, each with a new pair set (a new compiled NLP).  The
continuum state of :mod:`eqopt.theory.double_strand` is the ramp's end branch: laid on the links (the two
strands a contact distance apart, the fold at the middle node) with the pairs it holds, one solve finishes it.
The self-contact loop (:func:`eqopt.solvers.contact.solve_with_contact`) tries it first and keeps the ramp as
its fallback.
"""

from __future__ import annotations

import math

import numpy as np

from ..theory.double_strand import double_strand, staggered_nodes
from ..theory.pairs import identify_pair
from ..warm import WarmState
from .base import DiscreteProblem
from .pair_rules import start_pairs

__all__ = ["double_strand_start", "STRAND_START", "MIN_STRAND_LINKS"]

#: the start's name in a self-contact history
STRAND_START = "continuum double strand"
#: the construction is used only where the continuum double strand is at least this many links long (shorter,
#: as h/g -> x0/L, the state is the wedge's fold held by one contact, which the direct solve from the sag
#: reaches itself); measured: the start's state is the direct or ramped solve's (same energy to 1e-16, the same
#: or the mirrored contacts) down to d = 0.35 l (N = 100, h/g = 0.7) and 0.4 l (N = 400, h/g = 0.68)
MIN_STRAND_LINKS = 0.25
#: points of the continuum arc sampled before the nodes are spaced along it (>> any N it is laid on)
ARC_SAMPLES = 2000


def double_strand_start(problem: DiscreteProblem) -> WarmState | None:
    """The warm state (scaled units: nodes, link tensions T = g (y - y_fold), contact pairs) of the continuum
    double strand on ``problem``'s links, or None where it does not apply: not a plain g - h pair on level
    supports without obstacles, rows, points or stretch; N odd (no middle node for the fold); h/g outside the
    range where the continuum state exists; a strand shorter than :data:`MIN_STRAND_LINKS` links."""
    scene = problem.scene
    if (problem.obstacles or problem.rows or problem.points or problem.ea is not None or problem.N % 2
            or not scene.self_contact or scene.y0 != 0.0):
        return None
    pair = identify_pair(scene.load)
    if pair is None or pair.kind != "h":
        return None
    N, l = problem.N, problem.l
    state = double_strand(pair.ratio, 1.0, problem.length)
    if state is None or state.strand < MIN_STRAND_LINKS * l:
        return None
    nodes = staggered_nodes(state.half(ARC_SAMPLES), N, l)
    g = scene.load.intensity("g") / problem.load_unit
    mid = 0.5 * (nodes[1:, 1] + nodes[:-1, 1])
    tension = g * np.maximum(mid - float(np.min(nodes[:, 1])), 0.0)
    # the pairs the self-contact loop would add (within its margin) and its look-ahead (eqopt.solvers.pair_rules)
    pairs = start_pairs(nodes, l)
    # the pressure on a strand node (h l, across the strands) is carried by its two contacts with the other strand,
    # at +-30 degrees from the horizontal: h l / sqrt(3) each
    h = pair.ratio * scene.load.intensity("g") / problem.load_unit
    gap = nodes[pairs[:, 0]] - nodes[pairs[:, 1]]
    on_strand = (np.maximum(nodes[pairs[:, 0], 1], nodes[pairs[:, 1], 1]) <= -state.junction + 0.5 * l) \
        & (np.abs(np.abs(gap[:, 1]) - 0.5 * l) < 0.25 * l)
    forces = np.where(on_strand, h * l / math.sqrt(3.0), 0.0)
    return WarmState(nodes=nodes, tension=tension, contact_pairs=pairs, contact_forces=forces, non_crossing=True)
