"""Rigid obstacles: everything a solver needs to know about one, in one class per kind.

Each obstacle is an immutable, validated value object with the same methods:

=====================  ===============================================================
``kind``               its name (``"halfplane"`` / ``"disk"``; the TOML ``kind``)
``is_convex``          True if the admissible side is convex (the SOCP can take it)
``signed_distance``    distance of points from the boundary, > 0 on the admissible side
``normal_at``          outward unit normal at (the projection of) points
``scaled``/``mirrored`` the obstacle in scaled / mirrored coordinates
``constraint_terms``   the constraint ``g(r) >= 0`` of the constraint model
                       (:mod:`eqopt.constraints.model`): value, gradient, Hessian coefficient
``contact_terms``      the Newton form: distance, unit normal, curvature of the normal field
``casadi_value``       ``g`` as a CasADi expression (the IPOPT least-squares fallback)
``nlp_parameters``,    the NLP's compiled structure takes the obstacle data as parameters;
``nlp_row``,           ``nlp_row`` is its scaled row ``c * g >= 0`` (c > 0) in those parameters,
``nlp_force``          ``nlp_force`` the contact force of its multiplier
``cone_row``           the SOCP row ``n . r >= offset`` (convex kinds only)
=====================  ===============================================================

``g`` (scaled as in :mod:`eqopt.constraints.model`): half-plane ``n . (r - p)``;
disk ``(|r - c|^2 - R^2) / (2 R)``.  Its gradient at contact is the outward
normal, so the multiplier of ``g`` is the contact force.

Code outside this module never asks which class an obstacle is: it calls
these methods (``check_obstacle`` / ``check_ground`` validate scene input).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from .validation import SceneError, point, real

__all__ = ["HalfPlane", "Ground", "Disk", "Obstacle", "OBSTACLE_KINDS", "check_obstacle", "check_ground",
           "obstacle_keys"]

#: Smallest distance used to normalise a direction (a node exactly at a disk centre).
_TINY = 1e-300


@dataclass(frozen=True)
class HalfPlane:
    """The admissible side of a line: ``normal . (r - point) >= 0``.

    The string must stay on the side the (unit) normal points to; the contact
    pressure is the constraint multiplier.  Convex: usable by every method.
    """

    point: tuple[float, float]
    normal: tuple[float, float]

    kind: ClassVar[str] = "halfplane"
    convex: ClassVar[bool] = True
    #: number of NLP parameters (point, normal)
    nlp_parameter_count: ClassVar[int] = 4

    def __post_init__(self):
        pt = point("obstacle.point", self.point)
        nx, ny = point("obstacle.normal", self.normal)
        norm = math.hypot(nx, ny)
        if norm == 0.0:
            raise SceneError("obstacle.normal", self.normal, "must be a non-zero vector")
        object.__setattr__(self, "point", pt)
        object.__setattr__(self, "normal", (nx / norm, ny / norm))

    @property
    def is_convex(self) -> bool:
        return self.convex

    def signed_distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance of points (..., 2) from the line, positive on the admissible side."""
        xy = np.asarray(xy, dtype=float)
        return (xy[..., 0] - self.point[0]) * self.normal[0] + (xy[..., 1] - self.point[1]) * self.normal[1]

    def normal_at(self, xy: np.ndarray) -> np.ndarray:
        """The outward unit normal (the same everywhere), shaped like ``xy``."""
        return np.broadcast_to(np.asarray(self.normal, dtype=float), np.shape(xy)).copy()

    def scaled(self, factor: float) -> "HalfPlane":
        return HalfPlane(point=(factor * self.point[0], factor * self.point[1]), normal=self.normal)

    def mirrored(self, x0: float, y0: float) -> "HalfPlane":
        """The obstacle seen from the other support (x -> x0 - x, y -> y - y0)."""
        px, py = self.point
        nx, ny = self.normal
        return HalfPlane(point=(x0 - px, py - y0), normal=(-nx, ny))

    def to_dict(self) -> dict:
        return {"kind": "halfplane", "point": list(self.point), "normal": list(self.normal)}

    # ---- the constraint g(r) = n . (r - p) >= 0 --------------------------------------------
    def constraint_terms(self, xy: np.ndarray):
        """``g`` (M,), its gradient (M, 2) and Hessian coefficient (M,) (Hessian = coef * I) at points (M, 2)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        n = np.asarray(self.normal, dtype=float)
        return (xy - np.asarray(self.point)) @ n, np.broadcast_to(n, xy.shape).copy(), np.zeros(len(xy))

    def contact_terms(self, xy: np.ndarray):
        """Newton form at points (M, 2): signed distance, unit normal, curvature of the normal (0).

        (The same values as :meth:`constraint_terms`: for a half-plane ``g`` is the distance; this
        is the lean version for the Newton residual, which calls it at every step.)
        """
        n = self.normal
        sd = (xy[:, 0] - self.point[0]) * n[0] + (xy[:, 1] - self.point[1]) * n[1]
        return sd, n, 0.0

    def casadi_value(self, x, y):
        """``g`` and its gradient (gx, gy) for CasADi scalars x, y."""
        nx, ny = self.normal
        return (x - self.point[0]) * nx + (y - self.point[1]) * ny, nx, ny

    def nlp_parameters(self) -> list[float]:
        return [self.point[0], self.point[1], self.normal[0], self.normal[1]]

    @staticmethod
    def nlp_row(x, y, s, il):
        """The NLP row ``g / l >= 0`` with the parameters ``s`` = (point, normal) and ``il`` = 1 / l."""
        return ((x - s[0]) * s[2] + (y - s[1]) * s[3]) * il

    @staticmethod
    def nlp_force(lam: np.ndarray, xy: np.ndarray, l: float) -> np.ndarray:
        """Contact force of NLP multipliers ``lam >= 0`` of :meth:`nlp_row`: ``l lam |grad row|`` = lam."""
        return np.asarray(lam, dtype=float)

    def cone_row(self) -> tuple[np.ndarray, float]:
        """(n, offset) of the SOCP row ``n . r >= offset``."""
        n = np.asarray(self.normal, dtype=float)
        return n, float(n @ np.asarray(self.point, dtype=float))


def Ground(height: float = 0.0, slope: float = 0.0) -> HalfPlane:
    """Ground line ``y = height + slope * x``; the string stays on or above it."""
    height = real("ground.height", height)
    slope = real("ground.slope", slope)
    return HalfPlane(point=(0.0, height), normal=(-slope, 1.0))


@dataclass(frozen=True)
class Disk:
    """A rigid disk the string must stay outside of (non-convex: needs the NLP)."""

    center: tuple[float, float]
    radius: float

    kind: ClassVar[str] = "disk"
    convex: ClassVar[bool] = False
    #: number of NLP parameters (center, radius)
    nlp_parameter_count: ClassVar[int] = 3

    def __post_init__(self):
        object.__setattr__(self, "center", point("obstacle.center", self.center))
        r = real("obstacle.radius", self.radius)
        if r <= 0.0:
            raise SceneError("obstacle.radius", self.radius, "must be positive")
        object.__setattr__(self, "radius", r)

    @property
    def is_convex(self) -> bool:
        return self.convex

    def signed_distance(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        return np.hypot(xy[..., 0] - self.center[0], xy[..., 1] - self.center[1]) - self.radius

    def normal_at(self, xy: np.ndarray) -> np.ndarray:
        """The outward unit normal ``(r - c) / |r - c|`` at points (..., 2)."""
        v = np.asarray(xy, dtype=float) - np.asarray(self.center, dtype=float)
        return v / np.maximum(np.hypot(v[..., 0], v[..., 1]), _TINY)[..., None]

    def scaled(self, factor: float) -> "Disk":
        return Disk(center=(factor * self.center[0], factor * self.center[1]), radius=factor * self.radius)

    def mirrored(self, x0: float, y0: float) -> "Disk":
        cx, cy = self.center
        return Disk(center=(x0 - cx, cy - y0), radius=self.radius)

    def to_dict(self) -> dict:
        return {"kind": "disk", "center": list(self.center), "radius": self.radius}

    # ---- the constraint g(r) = (|r - c|^2 - R^2) / (2 R) >= 0 --------------------------------
    def constraint_terms(self, xy: np.ndarray):
        """``g`` (M,), its gradient (M, 2) and Hessian coefficient (M,) (Hessian = coef * I) at points (M, 2)."""
        u = np.asarray(xy, dtype=float).reshape(-1, 2) - np.asarray(self.center)
        R = self.radius
        return (np.sum(u * u, axis=1) - R * R) / (2 * R), u / R, np.full(len(u), 1.0 / R)

    def contact_terms(self, xy: np.ndarray):
        """Newton form at points (M, 2): distance ``|r - c| - R``, unit normal, curvature ``1 / |r - c|``."""
        w = np.asarray(xy, dtype=float).reshape(-1, 2) - np.asarray(self.center)
        wr = np.maximum(np.hypot(w[:, 0], w[:, 1]), _TINY)
        return wr - self.radius, w / wr[:, None], 1.0 / wr

    def casadi_value(self, x, y):
        ux, uy = x - self.center[0], y - self.center[1]
        R = self.radius
        return (ux * ux + uy * uy - R * R) / (2 * R), ux / R, uy / R

    def nlp_parameters(self) -> list[float]:
        return [self.center[0], self.center[1], self.radius]

    @staticmethod
    def nlp_row(x, y, s, il):
        """The NLP row ``2 g / R = |r - c|^2 / R^2 - 1 >= 0`` with the parameters ``s`` = (center, radius)."""
        return ((x - s[0]) ** 2 + (y - s[1]) ** 2) / (s[2] * s[2]) - 1.0

    def nlp_force(self, lam: np.ndarray, xy: np.ndarray, l: float) -> np.ndarray:
        """Contact force of NLP multipliers ``lam >= 0`` of :meth:`nlp_row`: ``l lam |grad row|``."""
        xy = np.asarray(xy, dtype=float)
        r = np.hypot(xy[..., 0] - self.center[0], xy[..., 1] - self.center[1])
        return 2.0 * l * lam * r / self.radius ** 2

    def cone_row(self):
        raise ValueError(f"{self!r} is not convex: it has no SOCP row (use method='nlp')")


Obstacle = HalfPlane | Disk
#: TOML ``kind`` -> class
OBSTACLE_KINDS = {cls.kind: cls for cls in (HalfPlane, Disk)}


def obstacle_keys(kind: str) -> set[str]:
    """The TOML keys of an obstacle kind (its fields)."""
    return {f.name for f in fields(OBSTACLE_KINDS[kind])}


def check_obstacle(label: str, ob) -> None:
    """SceneError unless ``ob`` is an obstacle."""
    if not isinstance(ob, (HalfPlane, Disk)):
        raise SceneError(label, ob, "must be a HalfPlane or a Disk")


def check_ground(ob) -> None:
    """SceneError unless ``ob`` is a half-plane (the ground)."""
    if not isinstance(ob, HalfPlane):
        raise SceneError("ground", ob, "must be a HalfPlane, e.g. Ground(height=-0.5)")
