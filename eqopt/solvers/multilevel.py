"""Coarse-to-fine for large N: the scene solved at a coarse N, resampled, and Newton on the fine active set.

An interior-point solve of the whole fine problem costs more than O(N) at large N: building the CasADi/IPOPT
instance takes ~0.1 ms per link (10 s at N = 10^5), and IPOPT's MUMPS factorisations of the g - h KKT matrix
grew as N^2 above N ~ 10^4 (measured: 0.4 s at 10^4, 1.3 s at 2 10^4, 5.6 s at 4 10^4 of IPOPT CPU for 17-18
iterations; N = 10^5 did not finish in 6 minutes and held 1.8 GB).  The equilibrium equations themselves are
banded along the string, and the active-set Newton core (:mod:`eqopt.solvers.newton`) solves them in O(N) per
iteration with a banded LU.  So for a cold solve at ``N >= MIN_SEGMENTS``:

1. the back-end solves the same scene at ``COARSE_SEGMENTS`` links (its ordinary route, cheap);
2. that answer, polished (:func:`eqopt.solvers.newton.polish`), has its nodes and tensions are resampled at the fine arc lengths
   (:func:`resample`: each coarse link is split into equal fine links,
   so the start already satisfies the link lengths);
3. the active-set loop (:func:`eqopt.solvers.newton.active_set_rounds`) solves the fine equations from it,
   with obstacle rows started at the fine nodes that touch (within ``TOUCH_RTOL`` links) where the coarse state
   touched; rows are dropped / added by the loop's sign tests.

The fine state is accepted only if Newton converged with every sign condition, does not cross itself and
brings no non-adjacent pair closer than the contact distance (a scene with self-contact); otherwise the caller
goes on with its ordinary solve, so the route changes the cost of an answer, never which answers exist.  It
returns the stationary point next to the coarse minimiser; whether that is a minimum is the pipeline's
stability question, as for every back-end.
"""

from __future__ import annotations

import numpy as np

from .. import tolerances as tol
from ..evidence import Evidence
from ..geometry import contact_depth, crossing_link_pairs
from ..result import Status
from ..warm import WarmState
from .base import DiscreteProblem, RawSolution, SolveOptions
from .blas_threads import single_blas_thread
from .drape import drape_start

__all__ = ["COARSE_SEGMENTS", "MIN_SEGMENTS", "applies", "coarse_to_fine", "resample"]

#: below this N the back-end's own solve is cheap and O(N) (IPOPT at N = 5000: 0.2 s); keeps every moderate-N
#: answer the back-end's own
MIN_SEGMENTS = 5000
#: with obstacles from this N: IPOPT takes ~80 iterations to settle a contact arc (a catenary on a disk: 2.8 s
#: CPU at N = 1000 against 0.01 s without the disk), Newton from a coarse contact set a few rounds
MIN_SEGMENTS_OBSTACLES = 1000
#: the coarse level has at most N / COARSE_RATIO links (at least MIN_COARSE); with obstacles it is N / COARSE_RATIO
#: where that goes coarse-to-fine itself, else MIN_COARSE: 10^5 -> 10^4 -> 10^3 -> 100, 3000 -> 100
COARSE_RATIO = 10
MIN_COARSE = 100
#: links of the coarse solve: its resampled shape is O(1/COARSE^2) x0 from the fine one, well inside Newton's
#: convergence region (3-5 iterations at N = 10^5), at the cost of one N = 1000 solve (~0.1 s)
COARSE_SEGMENTS = 1000
#: active-set rounds of the fine Newton (the polish's 4 plus room for a touchdown that moves a node or two)
MAX_ROUNDS = 8
#: a fine node within this many coarse link lengths of an obstacle, next to a coarse node in contact, starts
#: active: the resampled chord of two coarse nodes on a disk lies inside it by l_c^2 / (8 R) (1.3e-2 l_c at
#: R = 0.15, l_c = 0.015), the first free coarse link rises by up to l_c^2 times the curvature (~0.1 l_c), which the
#: shortening of each run by one coarse link removes (see _touching_rows)
TOUCH_COARSE = 5e-2
#: start the fine runs at the coarse state's interpolated touchdowns (see _within_touchdowns) instead of the
#: runs eroded by a coarse link
PREDICT_TOUCHDOWNS = True


def applies(problem: DiscreteProblem) -> bool:
    """Whether a cold solve of ``problem`` goes coarse-to-fine (its N against MIN_SEGMENTS[_OBSTACLES]); not with
    elastic links or user row kinds (the route's contact runs and resampling know the inextensible link only)."""
    if problem.ea is not None or problem.rows:
        return False
    return problem.N >= (MIN_SEGMENTS_OBSTACLES if problem.obstacles else MIN_SEGMENTS)


def coarse_to_fine(solve_coarse, problem: DiscreteProblem, options: SolveOptions, warm: WarmState | None = None,
                   coarse_segments: int | None = None) -> RawSolution | None:
    """The fine state of ``problem`` by Newton from a warm start's nodes and tensions (when it has them at this
    N, e.g. the verdict's resampled result) or else from a coarse solve (see the module docstring); None when
    the route gives no clean state.  ``solve_coarse(coarse_problem)`` returns the back-end's RawSolution, and
    ``solve_coarse(coarse_problem, start)`` its solve from a primal start (a WarmState; :func:`_wrapped_start`
    offers one only to back-ends that take non-convex obstacles, i.e. the NLP's)."""
    N = problem.N
    if warm is not None and warm.sized("tension", N) is not None and np.shape(warm.nodes) == (N + 1, 2):
        T0 = warm.sized("tension", N)
        r0 = np.asarray(warm.nodes, dtype=float)
        rows = [(int(n), k, 0.0) for k, ob in enumerate(problem.obstacles)
                for n in np.flatnonzero(np.abs(ob.signed_distance(r0[1:-1])) <= TOUCH_COARSE * problem.l) + 1]
        got = _newton(problem, r0, T0, np.array(rows, dtype=float).reshape(-1, 3),
                      "Newton from the warm start's nodes and tensions", 0, "")
        if got is not None:
            return got
    if problem.obstacles and coarse_segments is None:
        # uniform gravity on one disk: the continuum drape is a start as close as a coarse level's, for free
        start = drape_start(problem)
        if start is not None:
            got = _newton(problem, *start, "the continuum drape on the disk (catenary - arc - catenary), laid at "
                          "the nodes", 0, "")
            if got is not None:
                return got
    if coarse_segments is None:
        c = N // COARSE_RATIO
        if problem.obstacles:   # a level that goes coarse-to-fine itself, else the smallest (IPOPT's cheap there)
            coarse_segments = c if c >= MIN_SEGMENTS_OBSTACLES else MIN_COARSE
        else:
            coarse_segments = max(min(COARSE_SEGMENTS, c), MIN_COARSE)
    if not MIN_COARSE <= coarse_segments < N:
        return None
    coarse = DiscreteProblem.from_scene(problem.scene.replace(segments=int(coarse_segments)),
                                        load_unit=problem.load_unit)
    start = _wrapped_start(coarse, options) if problem.obstacles and coarse.N < MIN_SEGMENTS_OBSTACLES else None
    raw_c = solve_coarse(coarse, start) if start is not None else None
    if raw_c is None or raw_c.status is not Status.SOLVED:   # no wrapped start, or it did not lead to a solution
        raw_c = solve_coarse(coarse)
    if raw_c.status not in (Status.SOLVED, Status.INACCURATE) or len(np.asarray(raw_c.contacts).reshape(-1, 3)):
        return None
    from .newton import polish
    raw_c = polish(coarse, raw_c, options)   # its contact rows then hold exactly (an interior point's do not)
    r0, T0 = resample(coarse, raw_c, problem)
    how = f"coarse-to-fine: the scene at N = {coarse.N} ({raw_c.native_status}, {raw_c.iterations} it), resampled"
    return _newton(problem, r0, T0, _touching_rows(problem, coarse, raw_c, r0), how, raw_c.iterations,
                   raw_c.solver)


def _wrapped_start(coarse: DiscreteProblem, options: SolveOptions) -> WarmState | None:
    """A primal start for the coarsest level of a dead load on non-convex obstacles (a disk): the scene's
    equilibrium without them (the SOCP, ~2 ms at N = 100) with its nodes inside an obstacle moved onto its
    surface along its normal; None where there is none.  Measured on the disk of the scaling benchmark, where
    it is a faster failure rather than a better start: the back-end's first cold start, the sagging arc, lies
    across the disk and IPOPT ended it Restoration_Failed after a long restoration phase, then converged from
    the arch (its retry, 32 iterations; 0.21 s in all at N = 100, the whole cost of a disk solve at N = 10^3);
    from this start it ends Infeasible_Problem_Detected in 58 iterations (the nearest-point move puts part of a
    run below the disk: a start threaded through it) and the same retry from the arch gives the same state
    (0.065 s in all).  Lifting every node against the load onto the upper side instead gave one run that
    converges, but in 132 iterations (0.18 s): not adopted.  Only a start: the solve decides, and without a
    solution the caller solves from its cold starts as before."""
    sc = coarse.scene
    keep = tuple(ob for ob in sc.obstacles if ob.is_convex)
    if not sc.load.is_dead or len(keep) == len(sc.obstacles) or sc.points or sc.constraints:
        return None
    from . import get_backend
    free = DiscreteProblem.from_scene(sc.replace(obstacles=keep, self_contact=False), load_unit=coarse.load_unit)
    raw = get_backend("socp").solve(free, options, None)
    if raw.status is not Status.SOLVED or not np.all(np.isfinite(raw.nodes)):
        return None
    r0 = np.asarray(raw.nodes, dtype=float) * free.length_unit / coarse.length_unit
    for ob in coarse.obstacles:
        if ob.is_convex:
            continue
        d = np.asarray(ob.signed_distance(r0[1:-1]), dtype=float)
        inside = np.flatnonzero(d < 0.0) + 1
        if inside.size:
            r0[inside] -= d[inside - 1, None] * np.asarray(ob.normal_at(r0[inside]), dtype=float).reshape(-1, 2)
    return WarmState(x=r0[1:-1].ravel(), barrier="cold")


def resample(coarse: DiscreteProblem, raw, problem: DiscreteProblem) -> tuple[np.ndarray, np.ndarray]:
    """The coarse solution's nodes and link tensions at the fine problem's arc lengths, in its units (here, not
    in the equations package, so that the route does not import the cascade: 40 ms of a 60 ms solve at N = 1000)."""
    N, Nc = problem.N, coarse.N
    # both problems are in units of x0 (positions); tensions are converted between their load units
    s_c, s_f = np.linspace(0.0, 1.0, Nc + 1), np.linspace(0.0, 1.0, N + 1)
    r0 = np.column_stack([np.interp(s_f, s_c, raw.nodes[:, 0] * coarse.length_unit),
                          np.interp(s_f, s_c, raw.nodes[:, 1] * coarse.length_unit)]) / problem.length_unit
    mid_c, mid_f = 0.5 * (s_c[:-1] + s_c[1:]), 0.5 * (s_f[:-1] + s_f[1:])
    T0 = np.interp(mid_f, mid_c, raw.tension) * coarse.tension_unit / problem.tension_unit
    return r0, T0


def _newton(problem: DiscreteProblem, r0, T0, obstacle_rows, how: str, iterations: int, solver: str):
    """The active-set loop from (r0, T0); the RawSolution of its clean converged state or None."""
    from .newton import active_set_rounds
    with single_blas_thread():   # banded LU solves along the string (see eqopt.solvers.blas_threads)
        return _newton_rounds(active_set_rounds, problem, r0, T0, obstacle_rows, how, iterations, solver)


def _newton_rounds(active_set_rounds, problem, r0, T0, obstacle_rows, how, iterations, solver):
    T0 = np.maximum(T0, 0.0)
    out = active_set_rounds(problem, r0, T0, T0 > 0.0, np.zeros((0, 3)), obstacle_rows, max_rounds=1)
    first = out.iterations if not out.accepted else 0
    if not out.accepted and problem.obstacles and out.result is not None and "did not converge" not in out.reason:
        extended = _extended_rows(problem, obstacle_rows, out.result.nodes)
        if len(extended) == len(obstacle_rows):
            # no penetration to extend into (a run too long: its end pulls): the loop goes on from the round's
            # converged state and forces (a restart from r0 would repeat that round)
            res = out.result
            r0, T0, extended = res.nodes, res.tension, res.obstacle_forces
        out = active_set_rounds(problem, r0, T0, T0 > 0.0, np.zeros((0, 3)), extended, max_rounds=MAX_ROUNDS)
    if not out.accepted:
        return None
    res = out.result
    nodes = res.nodes
    if crossing_link_pairs(nodes).shape[0]:
        return None
    if problem.scene.self_contact and contact_depth(nodes, tol.CONTACT_DISTANCE * problem.l) > \
            tol.CHECK_PENETRATION_RTOL * problem.l:
        return None
    N, l = problem.N, problem.l
    ln = np.hypot(*np.diff(nodes, axis=0).T)
    lam_links = res.tension * l / (2.0 * np.maximum(ln, 1e-300))   # the NLP's multipliers (T = 2 lam |d| / l)
    energy = float(problem.model.energy(nodes)) if problem.model.is_conservative else None
    how = f"{how}, then {first + out.iterations} Newton iterations at N = {N}"
    warm = WarmState(x=nodes[1:-1].ravel(), lam_links=lam_links, contact_pairs=np.zeros((0, 2), int))
    return RawSolution(nodes=nodes, tension=res.tension, status=Status.SOLVED, native_status="coarse_to_fine",
                       iterations=iterations, solve_time=0.0, solver=solver or "newton", energy=energy,
                       contacts=np.zeros((0, 3)), obstacle_forces=res.obstacle_forces, message=how,
                       evidence=Evidence(newton_state=True), warm=warm, polish_iterations=first + out.iterations)


def _touching_rows(problem: DiscreteProblem, coarse: DiscreteProblem, raw_c: RawSolution, r0: np.ndarray):
    """(node, obstacle, force) rows of the fine nodes that start in contact: those on the obstacle (the
    resampled chord of two touching coarse nodes lies on a flat seabed) next to a coarse contact node, with
    each run of them shortened by one coarse link at either end.  A run then ends short of the fine touchdown
    (the coarse one is O(1) coarse links off), and the active-set loop adds the nodes that penetrate all in one
    round, where a run that ends too far gives up one node per round (only its last node pulls)."""
    O = np.asarray(raw_c.obstacle_forces, dtype=float).reshape(-1, 3)
    if not len(O) or not problem.obstacles:
        return np.zeros((0, 3))
    N = problem.N
    ratio = int(np.ceil(N / coarse.N))
    rows = []
    for k in np.unique(O[:, 1]).astype(int):
        cn = O[O[:, 1] == k, 0].astype(int)
        near = np.zeros(N + 1, dtype=bool)
        fine = np.round(cn * (N / coarse.N)).astype(int)
        for c in fine:
            near[max(c - ratio, 0):min(c + ratio, N) + 1] = True
        d = np.asarray(problem.obstacles[k].signed_distance(r0), dtype=float)
        on = near & (np.abs(d) <= TOUCH_COARSE * coarse.l * coarse.length_unit / problem.length_unit)
        # erosion by `ratio` nodes: a node stays if every node within `ratio` of it (clipped at the ends) is on
        run = np.concatenate([[0], np.cumsum(on)])
        lo, hi = np.clip(np.arange(N + 1) - ratio, 0, N), np.clip(np.arange(N + 1) + ratio, 0, N)
        kept = (run[hi + 1] - run[lo]) == (hi - lo + 1)
        # the coarse touchdowns bound the runs better than the erosion (a fine node or two): where they apply,
        # only the nodes on the obstacle inside them
        kept = on & _within_touchdowns(coarse, raw_c, k, cn, N) if PREDICT_TOUCHDOWNS else kept
        rows += [(int(n), k, 0.0) for n in np.flatnonzero(kept[1:-1]) + 1]
    return np.array(rows, dtype=float).reshape(-1, 3)


def _within_touchdowns(coarse: DiscreteProblem, raw_c: RawSolution, k: int, cn: np.ndarray, N: int) -> np.ndarray:
    """(N+1,) True at the fine nodes inside the coarse state's touchdowns on obstacle ``k`` (``cn``: its coarse
    contact nodes).  The touchdown of a run's end node c is where the normal force, growing from zero at the
    pressing rate, reaches the contact force the coarse node carries: ``s_td = s_c + step l_c (f_c / q_c - 1/2)``
    (q_c: the share pressing on the obstacle at a node of the run; :func:`eqopt.readout.touchdowns`), O(l_c^2) from the
    string's, i.e. a fine node or two at 10 fine links per coarse one.  The erosion in :func:`_touching_rows`
    ends a run on a flat seabed ~5 fine nodes past it at N = 1e5 (free nodes rise slowly from a tangential
    touchdown), each an active-set round's correction."""
    r = np.asarray(raw_c.nodes, dtype=float)
    O = np.asarray(raw_c.obstacle_forces, dtype=float).reshape(-1, 3)
    force = dict(zip(O[O[:, 1] == k, 0].astype(int).tolist(), O[O[:, 1] == k, 2].tolist()))
    F = coarse.model.forces(r)
    ratio = N / coarse.N
    inside = np.zeros(N + 1, dtype=bool)
    idx = np.unique(cn)
    for run in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1):
        ends = []
        for c, step in ((int(run[0]), -1), (int(run[-1]), 1)):
            if c + step in (0, coarse.N):      # the run reaches a support: the nodes on the obstacle decide
                ends.append(float(c + step) * ratio)
                continue
            n = np.asarray(coarse.obstacles[k].normal_at(r[c][None, :]), dtype=float).reshape(2)
            # the pressing share of a node on the run: its inner neighbour's force (with the tension's push on a
            # curved obstacle, T kappa l), else the nodal load's normal part (a flat obstacle's whole share)
            q = force.get(c - step, 0.0)
            q = q if q > 0.0 else -float(F[c] @ n)
            t = float(np.clip(force[c] / q, 0.0, 1.0)) - 0.5 if q > 0.0 else 0.0
            ends.append((c + step * t) * ratio)            # in fine links
        # a run's end node carries the touchdown within its half links (t in [-1/2, 1/2]): the nearest node
        inside[int(np.ceil(ends[0] - 0.5)):int(np.floor(ends[1] + 0.5)) + 1] = True
    return inside


def _extended_rows(problem: DiscreteProblem, rows: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """The contact runs of ``rows`` extended into the penetration next to them, up to its deepest node.

    With a run that ends short of the touchdown, the free string beyond it dips into the obstacle and comes
    back out; its deepest node is where its slope turns, and the free length from there to the support is the
    one that holds the support's vertical force, as the true touchdown's is: that node is the touchdown to a
    node or two, which the active-set rounds settle (adding every penetrating node overshoots it by ~20 nodes
    at N = 3 10^4, and each round gives up one)."""
    N = problem.N
    out = [rows]
    for k in range(len(problem.obstacles)):
        active = np.zeros(N + 1, dtype=bool)
        active[rows[rows[:, 1] == k, 0].astype(int)] = True
        d = np.asarray(problem.obstacles[k].signed_distance(nodes), dtype=float)
        bad = (d < -tol.CHECK_PENETRATION_RTOL * problem.l) & ~active
        bad[[0, N]] = False
        edges = np.flatnonzero(np.diff(np.concatenate([[0], bad.astype(int), [0]])))
        add = []
        for a, b in zip(edges[0::2], edges[1::2] - 1):     # penetrating runs [a, b]
            deep = a + int(np.argmin(d[a:b + 1]))
            if a > 0 and active[a - 1]:
                add.append(np.arange(a, deep + 1))
            if b < N and active[b + 1]:
                add.append(np.arange(deep, b + 1))
            if not ((a > 0 and active[a - 1]) or (b < N and active[b + 1])):
                add.append(np.arange(a, b + 1))
        if add:
            nodes_k = np.unique(np.concatenate(add))
            out.append(np.column_stack([nodes_k, np.full(nodes_k.size, k), np.zeros(nodes_k.size)]).astype(float))
    return np.concatenate(out)
