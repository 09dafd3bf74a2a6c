"""The constraint model (:mod:`.model`) and the obstacles (:mod:`.obstacles`)."""

from .model import ConstraintSet, LinkRows, PairRows, RowKind, normalise_pairs
from .obstacles import OBSTACLE_KINDS, Disk, Ground, HalfPlane, Obstacle

__all__ = ["ConstraintSet", "LinkRows", "PairRows", "RowKind", "normalise_pairs", "HalfPlane", "Ground", "Disk",
           "Obstacle", "OBSTACLE_KINDS"]
