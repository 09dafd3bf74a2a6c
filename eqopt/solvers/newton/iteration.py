"""Damped Newton on one active-set system: LU / LM steps, line search, stagnation, round-off floor.

Each step solves the Newton matrix by LU (:class:`~.linalg.NewtonMatrix`); when
the matrix is singular (slack regions whose nodes are not determined,
zero-tension families), the LU step is non-finite or absurdly long
(:data:`~eqopt.tolerances.NEWTON_SINGULAR_STEP_RATIO`), or it does not reduce
the residual, the regularised least-squares step (:func:`~.linalg.lm_step`) is
used instead.  Every step is damped by a backtracking (Armijo) line search on
the residual 2-norm, optionally after capping the node displacement
(no link vector changes by more than ``max_step`` link lengths); the iteration stops as stagnating when the
residual has not halved in :data:`~eqopt.tolerances.NEWTON_STAGNATION_STEPS`
steps.  Nothing here raises on a bad system: non-convergence is reported in
:class:`NewtonRun` (``converged=False`` and a message).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from .. import settings as cfg
from .linalg import NewtonMatrix, norm

__all__ = ["NewtonOptions", "NewtonRun", "DropRule", "SignTest", "iterate", "POLISH", "EQUATIONS"]

_EPS = np.finfo(float).eps
#: Armijo sufficient-decrease constant of the line search (standard textbook value).
_ARMIJO = 1e-4


class DropRule(Enum):
    """Which constraints with a negative multiplier leave the active set after a round."""

    #: every one of them (the polish: sign errors are small corrections)
    ALL = "all"
    #: links down to half the most negative tension, and only the most negative contact / obstacle row
    #: (releasing a node inside a contact run would pin it between two active neighbours)
    WORST_CONTACT = "worst contact"


class SignTest(Enum):
    """The limits at which a multiplier counts as negative and an inactive row as violated."""

    #: the independent check's limits: tension / force below -CHECK_TENSION_RTOL of the largest tension,
    #: slack links stretched by CHECK_STRETCH_RTOL, nodes inside an obstacle by CHECK_PENETRATION_RTOL l
    #: (self-contact pairs are not re-added)
    CHECK = "check"
    #: the equations back-end's: multipliers below -cfg.EQUATIONS.multiplier_rtol nodal loads, any row with
    #: g < -cfg.EQUATIONS.violation_rtol l
    SOLVER = "solver"


@dataclass(frozen=True)
class NewtonOptions:
    """Settings of the Newton core (one Newton solve, and the active-set loop around it).

    tol            : threshold on the max-norm of the scaled residual
    max_iter       : Newton iterations per active set
    max_step       : step cap in link lengths (node moves and link-vector changes, see _step_cap; None: no cap)
    roundoff_floor : raise ``tol`` to the round-off floor: ``roundoff_factor`` eps X T_max / (l l) on the
                     force rows, ``roundoff_factor`` eps X / l on the constraint rows (X >= 1: coordinates)
    sign_free      : keep every link taut and never change the active set (multipliers of either sign)
    drop_rule      : :class:`DropRule` of the active-set loop
    sign_test      : :class:`SignTest` of the active-set loop
    max_rounds     : active-set rounds
    restart        : every round starts from the given state (else from the last round's)
    clip           : on success, multipliers within the sign test's limit below zero are set to zero
    stagnation     : stop as stagnating when the residual has not halved in this many steps
    """

    tol: float = cfg.NEWTON.tol
    max_iter: int = cfg.NEWTON.max_iter
    max_step: float | None = None
    roundoff_floor: bool = True
    sign_free: bool = False
    drop_rule: DropRule = DropRule.ALL
    sign_test: SignTest = SignTest.CHECK
    max_rounds: int = cfg.POLISH.max_rounds
    restart: bool = True
    clip: bool = False
    stagnation: int = cfg.NEWTON.stagnation_steps

    def __post_init__(self):
        if not (0.0 < float(self.tol) < 1.0):
            raise ValueError(f"NewtonOptions.tol must be in (0, 1), got {self.tol!r}")
        if int(self.max_iter) < 0 or int(self.max_rounds) < 1:
            raise ValueError(f"NewtonOptions: max_iter >= 0 and max_rounds >= 1 needed, got "
                             f"{self.max_iter!r}, {self.max_rounds!r}")
        if int(self.stagnation) < 1:
            raise ValueError(f"NewtonOptions.stagnation must be >= 1, got {self.stagnation!r}")
        if self.max_step is not None and not self.max_step > 0:
            raise ValueError(f"NewtonOptions.max_step must be positive or None, got {self.max_step!r}")


#: the polish (and the SOCP warm start): check-level sign tests, restart each round, round-off floor
POLISH = NewtonOptions()
#: the equations back-end: steps capped, tol as given, the careful drop rule, continue from the last round
EQUATIONS = NewtonOptions(tol=cfg.EQUATIONS.newton_tol, max_iter=cfg.EQUATIONS.newton_max_iter,
                          max_step=cfg.EQUATIONS.max_step_links, roundoff_floor=True,
                          drop_rule=DropRule.WORST_CONTACT, sign_test=SignTest.SOLVER,
                          max_rounds=cfg.EQUATIONS.max_rounds, restart=False, clip=True)


@dataclass(frozen=True, eq=False)
class NewtonRun:
    """Outcome of :func:`iterate` on one system."""

    z: np.ndarray
    converged: bool
    iterations: int
    residual: float
    message: str


def _step_cap(sysm, dz: np.ndarray, max_step: float | None) -> float:
    """Largest step fraction <= 1 within the step caps of ``max_step`` link lengths.

    No node moves by more than ``max(max_step l, settings.EQUATIONS.max_node_step_span)`` (span
    units) and no link vector (the relative position of its two ends; the supports do not move)
    changes by more than ``2 max_step l``, which the node cap implies at small N.  The link cap
    guards against link flips; the span-relative node cap lets a smooth O(x0) change of shape,
    which moves nodes by O(N) link lengths but turns each link by O(1) radians, through in a few
    steps at every N.
    """
    if max_step is None or not sysm.nx:
        return 1.0
    dx = np.zeros((sysm.N + 1, 2))
    dx[1:-1] = dz[:sysm.n_in].reshape(-1, 2)   # the string's nodes (free points follow them)
    dd = np.diff(dx, axis=0)
    big_node = float(np.max(np.hypot(dx[:, 0], dx[:, 1])))
    big_link = float(np.max(np.hypot(dd[:, 0], dd[:, 1])))
    alpha = 1.0
    if big_node > 0:
        alpha = min(alpha, max(max_step * sysm.l, cfg.EQUATIONS.max_node_step_span) / big_node)
    if big_link > 0:
        alpha = min(alpha, 2.0 * max_step * sysm.l / big_link)
    return alpha


def iterate(sysm, z: np.ndarray, options: NewtonOptions) -> NewtonRun:
    """Damped Newton on one active-set system (see the module docstring); never raises on a bad system."""
    lin = NewtonMatrix(sysm.size, sysm.band_order())
    tol_, max_iter, max_step = options.tol, options.max_iter, options.max_step

    def within(Rv, zv) -> bool:
        """Converged: force rows below the force floor, constraint rows below the link floor.

        A position rounded by eps X (X the size of the coordinates, >= 1 span) changes a link force
        by eps X T_max / l, i.e. eps X T_max / l^2 nodal loads, but a link's scaled length equation
        only by eps X / l: one floor for both let links stay stretched by ~1e-8 l at N = 4000 (the
        force floor) after a warm SOCP re-solve, 40x the discretisation error in tension.
        """
        if not options.roundoff_floor:
            return float(np.max(np.abs(Rv), initial=0.0)) <= tol_
        tmax = sysm.max_multiplier(zv)
        X = max(1.0, float(np.max(np.abs(zv[:sysm.nx]), initial=0.0)))
        link = cfg.NEWTON.roundoff_factor * _EPS * X / sysm.l
        force = link * max(1.0, tmax) / sysm.load_ref
        return (float(np.max(np.abs(Rv[:sysm.nx]), initial=0.0)) <= max(tol_, force)
                and float(np.max(np.abs(Rv[sysm.nx:]), initial=0.0)) <= max(tol_, link))

    R = sysm.residual(z)
    res = float(np.max(np.abs(R), initial=0.0)) if np.all(np.isfinite(R)) else np.inf
    history = [norm(R)]
    it, message, converged, used_lm = 0, "", False, False
    while True:
        if not np.isfinite(res):
            message = "non-finite residual"
            break
        if within(R, z):
            converged = True
            break
        if it >= max_iter:
            message = f"iteration limit {max_iter} reached (residual {res:.2e})"
            break
        it += 1
        J = sysm.jacobian(z)
        norm0 = history[-1]
        accepted = False
        for kind in ("lu", "lm"):
            if kind == "lu":
                try:
                    dz = lin.solve(*J, -R)
                except (RuntimeError, np.linalg.LinAlgError, ValueError):  # singular (undetermined slack nodes)
                    continue
                if not np.all(np.isfinite(dz)) or norm(dz) > cfg.NEWTON.singular_step_ratio * (1.0 + norm0):
                    continue  # numerically singular (a degenerate family): least squares instead
            else:
                dz = lin.least_squares(*J, R)
                used_lm = True
            if not np.all(np.isfinite(dz)):
                continue
            alpha = _step_cap(sysm, dz, max_step)
            for _ in range(cfg.NEWTON.max_halvings):
                z_new = z + alpha * dz
                R_new = sysm.residual(z_new)
                if np.all(np.isfinite(R_new)) and (norm(R_new) <= (1.0 - _ARMIJO * alpha) * norm0
                                                   or within(R_new, z_new)):
                    # a step onto a converged state is taken even where the 2-norm does not fall: at the
                    # round-off floor the force rows' noise (~1e-9 nodal loads at N = 3000) hides a link
                    # still stretched by 3e-10 l above its own floor, and the seabed polish stagnated there
                    accepted = True
                    break
                alpha *= 0.5
            if accepted:
                break
        if not accepted:
            message = f"line search failed at iteration {it} (residual {res:.2e}); the active set may be wrong " \
                      "or the system degenerate"
            break
        z, R = z_new, R_new
        res = float(np.max(np.abs(R)))
        history.append(norm(R))
        w = options.stagnation
        if len(history) > w and history[-1] > 0.5 * history[-w] and not within(R, z):
            message = f"Newton stagnates (residual halved less than once in {w} steps, residual {res:.2e})"
            break
    if converged:
        message = f"converged in {it} Newton step(s), residual {res:.1e}" + \
                  (" (regularised least-squares steps used)" if used_lm else "")
    return NewtonRun(z, converged, it, res, message)
