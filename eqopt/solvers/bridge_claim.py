"""What is proved about the lumped g - p model inside Corollary 1's range, and the claim of no equilibrium built on it.

Weight against bridge load on level supports, N links of length l, uniform link weight W, bridge intensity q < 0
(``Gravity(g) - Bridge(p)``: rho = W / (|q| l) = g / p = cos theta_p).  The lumped link loads are vertical
(:mod:`eqopt.solvers.zero_tension`), so without contact forces every node balances its horizontal forces iff the
horizontal tension H = T_j cos a_j is the same in every link.  H < 0 would send every link leftwards; so a state is
either H = 0 or H > 0 with every link taut and pointing right.  Two closed-form facts (``LumpedExclusion``):

1. **H = 0** (exactly :mod:`eqopt.solvers.zero_tension`'s classification: hanging strands at the supports and a
   chain of zero-tension links whose horizontal projections alternate u, 2 rho - u, all in [2 rho - 1, 1] link
   lengths).  A *fold-free* chain spans x0 only if an odd n <= N has u = X0 - (n - 1) rho in [2 rho - 1, 1] or an
   even n <= N has n rho = X0 (X0 = x0 / l).  A *folded* chain has two consecutive chain links of opposite dx; with
   angles b, c from the horizontal, cos b + cos c = 2 rho, the nodes either side of their common node are
   2 sin((b + c) / 2) l apart or less, and cos((b + c) / 2) = rho / cos((b - c) / 2) >= rho gives
   (b + c) / 2 <= theta_p: they are at most 2 l sin theta_p apart, below the self-contact distance l when
   theta_p < 30 degrees (p/g < 2/sqrt(3)).  So where no fold-free chain fits and p/g < 2/sqrt(3), no H = 0 state
   honours the self-contact distance.
2. **H > 0, taut** (a discrete Corollary 1).  With v_j = V_j / (|q| l), h = H / (|q| l) and c(v) = h / sqrt(h^2 +
   v^2) the link cosines, node j+1 balances iff v_{j+1} + c(v_{j+1}) / 2 = v_j - c(v_j) / 2 + rho.  |c'(v)| <=
   2 / (3 sqrt(3) h), so for h >= 1 / (3 sqrt(3)) both sides are increasing in their argument and the map
   v_j -> v_{j+1} is an increasing bijection with the fixed points +-h tan theta_p (the critical slopes).  It keeps
   the three stripes: every link steeper upward than theta_p (sum of sines > 0 = y0), or steeper downward
   (sum < 0), or every link within theta_p of the horizontal (sum of cosines >= N rho > X0, since p/g < L/x0).  No
   taut state has H >= |q| l / (3 sqrt(3)).

Not excluded by either: taut states with 0 < H < |q| l / (3 sqrt(3)) (the lumped recursion is not monotone there:
the kinked strands + V states of tension ~1e-3 nodal loads the theory's starts converge to, e.g. p/g = 1.073 at
N = 400) and states held by self-contact forces.  :func:`closed_form_claim` is the claim of no equilibrium after the
theory's starts (:class:`eqopt.solvers.equations.newton_starts.TheoryStarts`, the one search that reaches the first
kind) failed: it does not run the shooting, the least squares and the N/2 seed, which never found a state in
1 < p/g < L/x0 (measured: 96 points, p/g = 1.02 ... 1.48 at N = 60, 100, 200, 400, L/x0 = 1.5: every state found was
the zero-tension construction's or a theory start's; 60 random points, L/x0 in [1.2, 2.5], p/g in (1.005, 1.154),
N in [40, 300]: the same answers with and without them).  ``settings.ZERO_TENSION.closed_form_claim = False`` runs
them.  What this means for the string: docs/regimes.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..evidence import Evidence, NoEquilibrium
from ..result import Status
from . import settings as cfg
from .base import RawSolution, initial_guess
from .zero_tension import _bridge_intensity, zero_tension_applicable

__all__ = ["LumpedExclusion", "lumped_exclusion", "fold_free_chain", "fold_gap_bound", "taut_tension_bound",
           "closed_form_claim", "CLAIM_NAME"]

#: the claim's name in ``evidence.no_equilibrium.ipopt_status`` (the field that says which method certified)
CLAIM_NAME = "closed form on the lumped g - p model (no H = 0 state, no taut state with H >= |q| l / (3 sqrt 3))"


@dataclass(frozen=True)
class LumpedExclusion:
    """The closed-form facts of the module docstring for one problem."""

    rho: float              #: W / (|q| l) = g / p
    span: float             #: X0 = x0 / l
    fold_gap: float         #: 2 sin theta_p: the most two nodes either side of a chain fold are apart (link lengths)
    tension_bound: float    #: |q| l / (3 sqrt 3) in the scene's units: no taut state has H at or above it

    def describe(self) -> str:
        return (f"proved (closed form, lumped model, rho = g/p = {self.rho:.6g}, x0 = {self.span:.6g} l): no H = 0 "
                f"state - no fold-free zero-tension chain spans the supports, and a folded chain brings nodes "
                f"{self.fold_gap:.4g} l < l apart; no taut state with H >= {self.tension_bound:.3g} "
                "(|q| l / (3 sqrt 3): the link recursion is monotone and keeps the critical-slope stripes)")


def fold_free_chain(N: int, X0: float, rho: float, slack: float) -> int | None:
    """The smallest chain length n <= N of a fold-free zero-tension chain that spans X0 link lengths within
    ``slack`` (odd n: u = X0 - (n - 1) rho in [2 rho - 1 - slack, 1 + slack]; even n: |n rho - X0| <= slack),
    None if there is none."""
    for n in range(1, N + 1):
        if n % 2:
            u = X0 - (n - 1) * rho
            if 2.0 * rho - 1.0 - slack <= u <= 1.0 + slack:
                return n
        elif abs(n * rho - X0) <= slack:
            return n
    return None


def fold_gap_bound(rho: float) -> float:
    """2 sin theta_p (cos theta_p = rho): the largest distance, in link lengths, of the two nodes either side of a
    fold of a zero-tension chain (module docstring, fact 1)."""
    return 2.0 * math.sqrt(max(1.0 - rho * rho, 0.0))


def taut_tension_bound(q: float, l: float) -> float:
    """|q| l / (3 sqrt 3): no taut state of the lumped model has a horizontal tension at or above it (fact 2)."""
    return abs(q) * l / (3.0 * math.sqrt(3.0))


def lumped_exclusion(problem) -> LumpedExclusion | None:
    """The closed-form facts where both hold: a plain g - p problem (bridge load pushing up, no obstacle, uniform
    weight), level supports, self-contact on, rho in (sqrt(3)/2, 1) (p/g < 2/sqrt 3), N rho > X0 (p/g < L/x0), and
    no fold-free chain within ``ZERO_TENSION.claim_fit_slack``; else None."""
    if zero_tension_applicable(problem) is not None or not problem.scene.self_contact:
        return None
    if problem.rows or problem.points or problem.ea is not None or problem.end[1] != problem.start[1]:
        return None
    l = problem.l
    q = _bridge_intensity(problem)
    rho = float(problem.model.link_weight[0]) / (-q * l)
    X0 = (problem.end[0] - problem.start[0]) / l
    S = cfg.ZERO_TENSION
    gap = fold_gap_bound(rho)
    if not (X0 > 0.0 and gap < 1.0 - S.claim_fit_slack and rho < 1.0 and problem.N * rho > X0 + S.claim_fit_slack):
        return None
    if fold_free_chain(problem.N, X0, rho, S.claim_fit_slack) is not None:
        return None
    return LumpedExclusion(rho, X0, gap, taut_tension_bound(q, l) * problem.tension_unit)


def closed_form_claim(problem, exclusion: LumpedExclusion, iters: int, t0: float, tried: list,
                      theory_failed: tuple[str, ...]) -> RawSolution:
    """NO_EQUILIBRIUM from ``exclusion`` after Newton from the theory's starts ``theory_failed`` failed: what is
    proved, what was searched, what is left (module docstring)."""
    searched = ", ".join(theory_failed) or "none"
    left = ("not excluded: taut states with 0 < H < the bound other than those Newton reaches from the theory's "
            f"starts (tried: {searched}) and states held by self-contact forces; the shooting, least squares and "
            "N/2 seed were not run (settings.ZERO_TENSION.closed_form_claim = False runs them)")
    text = exclusion.describe() + "; " + left
    nan = float("nan")
    evidence = Evidence(attempts=tuple(tried), theory_starts_failed=tuple(theory_failed), no_equilibrium=NoEquilibrium(
        best_force_residual=nan, best_objective=nan, best_complementarity=nan, ipopt_status=CLAIM_NAME,
        sign_free_converged=False, compressive_links=None, min_sign_free_tension=None, sign_free_nodes=None,
        sign_free_tension=None, certificate=text, zero_tension=exclusion.describe()))
    msg = ("no equilibrium with T >= 0: " + text)
    return RawSolution(initial_guess(problem), np.zeros(problem.N), Status.NO_EQUILIBRIUM, CLAIM_NAME, iters,
                       time.perf_counter() - t0, "equations", message=msg, evidence=evidence)
