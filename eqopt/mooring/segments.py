"""What a multi-segment mooring line is made of: segments, and point loads (clump weights, buoys) at joints.

A line runs from end A (the anchor end, s = 0) to end B (the fairlead end, s = L); ``segments[0]`` starts at A.
Joint ``j`` (1-based, ``1 <= j <= len(segments) - 1``) is where segment ``j`` ends and segment ``j + 1``
starts.  A :class:`PointLoad` there carries a clump ``weight`` and/or a buoy's ``buoyancy`` [N, both >= 0, in
water]; its net downward force is ``weight - buoyancy``.

Everything is validated here, before any solve, with errors that name the field (``segments[1].EA``,
``points[0].joint``) and its value.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..constraints.validation import number

__all__ = ["Segment", "PointLoad", "LineSpec", "line_spec"]


@dataclass(frozen=True)
class Segment:
    """One uniform stretch of line: unstretched ``length`` [m], ``weight`` in water per unstretched metre [N/m]
    (negative: buoyant), axial stiffness ``EA`` [N] (> 0, finite)."""
    length: float
    weight: float
    EA: float
    name: str = ""


@dataclass(frozen=True)
class PointLoad:
    """A clump weight and/or a buoy at ``joint`` (1-based joint between segments ``joint`` and ``joint + 1``)."""
    joint: int
    weight: float = 0.0
    buoyancy: float = 0.0
    name: str = ""

    @property
    def net(self) -> float:
        """Net downward force [N]."""
        return self.weight - self.buoyancy


@dataclass(frozen=True)
class LineSpec:
    """A validated line: segments from A to B and the net downward point load at each joint (``P[j-1]`` at
    joint j, 0 where none)."""
    segments: tuple
    points: tuple
    P: tuple
    field: str = ""

    @property
    def length(self) -> float:
        return sum(s.length for s in self.segments)

    @property
    def weight(self) -> float:
        """Total weight in water [N]: segments plus point loads (negative: the line floats)."""
        return sum(s.weight * s.length for s in self.segments) + sum(self.P)


def check_keys(field: str, table, known):
    """``table`` must be a dict (a TOML table) with keys among ``known``; else a ValueError naming ``field``."""
    if not isinstance(table, dict):
        raise ValueError(f"{field} must be a table, got {table!r}")
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise ValueError(f"{field}: unknown key(s) {unknown}; known keys are {sorted(known)}")


def _segment(field: str, item) -> Segment:
    if isinstance(item, Segment):
        L, W, EA, name = item.length, item.weight, item.EA, item.name
    elif isinstance(item, dict):
        check_keys(field, item, {"length", "weight", "EA", "name"})
        for key in ("length", "weight", "EA"):
            if key not in item:
                raise ValueError(f"{field}.{key} is missing (a segment needs length [m], weight [N/m in water] "
                                 "and EA [N])")
        L, W, EA, name = item["length"], item["weight"], item["EA"], item.get("name", "")
    else:
        try:
            L, W, EA = item
        except (TypeError, ValueError):
            raise ValueError(f"{field} must be a Segment, a dict or a (length, weight, EA) triple, got "
                             f"{item!r}") from None
        name = ""
    L = number(f"{field}.length", L, positive=True)
    W = number(f"{field}.weight", W)
    EA = number(f"{field}.EA", EA, positive=True)
    return Segment(L, W, EA, str(name))


def _point(field: str, item, nseg: int) -> PointLoad:
    if isinstance(item, PointLoad):
        j, w, b, name = item.joint, item.weight, item.buoyancy, item.name
    elif isinstance(item, dict):
        check_keys(field, item, {"joint", "weight", "buoyancy", "name"})
        if "joint" not in item:
            raise ValueError(f"{field}.joint is missing (the joint number, 1 = between segments 1 and 2)")
        j, w, b, name = item["joint"], item.get("weight", 0.0), item.get("buoyancy", 0.0), item.get("name", "")
    else:
        raise ValueError(f"{field} must be a PointLoad or a dict, got {item!r}")
    if isinstance(j, bool) or not isinstance(j, int) and not (isinstance(j, float) and j.is_integer()):
        raise ValueError(f"{field}.joint must be an integer, got {j!r}")
    j = int(j)
    if not 1 <= j <= nseg - 1:
        raise ValueError(f"{field}.joint={j} does not connect two segments: joints are 1..{nseg - 1} "
                         f"(joint j is between segments j and j+1; the line has {nseg} segment(s))")
    w = number(f"{field}.weight", w, nonneg=True)
    b = number(f"{field}.buoyancy", b, nonneg=True)
    return PointLoad(j, w, b, str(name))


def line_spec(segments, points=(), *, field: str = "") -> LineSpec:
    """Validate ``segments`` (Segments, dicts with length/weight/EA, or triples) and ``points`` (PointLoads or
    dicts with joint/weight/buoyancy); ``field`` prefixes the names in error messages."""
    pre = f"{field}." if field else ""
    if isinstance(segments, (str, bytes, dict)) or not hasattr(segments, "__len__"):
        raise ValueError(f"{pre}segments must be a list of segments, got {segments!r}")
    if len(segments) == 0:
        raise ValueError(f"{pre}segments is empty: a line needs at least one segment")
    segs = tuple(_segment(f"{pre}segments[{i}]", s) for i, s in enumerate(segments))
    pts = tuple(_point(f"{pre}points[{i}]", p, len(segs)) for i, p in enumerate(points or ()))
    P = [0.0] * (len(segs) - 1)
    for p in pts:
        P[p.joint - 1] += p.net
    return LineSpec(segs, pts, tuple(P), field)
