"""The obstacle base: a kind writes its geometry once, everything else is derived from it.

An obstacle kind is a frozen dataclass subclass of :class:`Obstacle`, registered with
:func:`register_obstacle` (from inside the package or from a user's own file).  It writes:

=====================  ===============================================================
``kind``               its name: the registry key and the TOML ``kind``
fields                 its data, each declared with :func:`dim` (the power of length it
                       scales with: 1 for points and lengths, 0 for directions, -1 for a
                       curvature); a field annotated ``tuple`` is a point (2 numbers)
``phi(x, y, p)``       a static function: ``phi > 0`` on the admissible side, ``0`` on the
                       boundary, non-zero gradient there, scaled like a length (near the
                       boundary ``phi`` is about the distance; exactly it where the kind has a
                       signed distance).  ``p`` is the fields flattened in order.  Written
                       with arithmetic and ``casadi`` functions: it is evaluated on CasADi
                       symbols (scalars, or column vectors elementwise in the NLP)
``mirrored(x0, y0)``   the obstacle seen from the other support (x -> x0 - x, y -> y - y0)
``convex``, ``cone_row`` optional: ``convex = True`` declares that the admissible side is a
                       half-plane ``n . r >= offset``; ``cone_row()`` gives (n, offset), the
                       SOCP's linear row.  Only such kinds are given to the SOCP
``check()``            optional: kind-specific validation (raise :class:`SceneError`)
=====================  ===============================================================

Derived here, by CasADi automatic differentiation of ``phi`` (one cached ``casadi.Function``
per kind, evaluated on whole node arrays at once): the gradient and the Hessian, and from them
every form a solver needs (see :class:`Obstacle`): the constraint model's rows, the Newton
rows (distance, unit normal and its derivative), the NLP rows and forces, the distance and
normals of the independent check, the contact read-out and the bead dynamics, the drawing
(the zero contour of ``phi``), TOML (de)serialisation and validation.  A kind may replace any
derived form with a closed form (the half-plane and the disk do, on hot paths);
``tests/test_obstacle_kinds.py`` checks those against the AD forms.
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np

from .validation import point, real

__all__ = ["Obstacle", "OBSTACLE_KINDS", "register_obstacle", "dim", "obstacle_keys", "ad_terms"]

#: TOML ``kind`` -> obstacle class: the one registry of obstacle kinds (see :func:`register_obstacle`)
OBSTACLE_KINDS: dict[str, type] = {}

#: Smallest gradient norm used to normalise a direction (a node at a critical point of phi).
_TINY = 1e-300
#: grid points per side of the window in which the drawing finds the zero contour of phi (161: a
#: curvature-1 boundary drawn to ~1e-4 of the window, in ~20 ms)
_CONTOUR_GRID = 161


def dim(power: int):
    """A field of an obstacle kind that scales like ``length ** power`` (see :meth:`Obstacle.scaled`)."""
    return dataclasses.field(metadata={"length_power": int(power)})


def _is_point(f: dataclasses.Field) -> bool:
    return "tuple" in str(f.type)


def register_obstacle(cls: type) -> type:
    """Class decorator: register an obstacle kind under ``cls.kind`` (the TOML ``kind``).

    Checks that ``cls`` is a frozen dataclass subclass of :class:`Obstacle`, that its ``kind``
    is a new name and that every field declares its length power (:func:`dim`).  Registering
    the same class again (a re-imported module) replaces the entry.
    """
    kind = check_kind_class(cls, Obstacle, OBSTACLE_KINDS, "register_obstacle", "obstacle kind")
    if cls.phi is Obstacle.phi:
        raise TypeError(f"register_obstacle: {cls.__name__} must define the static method phi(x, y, p)")
    cls.nlp_parameter_count = sum(2 if _is_point(f) else 1 for f in dataclasses.fields(cls))
    cls._ad_function = cls._phi_function = None
    OBSTACLE_KINDS[kind] = cls
    return cls


def check_kind_class(cls, base: type, registry: dict, caller: str, what: str) -> str:
    """The checks every registered kind class passes (obstacle kinds, row kinds): a frozen dataclass subclass
    of ``base`` with a new ``kind`` name (or the same class again) whose fields declare their length power
    (:func:`dim`); returns the name."""
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise TypeError(f"{caller}: {cls!r} is not a subclass of eqopt {base.__name__}")
    if not dataclasses.is_dataclass(cls) or not cls.__dataclass_params__.frozen:
        raise TypeError(f"{caller}: {cls.__name__} must be a frozen dataclass (@dataclass(frozen=True))")
    kind = getattr(cls, "kind", None)
    if not isinstance(kind, str) or not kind:
        raise TypeError(f"{caller}: {cls.__name__} must set the class attribute kind = '<name>'")
    old = registry.get(kind)
    if old is not None and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
        raise ValueError(f"{caller}: the {what} {kind!r} is already {old.__module__}.{old.__qualname__}")
    for f in dataclasses.fields(cls):
        if "length_power" not in f.metadata:
            raise TypeError(f"{caller}: field {cls.__name__}.{f.name} must declare how it scales, "
                            f"e.g. {f.name}: float = dim(1)")
    return kind


def obstacle_keys(kind: str) -> set[str]:
    """The TOML keys of an obstacle kind (its fields)."""
    return {f.name for f in dataclasses.fields(OBSTACLE_KINDS[kind])}


def _phi_function(cls):
    """The cached ``casadi.Function`` (x, y, p) -> phi of a kind (the drawing's many points)."""
    fun = cls.__dict__.get("_phi_function")
    if fun is None:
        import casadi as ca
        x, y, p = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("p", cls.nlp_parameter_count)
        fun = cls._phi_function = ca.Function(f"obstacle_{cls.kind}_phi", [x, y, p], [cls.phi(x, y, p)])
    return fun


def _ad_function(cls):
    """The cached ``casadi.Function`` (x, y, p) -> [phi, phi_x, phi_y, phi_xx, phi_xy, phi_yy] of a kind.

    Called with 1 x M rows of x and y it evaluates all M points at once (CasADi maps it)."""
    fun = cls.__dict__.get("_ad_function")
    if fun is None:
        import casadi as ca
        x, y = ca.SX.sym("x"), ca.SX.sym("y")
        p = ca.SX.sym("p", cls.nlp_parameter_count)
        v = cls.phi(x, y, p)
        xy = ca.vertcat(x, y)
        g = ca.gradient(v, xy)
        H = ca.jacobian(g, xy)
        fun = ca.Function(f"obstacle_{cls.kind}", [x, y, p], [ca.vertcat(v, g[0], g[1], H[0, 0], H[0, 1], H[1, 1])])
        cls._ad_function = fun
    return fun


def ad_terms(ob, xy: np.ndarray):
    """phi (M,), gradient (M, 2) and Hessian (M, 2, 2) of ``ob`` at points (M, 2), by CasADi AD."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    M = xy.shape[0]
    if M == 0:
        return np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2, 2))
    out = np.asarray(_ad_function(type(ob))(xy[:, 0][None, :], xy[:, 1][None, :], ob.parameters())).reshape(6, M)
    H = np.empty((M, 2, 2))
    H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1] = out[3], out[4], out[4], out[5]
    return out[0], out[1:3].T.copy(), H


class Obstacle:
    """Base class of the obstacle kinds (see the module docstring for what a kind writes).

    Every method below is defined for every kind; code outside the kinds calls only these.
    Points are arrays (..., 2) or (M, 2) in the obstacle's coordinates.
    """

    kind: ClassVar[str] = ""
    #: True if the admissible side is a half-plane: the SOCP takes it as the row :meth:`cone_row`
    convex: ClassVar[bool] = False
    #: number of numbers in :meth:`parameters` (set by :func:`register_obstacle`)
    nlp_parameter_count: ClassVar[int] = 0

    # ---- what a kind writes -------------------------------------------------------------------
    @staticmethod
    def phi(x, y, p):
        """The implicit function (see the module docstring)."""
        raise NotImplementedError

    def mirrored(self, x0: float, y0: float) -> "Obstacle":
        """The obstacle seen from the other support (x -> x0 - x, y -> y - y0)."""
        raise NotImplementedError(f"obstacle kind {self.kind!r} does not define mirrored(x0, y0)")

    def check(self) -> None:
        """Kind-specific validation after the fields were read (raise SceneError)."""

    def cone_row(self) -> tuple[np.ndarray, float]:
        """(n, offset) of the SOCP row ``n . r >= offset`` (convex kinds only)."""
        raise ValueError(f"{self!r} is not convex: it has no SOCP row (use method='nlp')")

    # ---- validation, data ----------------------------------------------------------------------
    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            read = point if _is_point(f) else real
            object.__setattr__(self, f.name, read(f"obstacle.{f.name}", value))
        self.check()

    @property
    def is_convex(self) -> bool:
        return self.convex

    def parameters(self) -> list[float]:
        """The fields flattened in order: the ``p`` of :meth:`phi` (and the NLP's parameters)."""
        out: list[float] = []
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out.extend(v) if isinstance(v, tuple) else out.append(v)
        return out

    def nlp_parameters(self) -> list[float]:
        return self.parameters()

    def scaled(self, factor: float) -> "Obstacle":
        """The obstacle in coordinates multiplied by ``factor`` (each field by factor ** its length power)."""
        new = {}
        for f in dataclasses.fields(self):
            k = factor ** f.metadata["length_power"]
            v = getattr(self, f.name)
            new[f.name] = tuple(float(k * c) for c in v) if isinstance(v, tuple) else float(k * v)
        if type(self).__post_init__ is not Obstacle.__post_init__ or not all(
                math.isfinite(c) for v in new.values() for c in (v if isinstance(v, tuple) else (v,))):
            return type(self)(**new)     # (user rows borrow this method) the validation names a field that overflowed
        # the fields were validated when this obstacle was made and scaling keeps them floats: only the kind's
        # own check (e.g. a positive radius) is repeated, not the reading of every field (every solve scales)
        out = object.__new__(type(self))
        for name, v in new.items():
            object.__setattr__(out, name, v)
        out.check()
        return out

    def to_dict(self) -> dict:
        """The TOML table of the obstacle (``kind`` and its fields); ``OBSTACLE_KINDS[kind](**rest)`` reads it."""
        out: dict = {"kind": self.kind}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    def straight_line(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """(point, unit normal) when the boundary is a straight line, else None (the grounded theory)."""
        return None

    # ---- geometry (by AD unless a kind has closed forms) ---------------------------------------
    def signed_distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance of points (..., 2) from the boundary, > 0 on the admissible side.

        ``phi / |grad phi|``: exact where ``phi`` is a signed distance, the first-order
        distance otherwise (exact on the boundary, error O(distance^2) near it)."""
        xy = np.asarray(xy, dtype=float)
        v, g, _ = ad_terms(self, xy)
        return (v / np.maximum(np.hypot(g[:, 0], g[:, 1]), _TINY)).reshape(xy.shape[:-1])

    def normal_at(self, xy: np.ndarray) -> np.ndarray:
        """The outward unit normal ``grad phi / |grad phi|`` at points (..., 2)."""
        xy = np.asarray(xy, dtype=float)
        _, g, _ = ad_terms(self, xy)
        return (g / np.maximum(np.hypot(g[:, 0], g[:, 1]), _TINY)[:, None]).reshape(xy.shape)

    def constraint_terms(self, xy: np.ndarray):
        """The constraint model's row ``g = phi >= 0``: value (M,), gradient (M, 2), Hessian (M, 2, 2)."""
        return ad_terms(self, xy)

    def contact_terms(self, xy: np.ndarray):
        """Newton form at points (M, 2): signed distance (M,), unit normal (M, 2), its derivative (M, 2, 2).

        The derivative ``dn_i / dx_j = ((I - n n^T) H)_ij / |grad phi|`` carries the curvature of the
        boundary into the Newton matrix; the distance's gradient is taken as ``n`` (exact on the
        boundary, where a converged contact lies)."""
        v, g, H = ad_terms(self, xy)
        gn = np.maximum(np.hypot(g[:, 0], g[:, 1]), _TINY)
        n = g / gn[:, None]
        P = np.eye(2)[None] - n[:, :, None] * n[:, None, :]
        return v / gn, n, (P @ H) / gn[:, None, None]

    def casadi_value(self, x, y):
        """``g`` and its gradient (gx, gy) for CasADi scalars x, y (symbols or numbers)."""
        out = _ad_function(type(self))(x, y, self.parameters())
        return out[0, :], out[1, :], out[2, :]

    @classmethod
    def nlp_row(cls, x, y, s, il):
        """The NLP row ``phi / l >= 0`` with the parameters ``s`` (CasADi vectors x, y; ``il`` = 1 / l)."""
        return cls.phi(x, y, s) * il

    def nlp_force(self, lam: np.ndarray, xy: np.ndarray, l: float) -> np.ndarray:
        """Contact force of NLP multipliers ``lam >= 0`` of :meth:`nlp_row`: ``l lam |grad row| = lam |grad phi|``."""
        _, g, _ = ad_terms(self, xy)
        return np.asarray(lam, dtype=float) * np.hypot(g[:, 0], g[:, 1])

    # ---- drawing ------------------------------------------------------------------------------
    def boundary(self, center: tuple[float, float], reach: float) -> list[np.ndarray]:
        """Polylines (K, 2) of the boundary inside the square ``center +- reach`` (closed ones repeat
        their first point): the zero contour of ``phi``."""
        import contourpy
        gx = np.linspace(center[0] - reach, center[0] + reach, _CONTOUR_GRID)
        gy = np.linspace(center[1] - reach, center[1] + reach, _CONTOUR_GRID)
        X, Y = np.meshgrid(gx, gy)
        v = np.asarray(_phi_function(type(self))(X.ravel()[None, :], Y.ravel()[None, :], self.parameters()))
        v = v.reshape(X.shape)
        lines = contourpy.contour_generator(gx, gy, v, line_type="Separate").lines(0.0)
        return [np.asarray(p, dtype=float) for p in lines if len(p) >= 2]

    def draw(self, ax, center: tuple[float, float], reach: float, *, color="0.35", label=None) -> None:
        """Draw the boundary on matplotlib axes ``ax``: a closed curve as a hatched patch, an open one
        as a line with a hatched strip on the forbidden side."""
        from matplotlib.patches import Polygon
        depth = 0.08 * reach / 1.5
        for k, line in enumerate(self.boundary(center, reach)):
            lab = label if k == 0 else None
            if len(line) > 2 and np.allclose(line[0], line[-1]):
                ax.add_patch(Polygon(line, closed=True, fc="0.8", ec="0.3", lw=1.0, hatch="//", label=lab, zorder=1))
                continue
            inner = line - depth * self.normal_at(line)
            ax.add_patch(Polygon(np.vstack([line, inner[::-1]]), closed=True, fc="none", ec="none", hatch="///",
                                 zorder=1))
            ax.plot(line[:, 0], line[:, 1], color=color, lw=1.5, label=lab, zorder=1)
