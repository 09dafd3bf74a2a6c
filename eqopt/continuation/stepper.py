"""One sweep step and its record: :class:`Stepper` (a step with bisection refinement, probes that only ask
whether the branch continues), the shape / energy change between points, and the table row of a point."""

from __future__ import annotations

import numpy as np

from .. import accuracy
from .. import io as eio
from .. import tolerances as tol
from ..result import Equilibrium, Status
from ..scene import Scene
from ..solve import solve

__all__ = ["Stepper", "CoarseShadow", "change", "events", "record", "contacts_array", "PHYSICAL"]

#: statuses that are findings about the scene, not solver failures (a step ending there is not refined)
PHYSICAL = (Status.NO_EQUILIBRIUM, Status.INFEASIBLE)


def events(prev, rec_status: Status, regime: str, n_contacts: int, snap: bool) -> list[str]:
    ev = []
    if snap:
        ev.append("snap")
    if prev is None:
        return ev
    if rec_status.ok and prev.ok:
        if prev.record.contacts == 0 and n_contacts > 0:
            ev.append("contact_on")
        elif prev.record.contacts > 0 and n_contacts == 0:
            ev.append("contact_off")
        if prev.record.regime != regime:
            ev.append(f"regime:{prev.record.regime}>{regime}")
    elif rec_status.ok and not prev.ok:
        ev.append("recovered")
    elif not rec_status.ok and prev.ok:
        ev.append(f"lost:{rec_status.value}")
    return ev


def change(a_nodes, a_energy, b: Equilibrium, x0: float, energy_unit: float) -> tuple[float, float]:
    """Largest node displacement / x0 and energy change / (q L x0) between a state and a result."""
    if a_nodes is None or not b.success:
        return 0.0, 0.0
    d = float(np.max(np.hypot(*(accuracy.resampled_nodes(a_nodes, b.nodes.shape[0]) - b.nodes).T))) / x0
    if a_energy is None or b.energy is None or not np.isfinite(a_energy):
        return d, 0.0
    return d, abs(b.energy - a_energy) / energy_unit


class Stepper:
    """Solves one sweep step with bisection refinement."""

    def __init__(self, scene, scene_of, method, solve_kw, max_refine, warm):
        """``scene_of(value)``: the swept scene at a parameter value."""
        self.scene, self.scene_of, self.method = scene, scene_of, method
        self.solve_kw, self.max_refine, self.warm = solve_kw, max_refine, warm
        self.x0 = scene.x0
        self.solves = self.iterations = 0
        self.memo: dict = {}  # (value, probe) -> [(start, result)] of the current step's bisection

    def _solve(self, value: float, prev: Equilibrium | None, probe: bool = False) -> Equilibrium:
        for start, done in self.memo.get((value, probe), ()):
            if start is prev:  # the bisection asked this already (a failed mid-point restarts from prev)
                return done
        sc = self.scene_of(value)
        # a sub-step only asks whether the branch continues: an iteration cap, no restart from the dead load
        kw = dict(self.solve_kw, max_iter=min(int(self.solve_kw["max_iter"]), tol.SWEEP_PROBE_ITER), restart=False) \
            if probe else self.solve_kw
        r = solve(sc, method=self.method, warm_start=prev if self.warm else None, **kw)
        self.solves += 1
        self.iterations += int(r.stats.iterations)
        self.memo.setdefault((value, probe), []).append((prev, r))
        return r

    def _bad(self, prev: Equilibrium | None, r: Equilibrium, sc_unit: float) -> tuple[bool, float, float]:
        if not r.success:
            return r.status not in PHYSICAL, 0.0, 0.0
        if prev is None or not prev.success:
            return False, 0.0, 0.0
        d, e = change(prev.nodes, prev.energy, r, self.x0, sc_unit)
        return (d > tol.SWEEP_REFINE_SHAPE or e > tol.SWEEP_REFINE_ENERGY), d, e

    def advance(self, prev: Equilibrium | None, v_from: float | None, v_to: float, depth: int = 0
                ) -> tuple[Equilibrium, bool, float]:
        """Result at ``v_to`` from ``prev`` (at ``v_from``), the jump flag and the largest shape change of the
        finest sub-steps (a jump on any sub-step marks the point).  Sub-steps are probes (an iteration
        limit): a failed probe marks its interval as the jump, and the direct step's state is kept."""
        self.memo = {} if depth == 0 else self.memo
        r = self._solve(v_to, prev, probe=depth > 0)
        bad, d, _ = self._bad(prev, r, energy_unit(r.scene))
        if not bad or v_from is None:  # v_from None: nothing to bisect towards (first point, or after a gap)
            return r, False, d
        if not self.warm or prev is None or depth >= self.max_refine:
            return r, bool(r.success), d
        if not r.success and depth >= tol.SWEEP_FAILED_PROBE_DEPTH:   # the branch ends inside this sub-step
            return r, False, d
        mid = 0.5 * (v_from + v_to)
        rm, jm, dm = self.advance(prev, v_from, mid, depth + 1)
        start = rm if rm.success else prev
        r2, j2, d2 = self.advance(start, mid if rm.success else v_from, v_to, depth + 1)
        if not r2.success and r.success:  # refinement made it worse: keep the direct step
            return r, True, d
        # the largest move over the finest sub-steps; a jump on any of them marks the point
        return r2, (jm and rm.success) or j2, max(dm if rm.success else 0.0, d2)


def energy_unit(scene: Scene) -> float:
    return scene.load.scale * scene.length * scene.x0


def record(index, parameter, value, direction, r: Equilibrium, seconds, iterations, substeps, jump, events,
            shape_change) -> eio.PointRecord:
    ok = r.success
    nan = float("nan")
    return eio.PointRecord(
        index=index, parameter=parameter, value=float(value), direction=direction, status=r.status.value,
        regime=r.regime.value, sag=float(r.sag) if ok else nan,
        rise=float(r.rise) if ok else nan, min_tension=r.min_tension if ok else nan,
        max_tension=r.max_tension if ok else nan, kinks=int(len(r.kinks)), contacts=len(r.contacts),
        obstacle_contacts=len(r.obstacle_contacts),
        energy=float(r.energy) if (ok and r.energy is not None) else nan, solve_time=float(seconds),
        iterations=int(iterations), substeps=int(substeps), branch_jump=bool(jump), events="+".join(events),
        shape_change=float(shape_change), method=r.method)


def contacts_array(r: Equilibrium) -> np.ndarray:
    return np.array([[c.i, c.j, c.force] for c in r.contacts], dtype=float).reshape(-1, 3)


#: a continued coarse level is kept as a sweep point's second resolution only while its shape stays this close
#: (largest node distance / x0, resampled) to the point's: after a jump of the fine branch it may still sit on
#: the old branch, and the verdict then solves its own second resolution
SHADOW_MATCH = 0.05
#: Newton iterations per active-set round of the coarse shadow's Newton step (:func:`newton_continued`): from the
#: previous point's coarse state (a step of 0.04 in h/g on the main job) it converges in 3-6 (measured, N = 50);
#: a start that needs more is far from the new state (e.g. a coarse state kept from 11 points back: 25+
#: iterations, then a stagnation) and the warm NLP solve is cheaper
SHADOW_NEWTON_MAX_ITER = 8
#: active-set rounds of that step: the accepted steps of the main job need 1-2 (a pair added or dropped); more
#: rounds restart Newton from a start that did not converge in the first two
SHADOW_NEWTON_MAX_ROUNDS = 2


class CoarseShadow:
    """The verdict's second resolution continued along a sweep: each recorded point's coarse level starts from
    the previous point's (warm, following its branch only), as the fine level does - so it stays on the same
    branch where two coexist (a cold N/2 solve may land on the other one) and costs a warm solve.

    Where the fine level jumps (snap-through) the previous coarse state sits on the branch left behind: it is
    not followed (a warm solve from the old branch runs to its iteration cap and is then refused by the shape
    test).  A coarse state kept earlier at the same parameter value (the other direction of an up-down sweep)
    is tried instead: on the tent's down jump at h/g = 1.48 the up branch's coarse contact state there is the
    down branch's too, and the verdict is spared a cold N/2 solve with its pressure continuation."""

    def __init__(self):
        self.last = None
        self.seen: dict = {}   # parameter value -> the coarse states kept there (both directions)

    def follow(self, step: Equilibrium, options, value: float | None = None, jump: bool = False,
               landed: bool = False) -> Equilibrium | None:
        """The coarse level at ``step``'s scene (at parameter ``value``; ``jump``: the fine level jumped onto
        another branch), or None to let the verdict solve it (or decide without one: then the kept state stays
        the start of the next point that needs a coarse level, e.g. past the end of the g - h exact range, where
        a cold N/2 solve would need a pressure continuation)."""
        from ..verdict import one_resolution
        if not step.success or one_resolution(step):
            return None
        starts = [self.last] if self.last is not None and not jump else []
        if jump and value is not None:
            starts += self.seen.get(value, [])
        if landed:
            starts.append(self._resampled(step))
        for start in starts:
            got = self._continued(step, start, options)
            if got is not None:
                return got
        return None

    @staticmethod
    def _resampled(step: Equilibrium) -> Equilibrium:
        """A landed state (``step``, from a jump's landing: the equations back-end's) resampled at the
        comparison resolution with its contact pairs, as the NLP's start.  The verdict's own start is the same
        shape with the result's back-end, and Newton does not converge from it: on the main job's curl landed at
        h/g = 1.48 the resampled nodes sit inside the coarse contact distance (twice the fine one), and the
        verdict's cold N/2 solve then found the smooth arch, "the regime changes with N", regime unknown.  The
        NLP from it ends on the N/2 curl (2 pairs, stable, 0.023 x0 from the fine one)."""
        from ..accuracy import resampled
        from ..verdict import _with_contact_pairs, comparison_segments
        return _with_contact_pairs(resampled(step, comparison_segments(step.scene.segments)))

    @staticmethod
    def _continued(step: Equilibrium, start: Equilibrium, options) -> Equilibrium | None:
        """``step``'s scene at ``start``'s resolution from ``start`` (its branch only), if the answer stays within
        SHADOW_MATCH of ``step``'s shape: Newton on ``start``'s active set (:func:`newton_continued`), else the
        NLP warm from ``start``."""
        from ..pipeline.core import solve_discrete
        sc = step.scene.replace(segments=start.scene.segments)
        got = newton_continued(sc, start) if options.polish else None
        if got is None:
            got = solve_discrete(sc, options.replace(restart=False, verify=False, stability=False, descend=False),
                                 warm_start=start)
        if not got.success:
            return None
        far = np.max(np.hypot(*(accuracy.resampled_nodes(got.nodes, step.nodes.shape[0]) - step.nodes).T))
        return got if far <= SHADOW_MATCH * step.scene.x0 else None

    def keep(self, verdict, step: Equilibrium, value: float | None = None) -> None:
        """Remember the level below ``step``'s that its verdict compared with (or forget it), also as a start for
        a later jump onto the branch at ``value``."""
        from ..verdict import comparison_segments
        want = comparison_segments(step.scene.segments)
        results = getattr(verdict, "results", ())
        if len(results) == 1 and results[0] is step:   # decided at one resolution: the kept state stays
            return
        below = [r for r in results if r.success and r.scene.segments == want and want < step.scene.segments]
        self.last = below[0] if below else None
        if self.last is not None and value is not None:
            self.seen.setdefault(value, []).append(self.last)


def newton_continued(scene: Scene, start: Equilibrium) -> Equilibrium | None:
    """``scene`` (at ``start``'s resolution, a nearby parameter value) by Newton on ``start``'s active set, or None.

    The coarse shadow's step: ``start`` is the previous point's coarse state (a converged, polished KKT point
    with its taut links and contact pairs); the polish's active-set rounds (:func:`eqopt.solvers.newton.polish.
    active_set_rounds`: Newton, then links with T < 0 made slack, negative pair forces dropped, penetrating pairs
    added) are run from it at the new parameter value, as the polish runs them from IPOPT's answer.  Accepted only
    where they converge with every sign condition (T >= 0, pair forces >= 0, slack links not stretched), the state
    has no crossing link pair and no non-adjacent node pair closer than the contact distance that is not an
    active row (the self-contact loop's clean test) and is not worse than the start by the polish's geometry test;
    then it is the KKT point the NLP's warm solve and its polish reach on that active set (both end at the
    polish's Newton tolerance).  The result is assembled as a solve's (units, the independent check, kinks,
    regime).  None - the caller solves with the NLP - for scenes with obstacles, free points, user rows or
    non-conservative loads (the shadow's scenes are the sweep's: none of those on the main job), where the
    rounds fail or where the independent check rejects the state.  2-7 ms at N = 50 against 3.5-12 ms for the
    warm NLP solve with its polish (a Newton iteration costs about an IPOPT one; IPOPT's fixed cost per call and the
    polish after it are saved); on the main job 35 of the 43 coarse solves, 0.83x their CPU with the refusals
    (``studies/shadow_newton.py``; the others: a pair comes into contact during the step, or the start is a coarse
    state kept from many points back)."""
    import time

    from ..evidence import Evidence
    from ..pipeline.core import assemble
    from ..solvers.base import DiscreteProblem, RawSolution, elastic_energy
    from ..solvers.contact import contact_violations
    from ..solvers.pair_rules import as_pairs, pairs_array
    from ..solvers.newton.polish import worse_geometry, active_set_rounds, taut_links
    t0 = time.perf_counter()
    problem = DiscreteProblem.from_scene(scene)
    N = problem.N
    if problem.points or problem.obstacles or problem.rows or not problem.model.is_conservative \
            or start.scene.segments != N or not start.success or np.shape(start.nodes) != (N + 1, 2):
        return None
    nodes = np.asarray(start.nodes, dtype=float) / problem.length_unit
    T = np.asarray(start.tension, dtype=float) / problem.tension_unit
    if not (np.all(np.isfinite(nodes)) and np.all(np.isfinite(T))):
        return None
    nodes[0], nodes[-1] = problem.start, problem.end
    # the start's active set, read as the polish reads an answer's
    taut = taut_links(problem, nodes, T)
    C = np.array([(c.i, c.j, c.force / problem.tension_unit) for c in start.contacts], dtype=float).reshape(-1, 3)
    out = active_set_rounds(problem, nodes, T, taut, C, np.zeros((0, 3)), max_iter=SHADOW_NEWTON_MAX_ITER,
                            max_rounds=SHADOW_NEWTON_MAX_ROUNDS)
    if not out.accepted:
        return None
    res = out.result
    new = res.nodes[:N + 1]
    if worse_geometry(problem, nodes, new):
        return None
    pairs = as_pairs(start.warm.contact_pairs) | as_pairs(res.contact_forces[:, :2])
    cross, close = contact_violations(problem, new, pairs)
    if cross.shape[0] or close:
        return None
    raw = RawSolution(nodes=new, tension=res.tension, status=Status.SOLVED, native_status="CoarseShadowNewton",
                      iterations=0, solve_time=time.perf_counter() - t0, solver="newton (coarse shadow)",
                      energy=elastic_energy(problem, new), contacts=res.contact_forces,
                      message="Newton on the previous coarse state's active set (the sweep's coarse shadow)",
                      evidence=Evidence(newton_state=True, newton_residual=float(res.residual), rounds=out.rounds,
                                        polish=out.summary()),
                      warm=start.warm.replace(contact_pairs=pairs_array(pairs), non_crossing=True),
                      polish_iterations=out.iterations)
    got = assemble(problem, raw, start.method, "the coarse shadow's Newton step on the previous coarse state's "
                   "active set", time.perf_counter() - t0)
    return got if got.status is Status.SOLVED else None   # the independent check rejected it: the NLP's turn
