"""The Newton solves the equations back-end and its strategies share: :func:`active_set_solve` (Newton on
the active set with active-set updates, from any start), :func:`load_continuation` (the live load ramped
from its dead part), :func:`least_squares_multipliers` (a start's multipliers) and :func:`bulge_order`
(which side of the chord to try first).  Below :mod:`eqopt.solvers.equations`,
:mod:`eqopt.solvers.blunting` and :mod:`eqopt.solvers.no_equilibrium`, which all call them.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..constraints import ConstraintSet, RowKind
from ..constraints.points import point_loads, start_positions
from . import settings as cfg
from .base import DiscreteProblem
from .newton import EQUATIONS, NewtonOutcome, active_set_loop

__all__ = ["active_set_solve", "load_continuation", "least_squares_multipliers", "bulge_order"]


def least_squares_multipliers(problem, cons, r, active) -> np.ndarray:
    """Multipliers minimising the force imbalance at fixed nodes (for a start), in O(N).

    The normal equations ``G G^T lam = -G F`` of the active rows are banded along the
    string (a link couples to its neighbours only); a tiny Tikhonov term
    (``settings.NEWTON.lm_reg`` of the largest diagonal) keeps rows that share
    no node with a force row (or duplicate one) determined.
    """
    rows = np.flatnonzero(active)
    lam = np.zeros(cons.size)
    if rows.size:
        G = sp.csr_matrix(cons.gradient_matrix(rows, r))
        N = problem.N
        F = problem.model.forces(r[:N + 1])[1:-1].ravel()
        if problem.points:   # the free points' own loads follow the interior nodes' (r holds their positions)
            F = np.concatenate([F, point_loads(problem.points, r[N + 1:])[0].ravel()])
        A = (G @ G.T).tocsc()
        mu = cfg.NEWTON.lm_reg * max(float(A.diagonal().max(initial=0.0)), 1e-300)
        sol = spla.spsolve(A + mu * sp.identity(rows.size, format="csc"), -(G @ F))
        lam[rows] = np.where(np.isfinite(sol), sol, 0.0)
    return lam


def active_set_solve(problem: DiscreteProblem, cons: ConstraintSet, r0: np.ndarray, lam0: np.ndarray | None = None,
                     active0: np.ndarray | None = None, *, sign_free: bool = False,
                     max_rounds: int = cfg.EQUATIONS.max_rounds,
                     max_iter: int = cfg.EQUATIONS.newton_max_iter,
                     tol_newton: float = cfg.EQUATIONS.newton_tol,
                     stagnation: int = cfg.NEWTON.stagnation_steps) -> NewtonOutcome:
    """Newton on the active set with active-set updates (see module docstring).

    The shared loop :func:`eqopt.solvers.newton.active_set_loop` with the settings
    :data:`~eqopt.solvers.newton.EQUATIONS` (node steps capped at
    :data:`~eqopt.tolerances.EQUATIONS_MAX_STEP_LINKS` link lengths, no
    roundoff floor: ``tol_newton`` is the threshold).  Starts with the links and the rows
    touching to the accuracy of an interior-point start active, unless ``active0`` is given.

    ``sign_free=True`` keeps every link taut and never drops a constraint
    (multipliers of either sign): the "where would compression be needed"
    solve used as evidence for NO_EQUILIBRIUM.
    """
    r = np.array(r0, dtype=float)
    if problem.points and r.shape[0] == problem.N + 1:   # a string-only start: the points where their rows say
        r = np.vstack([r, start_positions(problem.rows, problem.N, len(problem.points), r)])
    if active0 is None:
        g0 = cons.values(r)
        # obstacle / contact rows touching (to the accuracy of an interior-point start) start active
        active = (cons.kind == RowKind.LINK) | (g0 <= cfg.EQUATIONS.start_contact_margin * problem.l)
    else:
        active = np.array(active0, dtype=bool)
    if sign_free:
        active = active | (cons.kind == RowKind.LINK)
    lam = least_squares_multipliers(problem, cons, r, active) if lam0 is None else np.array(lam0, dtype=float)
    nodal = float(np.max(problem.model.nodal_weight()[1:-1])) if problem.N > 1 else problem.l
    nodal = max(nodal, problem.model.nodal_scale, 1e-300)
    options = replace(EQUATIONS, sign_free=sign_free, max_rounds=max_rounds, max_iter=max_iter, tol=tol_newton,
                      stagnation=stagnation)
    return active_set_loop(problem, cons, r, lam, active, options, multiplier_scale=nodal)


def load_continuation(problem: DiscreteProblem, cons: ConstraintSet, r0: np.ndarray,
                      first_step: float = 0.25, min_step: float = 1.0 / 256) -> NewtonOutcome:
    """Ramp the non-dead load terms (bridge, wind, pressure) from 0 to their value, Newton at each step.

    ``r0`` is an equilibrium of the dead-load part (the SOCP solution); every
    step starts from the previous state, its active set and multipliers, and
    the step is halved when Newton fails.
    """
    m = problem.model
    tau, step = 0.0, first_step
    out = active_set_solve(replace(problem, model=m.dead_part()), cons, r0)
    if not out.converged:
        return out
    total = out.iterations
    while tau < 1.0:
        t_new = min(1.0, tau + step)
        sub = replace(problem, model=m.ramped(t_new))
        trial = active_set_solve(sub, cons, out.nodes, out.lam, out.active)
        total += trial.iterations
        if trial.converged:
            out, tau = trial, t_new
            step = min(2 * step, 1.0 - tau) if tau < 1.0 else step
        else:
            step *= 0.5
            if step < min_step:
                trial.iterations = total
                trial.message = f"load continuation stalled at tau = {tau:.4g} ({trial.message})"
                return trial
    out.iterations = total
    return out


def bulge_order(problem) -> tuple[float, float]:
    """Sagging (-1) first where the load at the boundary slope points down (f_n >= 0), else arching (+1)."""
    sc = problem.scene
    fn = float(sc.load.f_n(sc.boundary_slope, None if sc.load.is_slope_only else 0.5))
    return (-1.0, 1.0) if fn >= 0 else (1.0, -1.0)
