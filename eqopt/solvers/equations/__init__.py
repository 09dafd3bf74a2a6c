"""Equilibrium equations with tension >= 0 complementarity, for ANY load.

Bridge and Newtonian-wind loads have no potential, so there is no energy to
minimise: this back-end solves the discrete equilibrium conditions directly.
Every unilateral constraint is written as ``g_k(r) >= 0`` with a multiplier
``lambda_k >= 0`` whose force on the nodes is ``lambda_k grad g_k``:

==============  ====================================  ========================
constraint      g_k(r) >= 0                           lambda_k is
==============  ====================================  ========================
link j          (l^2 - |d_j|^2) / (2 l)               the tension T_j
half-plane      n . (r_i - p)                         the contact pressure
disk            (|r_i - c|^2 - R^2) / (2 R)           the contact force
other obstacle  the kind's phi(r_i)                   the contact force
self-contact    (|r_i - r_j|^2 - D^2) / (2 D)         the contact force
==============  ====================================  ========================

and the interior nodes must balance ``F(r) + sum_k lambda_k grad g_k(r) = 0``
with ``g_k lambda_k = 0``.

Algorithm
---------
The back-end is a cascade of typed strategies (:mod:`.cascade`: :data:`~.cascade.CASCADE` lists them in
order, one loop drives them; each declares ``applies(problem, context)`` and answers with a typed outcome,
:mod:`.outcomes`; what they share is a :class:`~.context.Context`):

1. **Active-set Newton** (:func:`active_set_solve`, :class:`~.newton_starts.NewtonFromStart`): on the current
   active set (taut links, touching nodes) solve the square system ``F + G_A^T lambda_A = 0, g_A = 0`` by
   damped Newton - the shared core :func:`eqopt.solvers.newton.active_set_loop` with the settings
   :data:`~eqopt.solvers.newton.EQUATIONS` (banded LU along the string, sparse LU with contact pairs,
   regularised least squares on singular systems; exact load Jacobian
   :meth:`~eqopt.discrete.LoadModel.force_jacobian`), then drop constraints whose multiplier is negative
   (links that would need compression) and add violated ones (links that would stretch, nodes below the
   ground); repeat.  Starts (:class:`~eqopt.solvers.starts.Start`, typed by
   :class:`~eqopt.solvers.starts.StartKind`): the warm start, the SOCP solution of the dead-load part of
   the scene (then, if Newton fails from it, a load continuation), and sagging/arching circular arcs
   (:func:`~eqopt.solvers.base.initial_guess`), ordered by the sign of the load at the boundary slope
   (:mod:`eqopt.solvers.starts`), and the critical polygon.
   For weight against bridge load (level supports: before the cold starts, else after the first
   fails): the **zero-tension states** built directly (:mod:`eqopt.solvers.zero_tension`: H = 0,
   vertical strands and a V of zero-tension links with two slack links, a one-parameter family;
   :class:`~.searches.ZeroTensionStates`).
   After the first cold start fails, where the lumped loads depend only on link directions (no
   obstacle, no self-contact row): the **shooting** starts (:class:`~.searches.Shooting`:
   :mod:`eqopt.solvers.symmetric_shooting` for level mirror-symmetric scenes, else the 2-D scan and glued
   kinks of :mod:`eqopt.solvers.shooting`), each handed to the active-set Newton - before the cold starts
   where the continuum theory excludes a smooth state; a converged state that
   crosses itself is skipped, one that brings nodes closer than the contact distance is blunted.
2. **Least squares of the sign-constrained equations** from both arcs (:mod:`.least_squares`): for link-only
   scenes Levenberg-Marquardt on the Fischer-Burmeister equations (:mod:`eqopt.solvers.fb_certificate`,
   banded, O(N) per step); otherwise, or when its zero does not polish, IPOPT
   (:func:`~eqopt.solvers.complementarity.complementarity_nlp`, CasADi): minimise
   ``|F + G^T lambda|^2 / l^2`` subject to ``g >= 0, lambda >= 0`` and the relaxed complementarity
   ``lambda_k g_k / l <= eps``.  Either merit vanishes exactly at the equilibria, so a zero is one
   (then polished by step 1 on its active set) and a positive local minimum is the *best residual
   reachable with T >= 0* from those starts - the evidence for
   :attr:`~eqopt.result.Status.NO_EQUILIBRIUM`.
3. **The scene at N/2 as a start** (:mod:`.coarse_seed`), the last try before the claim of non-existence.

Non-existence and degeneracy
----------------------------
When no start gives an equilibrium and the least-squares optimum stays above
:data:`~eqopt.tolerances.NO_EQUILIBRIUM_FORCE_RTOL` (after a shooting search, IPOPT gets at most
``settings.EQUATIONS.ipopt_max_iter_after_scan`` iterations, and a capped run that has not reached a
zero residual counts: the shooting searched the taut tension-positive states), the answer is
NO_EQUILIBRIUM (:func:`eqopt.solvers.no_equilibrium.no_equilibrium_result`) with ``evidence`` holding the best residual and the links that
would need compression (negative tensions of the sign-free equations, all
links taut).  A compressive state is never returned as SOLVED.  After a
successful solve the null space of the active-set Jacobian is measured in O(N)
(block inverse iteration with one sparse LU, no dense SVD): a non-trivial null
space *with zero-tension links* (or zero-tension links that may fold, for gravity
against bridge load) is reported in ``evidence.degeneracy`` with the family
dimension, so the regime is DEGENERATE.  With every link tensioned the small
singular values of a near-taut string are ill-conditioning, not a family.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...constraints import ConstraintSet
from ...warm import WarmState
from ..base import DiscreteProblem, RawSolution, SolveOptions, beyond_scope
from ..complementarity import LSQOutcome, complementarity_nlp
from ..degeneracy import null_space_dimension
from ..ipopt import STATUS_MAP
from ..newton import NewtonOutcome, kkt_system
from ..newton_solves import active_set_solve, bulge_order, least_squares_multipliers, load_continuation
from ..starts import Start, StartKind, critical_polygon_guess, critical_root, starts
from .cascade import CASCADE, solve_problem

__all__ = ["EquationsBackend", "CASCADE",
           # re-exported for the modules and tests that import them from here
           "STATUS_MAP", "ConstraintSet", "LSQOutcome", "NewtonOutcome", "Start", "StartKind", "active_set_solve",
           "bulge_order", "complementarity_nlp", "critical_polygon_guess", "critical_root", "kkt_system",
           "least_squares_multipliers", "load_continuation", "null_space_dimension", "starts"]


class EquationsBackend:
    """Force balance + inextensibility with complementarity, for any load (see module docstring)."""

    name: ClassVar[str] = "equations"
    supports_self_contact: ClassVar[bool] = True

    def applicable(self, problem: DiscreteProblem) -> str | None:
        return beyond_scope(problem, "equations", rows=True, elastic=True, points=True)

    def exact_for(self, problem: DiscreteProblem) -> str | None:
        if self.applicable(problem) is not None:
            return None
        if not problem.model.is_conservative:
            from ...loads.registry import kind_names
            names = kind_names(t for t in problem.model.terms if not t.is_conservative)
            return (f"the load is not conservative ({names}): force balance with tension >= 0 complementarity "
                    "(Newton on the active set, IPOPT fallback)")
        return "force balance with tension >= 0 complementarity solves any load"

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm: WarmState | None = None,
              contact_pairs: np.ndarray | None = None) -> RawSolution:
        """The cascade's answer (:func:`.cascade.solve_problem` at recursion depth 0); never raises on a
        solver failure."""
        return solve_problem(problem, options, warm, contact_pairs, depth=0)
