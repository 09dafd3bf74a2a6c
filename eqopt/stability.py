"""Linear stability of a discrete equilibrium (``solve(..., stability=True)``).

Write every constraint as ``g_k(r) >= 0`` with multiplier ``lambda_k >= 0``
(tensions, contact forces; see :mod:`eqopt.constraints.model`).  The
equilibrium is ``F(r) + sum_k lambda_k grad g_k = 0`` and the linearised
restoring stiffness is

    K = -dF/dr - sum_k lambda_k Hess g_k

(for a link ``-lambda Hess g = (T/l) [[I, -I], [-I, I]]``: tension stiffens,
compression softens).  Perturbations must keep the *strongly* active
constraints (taut links with T > 0, contacts with force > 0): with ``Z`` an
orthonormal basis of the null space of their gradients, the reduced stiffness
is ``Z^T K Z``.

* Conservative loads (gravity, weight, pressure): ``K`` is the Hessian of the
  Lagrangian, symmetric; all eigenvalues of ``Z^T K Z`` positive -> stable, one
  negative -> unstable, smallest ~0 -> neutral.
* Non-conservative loads (bridge, wind): ``K`` is not symmetric.  With unit
  nodal masses the small motions obey ``q'' = -Z^T K Z q``; every eigenvalue
  ``mu`` must be real and positive (``omega^2 = mu``) for stability; negative
  real part -> divergence, complex -> flutter (both unstable).

"Near zero" is :data:`~eqopt.tolerances.STABILITY_NEUTRAL_RTOL` times the
largest |eigenvalue|.  Degenerate families (``evidence.degeneracy``) are
neutral by definition: moving along the family costs nothing.  Weakly active
links (taut at zero tension) are kept taut: a link cannot stretch, and the
one-sided folding directions (a copositivity question) are not examined, so
the verdict is the stability on the manifold of the taut links; the note
reports how many links were weakly active.  Contacts with zero force are
left free (they may separate).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from . import tolerances as tol
from .result import Equilibrium, Stability
from .solvers.base import DiscreteProblem
from .constraints import ConstraintSet, RowKind

__all__ = ["assess_stability", "reduced_stiffness", "unstable_mode"]


def reduced_stiffness(result: Equilibrium) -> tuple[np.ndarray, dict, np.ndarray]:
    """``Z^T K Z`` in scaled units (see module docstring), facts about the constraint set, and ``Z``."""
    problem = DiscreteProblem.from_scene(result.scene)
    N = problem.N
    Lu, Tu = problem.length_unit, problem.tension_unit
    r = np.asarray(result.nodes, dtype=float) / Lu
    T = np.asarray(result.tension, dtype=float) / Tu
    pairs = np.array([[c.i, c.j] for c in result.contacts], dtype=int).reshape(-1, 2)
    cons = ConstraintSet.build(problem, pairs)
    lam = np.zeros(cons.size)
    lam[:N] = T
    # obstacle multipliers: match (node, obstacle) rows
    for oc in result.obstacle_contacts:
        if 1 <= oc.node <= N - 1:
            lam[cons.obstacle_row(oc.node, oc.obstacle)] = oc.force / Tu
    for c in result.contacts:
        hit = cons.pair_rows([(c.i, c.j)])[0]
        if hit >= 0:
            lam[hit] = c.force / Tu
    nodal = max(float(np.max(problem.model.nodal_weight())), problem.l * 1e-300)
    floor = tol.ZERO_TENSION_NODAL * max(nodal, problem.l)
    g = cons.values(r)
    # kept as equalities: constraints with a non-zero multiplier (a compressive "equilibrium" keeps its
    # links too) and taut links at zero tension (a taut link cannot stretch; see the module docstring)
    taut = (cons.kind == RowKind.LINK) & (np.abs(g) <= tol.SLACK_RTOL * problem.l)
    strong = (np.abs(lam) > floor) | taut
    rows = np.flatnonzero(strong)
    K = -problem.model.force_jacobian(r)[2:-2, 2:-2] - cons.hessian_matrix(rows, lam[rows], r)
    G = cons.gradient_matrix(rows, r).toarray()
    Z = sla.null_space(G) if G.shape[0] else np.eye(2 * (N - 1))
    Kr = Z.T @ K.toarray() @ Z
    info = {"active_constraints": int(rows.size), "tangent_dimension": int(Z.shape[1]),
            "weakly_active_links": int(np.sum(taut[:N] & (np.abs(T) <= floor)))}
    return Kr, info, Z


def unstable_mode(result: Equilibrium) -> tuple[float, np.ndarray] | None:
    """The most negative eigenvalue of the reduced Hessian and its mode as interior-node displacements.

    Conservative loads only; ``None`` when there is no negative eigenvalue.  The mode keeps the
    strongly active constraints to first order and is normalised to a largest node move of 1.
    """
    if not result.scene.load.is_conservative:
        return None
    Kr, _info, Z = reduced_stiffness(result)
    if Kr.size == 0:
        return None
    ev, vec = np.linalg.eigh(0.5 * (Kr + Kr.T))
    if ev[0] >= -tol.STABILITY_NEUTRAL_RTOL * max(float(np.max(np.abs(ev))), 1e-300):
        return None
    move = (Z @ vec[:, 0]).reshape(-1, 2)
    return float(ev[0]), move / max(float(np.max(np.hypot(move[:, 0], move[:, 1]))), 1e-300)


#: ``stability=None`` (the default) assesses results of up to this many links (dense reduced stiffness: measured
#: 4-36 ms at N = 100-200, 0.2 s at 400, 0.5 s at 800 on the shared machine, against a 2-16 ms solve)
STABILITY_AUTO_MAX_SEGMENTS = 200


def default_stability(result: Equilibrium, requested: bool | None) -> Stability | None:
    """The stability a solve reports for ``requested`` (``SolveOptions.stability``): None when not assessed
    (False; None beyond STABILITY_AUTO_MAX_SEGMENTS links; an unsolved result).  With None a dead-load SOCP
    answer, or a continuum answer of a dead load with half-plane obstacles only, is stable by convexity (a linear
    energy on convex constraints: its minimum is global; the dense reduced stiffness of the continuum answer's
    100 samples had cost ~1 ms, more than the continuum solve itself)."""
    if not result.success or requested is False:
        return None
    if requested is None:
        convex = result.method == "socp" or (result.method == "continuum" and result.scene.load.is_dead
                                              and all(ob.is_convex for ob in result.scene.all_obstacles))
        if convex and not result.evidence.degenerate:   # the continuum's dead load: the same convex programme
            return Stability("stable", np.zeros(0), "convexity",
                             "a dead load's energy is linear and its constraints convex: the minimum is global")
        if result.scene.segments > STABILITY_AUTO_MAX_SEGMENTS:
            return None
    return assess_stability(result)


def assess_stability(result: Equilibrium) -> Stability:
    """stable / unstable / neutral, with the spectrum of the reduced stiffness (see module docstring)."""
    conservative = result.scene.load.is_conservative
    method = "reduced Hessian of the Lagrangian" if conservative else "reduced linearised force Jacobian"
    if result.evidence.degenerate or result.regime_evidence.get("degenerate"):
        dim = (result.evidence.degeneracy.family_dimension if result.evidence.degeneracy is not None
               else result.regime_evidence.get("family_dimension"))
        return Stability("neutral", np.zeros(0), method,
                         f"degenerate family of equilibria (dimension {dim}): neutral along the family")
    Kr, info, _basis = reduced_stiffness(result)
    if Kr.size == 0:
        return Stability("stable", np.zeros(0), method, "no free degree of freedom (fully constrained)")
    if conservative:
        ev = np.linalg.eigvalsh(0.5 * (Kr + Kr.T))
        scale = max(float(np.max(np.abs(ev))), 1e-300)
        thr = tol.STABILITY_NEUTRAL_RTOL * scale
        if ev[0] < -thr:
            verdict = "unstable"
        elif ev[0] <= thr:
            verdict = "neutral"
        else:
            verdict = "stable"
        note = f"smallest eigenvalue {ev[0]:.4g} (largest {ev[-1]:.4g}); {info}"
        return Stability(verdict, ev, method, note)
    ev = np.linalg.eigvals(Kr)
    ev = ev[np.argsort(ev.real)]
    scale = max(float(np.max(np.abs(ev))), 1e-300)
    thr = tol.STABILITY_NEUTRAL_RTOL * scale
    flutter = bool(np.any(np.abs(ev.imag) > thr))
    if ev[0].real < -thr or flutter:
        verdict = "unstable"
        why = "flutter (complex eigenvalues)" if flutter else "divergence (negative eigenvalue)"
    elif ev[0].real <= thr:
        verdict, why = "neutral", "zero eigenvalue"
    else:
        verdict, why = "stable", "all eigenvalues real and positive"
    note = f"{why}; smallest Re {ev[0].real:.4g}, max |Im| {float(np.max(np.abs(ev.imag))):.3g}; {info}"
    return Stability(verdict, ev, method, note)
