"""The constraint model (:mod:`.model`), the obstacle base (:mod:`.obstacle_base`) and the built-in obstacle
kinds (:mod:`.obstacles`);
the row-kind protocol and the user row kinds (:mod:`.rows`)."""

from .model import ConstraintSet, LinkRows, PairRows, RowKind, normalise_pairs
from .rows import ROW_KINDS, ConstraintRows, register_row_kind
from .obstacles import OBSTACLE_KINDS, Disk, Ground, HalfPlane, Obstacle, dim, register_obstacle

__all__ = ["ConstraintSet", "LinkRows", "PairRows", "RowKind", "normalise_pairs", "HalfPlane", "Ground", "Disk",
           "Obstacle", "OBSTACLE_KINDS", "register_obstacle", "dim", "ConstraintRows", "ROW_KINDS",
           "register_row_kind"]
