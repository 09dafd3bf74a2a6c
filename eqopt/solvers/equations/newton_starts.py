"""Strategies: the active-set Newton from a starting shape, the theory's non-smooth starts where the theory decides a
degenerate family, and the load continuation from the SOCP start."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import settings as cfg
from ..fb_certificate import fb_applicable
from ..newton_solves import active_set_solve, load_continuation
from ..starts import StartKind
from ..zero_tension import zero_tension_applicable
from .outcomes import Certificate, Failed, Found, NotApplicable, Outcome
from .strategy import Strategy
from .theory_gate import closed_form_claim_ahead, theory_starts_apply

__all__ = ["NewtonFromStart", "TheoryStarts", "LumpedBridgeClaim", "LoadContinuation", "theory_start_label"]


@dataclass(frozen=True)
class NewtonFromStart(Strategy):
    """Newton on the active set from the ``rank``-th start of ``kind`` (:mod:`eqopt.solvers.starts`).

    The warm start reuses the warm state's active set and multipliers; a cold start has all rows free to
    be chosen.  Not applicable: no such start; the critical polygon where the zero-tension construction
    builds its family exactly.  An arc after a fruitless shooting search (link-only scene) is left to the
    least squares, which starts from both arcs and, globalised, descends where Newton stagnates.
    """

    kind: StartKind
    rank: int = 0

    @property
    def name(self) -> str:
        return f"NewtonFromStart({self.kind.name}{'' if self.rank == 0 else f', {self.rank}'})"

    def _start(self, context):
        return context.warm_start() if self.kind is StartKind.WARM else context.cold_start(self.kind, self.rank)

    def applies(self, problem, context) -> str | None:
        if self._start(context) is None:
            return f"no {self.kind.value} start"
        if self.kind is StartKind.CRITICAL_POLYGON and zero_tension_applicable(problem, context.contact_pairs) is None:
            return "the zero-tension construction builds this family exactly"
        return None

    def run(self, problem, context) -> Outcome:
        start, cons = self._start(context), context.cons
        if context.shooting_report is not None and start.kind is StartKind.ARC and fb_applicable(cons):
            context.tried.append(f"{start.label}: left to the least squares")
            return NotApplicable("after a fruitless shooting search the least squares starts from both arcs")
        lam0 = act0 = None
        if start.kind is StartKind.WARM:
            act0 = context.warm_active
            if start.tension is not None and act0 is not None:
                lam0 = np.zeros(cons.size)
                lam0[:problem.N] = start.tension
                if context.warm.sized("multipliers", cons.size) is not None:
                    lam0 = context.warm.sized("multipliers", cons.size)
        out = active_set_solve(problem, cons, start.nodes, lam0, act0)
        context.tried.append(f"{start.label}: {out.message} ({out.iterations} it, {out.rounds} rounds)")
        if out.converged:
            return Found(out, cons, f"Newton from {start.label}", out.iterations)
        context.failed_starts.append(start.kind)
        return Failed(out.message, out.iterations)


@dataclass(frozen=True)
class LoadContinuation(Strategy):
    """From the SOCP start of the dead-load part, after Newton failed from it: the live load switched on
    in steps (:func:`eqopt.solvers.newton_solves.load_continuation`)."""

    def applies(self, problem, context) -> str | None:
        if StartKind.DEAD_LOAD_SOCP not in context.failed_starts:
            return "Newton has not failed from an SOCP start of the dead-load part"
        return None

    def run(self, problem, context) -> Outcome:
        start = context.cold_start(StartKind.DEAD_LOAD_SOCP)
        out = load_continuation(problem, context.cons, start.nodes)
        context.tried.append(f"load continuation from the {start.label}: {out.message} ({out.iterations} it)")
        if out.converged:
            return Found(out, context.cons, f"load continuation from the {start.label}", out.iterations)
        return Failed(out.message, out.iterations)


def theory_start_label(name: str) -> str:
    """How a state found from the theory's start ``name`` is labelled (``evidence.start``), here and by the
    pipeline's certificate (:mod:`eqopt.pipeline.certificate`)."""
    return f"the continuum's non-smooth state ({name}) as a start"


@dataclass(frozen=True)
class TheoryStarts(Strategy):
    """Where the continuum theory decides a degenerate family (g - p inside Corollary 1's range): Newton from the
    theory's non-smooth states (:func:`eqopt.families.candidate_starts`: strands + a V of zero-tension legs), right
    after the zero-tension construction and before the searches.

    Without it the same Newton ran only after the whole cascade had claimed no equilibrium: the pipeline's
    certificate solves from each candidate with ``restart=False`` (one contact round: Newton on the rows without
    pairs from the candidate's nodes, no active set, no multipliers).  Here it is the same Newton on the same rows
    (stopping after ``ZERO_TENSION.theory_start_stagnation`` flat steps and ``theory_start_rounds`` active-set
    rounds: every converging start needed 4-7 steps in one round), so only in a cold cascade at recursion depth 0 without contact pairs, and only a state that is clean (no
    crossing, no node pair closer than the contact distance: the certificate's solve would end after that same
    first round) is an answer; a candidate Newton failed from is recorded (``context.theory_failed``, reported in
    ``evidence.theory_starts_failed``) and the certificate does not repeat it; a converged but unclean one is left
    to the certificate, whose contact rounds add pairs.  Measured: p/g = 1.073, N = 400 (the candidate converges in
    28 ms, the cascade before it took 0.9 s); at p/g = 1.227 and 1.382 the construction answers first (a candidate
    converges there to a kinked state at N = 100, not the construction's degenerate one: the order matters)."""

    once = True

    def applies(self, problem, context) -> str | None:
        return theory_starts_apply(problem, context)

    def run(self, problem, context) -> Outcome:
        from ...families import candidate_starts
        from ...geometry import crossing_link_pairs
        from .searches import _contact_state
        cons, iters = context.cons, 0
        for cand in candidate_starts(problem.scene):
            nodes = np.asarray(cand.nodes, dtype=float) / problem.length_unit
            if crossing_link_pairs(nodes).size:   # the pipeline's solve would drop such a warm start
                continue
            out = active_set_solve(problem, cons, nodes, None, None, stagnation=cfg.ZERO_TENSION.theory_start_stagnation,
                                   max_rounds=cfg.ZERO_TENSION.theory_start_rounds)
            iters += out.iterations
            context.tried.append(f"Newton from the theory's {cand.name}: {out.message} ({out.iterations} it, "
                                 f"{out.rounds} rounds)")
            if not out.converged:
                context.theory_failed.append(cand.name)
                continue
            if any(_contact_state(problem, out.nodes[:problem.N + 1])):
                context.tried.append("  ... left to the certificate: it crosses itself or brings nodes closer than "
                                     "the contact distance")
                continue
            return Found(out, cons, theory_start_label(cand.name), iters)
        return Failed("Newton converged from none of the theory's starts to a clean state", iters)


@dataclass(frozen=True)
class LumpedBridgeClaim(Strategy):
    """Right after :class:`TheoryStarts` failed, where the closed form excludes every H = 0 state and every taut
    state with H >= |q| l / (3 sqrt 3) (:mod:`eqopt.solvers.bridge_claim`): NO_EQUILIBRIUM, saying what is proved,
    what Newton from the theory's starts searched and what neither excludes (small-tension taut states elsewhere,
    contact-held states).  The shooting, least squares and N/2 seed it leaves out found no state anywhere in
    1 < p/g < L/x0 on the 96 grid and 60 random points measured; ``ZERO_TENSION.closed_form_claim = False`` runs
    them."""

    once = True

    def applies(self, problem, context) -> str | None:
        if TheoryStarts not in context.ran:
            return "the theory's starts have not run"
        return None if closed_form_claim_ahead(problem, context) is not None else \
            "the closed form does not exclude the states of this scene (or settings.ZERO_TENSION.closed_form_claim)"

    def run(self, problem, context) -> Outcome:
        from ..bridge_claim import closed_form_claim
        exclusion = closed_form_claim_ahead(problem, context)
        context.tried.append(exclusion.describe())
        return Certificate(closed_form_claim(problem, exclusion, context.iterations, context.t0, context.tried,
                                             tuple(context.theory_failed)))
