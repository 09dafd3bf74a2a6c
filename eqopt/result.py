"""Result types: :class:`Equilibrium`, its status, regime and residuals.

Statuses are eqopt's own small enum; every back-end maps its native codes
onto it (see ``STATUS_MAP`` in each solver adapter) and every status carries
a message that says what to try.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from functools import cached_property

import numpy as np

from .scene import Scene
from .evidence import Evidence
from .warm import WarmState

__all__ = [
    "Status", "Regime", "Residuals", "Contact", "ObstacleContact", "RowForce", "PointState", "SolverStats", "Stability",
    "StabilityVerdict", "RegimeEvidence", "KinkDetail", "Equilibrium", "SolveError",
]


class Status(enum.Enum):
    """Outcome of a solve.  ``value`` is a stable string used in files."""

    SOLVED = "solved"
    NO_EQUILIBRIUM = "no_equilibrium"
    INFEASIBLE = "infeasible"
    ITERATION_LIMIT = "iteration_limit"
    INACCURATE = "inaccurate"
    CHECK_FAILED = "check_failed"
    NOT_SMOOTH = "not_smooth"
    NUMERICAL_ERROR = "numerical_error"

    @property
    def ok(self) -> bool:
        return self is Status.SOLVED

    @property
    def advice(self) -> str:
        return _ADVICE[self]


_ADVICE = {
    Status.SOLVED: "converged and passed the independent residual check",
    Status.NO_EQUILIBRIUM: ("no equilibrium with tension >= 0 exists for this discrete scene (see the evidence); "
                            "this is a physical answer, e.g. inside the paper's critical load-ratio range, "
                            "not a solver failure"),
    Status.INFEASIBLE: ("the constraints cannot all hold (e.g. the string cannot reach both supports without "
                        "entering an obstacle); check the scene geometry"),
    Status.ITERATION_LIMIT: ("the solver stopped at its iteration limit; raise max_iter, give a warm start from a "
                             "nearby solution (eqopt.sweep does this), or refine the load step"),
    Status.INACCURATE: ("the solver converged only to reduced accuracy; tighten tol, enable polish, or "
                        "reduce the number of segments"),
    Status.CHECK_FAILED: ("the solver reported success but the independent residual check rejected the state "
                          "(see residuals); try polish=True, a tighter tol, or another method"),
    Status.NOT_SMOOTH: ("the continuum method found no smooth equilibrium (inside the paper's critical ranges the "
                        "string kinks or touches itself); use a discrete method (method='auto')"),
    Status.NUMERICAL_ERROR: ("the solver hit a numerical problem (singular system, NaN); try another method, "
                             "a warm start, or a different number of segments"),
}


class Regime(enum.Enum):
    """Physical classification of an equilibrium (its evidence is in ``Equilibrium.regime_evidence``)."""

    SMOOTH = "smooth"
    KINKED = "kinked"
    SELF_CONTACT = "self_contact"
    GROUND_CONTACT = "ground_contact"
    DEGENERATE = "degenerate"
    NONE = "no_equilibrium"
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class Residuals:
    """Independent check of a state: every number recomputed from the scene, nothing taken from the solver.

    All values are relative (see :mod:`eqopt.tolerances`): ``force`` = max nodal
    force imbalance / max nodal load, ``stretch`` = max(|d_j|/l - 1, 0),
    ``compression`` = max(-T_j, 0) / max |T|, ``complementarity`` =
    max T_j (l - |d_j|) / (max T * l), also over contact forces times their gaps
    (obstacle distance; pair distance beyond the contact distance), ``penetration``
    = deepest obstacle violation / l, ``self_intersections`` = number of crossing
    link pairs.
    """

    force: float
    stretch: float
    compression: float
    complementarity: float
    penetration: float
    self_intersections: int
    ok: bool
    failures: tuple[str, ...] = ()
    #: under self-contact: how far (units l) the closest non-adjacent node pair lies inside the contact distance
    self_contact: float = 0.0
    #: free points (Scene.points): the largest force imbalance at a point / max(its own load, the nodal load)
    points: float = 0.0

    def as_dict(self) -> dict[str, object]:
        return {"force": self.force, "stretch": self.stretch, "compression": self.compression,
                "complementarity": self.complementarity, "penetration": self.penetration,
                "self_intersections": self.self_intersections, "self_contact": self.self_contact,
                "points": self.points, "ok": self.ok, "failures": list(self.failures)}


@dataclass(frozen=True)
class Contact:
    """A self-contact between nodes ``i`` and ``j`` (|i - j| >= 2): compressive force magnitude and direction."""

    i: int
    j: int
    force: float
    direction: tuple[float, float]  # unit vector from node j to node i (the push on i)


@dataclass(frozen=True)
class ObstacleContact:
    """Node ``node`` pressed against obstacle ``obstacle`` (index into scene.all_obstacles) with ``force``."""

    node: int
    obstacle: int
    force: float
    direction: tuple[float, float]  # the obstacle's push on the node (unit vector)


class ObstacleContacts(Sequence):
    """The :class:`ObstacleContact` s of a result, one block for all contact nodes: ``arrays`` (node (M,) int,
    obstacle (M,) int, force (M,), direction (M, 2)) is what the check, the regime and the verdict read; the
    objects are made when first asked for (48 285 of them cost ~0.13 s at N = 1e5).  Reads as a tuple of them
    (indexing, iteration, ``len``, ``==`` with a tuple or list)."""

    __slots__ = ("arrays", "_items")

    def __init__(self, node=(), obstacle=(), force=(), direction=()):
        self.arrays = (np.asarray(node, dtype=int).reshape(-1), np.asarray(obstacle, dtype=int).reshape(-1),
                       np.asarray(force, dtype=float).reshape(-1), np.asarray(direction, dtype=float).reshape(-1, 2))
        self._items = None

    def _all(self) -> tuple:
        if self._items is None:
            node, obstacle, force, direction = self.arrays
            self._items = tuple(ObstacleContact(n, k, f, (u[0], u[1])) for n, k, f, u in
                                zip(node.tolist(), obstacle.tolist(), force.tolist(), direction.tolist()))
        return self._items

    def __len__(self) -> int:
        return int(self.arrays[0].size)

    def __getitem__(self, i):
        return self._all()[i]

    def __iter__(self):
        return iter(self._all())

    def __eq__(self, other):
        if isinstance(other, (tuple, list, ObstacleContacts)):
            return self._all() == tuple(other)
        return NotImplemented

    def __hash__(self):
        return hash(self._all())

    def __add__(self, other):
        return self._all() + tuple(other)

    def __repr__(self) -> str:
        return repr(self._all())

    def __reduce__(self):
        return (ObstacleContacts, self.arrays)


def obstacle_contact_arrays(contacts) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(node, obstacle, force, direction) arrays of obstacle contacts: an :class:`ObstacleContacts` block's own,
    or gathered from any sequence of :class:`ObstacleContact`."""
    arrays = getattr(contacts, "arrays", None)
    if arrays is not None:
        return arrays
    return (np.array([c.node for c in contacts], dtype=int), np.array([c.obstacle for c in contacts], dtype=int),
            np.array([c.force for c in contacts], dtype=float),
            np.array([c.direction for c in contacts], dtype=float).reshape(-1, 2))


@dataclass(frozen=True)
class RowForce:
    """The multiplier of one row of a user row kind: row ``row`` of ``scene.constraints[constraint]``, acting on
    ``nodes``; ``force`` >= 0 is what the kind's ``multiplier`` says (its push on the nodes is
    ``force * grad g``)."""

    constraint: int
    row: int
    nodes: tuple[int, ...]
    force: float


@dataclass(frozen=True)
class PointState:
    """Free point ``point`` of ``scene.points`` in a state: its ``position``, its own ``load`` (``-grad E``, the
    kind's ``load``) and ``force``, the sum of the forces of the rows on it (``lambda grad_z g``); at an
    equilibrium ``load + force = 0``."""

    point: int
    position: tuple[float, float]
    load: tuple[float, float]
    force: tuple[float, float]


@dataclass(frozen=True)
class SolverStats:
    solver: str
    native_status: str
    iterations: int
    solve_time: float
    setup_time: float = 0.0
    polish_iterations: int = 0
    contact_rounds: int = 0


class StabilityVerdict(enum.StrEnum):
    """Linear stability: a string enum, so ``verdict == "stable"`` and JSON files read as before."""

    STABLE = "stable"
    UNSTABLE = "unstable"
    NEUTRAL = "neutral"


@dataclass(frozen=True)
class Stability:
    """Linear stability of an equilibrium: ``verdict`` is a :class:`StabilityVerdict` (stable, unstable or
    neutral); ``eigenvalues`` those of the reduced Hessian (or the method's equivalent), ``method`` how.  A sparse
    "stable" certified without an eigen-solve computes its eigenvalues when first read
    (:class:`eqopt.stability.SpectrumOnRead`)."""

    verdict: StabilityVerdict
    eigenvalues: np.ndarray
    method: str
    note: str = ""

    def __post_init__(self):
        object.__setattr__(self, "verdict", StabilityVerdict(self.verdict))


class _FieldMapping(Mapping):
    """A frozen dataclass read as a mapping of its set fields (None and False fields are absent): the typed
    evidence keeps the dict reading (``ev["kinks"]``, ``ev.get("degenerate")``, ``dict(ev)`` for JSON)."""

    def _items(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) is not None and getattr(self, f.name) is not False}

    def __getitem__(self, key):
        items = self._items()
        if key not in items:
            raise KeyError(key)
        return items[key]

    def __iter__(self):
        return iter(self._items())

    def __len__(self) -> int:
        return len(self._items())


@dataclass(frozen=True, eq=False)
class KinkDetail(_FieldMapping):
    """One kink of the N-link state: its node, the smaller adjacent link tension, the turning angle (rad,
    positive counter-clockwise)."""

    node: int
    tension: float
    turning_angle: float


@dataclass(frozen=True, eq=False)
class RegimeEvidence(_FieldMapping):
    """Why a result has its N-link regime (:func:`eqopt.regime.classify`): which multipliers are active and
    which vanish.  Fields that do not apply are None (and absent from the mapping reading and the JSON)."""

    #: the kink nodes (zero-tension nodes with a turning angle), and the active contacts' counts
    kinks: list | None = None
    self_contacts: int | None = None
    obstacle_contacts: int | None = None
    #: per kink: :class:`KinkDetail`; adjacent kinks of opposite turn (a sub-grid sawtooth)
    kink_details: list | None = None
    zigzag_kinks: int | None = None
    #: active self-contacts (i, j, force) and obstacle contacts (node, obstacle, force); per obstacle the
    #: first and last touching node
    contact_pairs: list | None = None
    obstacle_nodes: list | None = None
    touchdown: dict | None = None
    #: the solver's degeneracy measure (a family of equilibria at fixed load)
    zero_tension_links: list | None = None
    family_dimension: int | None = None
    null_space_dimension: int | None = None
    slack_links: list | None = None
    degenerate: bool = False
    #: no equilibrium: the certificate's numbers and why
    best_force_residual: float | None = None
    compressive_links: int | None = None
    min_sign_free_tension: float | None = None
    ipopt_status: str | None = None
    sign_free_converged: bool | None = None
    certificate: str | None = None
    reason: str | None = None


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A discrete equilibrium of a scene, in physical units.

    ``nodes`` (N+1, 2) and ``tension`` (N,) link tensions, read from the
    constraint multipliers.  ``residuals`` come from an independent check;
    ``status`` is SOLVED only if the solver converged *and* the check passed.
    """

    scene: Scene
    nodes: np.ndarray
    tension: np.ndarray
    status: Status
    method: str
    method_reason: str
    stats: SolverStats
    residuals: Residuals
    energy: float | None = None
    kinks: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    regime: Regime = Regime.UNKNOWN
    regime_evidence: RegimeEvidence = field(default_factory=RegimeEvidence)
    contacts: tuple[Contact, ...] = ()
    obstacle_contacts: tuple[ObstacleContact, ...] = ()
    #: multipliers of the scene's user constraint rows (``Scene.constraints``), active rows only
    row_forces: tuple[RowForce, ...] = ()
    #: the solved free points (``Scene.points``, extra unknowns): position, own load, forces of the rows on them
    points: tuple[PointState, ...] = ()
    stability: Stability | None = None
    message: str = ""
    evidence: Evidence = field(default_factory=Evidence)
    #: estimated distance from the continuum string (``solve(..., estimate_error=True)`` or ``rtol=``)
    error: "eqopt.accuracy.ErrorEstimate | None" = None
    #: what a re-solve of a nearby scene starts from (:class:`eqopt.warm.WarmState`, scaled units)
    warm: WarmState = field(default_factory=WarmState, repr=False)
    #: the regime verdict about the string (``solve(..., verify=True)``, the default; eqopt.verdict)
    verdict: "eqopt.verdict.Verdict | None" = None
    #: the N-link label: the lumped model's own regime and kinks (``regime`` and ``kinks`` are the string's
    #: wherever a verdict was made; without one, the two agree)
    discrete_regime: Regime | None = None
    discrete_kinks: np.ndarray | None = None

    def __post_init__(self):
        if isinstance(self.regime_evidence, Mapping) and not isinstance(self.regime_evidence, RegimeEvidence):
            object.__setattr__(self, "regime_evidence", RegimeEvidence(**self.regime_evidence))
        # a result built without a verdict (a back-end's, a trace point's, a test's): the N-link label is its regime
        if self.discrete_regime is None:
            object.__setattr__(self, "discrete_regime", self.regime)
        if self.discrete_kinks is None:
            object.__setattr__(self, "discrete_kinks", np.asarray(self.kinks, dtype=int))

    @property
    def success(self) -> bool:
        return self.status is Status.SOLVED

    @property
    def x(self) -> np.ndarray:
        return self.nodes[:, 0]

    @property
    def y(self) -> np.ndarray:
        return self.nodes[:, 1]

    @property
    def slopes(self) -> np.ndarray:
        d = np.diff(self.nodes, axis=0)
        return np.arctan2(d[:, 1], d[:, 0])

    @property
    def sag(self) -> float:
        """Largest depth of the string below its chord, measured vertically (negative: all above)."""
        x0, y0 = self.scene.span
        chord_y = self.nodes[:, 0] * (y0 / x0)
        return float(np.max(chord_y - self.nodes[:, 1]))

    @property
    def rise(self) -> float:
        """Largest height of the string above its chord, measured vertically (0 for a string that only sags)."""
        x0, y0 = self.scene.span
        chord_y = self.nodes[:, 0] * (y0 / x0)
        return float(np.max(self.nodes[:, 1] - chord_y))

    @cached_property
    def reactions(self):
        """Support forces on the string from the nodal balance at the supports, O(l^2), a support on an obstacle
        without the half link the obstacle carries (:class:`eqopt.readout.Reactions`; the end-link tensions are
        only O(l); the N-link model's own support forces: :func:`eqopt.readout.nodal_reactions`)."""
        from .readout import support_reactions
        return support_reactions(self.scene, self.nodes, self.tension, self.contacts, self.evidence.continuum_state,
                                 self.obstacle_contacts)

    def tension_at(self, s) -> np.ndarray:
        """Tension at arc lengths ``s`` in [0, L]: a continuum answer's own solution evaluated there (exact to its
        tolerance); a discrete answer's link tensions, consistent to O(l^2) (link midpoints and supports)."""
        from .readout import tension_at
        curve = self.evidence.continuum_curve
        if curve is not None and self.status is Status.SOLVED:
            tension_at(self.scene, self.tension, self.reactions, s)   # the same validation of s
            return np.asarray(curve(np.asarray(s, dtype=float))[3], dtype=float)
        return tension_at(self.scene, self.tension, self.reactions, s)

    @cached_property
    def _touchdown_data(self):
        from .readout import touchdowns
        return touchdowns(self.scene, self.nodes, self.obstacle_contacts, self.evidence.continuum_state)

    @property
    def touchdowns(self):
        """Where the string leaves each obstacle it rests on (:class:`eqopt.readout.Touchdown`, interpolated)."""
        return self._touchdown_data[0]

    @property
    def grounded_length(self) -> float:
        """Arc length resting on obstacles, between interpolated touchdown points (0 without contact)."""
        return self._touchdown_data[1]

    @property
    def min_tension(self) -> float:
        return float(np.min(self.tension))

    @property
    def max_tension(self) -> float:
        return float(np.max(self.tension))

    def summary(self) -> str:
        lines = [f"status    : {self.status.value} - {self.message or self.status.advice}",
                 f"method    : {self.method} ({self.method_reason})",
                 f"regime    : {self.regime.value}",
                 f"segments  : {self.scene.segments}",
                 f"sag, rise : {self.sag:.6g}, {self.rise:.6g} (below / above the chord)",
                 f"tension   : min {self.min_tension:.6g}, max {self.max_tension:.6g}",
                 f"kinks     : {list(map(int, self.kinks))}",
                 f"contacts  : {len(self.contacts)} self, {len(self.obstacle_contacts)} obstacle",
                 f"residuals : force {self.residuals.force:.2e}, stretch {self.residuals.stretch:.2e}, "
                 f"compression {self.residuals.compression:.2e}, crossings {self.residuals.self_intersections}",
                 f"solver    : {self.stats.solver} [{self.stats.native_status}], {self.stats.iterations} it, "
                 f"{1e3 * self.stats.solve_time:.2f} ms"]
        if self.energy is not None:
            lines.insert(4, f"energy    : {self.energy:.10g}")
        if self.success:
            R = self.reactions
            lines.insert(-2, f"reactions : left ({R.left[0]:.6g}, {R.left[1]:.6g}), right ({R.right[0]:.6g}, "
                             f"{R.right[1]:.6g}); support tensions {R.tension[0]:.6g}, {R.tension[1]:.6g}")
            if self.touchdowns:
                tds = ", ".join(f"s = {t.s:.6g} at ({t.point[0]:.6g}, {t.point[1]:.6g})" for t in self.touchdowns)
                lines.insert(-2, f"touchdown : {tds}; grounded length {self.grounded_length:.6g}")
        if self.error is not None:
            e = self.error
            lines.append(f"error est.: positions {e.positions:.2e}, tension {e.tension:.2e}, reactions "
                         f"{e.reactions:.2e} (relative {e.relative:.1e}; Richardson over N = "
                         f"{', '.join(map(str, e.levels))}, order {e.order:.2g}"
                         + ("" if e.reliable else "; UNRELIABLE: " + e.note) + ")")
        if self.stability is not None:
            lines.append(f"stability : {self.stability.verdict} ({self.stability.method})")
        return "\n".join(lines)


class SolveError(RuntimeError):
    """Raised by ``solve(..., throw=True)`` when the result is not SOLVED; carries the failed result."""

    def __init__(self, result: Equilibrium):
        self.result = result
        self.status = result.status
        super().__init__(f"eqopt solve failed: {result.status.value}: {result.message or result.status.advice}")
