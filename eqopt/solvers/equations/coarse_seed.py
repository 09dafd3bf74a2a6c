"""Strategy: half the resolution as a start, before the equations back-end answers NO_EQUILIBRIUM.

The shooting starts of :mod:`eqopt.solvers.shooting` and the least squares can miss an equilibrium at
one N that they find at N/2: the shooting map is exponentially sensitive where the tension stays near a
nodal load over many links, so its resolution decides (measured: gravity against wind at w/g = 2.145 and
2.3, L/x0 = 1.5, found at N = 50 and 200 but not at N = 100, where every shooting state crossed itself).
Before the back-end claims that no equilibrium exists, :class:`CoarseSeed` solves the same scene at N/2
(one level: the inner solve's recursion depth is an explicit argument, and at depth 1 this strategy does
not apply), resamples its nodes and link tensions at the N + 1 equally spaced arc lengths and hands them to
Newton (with the blunting of :mod:`eqopt.solvers.blunting`).  The answer is checked like any other; only
the claim of non-existence costs the extra solve.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...constraints import RowKind
from ...result import Status
from ..base import DiscreteProblem
from ..multilevel import resample  # noqa: F401  (its home: the coarse-to-fine route; imported from here before)
from .outcomes import Failed, Found, Outcome
from .strategy import Strategy
from .searches import newton_from_constructed

__all__ = ["CoarseSeed", "MIN_COARSE_SEGMENTS", "resample"]

#: the coarse model keeps at least this many links (below, its states say little about the fine ones)
MIN_COARSE_SEGMENTS = 20


@dataclass(frozen=True)
class CoarseSeed(Strategy):
    """Newton from the scene's N/2 solution, resampled; ``max_depth`` levels of coarsening (1: the coarse
    solve does not seed from N/4)."""

    max_depth: int = 1

    def applies(self, problem, context) -> str | None:
        if context.depth >= self.max_depth:
            return f"at recursion depth {context.depth}: the coarse solve does not seed from a coarser one"
        if problem.N // 2 < MIN_COARSE_SEGMENTS:
            return f"N/2 = {problem.N // 2} < {MIN_COARSE_SEGMENTS} links"
        return None

    def run(self, problem, context) -> Outcome:
        Nc = problem.N // 2
        coarse = DiscreteProblem.from_scene(problem.scene.replace(segments=Nc))
        raw = context.inner_solve(coarse, context.options, context.depth + 1)
        context.tried.append(f"the scene at N/2 = {Nc} as a start: {raw.status.value} ({raw.iterations} it)")
        if raw.status is not Status.SOLVED:
            return Failed(f"the N/2 solve: {raw.status.value}", raw.iterations)
        r0, T0 = resample(coarse, raw, problem)
        cons = context.cons
        got, it = newton_from_constructed(problem, cons, f"the N/2 = {Nc} solution resampled", r0, T0,
                                          cons.kind == RowKind.LINK, context.tried)
        if got is None:
            return Failed("Newton from the N/2 solution found no clean state", raw.iterations + it)
        return Found(got.newton, got.cons, "Newton from the N/2 solution", raw.iterations + it)
