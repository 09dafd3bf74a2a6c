"""The state the strategies of one equations solve share (typed fields; no dict of stage strings)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from ...constraints import ConstraintSet, RowKind
from ...result import Regime
from ..base import DiscreteProblem, RawSolution, SolveOptions, initial_guess
from ..newton_solves import bulge_order, least_squares_multipliers
from ..starts import Start, StartKind, cold_starts, warm_start

if TYPE_CHECKING:
    from ...warm import WarmState
    from ..complementarity import LSQOutcome
    from ..shooting import ShootingReport
    from .outcomes import Outcome

__all__ = ["Context", "InnerSolve"]

#: the inner solve of one discrete problem at a recursion depth: (problem, options, depth) -> RawSolution
#: (the coarse seed solves the scene at N/2 with depth + 1; it does not seed again below depth 1)
InnerSolve = Callable[[DiscreteProblem, SolveOptions, int], RawSolution]


@dataclass(eq=False)
class Context:
    """What the strategies of one solve read and write.  Inputs first, then what the cascade learned."""

    problem: DiscreteProblem
    cons: ConstraintSet
    #: the options; the IPOPT least squares caps ``max_iter`` after a shooting search, and what follows it
    #: (the coarse solve) inherits the cap
    options: SolveOptions
    warm: WarmState | None
    contact_pairs: np.ndarray | None
    t0: float
    #: recursion depth of this solve (0: the caller's; the coarse seed's solve at N/2 runs at depth 1)
    depth: int
    inner_solve: InnerSolve

    iterations: int = 0                      #: Newton / least-squares iterations spent so far
    tried: list[str] = field(default_factory=list)   #: one line per attempt (``evidence.attempts``)
    shooting_report: ShootingReport | None = None    #: the shooting search's report when it searched in vain
    zero_tension_note: str | None = None             #: what the zero-tension construction tried (None: n/a)
    failed_starts: list[StartKind] = field(default_factory=list)  #: the kinds of the starts Newton failed from
    lsq: LSQOutcome | None = None            #: the least-squares optimum the certificate reports
    ran: set[type] = field(default_factory=set)  #: the run-once strategies that have run
    trace: list[tuple[str, Outcome]] = field(default_factory=list)  #: (strategy, its outcome), in order
    #: the theory's starts (eqopt.families.candidate_starts) Newton failed from in this pairs-free cold cascade
    theory_failed: list[str] = field(default_factory=list)

    _cold: tuple[Start, ...] | None = field(default=None, repr=False)
    _no_smooth: bool | None = field(default=None, repr=False)
    _arcs: list | None = field(default=None, repr=False)

    # ---- derived inputs, computed once and only when a strategy asks -------------------------------
    @property
    def warm_active(self) -> np.ndarray | None:
        """The warm state's active set when it has one row per constraint, else None."""
        w = self.warm
        if w is not None and w.active is not None and np.size(w.active) == self.cons.size:
            return np.asarray(w.active, dtype=bool)
        return None

    def warm_start(self) -> Start | None:
        return warm_start(self.problem, self.warm)

    def cold_starts(self) -> tuple[Start, ...]:
        """The cold starts (:func:`eqopt.solvers.starts.cold_starts`; the SOCP of the dead-load part is
        solved the first time a strategy asks)."""
        if self._cold is None:
            self._cold = cold_starts(self.problem)
        return self._cold

    def cold_start(self, kind: StartKind, rank: int = 0) -> Start | None:
        """The ``rank``-th cold start of ``kind`` (in the order :func:`cold_starts` gives), or None."""
        of_kind = [s for s in self.cold_starts() if s.kind is kind]
        return of_kind[rank] if rank < len(of_kind) else None

    @property
    def cold_start_failed(self) -> bool:
        """Newton has failed from a cold start (the searches' cue)."""
        return any(kind is not StartKind.WARM for kind in self.failed_starts)

    @property
    def level(self) -> bool:
        """Level supports."""
        return bool(self.problem.end[1] == self.problem.start[1])

    @property
    def no_smooth_state(self) -> bool:
        """The continuum theory excludes a smooth state for this scene (the exact ranges; not asked for
        pressure: its range end is a 0.45 s arch-family computation the first time)."""
        if self._no_smooth is None:
            from ...families import theory_statement
            scene = self.problem.scene
            theory = None if "h" in {t.kind for t in scene.load.terms} else theory_statement(scene)
            self._no_smooth = theory is not None and Regime.SMOOTH not in theory.allowed
        return self._no_smooth

    def least_squares_arcs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The least squares' starts: both arcs (the side the load at the boundary slope prefers first) with
        the non-negative least-squares multipliers of every link and touching row."""
        if self._arcs is None:
            problem, cons = self.problem, self.cons
            self._arcs = []
            for bulge in bulge_order(problem):
                r0 = initial_guess(problem, bulge)
                full = (cons.kind == RowKind.LINK) | (cons.values(r0) <= 0)
                self._arcs.append((r0, np.maximum(least_squares_multipliers(problem, cons, r0, full), 0.0)))
        return self._arcs

    def has_run(self, strategy: object) -> bool:
        return type(strategy) in self.ran
