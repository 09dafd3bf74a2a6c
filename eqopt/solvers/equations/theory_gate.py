"""When the theory's starts run and when the closed-form g - p claim follows them (shared by the strategies of
:mod:`.newton_starts` and the zero-tension construction of :mod:`.searches`)."""

from __future__ import annotations

import numpy as np

from .. import settings as cfg

__all__ = ["decides_degenerate", "theory_starts_apply", "closed_form_claim_ahead"]


def decides_degenerate(scene) -> bool:
    """The continuum theory decides a degenerate family for ``scene`` (g - p inside Corollary 1's range)."""
    from ...families import theory_statement
    from ...result import Regime
    if "h" in {t.kind for t in scene.load.terms}:   # not asked for pressure (its range end is costly)
        return False
    theory = theory_statement(scene)
    return theory is not None and theory.allowed == (Regime.DEGENERATE,)


def theory_starts_apply(problem, context) -> str | None:
    """None where :class:`.newton_starts.TheoryStarts` runs (a cold cascade at depth 0 without contact pairs, the
    theory deciding a degenerate family), else why not."""
    if context.depth != 0 or context.warm is not None:
        return "only in a cold cascade at depth 0"
    if context.contact_pairs is not None and np.size(context.contact_pairs):
        return "contact pairs: the certificate's restart=False solve would use other rows"
    if not decides_degenerate(problem.scene):
        return "the theory does not decide a degenerate family for this scene"
    return None


def closed_form_claim_ahead(problem, context):
    """The closed-form facts (:func:`eqopt.solvers.bridge_claim.lumped_exclusion`) where
    :class:`.newton_starts.LumpedBridgeClaim` will answer if the theory's starts fail (``ZERO_TENSION.
    closed_form_claim`` on, the theory's starts apply), else None: the zero-tension construction then skips its
    folded chains (the exclusion proves that every one brings nodes closer than the contact distance; measured:
    their blunting Newton stagnated at every level)."""
    from ..bridge_claim import lumped_exclusion
    if not cfg.ZERO_TENSION.closed_form_claim or theory_starts_apply(problem, context) is not None:
        return None
    return lumped_exclusion(problem)
