"""The Newton polish every method ends with, and the row-based entry the SOCP warm start uses.

:func:`polish` reads the active set off a back-end's
:class:`~eqopt.solvers.base.RawSolution`, runs the active-set loop
(:func:`~.active_set.active_set_loop` with :data:`~.iteration.POLISH`), and
accepts the polished state only if it converged and keeps every sign
condition (T >= 0, contact forces >= 0, slack links not stretched, obstacles
not penetrated); otherwise the raw solution is returned unchanged with the
reason in ``evidence.polish``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ... import tolerances as tol
from .. import settings as cfg
from ...constraints import ConstraintSet
from ...constraints.points import point_loads
from ...evidence import PolishReport
from ...geometry import contact_depth, crossing_link_pairs
from ...result import Status
from ..base import DiscreteProblem, RawSolution, SolveOptions, elastic_energy
from .active_set import NewtonResult, active_set_loop, rows_state
from .iteration import POLISH

__all__ = ["polish", "active_set_rounds", "RoundsOutcome", "worse_geometry", "taut_links"]


@dataclass(frozen=True, eq=False)
class RoundsOutcome:
    """Result of :func:`active_set_rounds`: the last Newton result and whether it was accepted."""

    accepted: bool
    result: NewtonResult | None
    rounds: int
    iterations: int
    reason: str
    taut: np.ndarray

    def summary(self) -> PolishReport:
        if self.accepted:
            return PolishReport(True, self.rounds, self.iterations, residual=float(self.result.residual),
                                taut_links=int(self.taut.sum()))
        return PolishReport(False, self.rounds, self.iterations, reason=self.reason)


def active_set_rounds(problem: DiscreteProblem, nodes: np.ndarray, tension: np.ndarray, taut: np.ndarray,
                      contacts: np.ndarray, obstacles: np.ndarray, *, max_iter: int = cfg.NEWTON.max_iter,
                      max_rounds: int = cfg.POLISH.max_rounds, user_rows=None) -> RoundsOutcome:
    """The active-set loop (:data:`~.iteration.POLISH` settings) on an active set given as rows.

    ``contacts`` (K, 3) and ``obstacles`` (M, 3) rows (i, j | obstacle, starting force).  After
    each converged Newton solve, links with T < 0 become slack, stretched slack links taut,
    negative contact / obstacle rows are dropped and penetrating nodes added; each round
    restarts from the given state.
    """
    C = np.asarray(contacts, dtype=float).reshape(-1, 3)
    O = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    cons = ConstraintSet.build(problem, C[:, :2].astype(int))
    active, lam = rows_state(cons, tension, np.asarray(taut, dtype=bool), C[:, :2].astype(int), C[:, 2],
                             O[:, :2].astype(int), O[:, 2], user_rows)
    options = POLISH if (max_iter, max_rounds) == (POLISH.max_iter, POLISH.max_rounds) else \
        replace(POLISH, max_iter=max_iter, max_rounds=max_rounds)
    out = active_set_loop(problem, cons, nodes, lam, active, options)
    res = NewtonResult.from_rows(cons, out.nodes, out.lam, out.active, not out.newton_failed, out.iterations,
                                 out.residual, out.message)
    reason = "" if out.converged else (f"Newton did not converge: {out.message}" if out.newton_failed
                                       else out.message)
    return RoundsOutcome(out.converged, res, out.rounds, out.iterations, reason, out.active[:problem.N].copy())


def taut_links(problem: DiscreteProblem, nodes: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """The links a state holds taut (a boolean mask (N,); ``nodes`` and ``tension`` scaled), as the polish reads
    an answer's active set: a tension above ``POLISH.taut_tension_rtol`` times the largest, or a length within
    :data:`~eqopt.tolerances.SLACK_RTOL` of l.  The rest are slack (a fold's tip link: a solver leaves it at any
    length below l, its multiplier zero or an interior point's ~1e-9)."""
    T = np.asarray(tension, dtype=float)
    ln = np.hypot(*np.diff(np.asarray(nodes, dtype=float), axis=0).T)
    return (T > cfg.POLISH.taut_tension_rtol * max(float(T.max(initial=0.0)), 0.0)) | \
        (ln >= problem.l * (1.0 - tol.SLACK_RTOL))


def polish(problem: DiscreteProblem, raw: RawSolution, options: SolveOptions) -> RawSolution:
    """Refine a back-end's answer with Newton steps on its active set.

    Active set read from ``raw``: a link is taut when its tension exceeds
    :data:`~eqopt.tolerances.POLISH_TAUT_TENSION_RTOL` times the largest
    tension or its length is within :data:`~eqopt.tolerances.SLACK_RTOL` of l;
    a contact / obstacle row is active when its force exceeds
    :data:`~eqopt.tolerances.POLISH_ACTIVE_FORCE_RTOL` nodal loads *and* its
    force in nodal loads exceeds its gap in link lengths (on the interior-point
    path force x gap = mu, so active rows have force >> gap and inactive ones
    gap >> force; near a tangential touchdown both are small and the
    correction rounds below settle the last nodes).  If the
    polished state breaks a sign condition, the active set is corrected (drop
    negative multipliers, add stretched links and penetrating nodes) and Newton
    re-run, at most :data:`~eqopt.tolerances.POLISH_MAX_ROUNDS` times.

    The polished state replaces ``raw`` only if Newton converged and every sign
    condition holds; an INACCURATE raw status then becomes SOLVED (the state is
    an equilibrium to roundoff; the independent check still has the last word).
    Otherwise ``raw`` is returned with ``evidence.polish`` saying why.
    A state flagged with ``evidence.newton_state`` is returned as it is.
    """
    N, l = problem.N, problem.l
    nodes = np.asarray(raw.nodes, dtype=float)
    T = np.asarray(raw.tension, dtype=float)
    if raw.evidence.newton_state:
        # the back-end already returned a converged, sign-checked active-set Newton state
        return raw.with_(evidence=raw.evidence.replace(polish=PolishReport(
            True, note="back-end state is already a converged active-set Newton solution")))
    if nodes.shape != (N + 1, 2) or T.shape != (N,) or not (np.all(np.isfinite(nodes)) and np.all(np.isfinite(T))):
        return raw.with_(evidence=raw.evidence.replace(polish=PolishReport(
            False, reason="raw solution has a bad shape or non-finite values")))
    taut = taut_links(problem, nodes, T)
    f_min = cfg.POLISH.active_force_rtol * l
    C = np.asarray(raw.contacts, dtype=float).reshape(-1, 3)
    gap_c = np.hypot(*(nodes[C[:, 0].astype(int)] - nodes[C[:, 1].astype(int)]).T) - tol.CONTACT_DISTANCE * l
    C = C[(C[:, 2] > f_min) & (C[:, 2] > gap_c)]
    O = np.asarray(raw.obstacle_forces, dtype=float).reshape(-1, 3)
    gap_o = np.zeros(len(O))
    for k in np.unique(O[:, 1]).astype(int):      # each obstacle's gaps at once
        on = O[:, 1] == k
        gap_o[on] = problem.obstacles[k].signed_distance(nodes[O[on, 0].astype(int)])
    O = O[(O[:, 2] > f_min) & (O[:, 2] > gap_o)]
    U = np.asarray(raw.row_forces, dtype=float).reshape(-1, 3)
    U = U[(U[:, 2] > f_min) | _bilateral(problem, U)]   # user rows (their gaps: the correction rounds')
    P = len(problem.points)
    if P and np.shape(raw.points) != (P, 2):
        return raw.with_(evidence=raw.evidence.replace(polish=PolishReport(
            False, reason="raw solution has no positions of its free points")))
    start = np.vstack([nodes, np.asarray(raw.points, dtype=float).reshape(P, 2)])   # free points follow the nodes
    outcome = active_set_rounds(problem, start, T, taut, C, O, user_rows=U)
    if outcome.accepted and worse_geometry(problem, nodes, outcome.result.nodes[:N + 1]):
        outcome = replace(outcome, accepted=False, reason=(
            "the polished state crosses itself or brings non-adjacent nodes closer than the contact distance "
            "(slack links let nodes move past pairs that were not active rows)"))
    evidence = raw.evidence.replace(polish=outcome.summary())
    res = outcome.result
    if outcome.accepted:
        polished, points = res.nodes[:N + 1], res.nodes[N + 1:]
        energy = elastic_energy(problem, polished) if problem.model.is_conservative else raw.energy
        if P and energy is not None:
            energy += point_loads(problem.points, points)[1]
        status, message = raw.status, raw.message
        if status is Status.INACCURATE:
            status = Status.SOLVED
            message = (message + "; " if message else "") + "Newton polish restored full accuracy"
        return raw.with_(nodes=polished, points=points, tension=res.tension, contacts=res.contact_forces,
                         obstacle_forces=res.obstacle_forces, row_forces=res.row_forces, energy=energy,
                         status=status, message=message,
                         polish_iterations=outcome.iterations, evidence=evidence)
    return raw.with_(polish_iterations=outcome.iterations, evidence=evidence)


def _bilateral(problem: DiscreteProblem, U: np.ndarray) -> np.ndarray:
    """Which user rows (block, row, multiplier) are equalities: always active, whatever their multiplier."""
    return np.array([bool(problem.rows[int(q)].bilateral) for q in U[:, 0]], dtype=bool).reshape(-1)


def worse_geometry(problem: DiscreteProblem, before: np.ndarray, after: np.ndarray) -> bool:
    """Whether ``after`` has more crossing link pairs than ``before`` or, under self-contact, a pair of
    non-adjacent nodes further inside the contact distance (beyond the check's penetration limit)."""
    # as the check counts them: round-off across a line (two arms lying on one line) is no new crossing
    if crossing_link_pairs(after, tol.CHECK_PENETRATION_RTOL).shape[0] > \
            crossing_link_pairs(before, tol.CHECK_PENETRATION_RTOL).shape[0]:
        return True
    if not problem.scene.self_contact:
        return False
    D = tol.CONTACT_DISTANCE * problem.l
    return contact_depth(after, D) > contact_depth(before, D) + tol.CHECK_PENETRATION_RTOL * problem.l
