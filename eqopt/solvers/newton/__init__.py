"""THE active-set Newton core, split by concern.

Every Newton solve of eqopt runs here: :func:`polish` (every method), the
SOCP warm path (:mod:`eqopt.solvers.conic`) and the equations back-end
(:mod:`eqopt.solvers.equations`).  Constraints come from the constraint model
(:class:`eqopt.constraints.ConstraintSet`, rows ``g_k(r) >= 0``).

==================  =================================================================
module              concern
==================  =================================================================
``system``          the equations of one active set: residual, Newton matrix, band order
``linalg``          banded / sparse LU of the Newton matrix, the regularised LM step
``iteration``       damped Newton (line search, stagnation, round-off floor) and
                    :class:`NewtonOptions` with the presets ``POLISH`` and ``EQUATIONS``
``active_set``      :func:`solve_constraints` (the one front end) and
                    :func:`active_set_loop` (the one active-set loop)
``polish``          :func:`polish` and :func:`active_set_rounds` (active set given as rows)
==================  =================================================================
"""

from .active_set import (NewtonOutcome, NewtonResult, active_set_loop, rows_state, solve_active_set,
                         solve_constraints)
from .iteration import EQUATIONS, POLISH, DropRule, NewtonOptions, NewtonRun, SignTest, iterate
from .polish import NEWTON_STATE_KEY, RoundsOutcome, active_set_rounds, polish
from .system import ActiveSystem, kkt_system

__all__ = ["NewtonOutcome", "NewtonResult", "active_set_loop", "rows_state", "solve_active_set",
           "solve_constraints", "EQUATIONS", "POLISH", "DropRule", "NewtonOptions", "NewtonRun", "SignTest",
           "iterate", "NEWTON_STATE_KEY", "RoundsOutcome", "active_set_rounds", "polish", "ActiveSystem",
           "kkt_system"]
