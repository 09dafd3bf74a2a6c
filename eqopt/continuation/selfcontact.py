"""Self-contact rows along a trace: which node pairs the tracer's constraint set holds.

The pairs are not known in advance.  After every accepted point (and at the start) the tracer asks
:func:`candidate_pairs` for the pairs the lazy scheme of :mod:`eqopt.solvers.contact` would constrain
at that state - node pairs closer than ``CONTACT_DISTANCE (1 + CONTACT.margin) l`` and the
neighbourhoods of crossing links (:func:`~eqopt.solvers.contact.pairs_to_add`) - and adds the new ones
as INACTIVE rows (:meth:`~eqopt.continuation.bordered.Family.with_pairs`).  An inactive row's gap is
then one of the sign conditions of the active-set events: where a pair's distance reaches the contact
distance along the branch the tracer locates the event, activates the row and re-solves at that
parameter; an active pair whose force goes negative is released the same way.  Since every pair
within the margin of a point is already a row, a pair that is violated at the end of a step was at
least the contact distance apart at its start (the located event lies inside the step).
"""

from __future__ import annotations

import numpy as np

from ..constraints import normalise_pairs
from ..geometry import crossing_link_pairs
from ..solvers.contact import pairs_to_add

__all__ = ["candidate_pairs", "pair_label"]


def candidate_pairs(problem, nodes: np.ndarray, have: np.ndarray) -> np.ndarray:
    """Pairs (K, 2) the lazy scheme would constrain at ``nodes`` (scaled units) that ``have`` lacks."""
    new = normalise_pairs(sorted(pairs_to_add(problem, nodes, crossing_link_pairs(nodes))))
    if not len(new) or not len(have):
        return new
    base = problem.N + 1
    old = np.asarray(have, int)
    return new[~np.isin(new[:, 0] * base + new[:, 1], old[:, 0] * base + old[:, 1])]


def pair_label(cons, k: int, was_active: bool) -> str:
    """Words for the event of self-contact row ``k`` of a constraint set."""
    return f"self-contact ({int(cons.a[k])}, {int(cons.b[k])}) " + ("released" if was_active else "closes")
