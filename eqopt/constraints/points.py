"""Extra unknowns: free points (connection points, point masses) of a discrete problem, and the rows that tie them
to the string.

A scene's unknowns are the string's interior nodes; ``Scene(points=[...])`` adds **free points** ``z_m``
(two coordinates each) with their own loads.  Rows of user row kinds (:mod:`.rows`) refer to point ``m`` by
the node index ``N + 1 + m`` (:func:`point_node`): a one-node row on it constrains the point alone (a rail, a
leg to an anchor), a two-node row couples it to a string node (``u = r_k - z_m``: a hanger, a pin).  The
point's force balance is ``-grad E_m(z_m) + sum_k lambda_k grad_z g_k = 0``: its own load plus the forces of
the rows on it.

A **point kind** is a frozen dataclass subclass of :class:`FreePoint`, registered with
:func:`register_point_kind`, in the package or in the user's own file.  It writes

=====================  ==========================================================================
``kind``               its name (the registry key)
``load``               what its own load is, in words (e.g. "weight of the point mass")
fields                 its data, each declared with :func:`~eqopt.constraints.obstacle_base.dim` (a
                       power of length) or :func:`force_dim` (a force, load per length times length,
                       times a power of length)
``energy(x, y, p)``    a static function: the potential energy of the point's load at ``(x, y)``
                       (arithmetic and ``casadi`` functions: the load ``-grad E`` is derived by AD);
                       the default is none (a massless junction)
=====================  ==========================================================================

Who takes free points: the NLP (the points' coordinates are NLP variables, their energies part of the
objective), the Newton core (:mod:`eqopt.solvers.newton.system`: the points' coordinates follow the interior
nodes among the unknowns; so the polish after the NLP, and the equations back-end's Newton starts for any
load, the dead-load start solved by the NLP) and the independent check (:func:`eqopt.check.check_equilibrium`:
the balance at every point from the multipliers of the rows on it and its own load).  The SOCP and the
continuum solution do not (``beyond_scope`` names the points); stability is not assessed (``None``).
The readout is :class:`eqopt.result.PointState` (``Equilibrium.points``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .obstacle_base import Obstacle, check_kind_class, dim
from .rows import ConstraintRows, register_row_kind
from .validation import SceneError, items, real

__all__ = ["FreePoint", "POINT_KINDS", "register_point_kind", "force_dim", "point_node", "check_points",
           "point_loads", "start_positions", "PointMass", "Hanger", "PinAxis", "pin"]

#: kind name -> point class: the one registry of point kinds (see :func:`register_point_kind`)
POINT_KINDS: dict[str, type] = {}


def force_dim(length_power: int = 0):
    """A field of a point kind that is a force times ``length ** length_power`` (a weight: 0; a spring's
    stiffness, force per length: -1): it scales with the force unit (load per length times length) too."""
    return dataclasses.field(metadata={"length_power": int(length_power), "force_power": 1})


def point_node(N: int, m: int) -> int:
    """The node index by which rows refer to free point ``m`` of a problem of N links: ``N + 1 + m``."""
    return N + 1 + int(m)


class FreePoint:
    """Base class of the point kinds (see the module docstring for what a kind writes)."""

    kind: ClassVar[str] = ""
    load: ClassVar[str] = "none (a massless point)"
    nlp_parameter_count: ClassVar[int] = 0

    @staticmethod
    def energy(x, y, p):
        return 0.0 * x

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, real(f"points.{self.kind}.{f.name}", getattr(self, f.name)))

    parameters = Obstacle.parameters

    def scaled(self, length_factor: float, force_factor: float | None = None) -> "FreePoint":
        """The point in other units: lengths times ``length_factor``, forces times ``force_factor`` (default:
        the length factor, loads per length unchanged)."""
        force_factor = length_factor if force_factor is None else force_factor
        new = {}
        for f in dataclasses.fields(self):
            k = length_factor ** f.metadata["length_power"]
            new[f.name] = k * (force_factor if "force_power" in f.metadata else 1.0) * getattr(self, f.name)
        return type(self)(**new)

    def mirrored(self, x0: float, y0: float) -> "FreePoint":
        raise NotImplementedError(f"point kind {self.kind!r} does not define mirrored(x0, y0)")


def register_point_kind(cls: type) -> type:
    """Class decorator: register a point kind under ``cls.kind`` (see the module docstring)."""
    kind = check_kind_class(cls, FreePoint, POINT_KINDS, "register_point_kind", "point kind")
    cls.nlp_parameter_count = len(dataclasses.fields(cls))
    cls._energy_function = None
    POINT_KINDS[kind] = cls
    return cls


def _energy_function(cls):
    """The cached ``casadi.Function`` (x, y, p) -> [E, E_x, E_y, E_xx, E_xy, E_yy] of a point kind."""
    fun = cls.__dict__.get("_energy_function")
    if fun is None:
        import casadi as ca
        x, y, p = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("p", cls.nlp_parameter_count)
        E = cls.energy(x, y, p) + 0 * x
        xy = ca.vertcat(x, y)
        g = ca.gradient(E, xy)
        H = ca.jacobian(g, xy)
        fun = cls._energy_function = ca.Function(f"point_{cls.kind}_energy", [x, y, p],
                                                 [ca.vertcat(E, g, H[0, 0], H[0, 1], H[1, 1])])
    return fun


def point_loads(points, z: np.ndarray, stiffness: bool = False):
    """The points' own loads ``-grad E_m(z_m)`` (P, 2) at positions ``z`` (P, 2), and their total energy; with
    ``stiffness`` also the loads' derivatives ``-Hess E_m`` (P, 2, 2) (the Newton matrix's point blocks)."""
    z = np.asarray(z, dtype=float).reshape(-1, 2)
    F, K, energy = np.zeros_like(z), np.zeros((len(z), 2, 2)), 0.0
    for m, pt in enumerate(points):
        out = np.asarray(_energy_function(type(pt))(z[m, 0], z[m, 1], pt.parameters()), dtype=float).ravel()
        energy += float(out[0])
        F[m] = -out[1:3]
        K[m] = -np.array([[out[3], out[4]], [out[4], out[5]]])
    return (F, energy, K) if stiffness else (F, energy)


def casadi_energy(kinds, zx, zy, syms):
    """The points' energy on CasADi coordinates ``zx, zy``: ``kinds`` their classes, ``syms`` their parameters."""
    total = 0.0
    for m, (cls, s) in enumerate(zip(kinds, syms)):
        total = total + cls.energy(zx[m], zy[m], s)
    return total


def check_points(points) -> tuple:
    """The scene's ``points`` as a tuple of registered point kinds, or a SceneError naming the entry."""
    points = items("points", points, FreePoint, "must be a list of free points (eqopt.constraints.FreePoint)")
    for i, p in enumerate(points):
        if not isinstance(p, FreePoint) or POINT_KINDS.get(p.kind) is not type(p):
            raise SceneError(f"points[{i}]", p, "must be an instance of a point kind registered with "
                                                "eqopt.constraints.register_point_kind")
    return points


def start_positions(rows, N: int, n_points: int, nodes: np.ndarray) -> np.ndarray:
    """Start positions (P, 2) of the free points for a start ``nodes`` (N+1, 2) of the string: each point at the
    mean of the string nodes its rows tie it to (a pin starts on its node, a hanger with zero length), else at
    the mean of the string's nodes."""
    from .rows import UserBlock
    total, count = np.zeros((n_points, 2)), np.zeros(n_points)
    for r in rows:
        blk = UserBlock(r, N, n_points)
        for a, b in zip(blk.a, blk.b):
            for p, q in ((a, b), (b, a)):
                if p > N and 0 <= q <= N:
                    total[p - N - 1] += nodes[q]
                    count[p - N - 1] += 1
    out = np.where(count[:, None] > 0, total / np.maximum(count, 1)[:, None], np.mean(nodes, axis=0))
    return out


# ---------------------------------------------------------------------------------------------------
# built-in kinds: a point mass, a rigid hanger from a node to a point, a pin of a node to a point
# ---------------------------------------------------------------------------------------------------
@register_point_kind
@dataclass(frozen=True)
class PointMass(FreePoint):
    """A free point with a weight ``weight`` (a force, downward): energy ``weight * y``; 0 is a massless junction."""

    kind = "point_mass"
    load = "weight of the point mass"
    weight: float = force_dim()

    @staticmethod
    def energy(x, y, p):
        return p[0] * y


@register_row_kind
@dataclass(frozen=True)
class Hanger(ConstraintRows):
    """A rigid inextensible massless hanger of length ``length`` from the string's node nearest the fraction
    ``at`` of its length to free point ``point``: ``g = (c^2 - |r_k - z|^2) / (2 c) >= 0``; its multiplier is
    the hanger's tension."""

    kind = "hanger"
    multiplier = "tension of the hanger"
    arity = 2
    length: float = dim(1)
    at: float = dim(0)
    point: float = dim(0)

    @staticmethod
    def g(x, y, p):
        return (p[0] * p[0] - x * x - y * y) / (2 * p[0])

    def nodes(self, N):
        return np.array([[round(self.at * N), point_node(N, self.point)]])


@register_row_kind
@dataclass(frozen=True)
class PinAxis(ConstraintRows):
    """One component of a pin: ``(r_k - z) . (ex, ey) = 0`` for the node nearest the fraction ``at`` and free
    point ``point`` (bilateral); its multiplier is the pin's force on the node along (ex, ey)."""

    kind = "pin_axis"
    multiplier = "force of the pin on the node along its axis"
    bilateral = True
    arity = 2
    at: float = dim(0)
    point: float = dim(0)
    ex: float = dim(0)
    ey: float = dim(0)

    @staticmethod
    def g(x, y, p):
        return p[2] * x + p[3] * y

    def nodes(self, N):
        return np.array([[round(self.at * N), point_node(N, self.point)]])


def pin(at: float, point: int) -> list:
    """The two rows that make the string's node nearest the fraction ``at`` coincide with free point ``point``."""
    return [PinAxis(at, point, 1.0, 0.0), PinAxis(at, point, 0.0, 1.0)]
