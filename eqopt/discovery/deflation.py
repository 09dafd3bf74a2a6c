"""Deflated Newton on the active-set equations (Farrell, Birkisson & Funke 2015).

Given known equilibria u_1 ... u_k (interior node positions), a start that leads Newton back to one of them
is run again on the deflated residual ``G(z) = M(u) R(z)`` with

    M(u) = prod_k ( 1 / ||u - u_k||^p + shift ),     ||.|| the RMS node distance (units x0),

which keeps every other root of R and removes the known ones (G does not vanish at u_k: M blows up there).
The Newton step of G is the Newton step d of R scaled by ``tau = 1 / (1 - grad(log M) . d_u)`` (Sherman-
Morrison on ``J_G = M J + R grad(M)^T``; the paper's eq. (3.7)), so the active-set system's own banded
solve is used unchanged; the line search is on ||G||.  The active set is the start's: every link taut (or the given ones),
the node pairs the start holds within the contact reach, and no obstacle row (the full solve that follows
corrects the set: :func:`eqopt.discover` hands every deflated root to the equations back-end).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cache import BoundedCache
from ..constraints import ConstraintSet
from ..solvers.base import DiscreteProblem
from ..solvers.newton.active_set import rows_state
from ..solvers.newton.linalg import NewtonMatrix, norm
from ..solvers.newton.system import ActiveSystem
from ..warm import WarmState

__all__ = ["deflated_newton", "DeflationResult", "root_warm_state", "stalled", "DEFLATION_POWER", "DEFLATION_SHIFT",
           "STALL_WINDOW", "STALL_ALPHA", "STALL_FACTOR"]

#: the paper's choice p = 2, shift = 1: M -> 1 far from every known root (the residual's own Newton there)
DEFLATION_POWER = 2.0
DEFLATION_SHIFT = 1.0
#: scaled residual (nodal loads, relative link lengths) at which a deflated root counts as converged; the
#: full solve that follows polishes it to the check's tolerances
DEFLATION_TOL = 1e-9
DEFLATION_MAX_ITER = 80
#: largest node move of one deflated step, in link lengths (the undeflated step times tau can be long)
DEFLATION_MAX_STEP = 2.0
#: step halvings of the line search at most (a step 2^-30 of Newton's is no progress)
DEFLATION_HALVINGS = 30
#: a run whose last STALL_WINDOW steps were all cut below STALL_ALPHA of Newton's step (by the line search or the
#: step cap), with that fraction not growing by STALL_FACTOR over them (a run nearing its root's basin takes ever
#: longer steps: Newton's step shrinks as the linear model starts to hold) and its merit (||M R||; ||R|| for a
#: probe) not falling by STALL_FACTOR either, is making no headway and is given up (:func:`stalled`).  A step of
#: fraction alpha lowers the merit by about alpha of it.  Measured over every Newton run of six discovers
#: (studies/bench_newton_stop.py: tent h/g 1.2, 1.6, g - w 0.5, N = 30 - 100; 1343 runs): runs that converge
#: take at most 7 such steps in a row and then with the fraction doubling every step or two; runs that never
#: converge sit at alpha 1e-5 - 1e-2 for tens of steps
STALL_WINDOW = 5
STALL_ALPHA = 1e-2
STALL_FACTOR = 2.0


def stalled(merits, alphas, window: int = STALL_WINDOW, alpha_min: float = STALL_ALPHA,
            factor: float = STALL_FACTOR) -> bool:
    """True when the run's last ``window`` step fractions ``alphas`` are all below ``alpha_min`` and grew by less
    than ``factor`` over them, and its merit history ``merits`` (one value a Newton iteration, before its step;
    one more than ``alphas``) fell by less than ``factor`` over them: the run is not converging.  ``window=0``
    never stops."""
    if window <= 0 or len(alphas) < window or len(merits) <= window:
        return False
    last = alphas[-window:]
    return (max(last) < alpha_min and not last[-1] >= factor * last[0]
            and not merits[-1] * factor <= merits[-1 - window])


@dataclass(frozen=True, eq=False)
class DeflationResult:
    """A deflated Newton run: the nodes (physical units), link tensions and pairs reached, converged or not."""

    nodes: np.ndarray
    tension: np.ndarray
    pairs: np.ndarray
    converged: bool
    iterations: int
    residual: float
    message: str
    #: the smallest multiplier (link tension or pair force, scaled by the problem's tension unit) at the end:
    #: below zero the start's active set is not the root's (a link goes slack, a pair lets go)
    min_multiplier: float = 0.0
    #: the contact force of each row of ``pairs`` (scaled; 0 for a pair the constraint set has no row for)
    pair_forces: np.ndarray | None = None
    #: the links held taut (a boolean mask (N,)): the others are slack, tension 0
    taut: np.ndarray | None = None
    #: the merit (||M R||) before each iteration's step, and the line search's step fraction of each step
    merits: tuple = ()
    alphas: tuple = ()


#: the scaled problems of the last few scenes and the constraint sets of the last few (problem, pairs): a search
#: runs hundreds of deflations and probes on one scene and a few dozen pair sets (both are immutable)
_PROBLEMS = BoundedCache(4, "deflation: scaled problems by id(scene)")
_CONSTRAINTS = BoundedCache(64, "deflation: constraint sets by (id(problem), pairs)")


def _problem_and_constraints(scene, pairs: np.ndarray) -> tuple[DiscreteProblem, ConstraintSet]:
    """``DiscreteProblem.from_scene(scene)`` and ``ConstraintSet.build(problem, pairs)``, each built once for the
    last few scenes (held by identity: a Scene is immutable) and pair sets."""
    problem = _PROBLEMS.get_or_build(id(scene), lambda: DiscreteProblem.from_scene(scene), owner=scene)
    cons = _CONSTRAINTS.get_or_build((id(problem), pairs.tobytes()), lambda: ConstraintSet.build(problem, pairs),
                                     owner=problem)
    return problem, cons


def deflated_newton(scene, nodes: np.ndarray, tension: np.ndarray, pairs: np.ndarray, known: list[np.ndarray],
                    *, taut=None, power: float = DEFLATION_POWER, shift: float = DEFLATION_SHIFT,
                    max_iter: int = DEFLATION_MAX_ITER, max_halvings: int = DEFLATION_HALVINGS,
                    stall_window: int = STALL_WINDOW) -> DeflationResult:
    """Newton on ``M(u) R(z)`` from ``nodes`` (physical units) with the ``known`` states deflated; ``taut`` the
    taut links (a boolean mask; default every link); ``max_halvings`` the line search's step halvings; a run
    that is not converging (:func:`stalled` over ``stall_window`` iterations; 0: never) is stopped early."""
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    problem, cons = _problem_and_constraints(scene, pairs)
    Lu, Tu = problem.length_unit, problem.tension_unit
    active, lam = rows_state(cons, np.asarray(tension, dtype=float) / Tu, taut, pairs)
    sysm = ActiveSystem(problem, cons, active)
    z = sysm.pack(np.asarray(nodes, dtype=float) / Lu, lam[sysm.rows])
    nx = sysm.nx
    roots = np.array([np.asarray(k, dtype=float)[1:-1].ravel() / Lu for k in known]).reshape(-1, nx)
    scale = 1.0 / max(nx // 2, 1)   # RMS over the interior nodes

    def m_and_grad(u, grad: bool = True):
        """M(u) and grad(log M)(u) (None when ``grad`` is False: the line search needs M only), the known
        roots as one matrix; log M summed root by root, in their order."""
        if not len(roots):
            return 1.0, (np.zeros(nx) if grad else None)
        D = u - roots
        dist2 = np.maximum(np.einsum("ij,ij->i", D, D) * scale, 1e-300)
        inv = dist2 ** (-0.5 * power)
        mk = inv + shift
        logm = 0.0
        for x in np.log(mk).tolist():
            logm += x
        g = ((-power * scale) * inv / dist2 / mk) @ D if grad else None   # sum_k grad(log m_k)
        return float(np.exp(logm)), g

    lin = NewtonMatrix(sysm.size, sysm.band_order())
    R = sysm.residual(z)
    message, converged, it = "", False, 0
    merits, alphas = [], []
    for it in range(1, max_iter + 1):
        if not np.all(np.isfinite(R)):
            message = "non-finite residual"
            break
        if float(np.max(np.abs(R))) <= DEFLATION_TOL:
            converged = True
            break
        try:
            d = lin.solve(*sysm.jacobian(z), -R)
        except (RuntimeError, np.linalg.LinAlgError, ValueError):
            message = "singular Newton matrix"
            break
        m, glog = m_and_grad(z[:nx])
        denom = 1.0 - float(glog @ d[:nx])
        tau = 1.0 / denom if abs(denom) > 1e-12 else 1.0
        step = tau * d
        big = float(np.max(np.hypot(*step[:nx].reshape(-1, 2).T), initial=0.0))
        alpha = min(1.0, DEFLATION_MAX_STEP * problem.l / big) if big > 0 else 1.0
        g0 = m * norm(R)
        merits.append(g0)
        if stalled(merits, alphas, stall_window):
            message = f"not converging: {stall_window} steps below {STALL_ALPHA:g} of Newton's (merit {g0:.2g})"
            break
        for _ in range(max_halvings):
            z_new = z + alpha * step
            R_new = sysm.residual(z_new)
            if np.all(np.isfinite(R_new)) and \
                    m_and_grad(z_new[:nx], False)[0] * norm(R_new) < (1.0 - 1e-4 * alpha) * g0:
                break
            alpha *= 0.5
        else:
            message = f"line search failed at iteration {it}"
            break
        alphas.append(alpha)
        z, R = z_new, R_new
    else:
        message = f"iteration limit {max_iter}"
    out_nodes, T, _fc, _fo = sysm.unpack(z)
    tension = np.zeros(problem.N)
    tension[sysm.taut] = T
    res = float(np.max(np.abs(R))) if np.all(np.isfinite(R)) else np.inf
    taut_mask = np.zeros(problem.N, dtype=bool)
    taut_mask[sysm.taut] = True
    fpair = np.zeros(len(pairs))
    if len(pairs):
        idx = cons.pair_rows(pairs)
        where = {int(r): k for k, r in enumerate(sysm.rows)}
        lam_all = z[nx:]
        fpair = np.array([lam_all[where[int(r)]] if r >= 0 and int(r) in where else 0.0 for r in idx])
    return DeflationResult(out_nodes * Lu, tension * Tu, pairs, converged, it, res,
                           message or f"converged in {it} deflated Newton steps",
                           float(np.min(z[nx:], initial=0.0)), fpair, taut_mask,
                           tuple(merits), tuple(alphas))


def root_warm_state(scene, root: DeflationResult) -> WarmState:
    """The equations back-end's warm data (scaled) for a root of :func:`deflated_newton`: its contact pairs with
    their forces and its active set - the slack links left out - with its multipliers, so the back-end's Newton
    starts on the root's own active set.  (A start given only its pairs starts with every link taut: at a fold
    whose tip link is slack and of zero length, as the lumped string's double strands and curls hold it, that
    link's row has a zero gradient and Newton's matrix is singular.)"""
    problem = DiscreteProblem.from_scene(scene)
    P = np.sort(np.asarray(root.pairs, dtype=int).reshape(-1, 2), axis=1)
    forces = np.zeros(len(P)) if root.pair_forces is None else np.asarray(root.pair_forces, dtype=float)
    order = sorted({(int(i), int(j)): k for k, (i, j) in enumerate(P) if j - i >= 2}.items())
    pairs = np.array([ij for ij, _k in order], dtype=int).reshape(-1, 2)   # the contact loop's order (sorted)
    cons = ConstraintSet.build(problem, pairs)
    active, lam = rows_state(cons, np.asarray(root.tension, dtype=float) / problem.tension_unit, root.taut, pairs,
                             np.array([forces[k] for _ij, k in order]))
    return WarmState(method="equations", contact_pairs=pairs, active=active, multipliers=lam)
