"""What :func:`~eqopt.continuation.trace` returns: branch points as table rows, special points, shapes.

A :class:`TraceResult` holds the points of one traced branch in arclength order (each a
:class:`TracePoint`: its table row and its shape), and the :class:`SpecialPoint` s located on it
(folds, branch points, active-set events).  ``table()`` gives the rows as dicts (the columns of
:data:`COLUMNS`); ``pieces()`` splits the branch into runs of equal stability for drawing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ..scene import Scene

__all__ = ["TracePoint", "SpecialPoint", "TraceResult", "COLUMNS", "FOLD", "BRANCH_POINT", "EVENT"]

FOLD, BRANCH_POINT, EVENT = "fold", "branch point", "event"

COLUMNS = ("index", "arclength", "value", "sag", "rise", "energy", "min_tension", "stability",
           "smallest_eigenvalue", "negative_eigenvalues", "regime", "check_ok", "self_intersecting",
           "active_links", "contacts", "obstacle_contacts", "iterations", "tangent_value", "det_sign")


@dataclass(frozen=True)
class PointRow:
    """One row of a trace table (physical units; see :data:`COLUMNS`)."""

    index: int
    arclength: float
    value: float
    sag: float
    rise: float
    energy: float
    min_tension: float
    stability: str
    smallest_eigenvalue: float
    negative_eigenvalues: int
    regime: str
    check_ok: bool
    self_intersecting: bool
    active_links: int
    contacts: int
    obstacle_contacts: int
    iterations: int
    tangent_value: float
    det_sign: int


@dataclass(frozen=True, eq=False)
class TracePoint:
    """A point of a branch: its row, its shape (physical units) and the Equilibrium it was checked as."""

    row: PointRow
    nodes: np.ndarray
    tension: np.ndarray
    equilibrium: object = field(default=None, repr=False)

    @property
    def value(self) -> float:
        return self.row.value


@dataclass(frozen=True, eq=False)
class SpecialPoint:
    """A fold, branch point or active-set event located on a branch.

    ``kind``: :data:`FOLD`, :data:`BRANCH_POINT` or :data:`EVENT`; ``value`` the parameter there;
    ``accuracy`` the bracket width in the parameter when the location stopped; ``mode`` the null vector
    of the Newton matrix there as interior-node displacements (N-1, 2), largest move 1 (folds and branch
    points); ``detail`` words (the event's row change).
    """

    kind: str
    value: float
    arclength: float
    accuracy: float
    nodes: np.ndarray
    mode: np.ndarray | None = None
    detail: str = ""
    sag: float = float("nan")
    rise: float = float("nan")
    #: whether the state at the point passes the independent check (False: e.g. a self-intersecting member)
    check_ok: bool | None = None
    #: (u, tangent, active) of the located point in the trace's scaled units, for branch switching
    state: tuple | None = field(default=None, repr=False)
    #: the self-contact node pairs (K, 2) of the constraint set ``state``'s ``active`` refers to (None: none)
    pairs: np.ndarray | None = field(default=None, repr=False)

    def as_dict(self) -> dict:
        return {"kind": self.kind, "value": self.value, "arclength": self.arclength, "accuracy": self.accuracy,
                "detail": self.detail, "sag": self.sag, "rise": self.rise, "check_ok": self.check_ok}


@dataclass(frozen=True, eq=False)
class TraceResult:
    """One traced branch: points in arclength order, special points, how the trace ended."""

    scene: Scene
    parameter: str
    start: float
    stop: float
    points: tuple[TracePoint, ...]
    special: tuple[SpecialPoint, ...]
    status: str
    message: str
    elapsed: float = 0.0
    out: str | None = None

    def __len__(self) -> int:
        return len(self.points)

    def table(self) -> list[dict]:
        return [asdict(p.row) for p in self.points]

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(p.row, name) for p in self.points])

    @property
    def folds(self) -> list[SpecialPoint]:
        return [s for s in self.special if s.kind == FOLD]

    @property
    def branch_points(self) -> list[SpecialPoint]:
        return [s for s in self.special if s.kind == BRANCH_POINT]

    @property
    def events(self) -> list[SpecialPoint]:
        return [s for s in self.special if s.kind == EVENT]

    def pieces(self) -> list[tuple[str, np.ndarray]]:
        """Runs of consecutive points of equal stability: (stability, point indices); runs share their ends."""
        st = [p.row.stability for p in self.points]
        out, lo = [], 0
        for k in range(1, len(st) + 1):
            if k == len(st) or st[k] != st[lo]:
                out.append((st[lo], np.arange(lo, min(k + 1, len(st)))))
                lo = k
        return out
