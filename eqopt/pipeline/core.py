"""The core of the solve pipeline: one discrete problem, solved by one back-end.

:func:`solve_discrete` picks the back-end (``method="auto"``: the cheapest formulation exact for the
scene, :func:`choose_method`), runs it (with the lazy self-contact loop where the scene asks for it),
polishes the answer with Newton steps on its active set, converts it to physical units and assembles the
:class:`~eqopt.result.Equilibrium` (:func:`assemble`: the independent residual check, kinks, regime).
Two fallbacks of ``auto`` live here, because they are about which back-end is exact for the scene: an SOCP
answer that breaks self-contact is re-solved by the NLP, an NLP answer the check rejects by the equations
back-end.  Nothing here calls the public :func:`eqopt.solve`; the stages of :mod:`eqopt.pipeline.stages`
(stability and descent, error estimates, accuracy targets, verdicts) call this core.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .. import tolerances as tolerances_mod
from ..check import check_equilibrium, force_residual, link_measures
from ..options import SolveOptions
from ..regime import classify, detect_kinks
from ..constraints.rows import UserBlock
from ..result import Contact, Equilibrium, ObstacleContacts, PointState, RowForce, SolverStats, Status
from ..scene import Scene
from ..solvers import REGISTRY, get_backend
from ..solvers.base import DiscreteProblem, RawSolution
from ..warm import WarmState

__all__ = ["solve_discrete", "choose_method", "assemble"]


def choose_method(scene: Scene) -> tuple[str, str]:
    """The cheapest formulation exact for a scene, and why: each back-end of the registry, cheapest
    first, is asked whether it is exact for the scene's discrete problem (``Backend.exact_for``)."""
    return _choose(DiscreteProblem.from_scene(scene))


def _choose(problem: DiscreteProblem) -> tuple[str, str]:
    for name in REGISTRY:
        reason = get_backend(name).exact_for(problem)
        if reason:
            return name, reason
    # every plain string is solved by the equations back-end; a scene beyond it (elastic links under a
    # non-conservative load, user rows without the NLP) is refused before any solver runs
    why = "; ".join(f"{name}: {get_backend(name).applicable(problem)}" for name in REGISTRY
                    if get_backend(name).applicable(problem))
    raise ValueError(f"no back-end can solve this scene ({why})")


def solve_discrete(scene: Scene, options: SolveOptions, warm_start: Equilibrium | None = None,
                   certify: bool = True) -> Equilibrium:
    """``scene``'s discrete problem solved by one back-end (see the module docstring); ``options`` are used
    as given (their stages - stability, rtol, estimate_error, verify, throw - are the pipeline's, not read
    here); ``warm_start`` a previous result of the same number of segments.  A claim of no equilibrium
    stands only after the starts of :mod:`eqopt.pipeline.certificate` failed too (``certify``; not for
    ``restart=False``, a probe that only asks whether a branch continues)."""
    result = _solve_discrete(scene, options, warm_start)
    if certify and options.restart and result.status is Status.NO_EQUILIBRIUM:
        from .certificate import confirm_no_equilibrium
        result = confirm_no_equilibrium(scene, options, result,
                                        lambda sc, opts, warm: solve_discrete(sc, opts, warm, certify=False))
    return result


def unreachable(scene: Scene) -> str:
    """Why no state of ``scene`` can exist by its geometry alone, or "": the string is shorter than the
    shortest path between its supports around one of its disks (any path around all of them is at least as
    long; half-planes cannot block: both supports lie on their convex side)."""
    from ..constraints.obstacles import Disk
    from ..geometry import path_around_disk
    a, b = (0.0, 0.0), scene.span
    for k, ob in enumerate(scene.all_obstacles):
        if isinstance(ob, Disk):
            need = path_around_disk(a, b, ob.center, ob.radius)
            if need > scene.length:
                return (f"the string (L = {scene.length:.10g}) is shorter than the shortest path between its supports "
                        f"around obstacle {k} ({ob!r}: {need:.10g}); no state exists: lengthen the string or move "
                        "the obstacle")
    return ""


def _solve_discrete(scene: Scene, options: SolveOptions, warm_start: Equilibrium | None) -> Equilibrium:
    method = options.method
    problem = DiscreteProblem.from_scene(scene)
    why = unreachable(scene) if scene.ea is None else ""   # a stretched line may reach further
    if why:   # decided by geometry before any solver runs (an iterative solver took 26 s to say less)
        from ..solvers.base import initial_guess
        raw = RawSolution(initial_guess(problem), np.zeros(problem.N), Status.INFEASIBLE, "geometry", 0, 0.0,
                          "geometry", message=why)
        return assemble(problem, raw, "geometry", why, 0.0)
    if method == "auto":
        name, reason = _choose(problem)
    else:
        name, reason = method, "requested by the caller"
    backend = get_backend(name)
    why_not = backend.applicable(problem)
    if why_not:
        raise ValueError(f"method {name!r} cannot solve this scene: {why_not}")
    warm = _warm_data(warm_start, problem, name)

    t0 = time.perf_counter()
    if scene.self_contact and backend.supports_self_contact:
        from ..solvers.contact import solve_with_contact
        raw = solve_with_contact(backend, problem, options, warm)
    else:
        raw = backend.solve(problem, options, warm)
    # Polish only what needs it: a contact-free answer already at Newton accuracy (IPOPT reaches
    # ~1e-13) gains nothing from the Newton steps; one that merely passes the check may (an
    # interior-point gap of 1e-9 at a tangential touchdown still moves nodes by ~1e-5).
    discrete = name != "continuum"  # the continuum answer has no lumped model to polish
    if discrete and options.polish and raw.status in (Status.SOLVED, Status.INACCURATE) \
            and not _at_newton_accuracy(problem, raw):
        from ..solvers.newton import polish as newton_polish
        raw = newton_polish(problem, raw, options)
    if discrete and raw.status is Status.INACCURATE and _at_newton_accuracy(problem, raw):
        # e.g. IPOPT's Search_Direction_Becomes_Too_Small at tol = 1e-12: the back-end could not reach a
        # tolerance below double-precision round-off, but its answer already is an equilibrium to round-off
        raw = raw.with_(status=Status.SOLVED, message=(
            f"the back-end stopped short of its tolerance ({raw.native_status}), but its answer is at Newton "
            "accuracy (force balance, stretch and complementarity below POLISH_SKIP_RTOL)"))
    result = assemble(problem, raw, name, reason, time.perf_counter() - t0)
    if (method == "auto" and name == "socp" and scene.self_contact
            and (result.residuals.self_intersections or result.residuals.self_contact > 0.0)):
        # the SOCP cannot express self-contact.  Its answer is exact when no pair of non-adjacent nodes lies
        # closer than the contact distance (the optimum of the relaxation is feasible, hence optimal, for the
        # scene with self-contact); otherwise (two strands side by side, a string piled up on an obstacle)
        # the NLP, which honours the pairs, solves the scene
        why = "the SOCP answer brought non-adjacent nodes closer than the self-contact distance; re-solved with " \
              "self-contact, which needs the NLP"
        result = _stacked(scene, options, result, why) or _re_solved(scene, options, "nlp", result, why)
    if method == "auto" and name == "nlp" and result.status in (Status.INACCURATE, Status.CHECK_FAILED) \
            and get_backend("equations").applicable(problem) is None:
        # e.g. a nearly taut string (L/x0 = 1 + 1e-8): IPOPT's interior point cannot resolve a slack of
        # 1e-8 and the polish cannot repair its state; the equations back-end (Newton from the shooting
        # and strand starts) is exact for every load
        retry = _re_solved(scene, options, "equations", result, f"the NLP answer was {result.status.value} "
                           f"({result.message}); re-solved with the equations back-end")
        if retry.success:
            result = retry
    return result


def _stacked(scene: Scene, options: SolveOptions, relaxed: Equilibrium, why: str) -> Equilibrium | None:
    """The NLP from the SOCP answer with its stacked strands lifted (:mod:`eqopt.pipeline.stacked`: a doubled
    strand on a sloping ground; a cold NLP start builds a slow, higher heap instead), or None when that pattern
    does not apply or the NLP fails from there (the caller re-solves cold)."""
    from .stacked import STACKED_START, stacked_start
    start = stacked_start(relaxed)
    if start is None:
        return None
    retry = solve_discrete(scene, options.replace(method="nlp"), warm_start=start)
    if not retry.success:
        return None
    return replace(retry, method_reason=f"{why}, from the SOCP answer with its stacked strands lifted by the contact "
                   "distance", evidence=retry.evidence.replace(start=STACKED_START),
                   stats=replace(retry.stats, solve_time=retry.stats.solve_time + relaxed.stats.solve_time))


def _re_solved(scene: Scene, options: SolveOptions, method: str, first: Equilibrium, why: str) -> Equilibrium:
    """``scene`` solved again with ``method`` after ``first`` (stability, descent and throw are left to the
    caller), with ``why`` as its method_reason and the solve time of both attempts."""
    retry = solve_discrete(scene, options.replace(method=method))
    return replace(retry, method_reason=why,
                   stats=replace(retry.stats, solve_time=retry.stats.solve_time + first.stats.solve_time))


def _warm_data(warm_start: Equilibrium | None, problem: DiscreteProblem, method: str) -> WarmState | None:
    """Scaled warm-start data from a previous result, if it is compatible."""
    if warm_start is None:
        return None
    if warm_start.scene.segments != problem.N:
        raise ValueError(f"warm_start has {warm_start.scene.segments} segments, the scene {problem.N}")
    N = problem.N
    if np.shape(warm_start.nodes) != (N + 1, 2) or np.shape(warm_start.tension) != (N,):
        raise ValueError(f"warm_start has nodes of shape {np.shape(warm_start.nodes)} and tensions of shape "
                         f"{np.shape(warm_start.tension)}; a scene with {N} segments needs ({N + 1}, 2) and ({N},)")
    if not (np.all(np.isfinite(warm_start.nodes)) and np.all(np.isfinite(warm_start.tension))):
        raise ValueError(f"warm_start has non-finite nodes or tensions (its status is "
                         f"{warm_start.status.value!r}); pass a solved result or None")
    data = warm_start.warm if warm_start.warm.method == method else _foreign_contacts(warm_start, problem)
    # primal and tension are always usable, rescaled to this problem's units
    points = np.array([p.position for p in warm_start.points], dtype=float).reshape(-1, 2) / problem.length_unit
    return data.replace(nodes=warm_start.nodes / problem.length_unit,
                        tension=warm_start.tension / problem.tension_unit,
                        points=points if len(points) == len(problem.points) and len(points) else None)


def _foreign_contacts(warm_start: Equilibrium, problem: DiscreteProblem) -> WarmState:
    """The warm data another back-end can use from a contact state: its self-contact pairs with their forces
    (scaled) and the pairs about to touch (:func:`~eqopt.solvers.contact.lookahead_pairs`, force 0).  Without
    them a contact state made by the equations back-end (a landed curled end) handed to the NLP starts with no
    pairs and no pair multipliers, crosses itself and is ramped from the dead load onto another branch."""
    pairs = warm_start.warm.pairs()
    if not len(pairs):
        return WarmState()
    from ..solvers.contact import lookahead_pairs
    keep = sorted({(int(min(i, j)), int(max(i, j))) for i, j in pairs}
                  | lookahead_pairs(problem, warm_start.nodes / problem.length_unit))
    force = {(min(c.i, c.j), max(c.i, c.j)): c.force for c in warm_start.contacts}
    forces = np.array([force.get(pr, 0.0) for pr in keep]) / problem.tension_unit
    return WarmState(contact_pairs=np.array(keep, dtype=int).reshape(-1, 2), contact_forces=forces)


def assemble(problem: DiscreteProblem, raw: RawSolution, method: str, reason: str,
             elapsed: float) -> Equilibrium:
    """A back-end's scaled answer as a physical :class:`~eqopt.result.Equilibrium`: units, contacts,
    the independent check (a failed check changes the status), kinks and regime, as :func:`solve` does.

    ``method`` / ``reason`` go into the result (``method_reason``); ``elapsed`` is its solve time."""
    scene = problem.scene
    Lu, Tu = problem.length_unit, problem.tension_unit
    nodes = np.asarray(raw.nodes, dtype=float) * Lu
    tension = np.asarray(raw.tension, dtype=float) * Tu
    contacts = []
    for i, j, f in np.asarray(raw.contacts).reshape(-1, 3):
        i, j = int(i), int(j)
        u = nodes[i] - nodes[j]
        n = float(np.hypot(*u))
        contacts.append(Contact(i, j, float(f) * Tu, tuple(u / n) if n > 0 else (0.0, 0.0)))
    P = len(problem.points)
    row_forces = tuple(RowForce(int(q), int(i), tuple(int(n) for n in UserBlock(scene.constraints[int(q)],
                                                                                  problem.N, P).nodes[int(i)]),
                                float(f) * Tu) for q, i, f in np.asarray(raw.row_forces).reshape(-1, 3))
    points = np.asarray(raw.points, dtype=float).reshape(-1, 2) * Lu
    if points.shape != (P, 2):   # a back-end that gave none (a refusal, a geometry verdict): not known
        points = np.full((P, 2), np.nan)
    obstacles = scene.all_obstacles
    forces = np.asarray(raw.obstacle_forces, dtype=float).reshape(-1, 3)
    normals = np.zeros((forces.shape[0], 2))
    for k in sorted(set(forces[:, 1].astype(int).tolist())):   # every obstacle's normals at once (np.unique
        # would import numpy.ma on a process's first solve: ~3x a steady continuum solve)
        on = forces[:, 1] == k
        normals[on] = obstacles[k].normal_at(nodes[forces[on, 0].astype(int)])
    obstacle_contacts = ObstacleContacts(forces[:, 0], forces[:, 1], forces[:, 2] * Tu, normals)
    status, message = raw.status, raw.message
    if method == "continuum":
        from ..solvers.continuum import check_continuum
        residuals = check_continuum(scene, nodes, tension, raw.evidence.continuum_state)  # physical units
        if status is Status.SOLVED and not residuals.ok:
            status, message = Status.CHECK_FAILED, ("the independent check rejected the continuum answer: "
                                                    + "; ".join(residuals.failures))
        kinks = np.zeros(0, dtype=int)  # a smooth solution has no kinks
    else:
        residuals = check_equilibrium(scene, nodes, tension, tuple(contacts), obstacle_contacts, row_forces,
                                      points)
        if status in (Status.SOLVED, Status.INACCURATE) and not residuals.ok:
            status, message = _grade_failed_check(residuals)
        kinks = detect_kinks(scene, nodes, tension) if status.ok else np.zeros(0, dtype=int)
    regime, evidence = classify(status, kinks, contacts, obstacle_contacts, raw.evidence, nodes=nodes,
                                tension=tension, force_floor=tolerances_mod.ACTIVE_FORCE_NODAL
                                * scene.load.scale * scene.link_length)
    stats = SolverStats(solver=raw.solver, native_status=raw.native_status, iterations=raw.iterations,
                        solve_time=elapsed, setup_time=raw.setup_time, polish_iterations=raw.polish_iterations,
                        contact_rounds=raw.contact_rounds)
    energy = None if raw.energy is None else float(raw.energy) * Tu * Lu
    warm = raw.warm if raw.warm.method == method else raw.warm.replace(method=method)   # frozen: shared as it is
    return Equilibrium(scene=scene, nodes=nodes, tension=tension, status=status, method=method,
                       method_reason=reason, stats=stats, residuals=residuals, energy=energy, kinks=kinks,
                       regime=regime, regime_evidence=evidence, contacts=tuple(contacts),
                       obstacle_contacts=obstacle_contacts, row_forces=row_forces,
                       points=point_states(scene, nodes, points, row_forces), message=message or status.advice,
                       evidence=raw.evidence, warm=warm)


def point_states(scene: Scene, nodes: np.ndarray, points: np.ndarray, row_forces) -> tuple:
    """The readout of the free points: position, own load and the rows' forces on each (physical units)."""
    if not len(points):
        return ()
    from ..check import user_row_forces
    from ..constraints.points import point_loads
    F, _ = user_row_forces(scene, nodes, np.nan_to_num(points), row_forces, 1.0)   # (the measures are unused)
    own, _ = point_loads(scene.points, np.nan_to_num(points))
    N = scene.segments
    return tuple(PointState(m, tuple(points[m].tolist()), tuple(own[m].tolist()), tuple(F[N + 1 + m].tolist()))
                 for m in range(len(points)))


def _at_newton_accuracy(problem: DiscreteProblem, raw: RawSolution) -> bool:
    """True for a contact-free raw answer whose force balance, stretch and complementarity (scaled
    units, relative as in the independent check) are all below POLISH_SKIP_RTOL, with T >= 0.

    States with contacts are always polished: interior-point multipliers of nearly active contact
    rows (~mu / gap) are only sorted into active and inactive by the polish's active-set rounds.
    """
    if np.asarray(raw.contacts).size or np.asarray(raw.obstacle_forces).size or np.asarray(raw.row_forces).size:
        return False
    nodes, T = np.asarray(raw.nodes, dtype=float), np.asarray(raw.tension, dtype=float)
    if nodes.shape != (problem.N + 1, 2) or T.shape != (problem.N,) or not np.all(np.isfinite(T)) \
            or np.min(T) < 0.0:
        return False
    l = problem.l
    R = force_residual(problem.scene, nodes, T, model=problem.model)
    t_ref = max(float(np.max(T)), l)  # scaled: the load unit is 1, a nodal load ~ l
    worst = max(float(np.max(np.hypot(R[:, 0], R[:, 1]))) / l, *link_measures(nodes, T, l, t_ref, problem.ea))
    return worst <= tolerances_mod.POLISH_SKIP_RTOL


def _grade_failed_check(residuals) -> tuple[Status, str]:
    """Status for a state the solver called converged but the independent check rejected.

    Only force-balance / stretch / complementarity defects within the loose limits (an un-polished
    interior-point answer) count as INACCURATE; anything else (compression, crossings, penetration,
    large imbalance) is CHECK_FAILED.  Neither is ever SOLVED.
    """
    accuracy_only = all(f.startswith(("force balance", "stretch", "complementarity")) for f in residuals.failures)
    if (accuracy_only and residuals.force <= tolerances_mod.CHECK_FORCE_LOOSE_RTOL
            and residuals.stretch <= tolerances_mod.CHECK_STRETCH_LOOSE_RTOL):
        return Status.INACCURATE, ("converged to reduced accuracy (" + "; ".join(residuals.failures) +
                                   "); tighten tol, enable polish=True if it was off, or try method=\"equations\"")
    if accuracy_only:
        return Status.CHECK_FAILED, ("the independent check rejected the solver's answer as too inaccurate to "
                                     "count as an equilibrium ("
                                     + "; ".join(residuals.failures) + f"; an un-polished answer counts as "
                                     f"inaccurate up to force {tolerances_mod.CHECK_FORCE_LOOSE_RTOL:g} nodal "
                                     f"loads and stretch {tolerances_mod.CHECK_STRETCH_LOOSE_RTOL:g}): tighten "
                                     "tol, enable polish=True if it was off, or try method=\"equations\"")
    return Status.CHECK_FAILED, "independent check rejected the solver's answer: " + "; ".join(residuals.failures)
