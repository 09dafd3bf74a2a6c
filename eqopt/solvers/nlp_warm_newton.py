"""The NLP's warm step: Newton on the active set of the previous state before IPOPT (a sweep's step).

A sweep step (and the verdict's coarse level continued along it) re-solves a nearby scene from the previous
point's NLP answer.  Where the contact set does not change, that answer's active set (taut links, the self-contact
pairs carrying a force) is the new one's, and Newton on it (:func:`~.newton.polish.polish`: the active-set loop
with its sign corrections) reaches the same KKT point IPOPT's warm start converges to, in a few banded solves and
without compiling an IPOPT problem for the pair set.  The state is kept only when

* the start is the NLP's own answer at the same N (``warm.x`` and ``warm.lam_links``: a previous point, not a
  resampled or foreign start, whose active set could be anything);
* the scene has no obstacles, user rows, free points or elastic links (the main job's string: gravity, pressure,
  self-contact; the rest is IPOPT's as before);
* Newton converged and every sign condition holds (T >= 0, contact forces >= 0, no link stretched), and
* the state crosses nowhere and no pair of nodes two or more links apart is inside the contact distance (the
  contact loop would add a pair there: IPOPT's job, with the new pair as a row).

The pipeline's independent check then judges the state like any back-end's answer.

Otherwise (the active set changed: a pair touches or lets go, a link goes slack; a fold, where Newton fails)
``None``, and IPOPT solves the step as before.  Measured on the quick start's main job: see docs/jobcost.md.
"""

from __future__ import annotations

import time

import numpy as np

from .. import tolerances as tol
from ..evidence import Evidence
from ..result import Status
from ..warm import WarmState
from .base import DiscreteProblem, RawSolution, SolveOptions

__all__ = ["warm_newton_step", "applies"]

#: native status of a step solved by the warm Newton (IPOPT never ran)
NATIVE = "WarmNewton"


def applies(problem: DiscreteProblem, warm: WarmState | None) -> bool:
    """Whether the warm Newton step is tried: an NLP start of the same N on a plain string (module docstring)."""
    if warm is None or warm.barrier == "cold" or warm.x is None or warm.lam_links is None:
        return False
    if problem.obstacles or problem.rows or problem.points or problem.ea is not None:
        return False
    N = problem.N
    return (np.shape(warm.nodes) == (N + 1, 2) and np.shape(warm.tension) == (N,)
            and np.size(warm.x) == 2 * (N - 1) and np.size(warm.lam_links) == N)


def _pair_forces(problem: DiscreteProblem, warm: WarmState, nodes: np.ndarray, pairs: tuple) -> np.ndarray:
    """(K, 3) rows (i, j, force) of the warm state's pairs that are among ``pairs`` and carry a force (scaled)."""
    wp = warm.pairs()
    lam = np.asarray(warm.lam_pairs if warm.lam_pairs is not None else [], dtype=float).ravel()
    if warm.lam_pairs is None or lam.size != len(wp) or not len(wp):
        return np.zeros((0, 3))
    keep = set(pairs)
    rows = []
    l = problem.l
    for (i, k), lm in zip(wp, lam):
        pr = (int(min(i, k)), int(max(i, k)))
        if pr not in keep or lm >= 0.0:
            continue
        dist = float(np.hypot(*(nodes[pr[0]] - nodes[pr[1]])))
        rows.append((pr[0], pr[1], 2.0 * (-lm) * dist / (tol.CONTACT_DISTANCE ** 2 * l)))
    return np.array(rows, dtype=float).reshape(-1, 3)


def warm_newton_step(problem: DiscreteProblem, options: SolveOptions, warm: WarmState,
                     pairs: tuple) -> RawSolution | None:
    """The step's state from Newton on the warm state's active set, or None (see the module docstring).
    ``pairs``: the self-contact pairs the contact loop constrains (sorted (i, j), j - i >= 2)."""
    from .contact import contact_violations
    from .newton.polish import polish
    t0 = time.perf_counter()
    N, l = problem.N, problem.l
    nodes = np.asarray(warm.nodes, dtype=float).copy()
    T = np.asarray(warm.tension, dtype=float)
    if not (np.all(np.isfinite(nodes)) and np.all(np.isfinite(T))):
        return None
    nodes[0], nodes[-1] = problem.start, problem.end
    start = RawSolution(nodes=nodes, tension=T, status=Status.SOLVED, native_status=NATIVE, iterations=0,
                        solve_time=0.0, solver="newton (warm start)",
                        contacts=_pair_forces(problem, warm, nodes, pairs))
    out = polish(problem, start, options)
    if not (out.evidence.polish is not None and out.evidence.polish.accepted):
        return None
    new = np.asarray(out.nodes, dtype=float)
    cross, close = contact_violations(problem, new, set())
    if cross.shape[0] or close:   # a crossing, or two nodes inside the contact distance: the contact loop's job
        return None
    C = np.asarray(out.contacts, dtype=float).reshape(-1, 3)
    active = tol.ACTIVE_FORCE_NODAL * l   # as the NLP reports a contact (eqopt.solvers.nlp._unpack)
    C = C[C[:, 2] > active]
    if not _stable(problem, new, np.asarray(out.tension, dtype=float), C):
        return None
    forced = {(int(i), int(j)): f for i, j, f in C}
    ln = np.hypot(*np.diff(new, axis=0).T)
    lam_links = np.asarray(out.tension, dtype=float) * l / (2.0 * np.maximum(ln, 1e-300))
    lam_pairs = np.array([-forced.get(pr, 0.0) * tol.CONTACT_DISTANCE ** 2 * l
                          / (2.0 * max(float(np.hypot(*(new[pr[0]] - new[pr[1]]))), 1e-300)) for pr in pairs])
    warm_out = WarmState(x=new[1:-1].ravel().copy(), lam_links=lam_links,
                         contact_pairs=np.array(pairs, dtype=int).reshape(-1, 2), lam_pairs=lam_pairs,
                         lam_obs=np.zeros(0), obstacle_kinds=())
    return RawSolution(nodes=new, tension=np.asarray(out.tension, dtype=float), status=Status.SOLVED,
                       native_status=NATIVE, iterations=0, solve_time=time.perf_counter() - t0,
                       solver="newton (warm start)", energy=out.energy, contacts=C,
                       message="Newton on the warm start's active set (taut links, forced pairs) reached a KKT point "
                               "that keeps every sign condition and the contact distance",
                       evidence=Evidence(warm_newton=True, newton_state=True,
                                         newton_residual=float(out.evidence.polish.residual)),
                       warm=warm_out, polish_iterations=out.polish_iterations)


def _stable(problem, nodes, T, C) -> bool:
    """EXPERIMENT: the reduced stiffness positive definite."""
    from types import SimpleNamespace
    from ..evidence import Evidence
    from ..result import ObstacleContacts
    from ..stability import assess_stability
    Lu, Tu = problem.length_unit, problem.tension_unit
    contacts = [SimpleNamespace(i=int(i), j=int(j), force=float(f) * Tu) for i, j, f in C]
    z = np.zeros(0)
    res = SimpleNamespace(scene=problem.scene, nodes=nodes * Lu, tension=T * Tu, contacts=contacts,
                          obstacle_contacts=ObstacleContacts(z, z, z, np.zeros((0, 2))), evidence=Evidence(),
                          regime_evidence={})
    return assess_stability(res).verdict == "stable"
