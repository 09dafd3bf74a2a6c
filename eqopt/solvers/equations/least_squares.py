"""Strategies: least squares of the sign-constrained equations from both arcs, and the no-equilibrium certificate.

Levenberg-Marquardt on the Fischer-Burmeister equations for link-only scenes
(:mod:`eqopt.solvers.fb_certificate`, banded, O(N) per step); IPOPT with complementarity
(:func:`eqopt.solvers.complementarity.complementarity_nlp`) otherwise or when a zero the former reaches
does not polish.  A zero of either merit is polished by Newton on its active set; a positive optimum is
kept in ``context.lsq`` for the certificate.
"""

from __future__ import annotations

from dataclasses import dataclass

from ... import tolerances as tol
from .. import settings as cfg
from ..complementarity import complementarity_nlp
from ..fb_certificate import fb_applicable, fb_least_squares
from ..newton_solves import active_set_solve
from ..no_equilibrium import no_equilibrium_result
from .outcomes import Certificate, Failed, Found, Outcome
from .strategy import Strategy

__all__ = ["FischerBurmeisterLeastSquares", "ComplementarityLeastSquares", "NoEquilibriumCertificate"]


def _polish(problem, cons, lsq, tried, how: str) -> Found | Failed:
    """Newton on the active set of a least-squares zero."""
    g = cons.values(lsq.nodes)
    act = (g <= 1e-6 * problem.l) | (lsq.lam > 1e-8 * problem.l)
    out = active_set_solve(problem, cons, lsq.nodes, lsq.lam, act)
    tried.append(f"Newton from the {how} point: {out.message}")
    if out.converged:
        return Found(out, cons, f"{how} + Newton", out.iterations)
    return Failed(f"the {how} zero does not polish: {out.message}", out.iterations)


@dataclass(frozen=True)
class FischerBurmeisterLeastSquares(Strategy):
    """Levenberg-Marquardt on the Fischer-Burmeister equations from both arcs (link-only scenes)."""

    how = "Levenberg-Marquardt"

    def applies(self, problem, context) -> str | None:
        return None if fb_applicable(context.cons) else "not a link-only scene"

    def run(self, problem, context) -> Outcome:
        cons, N = context.cons, problem.N
        lsq = fb_least_squares(problem, cons, [(r, lam[:N]) for r, lam in context.least_squares_arcs()])
        context.tried.append(f"{lsq.native_status}: residual {lsq.force_residual:.2e} ({lsq.iterations} steps)")
        if lsq.force_residual < tol.NO_EQUILIBRIUM_FORCE_RTOL:
            polished = _polish(problem, cons, lsq, context.tried, self.how)
            # a zero that does not polish is no evidence of non-existence: IPOPT looks again
            return _plus(polished, lsq.iterations)
        context.lsq = lsq
        return Failed(f"best residual {lsq.force_residual:.2e}", lsq.iterations)


@dataclass(frozen=True)
class ComplementarityLeastSquares(Strategy):
    """IPOPT on the complementarity least squares from the preferred arc, where Levenberg-Marquardt left no
    optimum (not a link-only scene, or its zero did not polish).  After a shooting search it gets at most
    ``settings.EQUATIONS.ipopt_max_iter_after_scan`` iterations: the scan covered the taut tension-positive
    states it resolves; IPOPT looks for the rest (low or zero tension, slack links) and reaches a zero
    optimum fast when there is one nearby."""

    how = "IPOPT complementarity least squares"

    def applies(self, problem, context) -> str | None:
        return None if context.lsq is None else "the Levenberg-Marquardt optimum stands"

    def run(self, problem, context) -> Outcome:
        if context.shooting_report is not None:
            context.options = context.options.replace(
                max_iter=min(context.options.max_iter, cfg.EQUATIONS.ipopt_max_iter_after_scan))
        lsq = complementarity_nlp(problem, context.cons, *context.least_squares_arcs()[0], context.options)
        context.tried.append(f"IPOPT complementarity least squares: {lsq.native_status}, "
                             f"force residual {lsq.force_residual:.2e}")
        context.lsq = lsq
        if lsq.force_residual < tol.NO_EQUILIBRIUM_FORCE_RTOL:
            return _plus(_polish(problem, context.cons, lsq, context.tried, self.how), lsq.iterations)
        return Failed(f"best residual {lsq.force_residual:.2e}", lsq.iterations)


def _plus(outcome: Found | Failed, iterations: int) -> Found | Failed:
    """``outcome`` with ``iterations`` more (the least squares' own before the polish)."""
    if isinstance(outcome, Found):
        return Found(outcome.newton, outcome.cons, outcome.how, outcome.iterations + iterations)
    return Failed(outcome.reason, outcome.iterations + iterations)


@dataclass(frozen=True)
class NoEquilibriumCertificate(Strategy):
    """The answer when nothing converged: NO_EQUILIBRIUM with the best least-squares residual, the links that
    would need compression, the shooting report and what the zero-tension construction tried
    (:func:`eqopt.solvers.no_equilibrium.no_equilibrium_result`)."""

    def applies(self, problem, context) -> str | None:
        return None if context.lsq is not None else "no least-squares optimum to report"

    def run(self, problem, context) -> Outcome:
        raw = no_equilibrium_result(problem, context.cons, context.lsq, context.iterations, context.t0,
                                    context.tried, context.shooting_report, context.zero_tension_note)
        return Certificate(raw.with_(evidence=raw.evidence.replace(
            theory_starts_failed=tuple(context.theory_failed))))
