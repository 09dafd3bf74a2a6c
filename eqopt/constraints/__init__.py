"""The constraint model (:mod:`.model`), the obstacle base (:mod:`.obstacle_base`) and the built-in obstacle
kinds (:mod:`.obstacles`);
the row-kind protocol and the user row kinds (:mod:`.rows`); free points, extra unknowns (:mod:`.points`)."""

from .model import ConstraintSet, LinkRows, PairRows, RowKind, normalise_pairs
from .rows import ROW_KINDS, ConstraintRows, register_row_kind
from .points import POINT_KINDS, FreePoint, Hanger, PinAxis, PointMass, force_dim, pin, point_node, register_point_kind
from .obstacles import OBSTACLE_KINDS, Disk, Ground, HalfPlane, Obstacle, dim, register_obstacle

__all__ = ["ConstraintSet", "LinkRows", "PairRows", "RowKind", "normalise_pairs", "HalfPlane", "Ground", "Disk",
           "Obstacle", "OBSTACLE_KINDS", "register_obstacle", "dim", "ConstraintRows", "ROW_KINDS",
           "register_row_kind", "FreePoint", "POINT_KINDS", "register_point_kind", "force_dim", "point_node", "PointMass",
           "Hanger", "PinAxis", "pin"]
