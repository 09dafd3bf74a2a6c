"""The self-contact loop's pair rules, shared by the loop (:mod:`eqopt.solvers.contact`), the starts that hand it
their pairs (:mod:`eqopt.solvers.strand_start`) and the verdict's resampled starts: which node pairs of a state a
solve constrains.  Lengths in any unit, with ``l`` the link length in the same unit.

* *near*: pairs closer than the margin radius ``CONTACT_DISTANCE (1 + CONTACT.margin) l`` (at least 2 apart
  along the string);
* *look-ahead*: pairs at least 3 apart closer than ``CONTACT.lookahead`` contact distances, the next to touch
  ((i, i + 2) pairs are left to the near test: at 2 l apart on a straight string they would all qualify).
"""

from __future__ import annotations

import numpy as np

from .. import tolerances as tol
from ..geometry import close_node_pairs
from . import settings as cfg

__all__ = ["as_pairs", "pairs_array", "margin_radius", "lookahead_radius", "near_pairs", "lookahead_pairs", "start_pairs"]


def as_pairs(arr) -> set[tuple[int, int]]:
    """The pairs of an (K, 2) array (any order within a row) as a set of sorted tuples, at least 2 apart."""
    a = np.asarray(arr if arr is not None else np.zeros((0, 2)), dtype=int).reshape(-1, 2)
    a = np.sort(a, axis=1)
    return {(int(i), int(j)) for i, j in a if j - i >= 2}


def pairs_array(pairs) -> np.ndarray:
    """A set of pairs as a sorted (K, 2) int array."""
    return np.array(sorted(pairs), dtype=int).reshape(-1, 2)


def margin_radius(l: float) -> float:
    """The near test's radius: the contact distance with the loop's margin, ``c (1 + CONTACT.margin) l``."""
    return tol.CONTACT_DISTANCE * (1.0 + cfg.CONTACT.margin) * l


def lookahead_radius(l: float) -> float:
    """The look-ahead's radius: ``CONTACT.lookahead`` contact distances, ``CONTACT.lookahead c l``."""
    return cfg.CONTACT.lookahead * tol.CONTACT_DISTANCE * l


def near_pairs(nodes: np.ndarray, l: float) -> set:
    """The pairs closer than :func:`margin_radius`."""
    return as_pairs(close_node_pairs(np.asarray(nodes, dtype=float), margin_radius(l)))


def lookahead_pairs(nodes: np.ndarray, l: float) -> set:
    """The pairs at least 3 apart closer than ``CONTACT.lookahead`` contact distances: the next to touch."""
    return as_pairs(close_node_pairs(np.asarray(nodes, dtype=float), lookahead_radius(l), min_gap=3))


def start_pairs(nodes: np.ndarray, l: float) -> np.ndarray:
    """The pairs a start hands the self-contact loop's first round: near and look-ahead, as an array."""
    return pairs_array(near_pairs(nodes, l) | lookahead_pairs(nodes, l))
