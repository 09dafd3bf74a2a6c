"""What every solver back-end sees and returns.

A back-end works on a :class:`DiscreteProblem`: the scene non-dimensionalised
(lengths by the span x0, load intensities by the load scale q, so tensions
come in units of q * x0).  It returns a :class:`RawSolution` in the same
scaled units; :func:`eqopt.solve` turns it into a physical
:class:`~eqopt.result.Equilibrium` and runs the independent check.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar, Protocol

import numpy as np

from ..discrete import LoadModel
from ..evidence import Evidence
from ..options import SolveOptions
from ..warm import WarmState
from ..result import Status
from ..scene import Scene

__all__ = ["SolveOptions", "DiscreteProblem", "RawSolution", "Backend", "initial_guess", "beyond_scope", "elastic_energy"]


@dataclass(frozen=True, eq=False)
class DiscreteProblem:
    """The scaled discrete problem.  ``length_unit`` = x0, ``load_unit`` = q (force per length)."""

    scene: Scene
    length_unit: float
    load_unit: float
    N: int
    l: float                      # scaled link length L / (N x0)
    start: np.ndarray             # (2,) scaled left support = (0, 0)
    end: np.ndarray               # (2,) scaled right support
    model: LoadModel              # scaled load model
    obstacles: tuple              # scaled Obstacle objects (eqopt.constraints.obstacle_base)
    rows: tuple = ()              # scaled user constraint rows (eqopt.constraints.rows), Scene.constraints
    ea: float | None = None       # scaled axial stiffness EA / (q x0); None: inextensible
    points: tuple = ()            # scaled free points (eqopt.constraints.points), Scene.points

    @staticmethod
    def from_scene(scene: Scene, load_unit: float | None = None) -> "DiscreteProblem":
        """The scene scaled by x0 and ``load_unit`` (default: the discrete model's own load scale).

        A fixed ``load_unit`` keeps the scaled unknowns comparable across a family of scenes whose own
        load scale changes (the continuation's :class:`~eqopt.continuation.bordered.Family`)."""
        Lu = scene.x0
        # the load unit is the largest load intensity of the discrete model itself (the lumped weights, not
        # a weight profile probed between them), so the scaled nodal loads are O(l)
        lumped = LoadModel.from_load(scene.load, scene.length / Lu, scene.segments)
        if load_unit is None:
            q = lumped.nodal_scale / lumped.link_length
        else:
            q = float(load_unit)
            if not (np.isfinite(q) and q > 0):
                raise ValueError(f"load_unit must be a positive finite number or None, got {load_unit!r}")
        model = lumped.divided(q)
        obs = [ob.scaled(1.0 / Lu) for ob in scene.all_obstacles]
        rows = tuple(c.scaled(1.0 / Lu) for c in scene.constraints)
        ea = None if scene.ea is None else scene.ea / (q * Lu)
        points = tuple(p.scaled(1.0 / Lu, 1.0 / (q * Lu)) for p in scene.points)   # forces in units of q x0
        return DiscreteProblem(scene, Lu, q, scene.segments, scene.length / Lu / scene.segments,
                               np.zeros(2), np.array([1.0, scene.y0 / Lu]), model, tuple(obs), rows, ea, points)

    @property
    def tension_unit(self) -> float:
        return self.load_unit * self.length_unit

    @property
    def length(self) -> float:
        return self.N * self.l


@dataclass(frozen=True, eq=False)
class RawSolution:
    """A back-end's answer in scaled units.

    ``contacts``: array (K, 3) of (i, j, force) self-contact pairs (force >= 0
    pushes the nodes apart); ``obstacle_forces``: array (M, 3) of
    (node, obstacle index, force >= 0).  ``warm`` holds what the back-end
    needs to warm-start a re-solve (:class:`~eqopt.warm.WarmState`: duals, active sets).
    """

    nodes: np.ndarray
    tension: np.ndarray
    status: Status
    native_status: str
    iterations: int
    solve_time: float
    solver: str
    setup_time: float = 0.0
    energy: float | None = None
    contacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    obstacle_forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: (K, 3) rows (user block index into ``problem.rows``, row within the block, multiplier >= 0)
    row_forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: (P, 2) positions of the problem's free points (``problem.points``)
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    message: str = ""
    evidence: Evidence = field(default_factory=Evidence)
    warm: WarmState = field(default_factory=WarmState)
    polish_iterations: int = 0
    contact_rounds: int = 0

    def with_(self, **changes) -> "RawSolution":
        return replace(self, **changes)


class Backend(Protocol):
    """A solver adapter.  ``name`` is the method string users pass to ``solve``."""

    name: ClassVar[str]
    #: True when the back-end can take a set of self-contact node pairs
    supports_self_contact: ClassVar[bool]

    def applicable(self, problem: DiscreteProblem) -> str | None:
        """None if this back-end can solve the problem, else the reason it cannot."""

    def exact_for(self, problem: DiscreteProblem) -> str | None:
        """Why this formulation is exact for the problem (``method="auto"`` takes the first back-end
        of :data:`eqopt.solvers.REGISTRY`, cheapest first, that gives a reason), or None."""

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm: WarmState | None = None,
              contact_pairs: np.ndarray | None = None) -> RawSolution:
        """Solve; never raise for solver failures (report them in the status)."""


def beyond_scope(problem: DiscreteProblem, method: str, *, rows: bool = False, elastic: bool = False,
                 points: bool = False) -> str | None:
    """Why back-end ``method`` cannot take the problem's user constraint rows (unless ``rows``), its elastic
    links (unless ``elastic``) or its free points (unless ``points``), or None."""
    if problem.points and not points:
        kinds = ", ".join(sorted({p.kind for p in problem.points}))
        return (f"the free points ({kinds}: extra unknowns, Scene.points) have no {method} form (the NLP and the "
                "equations back-end take them): use method='nlp' or 'equations'")
    if problem.rows and not rows:
        kinds = ", ".join(sorted({r.kind for r in problem.rows}))
        return (f"the user constraint rows ({kinds}) have no {method} form (the NLP takes any row kind): "
                "use method='nlp'")
    if problem.ea is not None and not elastic:
        return (f"the {method} back-end has no elastic link law (Scene.ea); use method='socp' (dead loads), "
                "'nlp' (conservative loads) or 'equations' (any load)")
    return None


def elastic_energy(problem: DiscreteProblem, nodes: np.ndarray) -> float:
    """The potential energy of a state (scaled): the load model's, plus with elastic links
    ``sum_j EA l / 2 max(0, |d_j| / l - 1)^2`` (a slack link stores nothing)."""
    energy = float(problem.model.energy(nodes))
    if problem.ea is not None:
        strain = np.maximum(np.hypot(*np.diff(np.asarray(nodes, dtype=float), axis=0).T) / problem.l - 1.0, 0.0)
        energy += 0.5 * problem.ea * problem.l * float(np.sum(strain * strain))
    return energy


def initial_guess(problem: DiscreteProblem, bulge: float = -1.0) -> np.ndarray:
    """A feasible start: a circular arc of the string's length through both supports.

    ``bulge`` -1 sags below the chord, +1 arches above it.  All links have length
    l (strictly feasible up to rounding), and the arc is symmetric about the chord
    bisector.
    """
    N, Ltot = problem.N, problem.length
    a, b = problem.start, problem.end
    c = float(np.hypot(*(b - a)))
    # half-angle t of the arc: L = R * 2t, c = 2 R sin t  =>  sin(t)/t = c/L
    ratio = c / Ltot
    if ratio >= 1.0:   # an elastic line no longer than its chord: the chord itself, stretched
        nodes = a + np.linspace(0.0, 1.0, N + 1)[:, None] * (b - a)
        nodes[0], nodes[-1] = a, b
        return nodes
    lo, hi = 1e-12, np.pi - 1e-12
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if np.sin(mid) / mid > ratio:
            lo = mid
        else:
            hi = mid
    t = 0.5 * (lo + hi)
    R = Ltot / (2 * t)
    phi = np.linspace(-t, t, N + 1)
    # arc in a frame with the chord along +x from (-c/2, 0) to (c/2, 0), centre at (0, -bulge*R*cos t)
    px = R * np.sin(phi)
    py = bulge * (R * np.cos(phi) - R * np.cos(t))
    ang = np.arctan2(*(b - a)[::-1])
    ca, sa = np.cos(ang), np.sin(ang)
    mid_pt = 0.5 * (a + b)
    nodes = np.column_stack([mid_pt[0] + ca * px - sa * py, mid_pt[1] + sa * px + ca * py])
    nodes[0], nodes[-1] = a, b
    return nodes
