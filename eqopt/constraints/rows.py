"""Row kinds: the constraint model's blocks, and the protocol a new kind of row follows.

Every unilateral constraint of a discrete problem is a row ``g_k(r) >= 0`` with multiplier
``lambda_k >= 0``; the force the row puts on the nodes is ``lambda_k grad g_k`` and
``lambda_k g_k = 0`` (complementarity).  A :class:`~eqopt.constraints.model.ConstraintSet` is a
sequence of *blocks*, each a :class:`RowBlock`: the links, one block per obstacle, the self-contact
pairs (built in, :class:`LinkBlock`, :class:`ObstacleBlock`, :class:`PairBlock`) and any number of
blocks of user row kinds (:class:`ConstraintRows`, given to a scene as ``Scene(constraints=...)``).

A block provides, side by side, the forms the solvers need:

=====================  ==========================================================================
``code``               the value it stores in ``ConstraintSet.kind`` (:class:`RowKind` for the
                       built-in kinds; ``RowKind.USER`` for every user kind)
``multiplier``         what ``lambda_k`` is, in words (the readout's label)
``terms(r, a, b)``     value ``g`` (M,), gradient on node ``a`` (M, 2), gradient on node ``b``
                       (M, 2, or None for one-node rows) and the 2 x 2 Hessian block (M, 2, 2) (see
                       :meth:`ConstraintSet.values_and_gradients`)
``casadi_terms``       the same row on CasADi symbols: ``g`` and its gradient per node
=====================  ==========================================================================

A **user row kind** (a new physics: a bound, a tie, a pin; see docs/constraints.md) is a frozen
dataclass subclass of :class:`ConstraintRows`, registered with :func:`register_row_kind`, that
writes only

=====================  ==========================================================================
``kind``               its name (the registry key)
``multiplier``         what its multiplier is (e.g. "upward force of the bound on the node")
``arity``              1: a row acts on one node ``r_a``; 2: on two nodes through their difference
                       ``u = r_a - r_b`` (ties, struts, links, pairs have this form)
fields                 its data, each declared with :func:`~eqopt.constraints.obstacle_base.dim`
``g(x, y, p)``         a static function of the node position (arity 1) or of ``u`` (arity 2):
                       ``g >= 0`` admissible, scaled like a length; ``p`` the fields flattened.
                       Written with arithmetic and ``casadi`` functions (evaluated on symbols)
``nodes(N)``           the rows: an int array (M, arity) of node indices (default for arity 1:
                       every interior node); supports (nodes 0 and N) may appear, they carry no
                       unknown.  Give nodes as a function of N (e.g. from fractions of the
                       length): the pipeline solves a scene at other N too (verdict, rtol)
``check_state``        optional: kind-specific failures of a state (a list of strings)
``bilateral``          optional: True for an equality ``g = 0`` (a pin, a guide): its multiplier may
                       have either sign, its rows are always active
=====================  ==========================================================================

The gradient and the Hessian come from CasADi automatic differentiation of ``g`` (the obstacle
base's machinery); the NLP takes the row as ``g / l >= 0`` (its multiplier ``-lam`` is
``lambda``); the independent check (:func:`eqopt.check.check_equilibrium`) adds the rows' forces
``lambda grad g`` to the nodal balance and measures their sign, feasibility and complementarity.
The Newton core takes them too (the polish, the equations back-end's Newton starts:
``g / l = 0`` on active rows, the force ``lambda grad g`` with its Hessian in the Newton matrix).  The
SOCP does not take user rows (``applicable`` says so); stability is not assessed for scenes with them
(``stability is None``).

Rows may also act on the scene's **free points** (extra unknowns, :mod:`.points`): node index ``N + 1 + m``
is point ``m`` (:func:`~eqopt.constraints.points.point_node`); such scenes are solved by the NLP and the
equations back-end (the Newton core).
"""

from __future__ import annotations

import dataclasses
from enum import IntEnum
from typing import ClassVar

import numpy as np

from .. import tolerances as tol
from .obstacle_base import Obstacle, ad_terms, check_kind_class
from .validation import SceneError, items, real

__all__ = ["RowKind", "RowBlock", "LinkRows", "PairRows", "LinkBlock", "ObstacleBlock", "PairBlock", "ConstraintRows", "UserBlock",
           "ROW_KINDS", "register_row_kind", "check_constraints"]

#: kind name -> user row class: the one registry of user row kinds (see :func:`register_row_kind`)
ROW_KINDS: dict[str, type] = {}


class RowKind(IntEnum):
    """The kind of a row of a ConstraintSet (``ConstraintSet.kind`` holds these values)."""

    LINK = 0
    OBSTACLE = 1
    PAIR = 2
    USER = 3      #: a row of a user row kind (:class:`ConstraintRows`); its block says which


#: Smallest length used to normalise a direction (coincident nodes).
_TINY = 1e-300


class LinkRows:
    """Inextensibility ``|d_j| <= l`` of links, ``d_j = r_{j+1} - r_j`` (the vectors ``d`` are (M, 2))."""

    @staticmethod
    def terms(d: np.ndarray, l: float):
        """g (M,), gradient on node j (M, 2) (on node j + 1 it is the negative), Hessian coefficient."""
        return (l * l - np.sum(d * d, axis=1)) / (2 * l), d / l, -1.0 / l

    @staticmethod
    def newton(d: np.ndarray):
        """Newton form: length |d| (M,) and unit direction e (M, 2) (the force on node j is +T e)."""
        ln = np.maximum(np.hypot(d[:, 0], d[:, 1]), _TINY)
        return ln, d / ln[:, None]

    @staticmethod
    def newton_equation(d: np.ndarray, l: float) -> np.ndarray:
        """Newton equation of a taut link: ``(|d|^2 / l^2 - 1) / 2 = -g / l``."""
        return 0.5 * ((d[:, 0] ** 2 + d[:, 1] ** 2) / l ** 2 - 1.0)

    @staticmethod
    def nlp_row(dx, dy, il):
        """The NLP row ``|d|^2 / l^2 - 1 = -2 g / l <= 0`` with ``il`` = 1 / l (CasADi or numpy)."""
        return (dx * dx + dy * dy) * (il * il) - 1.0

    @staticmethod
    def cone_matrix(N: int):
        """COO (rows, cols, vals) of ``A`` in ``s = b - A x``: rows 3j (t), 3j+1, 3j+2 (``s_u = d_j``).

        ``x`` = interior coordinates x_1, y_1, ..., x_{N-1}, y_{N-1}; the supports go into ``b``.
        """
        rows, cols, vals = [], [], []
        j = np.arange(N)
        for c in range(2):
            has_next = j + 1 <= N - 1          # r_{j+1} is a variable
            rows.append(3 * j[has_next] + 1 + c); cols.append(2 * j[has_next] + c)
            vals.append(-np.ones(has_next.sum()))
            has_prev = j >= 1                   # r_j is a variable
            rows.append(3 * j[has_prev] + 1 + c); cols.append(2 * (j[has_prev] - 1) + c)
            vals.append(np.ones(has_prev.sum()))
        return rows, cols, vals

    @staticmethod
    def cone_offset(N: int, l: float, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """``b`` of the link cones (3N,): ``s_t = l``, and the supports' share of ``s_u``."""
        b = np.zeros(3 * N)
        b[0::3] = l
        b[1:3] -= start                      # link 0: d_0 = r_1 - start
        b[3 * (N - 1) + 1:3 * (N - 1) + 3] += end  # link N-1: d = end - r_{N-1}
        return b


class PairRows:
    """Self-contact ``|r_i - r_j| >= D`` of node pairs (the vectors ``u = r_i - r_j`` are (M, 2))."""

    @staticmethod
    def terms(u: np.ndarray, D: float):
        """g (M,), gradient on node i (M, 2) (on node j the negative), Hessian coefficient."""
        return (np.sum(u * u, axis=1) - D * D) / (2 * D), u / D, 1.0 / D

    @staticmethod
    def newton(u: np.ndarray):
        """Newton form: distance (M,) and unit direction (M, 2) (the force on node i is +f u/|u|)."""
        rho = np.maximum(np.hypot(u[:, 0], u[:, 1]), _TINY)
        return rho, u / rho[:, None]

    @staticmethod
    def newton_equation(rho: np.ndarray, D: float) -> np.ndarray:
        """Newton equation of an active pair at distance ``rho``: ``(rho^2 / D^2 - 1) / 2 = g / D``."""
        return 0.5 * (rho ** 2 / D ** 2 - 1.0)

    @staticmethod
    def nlp_row(ex, ey, il):
        """The NLP row ``|u|^2 / D^2 - 1 = 2 g / D >= 0`` with ``il`` = 1 / l."""
        ic2 = (il * il) / tol.CONTACT_DISTANCE ** 2
        return (ex * ex + ey * ey) * ic2 - 1.0


class RowBlock:
    """One block of rows of a ConstraintSet (see the module docstring for what a block provides)."""

    code: ClassVar[RowKind]
    multiplier: ClassVar[str] = ""

    def terms(self, r: np.ndarray, a: np.ndarray, b: np.ndarray):
        raise NotImplementedError

    def casadi_terms(self, X, a: int, b: int):
        """``(g, [(node, gx, gy), ...])`` of one row on the CasADi node matrix ``X`` (N+1, 2)."""
        raise NotImplementedError


class LinkBlock(RowBlock):
    """The links ``(l^2 - |d_j|^2) / (2 l) >= 0``, ``d_j = r_{j+1} - r_j``; lambda is the tension."""

    code = RowKind.LINK
    multiplier = "link tension"

    def __init__(self, l: float):
        self.l = l

    def terms(self, r, a, b):
        g, vA, h = LinkRows.terms(r[a + 1] - r[a], self.l)
        return g, vA, -vA, h * np.eye(2)

    def casadi_terms(self, X, a, b):
        l = self.l
        ux, uy = X[a + 1, 0] - X[a, 0], X[a + 1, 1] - X[a, 1]
        return (l * l - ux * ux - uy * uy) / (2 * l), [(a, ux / l, uy / l), (a + 1, -ux / l, -uy / l)]


class PairBlock(RowBlock):
    """Self-contact ``(|r_i - r_j|^2 - D^2) / (2 D) >= 0``; lambda is the contact force."""

    code = RowKind.PAIR
    multiplier = "self-contact force"

    def __init__(self, D: float):
        self.D = D

    def terms(self, r, a, b):
        g, vA, h = PairRows.terms(r[a] - r[b], self.D)
        return g, vA, -vA, h * np.eye(2)

    def casadi_terms(self, X, a, b):
        D = self.D
        ux, uy = X[a, 0] - X[b, 0], X[a, 1] - X[b, 1]
        return (ux * ux + uy * uy - D * D) / (2 * D), [(a, ux / D, uy / D), (b, -ux / D, -uy / D)]


class ObstacleBlock(RowBlock):
    """One obstacle's rows ``phi(r_i) >= 0`` at the interior nodes; lambda is the contact force."""

    code = RowKind.OBSTACLE
    multiplier = "obstacle contact force"

    def __init__(self, obstacle):
        self.obstacle = obstacle

    def terms(self, r, a, b):
        g, vA, H = self.obstacle.constraint_terms(r[a])
        return g, vA, None, H

    def casadi_terms(self, X, a, b):
        gv, gx, gy = self.obstacle.casadi_value(X[a, 0], X[a, 1])
        return gv, [(a, gx, gy)]


# ---------------------------------------------------------------------------------------------------
# user row kinds
# ---------------------------------------------------------------------------------------------------
class ConstraintRows(RowBlock):
    """Base class of the user row kinds (see the module docstring for what a kind writes)."""

    code = RowKind.USER
    kind: ClassVar[str] = ""
    arity: ClassVar[int] = 1
    #: True: the rows are equalities g = 0 (multiplier of either sign, always active)
    bilateral: ClassVar[bool] = False
    #: number of numbers in :meth:`parameters` (set by :func:`register_row_kind`)
    nlp_parameter_count: ClassVar[int] = 0

    @staticmethod
    def g(x, y, p):
        raise NotImplementedError

    def nodes(self, N: int) -> np.ndarray:
        """The rows' nodes (M, arity); the default (one-node kinds) is every interior node."""
        if self.arity != 1:
            raise NotImplementedError(f"row kind {self.kind!r} (arity {self.arity}) must define nodes(N)")
        return np.arange(1, N)[:, None]

    def check_state(self, nodes: np.ndarray, g: np.ndarray, lam: np.ndarray) -> list[str]:
        """Kind-specific failures of a state (physical units); none by default."""
        return []

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, real(f"constraints.{self.kind}.{f.name}", getattr(self, f.name)))

    # the fields' flattening and scaling are the obstacle base's (same dim() declarations)
    parameters = Obstacle.parameters
    scaled = Obstacle.scaled

    def nlp_parameters(self) -> list[float]:
        return self.parameters()

    def mirrored(self, x0: float, y0: float, N: int) -> "ConstraintRows":
        raise NotImplementedError(f"row kind {self.kind!r} does not define mirrored(x0, y0, N)")

    # ---- the block forms, derived from g ------------------------------------------------------
    def _points(self, r, a, b):
        return r[a] if self.arity == 1 else r[a] - r[b]

    def terms(self, r, a, b):
        g, grad, H = ad_terms(self, self._points(r, a, b))
        return g, grad, (None if self.arity == 1 else -grad), H

    def casadi_terms(self, X, a, b):
        x, y = (X[a, 0], X[a, 1]) if self.arity == 1 else (X[a, 0] - X[b, 0], X[a, 1] - X[b, 1])
        gv, gx, gy = Obstacle.casadi_value(self, x, y)
        return gv, [(a, gx, gy)] + ([] if self.arity == 1 else [(b, -gx, -gy)])

    @classmethod
    def nlp_row(cls, xv, yv, a, b, s, il):
        """The NLP rows ``g / l >= 0`` (CasADi node vectors ``xv, yv``; rows on nodes ``a`` (and ``b``);
        parameters ``s``; ``il`` = 1 / l).  Their CasADi multipliers are ``-lambda``."""
        if cls.arity == 1:
            return cls.phi(xv[a], yv[a], s) * il
        return cls.phi(xv[a] - xv[b], yv[a] - yv[b], s) * il


def register_row_kind(cls: type) -> type:
    """Class decorator: register a user row kind under ``cls.kind`` (see the module docstring)."""
    kind = check_kind_class(cls, ConstraintRows, ROW_KINDS, "register_row_kind", "row kind")
    if cls.arity not in (1, 2):
        raise TypeError(f"register_row_kind: {cls.__name__}.arity must be 1 or 2, got {cls.arity!r}")
    if not cls.multiplier:
        raise TypeError(f"register_row_kind: {cls.__name__} must say what its multiplier is (multiplier = '...')")
    if cls.g is ConstraintRows.g:
        raise TypeError(f"register_row_kind: {cls.__name__} must define the static method g(x, y, p)")
    cls.phi = staticmethod(cls.g)        # the obstacle base's AD machinery differentiates ``phi``
    cls.nlp_parameter_count = len(dataclasses.fields(cls))
    cls._ad_function = cls._phi_function = None
    ROW_KINDS[kind] = cls
    return cls


def check_constraints(constraints, N: int, n_points: int = 0) -> tuple:
    """The scene's ``constraints`` as a tuple of user rows, or a SceneError naming the entry (also for rows
    whose nodes do not exist at the scene's N links and ``n_points`` free points)."""
    constraints = items("constraints", constraints, ConstraintRows,
                        "must be a list of user row kinds (eqopt.constraints.ConstraintRows)")
    for i, c in enumerate(constraints):
        if not isinstance(c, ConstraintRows) or ROW_KINDS.get(c.kind) is not type(c):
            raise SceneError(f"constraints[{i}]", c, "must be an instance of a row kind registered with "
                                                    "eqopt.constraints.register_row_kind")
        UserBlock(c, N, n_points)
    return constraints


class UserBlock:
    """The rows of one user row kind on a problem of N links: the kind and its nodes (M, arity).  Indices
    ``N + 1 + m`` are the problem's free points (:mod:`.points`, ``n_points`` of them)."""

    def __init__(self, rows: ConstraintRows, N: int, n_points: int = 0):
        nodes = np.asarray(rows.nodes(N), dtype=int).reshape(-1, rows.arity)
        top = N + n_points
        if nodes.size and (nodes.min() < 0 or nodes.max() > top):
            where = f"0..{N}" + (f" (the string) or {N + 1}..{top} (the free points)" if n_points else "")
            raise SceneError(f"constraints ({rows.kind}).nodes", nodes.tolist(), f"node indices must lie in {where}")
        self.rows, self.nodes = rows, nodes
        self.a = nodes[:, 0]
        self.b = nodes[:, 1] if rows.arity == 2 else np.full(len(nodes), -1)


def user_row_measures(rows: ConstraintRows, nodes: np.ndarray, lam: np.ndarray, l: float, t_ref: float,
                      n_points: int = 0):
    """The independent check's numbers of one user block at a state (physical units; ``nodes`` the N+1 nodes
    followed by the ``n_points`` free points): forces ``lambda grad g`` (N+1+P, 2), the deepest violation
    ``-min g / l``, the complementarity ``max lambda g^+ / (t_ref l)``, the most negative multiplier
    ``-min lambda / t_ref``, and the kind's own failures."""
    blk = UserBlock(rows, nodes.shape[0] - 1 - n_points, n_points)
    g, vA, vB, _ = rows.terms(nodes, blk.a, blk.b)
    F = np.zeros_like(nodes)
    np.add.at(F, blk.a, lam[:, None] * vA)
    if vB is not None:
        np.add.at(F, blk.b, lam[:, None] * vB)
    if rows.bilateral:       # an equality: violated on either side, a multiplier of either sign
        depth = float(np.max(np.abs(g), initial=0.0)) / l
        return F, depth, 0.0, 0.0, list(rows.check_state(nodes, g, lam))
    depth = float(max(-np.min(g, initial=0.0), 0.0)) / l
    compl = float(np.max(np.maximum(lam, 0.0) * np.maximum(g, 0.0), initial=0.0)) / (t_ref * l)
    negative = float(max(-np.min(lam, initial=0.0), 0.0)) / t_ref
    return F, depth, compl, negative, list(rows.check_state(nodes, g, lam))


#: the multipliers of a user block's rows below this many nodal loads are not reported (the
#: interior-point multipliers of inactive rows, ~ mu / gap); the same floor as contact forces
ACTIVE_ROW_FORCE = tol.ACTIVE_FORCE_NODAL
