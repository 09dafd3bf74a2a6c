"""The equations cascade: the strategies in their order, and the one loop that drives them.

Read :data:`CASCADE` top to bottom.  Each entry is asked ``applies(problem, context)`` (None: its turn, run
it); the first :class:`~.outcomes.Found` is the answer (SOLVED, with its evidence), the final
:class:`~.least_squares.NoEquilibriumCertificate` answers when nothing converged.  The two searches (zero-tension
states, shooting) stand at several places and run once, at the first whose cue holds: before the cold
starts where the scene says so, else right after the first cold start Newton fails from.
"""

from __future__ import annotations

import copy
import time

import numpy as np

from ...cache import BoundedCache
from ...constraints import ConstraintSet, RowKind
from ...constraints.points import point_loads
from ...evidence import Evidence
from ...result import Status
from ...warm import WarmState
from ..base import DiscreteProblem, RawSolution, SolveOptions, initial_guess
from ..degeneracy import degeneracy
from ..starts import StartKind
from .coarse_seed import CoarseSeed
from .context import Context
from .least_squares import ComplementarityLeastSquares, FischerBurmeisterLeastSquares, NoEquilibriumCertificate
from .newton_starts import LoadContinuation, LumpedBridgeClaim, NewtonFromStart, TheoryStarts
from .outcomes import Certificate, Failed, Found, NotApplicable
from .searches import Cue, Shooting, ZeroTensionStates
from .strategy import Strategy

__all__ = ["CASCADE", "solve_problem", "run_cascade", "drive", "new_context", "solution"]

#: after a cold start: the searches, if Newton failed from it and they have not run yet
_AFTER_A_COLD_START = (ZeroTensionStates(Cue.COLD_START_FAILED), Shooting(Cue.COLD_START_FAILED))

#: the equations back-end's strategies, in the order they are tried
CASCADE: tuple[Strategy, ...] = (
    NewtonFromStart(StartKind.WARM),
    ZeroTensionStates(Cue.LEVEL_SUPPORTS),     # before the cold starts: level supports
    TheoryStarts(),                            # the theory decides a degenerate family: its starts
    LumpedBridgeClaim(),                       # they failed, the closed form excludes the rest it can
    Shooting(Cue.NO_SMOOTH_STATE),             # before the cold starts: no smooth state exists
    NewtonFromStart(StartKind.DEAD_LOAD_SOCP),
    *_AFTER_A_COLD_START,
    LoadContinuation(),                        # from the SOCP start, when Newton failed from it
    NewtonFromStart(StartKind.ARC, 0),         # the arc the load at the boundary slope prefers
    *_AFTER_A_COLD_START,
    NewtonFromStart(StartKind.ARC, 1),         # the other arc
    *_AFTER_A_COLD_START,
    NewtonFromStart(StartKind.CRITICAL_POLYGON),
    *_AFTER_A_COLD_START,
    FischerBurmeisterLeastSquares(),           # link-only scenes
    ComplementarityLeastSquares(),             # otherwise, or when the former's zero does not polish
    CoarseSeed(),                              # the last try before the claim of non-existence
    NoEquilibriumCertificate(),
)


def solve_problem(problem: DiscreteProblem, options: SolveOptions, warm: WarmState | None = None,
                  contact_pairs: np.ndarray | None = None, depth: int = 0) -> RawSolution:
    """The equations back-end's answer for one discrete problem at recursion ``depth`` (0 for the caller's
    problem); never raises on a solver failure (a NUMERICAL_ERROR answer instead)."""
    t0 = time.perf_counter()
    try:
        return run_cascade(problem, options, warm, contact_pairs, depth, t0)
    except (np.linalg.LinAlgError, FloatingPointError, RuntimeError) as exc:  # never raise on solver failure
        r = initial_guess(problem)
        return RawSolution(r, np.zeros(problem.N), Status.NUMERICAL_ERROR, type(exc).__name__, 0,
                           time.perf_counter() - t0, "equations", message=f"equations back-end: {exc}")


def _inner(problem: DiscreteProblem, options: SolveOptions, depth: int) -> RawSolution:
    return solve_problem(problem, options, None, None, depth)


def new_context(problem, options, warm=None, contact_pairs=None, depth: int = 0, t0: float | None = None) -> Context:
    """A fresh context for one solve (its inner solve is :func:`solve_problem`)."""
    return Context(problem, ConstraintSet.build(problem, contact_pairs), options, warm, contact_pairs,
                   time.perf_counter() if t0 is None else t0, depth, _inner)


#: ``restart=False`` with a warm start: follow that start's branch only (a sweep's probe, a start handed over
#: by the pipeline's certificate check); its end is reported, not searched past
WARM_ONLY: tuple[Strategy, ...] = (NewtonFromStart(StartKind.WARM),)

#: elastic links (``problem.ea``) or user constraint rows (``problem.rows``): Newton (whose taut-link equation is
#: the elastic law, and which takes user rows by their gradients) from the starts that do not assume an
#: inextensible string with the built-in rows only; the zero-tension and shooting searches, the least squares
#: and the certificate of non-existence are written for those and are not tried
NEWTON_ONLY: tuple[Strategy, ...] = (
    NewtonFromStart(StartKind.WARM),
    NewtonFromStart(StartKind.DEAD_LOAD_SOCP),  # the elastic SOCP of the dead-load part
    LoadContinuation(),
    NewtonFromStart(StartKind.ARC, 0),          # (a line no longer than its chord: the chord)
    NewtonFromStart(StartKind.ARC, 1),
)


def run_cascade(problem, options, warm, contact_pairs, depth: int, t0: float) -> RawSolution:
    """:data:`CASCADE`'s answer for one problem (:data:`WARM_ONLY` for ``restart=False`` with a warm start)."""
    context = new_context(problem, options, warm, contact_pairs, depth, t0)
    if problem.ea is not None or problem.rows or problem.points:
        try:
            return drive(problem, context, NEWTON_ONLY if options.restart or warm is None or warm.nodes is None
                         else WARM_ONLY)
        except RuntimeError:
            return RawSolution(initial_guess(problem), np.zeros(problem.N), Status.NUMERICAL_ERROR,
                               "no Newton start converged", context.iterations, time.perf_counter() - t0,
                               "equations", evidence=Evidence(attempts=tuple(context.tried)),
                               message="Newton (elastic links / user rows) converged from none of its starts ("
                                       + "; ".join(context.tried) + "); give a warm start from a nearby "
                                       "solution (or, elastic, a stiffer EA to continue from)")
    if options.restart or warm is None or warm.nodes is None:
        return drive(problem, context)
    try:
        return drive(problem, context, WARM_ONLY)
    except RuntimeError:   # the warm start did not converge: its branch ends here
        return RawSolution(np.asarray(warm.nodes, dtype=float), np.zeros(problem.N), Status.ITERATION_LIMIT,
                           "warm start only", context.iterations, time.perf_counter() - t0, "equations",
                           message="Newton from the warm start did not converge and restart=False: the warm "
                                   "start's branch does not continue here (pass restart=True to search further)",
                           evidence=Evidence(attempts=tuple(context.tried)))


#: what the cold cascades of recent problems learned before :class:`CoarseSeed`'s turn, by problem: the coarse
#: seed's own N/2 solve (depth 1, where CoarseSeed does not apply) and a later cold depth-0 solve of the same
#: problem (the verdict's second resolution N/2 of a claim of no equilibrium) run the same strategies on the same
#: rows up to there - deterministic, so the second takes the first's state and goes on from CoarseSeed (the last
#: four problems: a verdict needs the last one or two; each holds a few N-sized arrays)
_BEFORE_COARSE = BoundedCache(4, "equations cascade: states before CoarseSeed")
#: the Context fields a strategy writes (the rest are the solve's inputs)
_LEARNED = ("cons", "iterations", "tried", "shooting_report", "zero_tension_note", "failed_starts", "lsq", "ran",
            "trace", "_cold", "_no_smooth", "_arcs")
#: the option fields the pipeline's stages read and no strategy does (eqopt.pipeline.core.solve_discrete)
_STAGE_FIELDS = ("method", "stability", "descend", "rtol", "estimate_error", "verify", "throw", "verbose")


def _reuse_key(problem, context: Context, cascade) -> tuple | None:
    if cascade is not CASCADE or context.warm is not None:
        return None
    pairs = () if context.contact_pairs is None else tuple(map(tuple, np.asarray(context.contact_pairs, int).reshape(-1, 2)))
    opts = context.options.replace(**{f: getattr(type(context.options)(), f) for f in _STAGE_FIELDS})
    return (problem.scene, problem.N, float(problem.l), float(problem.length_unit), float(problem.tension_unit),
            opts, pairs)


def drive(problem, context: Context, cascade: tuple[Strategy, ...] = CASCADE) -> RawSolution:
    """The one loop: ask each strategy of ``cascade`` in turn; the first Found or Certificate answers.
    ``context.trace`` keeps (strategy name, outcome) for every entry asked.  A cold cascade whose problem
    reached CoarseSeed before at recursion depth 1 resumes there with that solve's state (:data:`_BEFORE_COARSE`)."""
    key = _reuse_key(problem, context, cascade)
    seed_at = next(i for i, s in enumerate(CASCADE) if isinstance(s, CoarseSeed))
    start = 0
    hit = _BEFORE_COARSE.get(key) if key is not None and context.depth == 0 else None
    if hit is not None:
        learned, max_iter = hit
        for name, value in copy.deepcopy(learned).items():
            setattr(context, name, value)
        context.options = context.options.replace(max_iter=max_iter)   # the least squares' cap, if it set one
        start = seed_at
    for i, strategy in enumerate(cascade):
        if i < start:
            continue
        if i == seed_at and key is not None and context.depth > 0 and cascade is CASCADE:
            state = copy.deepcopy({f: getattr(context, f) for f in _LEARNED})
            _BEFORE_COARSE.put(key, (state, context.options.max_iter))
        why = "has run" if strategy.once and context.has_run(strategy) else strategy.applies(problem, context)
        if why is not None:
            context.trace.append((strategy.name, NotApplicable(why)))
            continue
        outcome = strategy.run(problem, context)
        if strategy.once:
            context.ran.add(type(strategy))
        context.trace.append((strategy.name, outcome))
        if isinstance(outcome, (Found, Failed)):
            context.iterations += outcome.iterations
        if isinstance(outcome, Found):
            return solution(problem, outcome, context)
        if isinstance(outcome, Certificate):
            return outcome.raw
    raise RuntimeError("the equations cascade ended without an answer")


def solution(problem, found: Found, context: Context) -> RawSolution:
    """The SOLVED answer from a converged Newton outcome, with its evidence and warm state."""
    N, cons, out = problem.N, found.cons, found.newton
    lam = out.lam
    T = lam[:N].copy()
    contacts, obst = [], []
    for k in np.flatnonzero(out.active & (cons.kind != RowKind.LINK)):
        if cons.kind[k] == RowKind.PAIR:
            contacts.append((cons.a[k], cons.b[k], lam[k]))
        elif cons.kind[k] == RowKind.OBSTACLE:
            obst.append((cons.a[k], cons.b[k], lam[k]))
    evidence = Evidence(start=found.how, attempts=tuple(context.tried), newton_residual=float(out.residual),
                        active_links=int(np.sum(out.active[:N])),
                        slack_links=tuple(int(j) for j in np.flatnonzero(~out.active[:N])),
                        degeneracy=degeneracy(problem, cons, out))
    pr = cons.kind == RowKind.PAIR  # reported: blunting may have added pairs to the caller's
    warm = WarmState(active=out.active.copy(), multipliers=lam.copy(),
                     contact_pairs=np.column_stack([cons.a[pr], cons.b[pr]]).astype(int) if pr.any() else None)
    nodes, points = out.nodes[:N + 1], out.nodes[N + 1:]     # free points (Scene.points) follow the nodes
    model_e = problem.model.energy(nodes) if problem.model.is_conservative else None
    if model_e is not None and len(points):
        model_e += point_loads(problem.points, points)[1]
    return RawSolution(nodes, T, Status.SOLVED, "converged", context.iterations, time.perf_counter() - context.t0,
                       "equations", energy=model_e,
                       contacts=np.array(contacts, dtype=float).reshape(-1, 3),
                       obstacle_forces=np.array(obst, dtype=float).reshape(-1, 3),
                       row_forces=cons.user_forces(lam, out.active), points=points,
                       message=f"equilibrium found by {found.how}", evidence=evidence, warm=warm)
