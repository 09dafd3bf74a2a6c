"""Lazy self-contact: solve, find crossings and near contacts, add those pairs, re-solve.

The self-contact model is a string of thickness ``c l`` (``c`` =
:data:`~eqopt.tolerances.CONTACT_DISTANCE`): any two nodes at least two links
apart along the string keep a distance ``>= c l``.  With ``c = 1`` two
strands cannot pass through each other between constrained nodes (a node at
distance >= l from both ends of a link of length l is at least l sqrt(3)/2
from the link).  Only the pairs the scene needs are constrained:

1. solve with the pair set of the warm start (none on a cold start);
2. find crossing links (:func:`~eqopt.geometry.crossing_link_pairs`) and node
   pairs closer than ``c l`` that are not constrained (actual violations);
3. if there are none, done.  Otherwise add every node pair closer than
   ``c (1 + cfg.CONTACT.margin) l`` (:func:`~eqopt.geometry.close_node_pairs`) and,
   for each crossing of links (j, k), the node pairs of the two links and of
   their neighbourhood (cfg.CONTACT.crossing_halo nodes either side);
4. re-solve from the last state that did not cross itself (a crossed iterate
   would have to pull the strands through each other against the new
   constraints), at most cfg.CONTACT.max_rounds rounds in all.

Both queries are k-d-tree based, O(N log N); the pair set grows only with the
contact region, never to all O(N^2) pairs.  Pairs that are far apart and carry
no force are dropped when a round has to re-solve anyway (keeps the compiled
structure small along a sweep).

Any back-end with ``supports_self_contact = True`` can be driven by this loop:
it must accept ``contact_pairs`` (K, 2), report ``contacts`` (i, j, force) and
may keep its own duals in ``warm``; the loop keeps the pair set in
``warm.contact_pairs``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .. import tolerances as tol
from . import settings as cfg
from ..geometry import close_node_pairs, crossing_link_pairs
from ..result import Status
from ..warm import WarmState
from .base import DiscreteProblem, RawSolution, SolveOptions
from .pair_rules import as_pairs, lookahead_radius, margin_radius, near_pairs, pairs_array
from .pair_rules import lookahead_pairs as rules_lookahead

__all__ = ["solve_with_contact", "contact_violations", "pairs_to_add", "lookahead_pairs", "rolling_pairs"]


def crossings(problem: DiscreteProblem, nodes: np.ndarray) -> np.ndarray:
    """:func:`~eqopt.geometry.crossing_link_pairs` of a state (any sign change) but for links j and j + 2 whose link
    between them has collapsed (:data:`~eqopt.tolerances.COLLAPSED_LINK_RTOL`): they meet at one point (a fold's
    slack tip link of zero length), and which side of each other round-off leaves them is no crossing.  Measured:
    the tent's curl at the right support (h/g = 1.6, N = 30), re-solved from its own root perturbed by 1e-10 x0:
    Newton converged in one step with the tip's nodes ~3e-15 l apart, and 6 of 20 runs read links 24 and 26 as
    crossing, added 30 pairs and failed."""
    cross = crossing_link_pairs(nodes)
    if not cross.size:
        return cross
    X = np.asarray(nodes, dtype=float)
    j, k = cross[:, 0], cross[:, 1]
    mid = np.hypot(*(X[j + 2] - X[j + 1]).T)      # the link between j and k = j + 2
    return cross[(k - j != 2) | (mid >= tol.COLLAPSED_LINK_RTOL * problem.l)]


def contact_violations(problem: DiscreteProblem, nodes: np.ndarray, pairs: set) -> tuple[np.ndarray, set]:
    """(crossing link pairs (:func:`crossings`), unconstrained node pairs closer than c l) of a state."""
    cross = crossings(problem, nodes)
    rmin = tol.CONTACT_DISTANCE * problem.l * (1.0 - tol.CHECK_PENETRATION_RTOL)
    close = as_pairs(close_node_pairs(nodes, rmin)) - pairs
    return cross, close


def pairs_to_add(problem: DiscreteProblem, nodes: np.ndarray, cross: np.ndarray) -> set:
    """Near pairs (within the margin radius) and the neighbourhoods of crossing links."""
    N = problem.N
    new = near_pairs(nodes, problem.l)
    m = cfg.CONTACT.crossing_halo
    for j, k in np.asarray(cross, dtype=int).reshape(-1, 2):
        a = np.arange(max(j - m, 0), min(j + 1 + m, N) + 1)
        b = np.arange(max(k - m, 0), min(k + 1 + m, N) + 1)
        A, B = np.meshgrid(a, b, indexing="ij")
        lo, hi = np.minimum(A, B).ravel(), np.maximum(A, B).ravel()
        keep = hi - lo >= 2
        new |= {(int(p), int(q)) for p, q in zip(lo[keep], hi[keep])}
    return new


def lookahead_pairs(problem: DiscreteProblem, nodes: np.ndarray) -> set:
    """The pairs at least 3 apart along the string closer than ``CONTACT.lookahead`` contact distances: the next
    to touch ((i, i+2) pairs are left to the near-contact test: at 2 l apart on a straight string they would all
    qualify; :mod:`eqopt.solvers.pair_rules`)."""
    return rules_lookahead(nodes, problem.l)


def rolling_pairs(problem: DiscreteProblem, nodes: np.ndarray, pairs: set) -> set:
    """The pairs a contact rolling over a support node touches next: for each run of pairs ``(s, k) ... (s, m)``
    of ``pairs`` in contact (closer than the margin radius, :func:`pairs_to_add`'s) at a support node ``s``, the
    pairs ``(s, k - 1)`` and ``(s, m + 1)`` past its ends, when they are closer than ``CONTACT.lookahead``
    contact distances and not in ``pairs``.  A curled end rolls over its support one node per sweep step (the
    main job's curl from h/g = 1.48 down to 0.78: (73, 100), (72, 100) -> (72, 100), (71, 100) -> ..., the next
    node 1.5 - 1.7 l from the support); without the next pair the warm round ran to its iteration cap
    (CONTACT.warm_round_iter, 60 x 2) before the lookahead round added it."""
    N = problem.N
    x = np.asarray(nodes, dtype=float)
    touch = margin_radius(problem.l)
    reach = lookahead_radius(problem.l)
    out: set = set()
    for s in (0, N):
        run = sorted(k for pr in pairs if s in pr for k in pr if k != s
                     and np.hypot(*(x[k] - x[s])) < touch)
        for k in run:
            for nb in (k - 1, k + 1):
                pr = (min(s, nb), max(s, nb))
                if 0 <= nb <= N and pr[1] - pr[0] >= 2 and pr not in pairs and nb not in run \
                        and np.hypot(*(x[nb] - x[s])) < reach:
                    out.add(pr)
    return out


def _prune(problem: DiscreteProblem, raw: RawSolution, pairs: set) -> set:
    """Drop constrained pairs that are far apart and carry no force."""
    far = cfg.CONTACT.drop_distance * tol.CONTACT_DISTANCE * problem.l
    forced = {(int(i), int(j)) for i, j, _ in np.asarray(raw.contacts).reshape(-1, 3)}
    nodes = raw.nodes
    return {pr for pr in pairs if pr in forced or np.hypot(*(nodes[pr[0]] - nodes[pr[1]])) < far}


def _start_data(raw: RawSolution, pairs: set) -> WarmState:
    """Warm state for the next round from a non-crossing result."""
    w = raw.warm
    return w.replace(nodes=raw.nodes, tension=raw.tension,
                     contact_pairs=pairs_array(pairs) if w.contact_pairs is None else w.contact_pairs)


def _rounds(backend, problem: DiscreteProblem, options: SolveOptions, start: WarmState | None, pairs: set,
            history: list, stage: str, crossing_restarts: int = cfg.CONTACT.max_rounds,
            give_up_iter: int | None = None, resto_stop: bool = False):
    """Detect-add-resolve rounds on one problem; returns (raw, pairs, clean, solver totals).

    A round that only finds unconstrained close pairs re-solves from its own
    state; a round that crosses itself re-solves from the previous start, at
    most ``crossing_restarts`` times (then the caller decides: the
    continuation halves its step).  At most cfg.CONTACT.max_rounds rounds; a crossing round that took
    more than ``give_up_iter`` iterations ends them too (the start's branch has ended).  ``resto_stop``: the
    back-end's warm runs end when IPOPT enters its feasibility restoration (CONTACT.stop_at_restoration).
    """
    iters, solve_time, setup_time = 0, 0.0, 0.0
    raw, clean, restarts = None, False, 0
    extra = {"stop_at_restoration": True} if resto_stop else {}
    for rnd in range(1, cfg.CONTACT.max_rounds + 1):
        raw = backend.solve(problem, options, start, contact_pairs=pairs_array(pairs), **extra)
        iters += raw.iterations
        solve_time += raw.solve_time
        setup_time += raw.setup_time
        entry = {"stage": stage, "round": rnd, "pairs": len(pairs), "iterations": raw.iterations}
        history.append(entry)
        if raw.status not in (Status.SOLVED, Status.INACCURATE):
            entry["status"] = raw.native_status
            break
        cross, close = contact_violations(problem, raw.nodes, pairs)
        entry.update(crossings=int(cross.shape[0]), unconstrained_close=len(close))
        if cross.shape[0] == 0 and not close:
            clean = True
            break
        new = pairs_to_add(problem, raw.nodes, cross) | close
        if cross.shape[0] == 0:
            pairs = _prune(problem, raw, pairs)
            if start is None or cfg.CONTACT.penetrated_restart == "self":
                start = _start_data(raw, pairs | new)
        else:
            restarts += 1
            if restarts > crossing_restarts or (give_up_iter is not None and raw.iterations > give_up_iter):
                pairs = pairs | new
                break
            if start is not None:
                start = start.replace(barrier=cfg.CONTACT.restart_barrier)
        pairs = pairs | new
    return raw, pairs, clean, (iters, solve_time, setup_time)


def _with_pressure_factor(problem: DiscreteProblem, tau: float) -> DiscreteProblem:
    """The same problem (same units) with the position-dependent load terms (pressure) scaled by tau."""
    scene = problem.scene.replace(load=problem.scene.load.ramped(tau))
    return replace(problem, scene=scene, model=problem.model.ramped(tau))


def _continuation(backend, problem, options, history):
    """Ramp the pressure from 0 (dead load: no self-contact) to its value, tracking the contact set.

    Each step is warm-started from the last accepted (non-crossing) state and
    may add close pairs and re-solve; a step that crosses itself keeps
    the pairs it found and is halved.  Returns (raw, pairs, clean, totals).
    """
    totals = np.zeros(3)
    pairs: set = set()
    start, last = None, None
    prev, step = 0.0, 1.0 / cfg.CONTACT.continuation_steps
    tau = 0.0
    while True:
        sub = problem if tau >= 1.0 else _with_pressure_factor(problem, tau)
        # a warm step that creeps (IPOPT at the warm start's small barrier with new pairs whose multipliers start
        # at 0) ends at CONTACT.step_iter (the back-end then retries it from its cold start, as any failed warm
        # solve); if that ends there too, the step is run again from its start at IPOPT's default barrier
        creeps = start is not None and cfg.CONTACT.step_iter < options.max_iter
        step_options = replace(options, max_iter=cfg.CONTACT.step_iter) if creeps else options
        raw, new_pairs, clean, tt = _rounds(backend, sub, step_options, start, pairs, history, f"tau={tau:.4g}", 0)
        totals += tt
        if creeps and raw.status is Status.ITERATION_LIMIT:
            raw, new_pairs, clean, tt = _rounds(backend, sub, options, start.replace(barrier="cold"), pairs, history,
                                                f"tau={tau:.4g}, default barrier", 0)
            totals += tt
        solved = raw.status in (Status.SOLVED, Status.INACCURATE)
        if clean and solved:
            if tau >= 1.0:
                return raw, new_pairs, True, totals
            # look ahead: constrain pairs that are close already, before the next step pushes them together
            ahead = lookahead_pairs(problem, raw.nodes)
            pairs, last, prev = new_pairs | ahead, raw, tau
            start = _start_data(raw, pairs)
            step = min(step * 1.5, 1.0 / cfg.CONTACT.continuation_steps, 1.0 - tau)
            tau = min(tau + step, 1.0)
            continue
        if last is None:
            return raw, new_pairs, False, totals
        if solved:
            pairs = new_pairs  # keep the pairs this attempt found
            start = _start_data(last, pairs).replace(barrier=cfg.CONTACT.restart_barrier)
        step *= 0.5
        if step < cfg.CONTACT.continuation_min_step:
            return raw, new_pairs, False, totals
        tau = prev + step


#: pressure continuations remembered per back-end (its ``continuation_cache``, least recently used first out): a
#: sweep's jump bisection asks for the same point's continuation again (the tent's down-jump at h/g = 1.48:
#: twice, ~140 iterations each)
CONTINUATION_CACHE_SIZE = 8


def _cached_continuation(backend, problem, options, history):
    """:func:`_continuation`, remembered when the back-end can key its problems (``problem_key``).

    The continuation starts from the dead load, never from a warm start, so its result is a function
    of the problem and the options.  A remembered run is reused for another iteration limit only if
    no solve of it came near either limit (each took fewer iterations than both), so the reuse
    returns exactly what a new run would.  A reused run adds its rounds to ``history`` marked
    ``"reused": True`` and counts no iterations or time (none were spent).
    """
    cache = getattr(backend, "continuation_cache", None)
    key_of = getattr(backend, "problem_key", None)
    if cache is None or key_of is None:
        return _continuation(backend, problem, options, history)
    # the options the pipeline reads and no back-end does (its stages around the solve) are not the run's:
    # a solve that differs only there (discover's two first solves: descend on / off) reuses it
    key = (key_of(problem), replace(options, max_iter=1, stability=None, descend=None, verify=True, rtol=None,
                                    estimate_error=False, throw=False))
    # (result, entries, used, limit): reusable when no solve came near either iteration limit
    hit = cache.get(key, accept=lambda h: h[2] < h[3] and h[2] < options.max_iter)
    if hit is not None:
        result, entries, _, _ = hit
        history.extend(dict(e, reused=True) for e in entries)
        raw, pairs, clean, _ = result
        return raw, pairs, clean, np.zeros(3)
    start = len(history)
    result = _continuation(backend, problem, options, history)
    entries = tuple(history[start:])
    used = max((int(e["iterations"]) for e in entries), default=0)
    cache.put(key, (result, entries, used, int(options.max_iter)))
    return result


def _strand_start(backend, problem: DiscreteProblem, options: SolveOptions, history: list):
    """The rounds (raw, pairs, clean, totals) from the continuum double strand (:mod:`eqopt.solvers.strand_start`;
    g - h inside its self-contact range, cold), or None where it does not apply.  Where they do not end clean the
    caller solves as before (the direct solve, then the pressure ramp).  Its solves follow the start only (no cold retry
    inside the back-end) for at most CONTACT.warm_round_iter iterations each: from the start the state is
    ~10 iterations away (measured N = 100 - 400, h/g = 0.9 - 1.4); a start that is not runs IPOPT for
    thousands."""
    from .strand_start import STRAND_START, double_strand_start
    start = double_strand_start(problem)
    if start is None:
        return None
    follow = replace(options, restart=False, max_iter=min(options.max_iter, cfg.CONTACT.warm_round_iter))
    raw, pairs, clean, totals = _rounds(backend, problem, follow, start, as_pairs(start.contact_pairs), history,
                                        STRAND_START, 0, cfg.CONTACT.warm_round_iter)
    if not clean:   # the direct solve and the pressure ramp follow
        history[-1]["fallback"] = True
    return raw, pairs, clean, totals


def solve_with_contact(backend, problem: DiscreteProblem, options: SolveOptions,
                       warm: WarmState | None = None) -> RawSolution:
    """Solve with lazily added self-contact constraints (see the module docstring)."""
    pairs = as_pairs(warm.contact_pairs) if warm is not None else set()
    if pairs and warm.nodes is not None:   # a contact at a support rolls on: its next pair from the start
        pairs |= rolling_pairs(problem, warm.nodes, pairs)
    start = warm
    if warm is not None and warm.nodes is not None and not warm.non_crossing:
        if crossings(problem, np.asarray(warm.nodes, dtype=float)).size:
            start = None  # a self-crossing warm start would have to be pulled through itself
    history: list = []
    # the continuation ramps conservative shape-dependent loads (pressure) from a dead load, which cannot
    # self-contact; non-conservative loads are not ramped (their zero-tension lumping artefacts would be
    # reached along the ramp)
    can_ramp = (problem.model.is_conservative and problem.model.has_live_terms
                and bool(np.any(problem.model.link_weight != 0.0)))
    ramp = can_ramp and options.restart  # restart=False: follow the warm start's branch only (a probe)
    # a cold start goes to the continuation at once; a warm start (a sweep) keeps its branch by
    # re-solving from itself with the added pairs
    if can_ramp and start is not None:
        direct = cfg.CONTACT.warm_restarts
    else:
        direct = 0 if ramp else cfg.CONTACT.max_rounds
    # with the continuation to fall back on, a warm start gets a limited budget per round: a branch that
    # continues needs a few dozen iterations, one that has ended sends IPOPT creeping for thousands
    capped = can_ramp and start is not None
    # ... and its warm runs end where IPOPT needs its feasibility restoration (lost the start's branch)
    resto = capped and cfg.CONTACT.stop_at_restoration and getattr(backend, "supports_restoration_stop", False)
    direct_options = replace(options, max_iter=min(options.max_iter, cfg.CONTACT.warm_round_iter)) if capped \
        else options
    strand = _strand_start(backend, problem, options, history) if start is None and ramp and cfg.CONTACT.strand_start \
        else None
    if strand is not None and strand[2]:   # the continuum double strand solved: the ramp's end branch, one solve
        raw, pairs, clean, totals = strand
    else:
        raw, pairs, clean, totals = _rounds(backend, problem, direct_options, start, pairs, history, "direct", direct,
                                            cfg.CONTACT.warm_round_iter if capped else None, resto)
    totals = np.asarray(totals, dtype=float) + (np.asarray(strand[3], dtype=float) if strand and not strand[2] else 0.0)
    if not clean and start is not None and pairs and start.nodes is not None:
        # a contact state's warm start that failed: its contact may be rolling onto a node pair it does not
        # constrain yet (the tent's curled end at a support: node 69 at 1.53 l from the support node, unconstrained,
        # slides through it and IPOPT wanders for its whole budget) - once more with the pairs about to touch,
        # before the dead-load continuation, which leaves the branch
        ahead = lookahead_pairs(problem, start.nodes) - pairs
        if ahead:
            raw_a, pairs_a, clean_a, tt = _rounds(backend, problem, direct_options, start, pairs | ahead, history,
                                                  "lookahead", direct, cfg.CONTACT.warm_round_iter if capped else None,
                                                  resto)
            totals += np.asarray(tt, dtype=float)
            if clean_a:
                raw, pairs, clean = raw_a, pairs_a, clean_a
    if not clean and ramp:
        raw_c, pairs_c, clean_c, tt = _cached_continuation(backend, problem, options, history)
        totals += tt
        if clean_c or raw.status not in (Status.SOLVED, Status.INACCURATE):
            raw, pairs, clean = raw_c, pairs_c, clean_c
        if start is not None:
            raw = raw.with_(evidence=raw.evidence.replace(contact_continuation=(
                "the warm start did not lead to a non-crossing state; the pressure was ramped from 0, so the "
                "result may lie on a different branch than the warm start")))
    if not clean and raw.status in (Status.SOLVED, Status.INACCURATE):
        raw = raw.with_(status=Status.ITERATION_LIMIT,
                        message=(f"self-contact loop still found crossings or unconstrained close pairs after "
                                 f"{cfg.CONTACT.max_rounds} rounds (cfg.CONTACT.max_rounds)"
                                 + (" and the pressure continuation" if ramp else "")
                                 + "; try a warm start from a nearby self-contact state (a sweep)"
                                 + (", restart=True" if can_ramp and not ramp else "") + " or more segments"))
    evidence = raw.evidence.replace(contact_history=tuple(history))
    warm_out = raw.warm.replace(contact_pairs=pairs_array(pairs) if raw.warm.contact_pairs is None
                                else raw.warm.contact_pairs,
                                non_crossing=bool(clean))  # lets the next warm start skip its crossing test
    return raw.with_(iterations=int(totals[0]), solve_time=float(totals[1]), setup_time=float(totals[2]),
                     contact_rounds=len(history), evidence=evidence, warm=warm_out)
