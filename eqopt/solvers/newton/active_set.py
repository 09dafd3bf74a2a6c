"""The active-set loop: Newton on an active set, corrected until every sign condition holds.

:func:`solve_constraints` is THE Newton front end: damped Newton
(:func:`~.iteration.iterate`) on the active rows of a
:class:`~eqopt.constraints.ConstraintSet`.  :func:`active_set_loop` wraps it:
after each converged solve, rows with a negative multiplier leave the active
set (:class:`~.iteration.DropRule`) and violated inactive rows join it
(:class:`~.iteration.SignTest`), until none is left, the active set repeats
(a cycle) or ``max_rounds`` is reached.  Both the polish (and the SOCP warm
start) and the equations back-end run this loop, with the settings of
:data:`~.iteration.POLISH` and :data:`~.iteration.EQUATIONS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ... import tolerances as tol
from .. import settings as cfg
from ...constraints import ConstraintSet, RowKind
from .iteration import DropRule, NewtonOptions, NewtonRun, SignTest, iterate
from .system import ActiveSystem

__all__ = ["NewtonOutcome", "NewtonResult", "solve_constraints", "active_set_loop", "solve_active_set"]


@dataclass
class NewtonOutcome:
    """Result of :func:`active_set_loop`: the last state (multipliers (M,) in ``cons`` order, zero on
    inactive rows) and how the loop ended; ``newton_failed`` when the last Newton solve did not converge."""

    nodes: np.ndarray
    lam: np.ndarray
    active: np.ndarray
    converged: bool
    iterations: int
    rounds: int
    residual: float
    message: str = ""
    newton_failed: bool = False


@dataclass(frozen=True, eq=False)
class NewtonResult:
    """A Newton state in rows (scaled units).

    ``tension`` (N,) is zero on slack links; ``contact_forces`` (K, 3) rows
    (i, j, force); ``obstacle_forces`` (M, 3) rows (node, obstacle index, force);
    ``residual`` is the final max-norm of the scaled residual.
    """

    nodes: np.ndarray
    tension: np.ndarray
    contact_forces: np.ndarray
    obstacle_forces: np.ndarray
    converged: bool
    iterations: int
    residual: float
    message: str
    #: (K, 3) rows (user block, row within it, multiplier) of the active user rows
    row_forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    @staticmethod
    def from_rows(cons: ConstraintSet, nodes, lam, active, converged, iterations, residual, message):
        N = cons.N
        T = np.where(active[:N], lam[:N], 0.0)
        if cons.size == N:
            return NewtonResult(nodes, T, np.zeros((0, 3)), np.zeros((0, 3)), converged, iterations, residual, message)
        blocks = []
        for lo, hi in ((cons.pair_start, cons.pair_stop), (N, cons.pair_start)):   # pairs, obstacle rows
            rows = lo + np.flatnonzero(active[lo:hi])
            blocks.append(np.column_stack([cons.a[rows], cons.b[rows], lam[rows]]).astype(float).reshape(-1, 3))
        return NewtonResult(nodes, T, blocks[0], blocks[1], converged, iterations, residual, message,
                            cons.user_forces(lam, active))


def solve_constraints(problem, cons: ConstraintSet, nodes: np.ndarray, lam: np.ndarray, active: np.ndarray,
                      options: NewtonOptions) -> tuple[np.ndarray, np.ndarray, NewtonRun]:
    """Damped Newton on the active rows of ``cons`` (multipliers ``lam`` (M,) in ``cons`` order).

    Returns the nodes, the multipliers (M,) (zero on inactive rows) and the run
    (converged, iterations, residual = max-norm of the scaled residual, message).
    """
    sysm = ActiveSystem(problem, cons, active)
    run = iterate(sysm, sysm.pack(nodes, np.asarray(lam, dtype=float)[sysm.rows]), options)
    lam_out = np.zeros(cons.size)
    lam_out[sysm.rows] = sysm.multipliers(run.z)
    return sysm.unpack(run.z)[0], lam_out, run


def _sign_errors(problem, cons: ConstraintSet, r, lam, active, options: NewtonOptions, scale):
    """(negative active rows, violated inactive rows, names of what broke) under ``options.sign_test``."""
    N, l = problem.N, problem.l
    viol = np.zeros(cons.size, dtype=bool)
    if options.sign_test is SignTest.SOLVER:
        neg = active & (lam < -cfg.EQUATIONS.multiplier_rtol * scale)
        viol = ~active & (cons.values(r) < -cfg.EQUATIONS.violation_rtol * l)
        return neg, viol, []
    t_ref = max(float(np.max(np.abs(lam[:N]), initial=0.0)), l)  # lam is zero on inactive rows
    neg = active & (lam < -tol.CHECK_TENSION_RTOL * t_ref)
    d = np.diff(r[:N + 1], axis=0)      # (free points follow the N + 1 nodes)
    viol[:N] = ~active[:N] & (np.hypot(d[:, 0], d[:, 1]) > l * (1.0 + tol.CHECK_STRETCH_RTOL))
    for k, ob in enumerate(cons.obstacles):
        sl = slice(N + k * (N - 1), N + (k + 1) * (N - 1))
        viol[sl] = ~active[sl] & (ob.signed_distance(r[1:N]) < -tol.CHECK_PENETRATION_RTOL * l)
    if cons.size > cons.pair_stop:   # user rows: violated beyond the check's limit
        user = slice(cons.pair_stop, cons.size)
        viol[user] = ~active[user] & (cons.values(r)[user] < -tol.CHECK_PENETRATION_RTOL * l)
    if not (neg.any() or viol.any()):
        return neg, viol, []
    link = np.zeros(cons.size, dtype=bool)
    link[:N] = True
    is_ob = cons.kind == RowKind.OBSTACLE
    names = [name for name, hit in (("negative_contact", neg & (cons.kind == RowKind.PAIR)),
                                    ("negative_obstacle", neg & is_ob), ("negative_tension", neg & link),
                                    ("negative_row", neg & (cons.kind == RowKind.USER)),
                                    ("row_violated", viol & (cons.kind == RowKind.USER)),
                                    ("penetration", viol & is_ob), ("stretched_slack", viol & link))
             if np.any(hit)]
    return neg, viol, sorted(names)


def _drop(cons: ConstraintSet, lam, neg, rule: DropRule, active) -> np.ndarray:
    if rule is DropRule.ALL:
        return _past_touchdown(cons, lam, neg, active)
    drop = np.zeros_like(neg)
    nl = neg.copy()
    nl[cons.N:] = False
    if np.any(nl):
        worst = float(np.min(lam[nl]))
        drop |= nl & (lam <= 0.5 * worst)
    no = neg & ~nl
    no[:cons.N] = False
    if np.any(no):
        drop[np.flatnonzero(no)[np.argmin(lam[no])]] = True
    return _past_touchdown(cons, lam, drop, active)


def _past_touchdown(cons: ConstraintSet, lam, drop, active) -> np.ndarray:
    """``drop`` with, at every dropped obstacle row that ends a contact run, the run's nodes the end's pull
    puts past the touchdown.  On a run each node carries its share ``f_in`` of the pressing load (its inner
    neighbour's force); a run continued k nodes past the touchdown has its end node pull the free string down
    by about the load of the missing free length, k shares (measured on the seabed line at N = 1e5: -4.46,
    -3.46, ..., -0.46 nodal loads as the run gave up one node per round), so the end and the next
    ``floor(-f_end / f_in)`` nodes leave at once.  The sign tests of the next round still decide: a node
    dropped too many penetrates and is added back."""
    N, stop = cons.N, cons.pair_start
    ends = np.flatnonzero(drop[N:stop]) + N
    if not ends.size:
        return drop
    drop = drop.copy()
    for row in ends:
        first = N + (row - N) // (N - 1) * (N - 1)        # the rows of this obstacle: first ... first + N - 2
        last = first + N - 2
        for step in (1, -1):                               # the run continues towards row + step
            inner, outer = row + step, row - step
            if not first <= inner <= last or not active[inner] or (first <= outer <= last and active[outer]):
                continue
            if not lam[inner] > 0.0 or not lam[row] < 0.0:
                continue
            extra = int(min(-lam[row] // lam[inner], N))
            at = inner
            # walk inwards, keeping the run's other end (a node whose next one is inactive stays)
            while extra > 0 and first <= at + step <= last and active[at] and active[at + step] \
                    and not drop[at]:
                drop[at] = True
                at += step
                extra -= 1
    return drop


#: a contact run rolls onto the row past its other end only when that row's gap is below this many link lengths
#: (the string wrapping round a node at the contact distance: the next node past the run is less than one link
#: further out; measured on the main job's curl unrolling over its support at h/g = 0.76: gaps 0.03 - 0.66 l)
ROLL_GAP_LINKS = 1.0


def _rolled(problem, cons: ConstraintSet, r, back, active) -> tuple[np.ndarray, np.ndarray]:
    """(pair rows to activate, rows of ``back`` handled by them): a contact rolling over a node.

    At a node ``i`` touched by a run of pairs ``(i, k), (i, k+1), ..., (i, m)`` (the string wrapping round it at
    the contact distance: a curled end rolling over its support) the run's end ``(i, k)`` pulls when the string
    rolls on.  Released alone, Newton puts node ``k`` through node ``i`` (0.2 - 0.3 l on the main job's landing at
    h/g = 0.76), re-adding it makes the loop cycle, and the step's active set (IPOPT's answer) is the run shifted
    by one node, ``(i, k+1) ... (i, m+1)``.  So a released pair row that penetrates again (``back``: released in
    an earlier round, violated now) stays released when the run it ended can roll on instead: the row past the
    run's other end joins, if it is in ``cons``, inactive and within :data:`ROLL_GAP_LINKS` link lengths (as
    :func:`_past_touchdown` moves an obstacle run's end).  The sign tests of the next round still decide."""
    s, stop = cons.pair_start, cons.pair_stop
    roll = np.zeros(cons.size, dtype=bool)
    handled = np.zeros(cons.size, dtype=bool)
    rows = s + np.flatnonzero(back[s:stop])
    if not rows.size:
        return roll, handled
    gap = cons.values(r)

    def row_of(pair):
        lo, hi = min(pair), max(pair)
        return cons.pair_rows(np.array([[lo, hi]]))[0] if lo >= 0 and hi <= cons.N and hi - lo >= 2 else -1

    for row in rows:
        a, b = int(cons.a[row]), int(cons.b[row])
        for fixed, moving in ((a, b), (b, a)):    # the run along the other node, the one node held
            for step in (1, -1):
                m, k = moving + step, row_of((fixed, moving + step))
                while k >= 0 and active[k]:
                    m += step
                    k = row_of((fixed, m))
                if m == moving + step or k < 0 or roll[k] or gap[k] >= ROLL_GAP_LINKS * problem.l:
                    continue
                roll[k] = handled[row] = True
    return roll, handled


def active_set_loop(problem, cons: ConstraintSet, r0: np.ndarray, lam0: np.ndarray, active0: np.ndarray,
                    options: NewtonOptions, *, multiplier_scale: float | None = None) -> NewtonOutcome:
    """Newton on ``active0`` with active-set corrections (see the module docstring).

    ``multiplier_scale`` (a nodal load) is required by :attr:`SignTest.SOLVER`.  With
    ``options.restart`` every round starts from ``r0`` and ``lam0``, else from the last state.
    """
    if options.sign_test is SignTest.SOLVER and multiplier_scale is None and not options.sign_free:
        raise ValueError("active_set_loop: SignTest.SOLVER needs multiplier_scale (a nodal load)")
    r0 = np.array(r0, dtype=float)
    lam0 = np.array(lam0, dtype=float)
    active = np.array(active0, dtype=bool)
    if options.sign_free:
        active[:problem.N] = True
    if cons.bilateral is not None:   # equalities are always active
        active |= cons.bilateral
    r, lam = r0, np.where(active, lam0, 0.0)
    total, seen, broke, resid = 0, set(), [], np.inf
    released, rolled = np.zeros(cons.size, dtype=bool), False
    for rnd in range(1, options.max_rounds + 1):
        # a rolled round starts afresh too: the last state has the released node through the one it rolls over,
        # and Newton from there stagnated (residual 0.1 - 0.5 in 8 steps, main job at h/g = 0.76)
        start_r, start_lam = (r0, lam0) if options.restart or rolled else (r, lam)
        r, lam, run = solve_constraints(problem, cons, start_r, start_lam, active, options)
        total += run.iterations
        resid = run.residual
        if not run.converged:
            return NewtonOutcome(r, lam, active, False, total, rnd, resid, run.message, newton_failed=True)
        if options.sign_free:
            return NewtonOutcome(r, lam, active, True, total, rnd, resid, "converged (sign-free)")
        neg, viol, broke = _sign_errors(problem, cons, r, lam, active, options, multiplier_scale)
        if cons.bilateral is not None:   # an equality's multiplier has either sign
            neg &= ~cons.bilateral
        if not np.any(neg) and not np.any(viol):
            if options.clip:
                lam = np.where(active, np.maximum(lam, 0.0), 0.0)
            return NewtonOutcome(r, lam, active, True, total, rnd, resid, "converged")
        key = np.packbits(active).tobytes()
        what = f" (Newton state broke {', '.join(broke)})" if broke else ""
        if key in seen:
            return NewtonOutcome(r, lam, active, False, total, rnd, resid, "active set cycles" + what)
        seen.add(key)
        active = active.copy()
        # a released contact that penetrates again: its run rolls on instead (_rolled)
        roll, handled = _rolled(problem, cons, r, viol & released, active)
        viol &= ~handled
        rolled = bool(roll.any())
        drop = _drop(cons, lam, neg, options.drop_rule, active)
        active[drop] = False
        lam[drop] = 0.0
        released |= drop
        active[viol | roll] = True
    what = f" (Newton state broke {', '.join(broke)})" if broke else ""
    return NewtonOutcome(r, lam, active, False, total, options.max_rounds, resid, "active-set round limit" + what)


def solve_active_set(problem, nodes: np.ndarray, tension: np.ndarray, *, taut=None, contact_pairs=None,
                     contact_forces=None, obstacle_active=None, obstacle_forces=None,
                     tol: float = cfg.NEWTON.tol, max_iter: int = cfg.NEWTON.max_iter) -> NewtonResult:
    """:func:`solve_constraints` with the active set given as rows: a convenience adapter.

    ``taut`` : boolean mask (N,) or index array of taut links (default all);
    ``contact_pairs`` (K, 2) with ``contact_forces`` (K,) and ``obstacle_active`` (M, 2) rows
    (node, obstacle index) with ``obstacle_forces`` (M,) are held active, starting from those forces.
    """
    N = problem.N
    pairs = np.zeros((0, 2), int) if contact_pairs is None else np.asarray(contact_pairs, int).reshape(-1, 2)
    cons = ConstraintSet.build(problem, pairs)
    active, lam = rows_state(cons, tension, taut, pairs, contact_forces, obstacle_active, obstacle_forces)
    r, lam, run = solve_constraints(problem, cons, np.array(nodes, dtype=float).reshape(N + 1, 2), lam, active,
                                    replace(NewtonOptions(), tol=tol, max_iter=max_iter))
    return NewtonResult.from_rows(cons, r, lam, active, run.converged, run.iterations, run.residual, run.message)


def rows_state(cons: ConstraintSet, tension, taut=None, pairs=None, pair_forces=None, obstacle_rows=None,
               obstacle_forces=None, user_rows=None) -> tuple[np.ndarray, np.ndarray]:
    """(active mask, multipliers) of ``cons`` from taut links, pairs and (node, obstacle) rows with forces, and
    ``user_rows`` (K, 3) (user block, row, multiplier)."""
    N = cons.N
    active = np.zeros(cons.size, dtype=bool)
    lam = np.zeros(cons.size)
    lam[:N] = np.asarray(tension, dtype=float).reshape(N)
    if taut is None:
        active[:N] = True
    else:
        taut = np.asarray(taut)
        active[:N] = taut.astype(bool) if taut.dtype == bool else np.isin(np.arange(N), taut)
    if pairs is not None and len(pairs):
        idx = cons.pair_rows(pairs)
        f = np.zeros(len(idx)) if pair_forces is None else np.asarray(pair_forces, dtype=float).ravel()
        ok = idx >= 0
        active[idx[ok]] = True
        lam[idx[ok]] = f[ok]
    if obstacle_rows is not None and len(obstacle_rows):
        o = np.asarray(obstacle_rows, dtype=int).reshape(-1, 2)
        f = np.zeros(len(o)) if obstacle_forces is None else np.asarray(obstacle_forces, dtype=float).ravel()
        ok = (o[:, 0] >= 1) & (o[:, 0] <= N - 1)   # supports carry no obstacle row
        idx = cons.obstacle_row(o[ok, 0], o[ok, 1])
        active[idx] = True
        lam[idx] = f[ok]
    if user_rows is not None and len(user_rows):
        u = np.asarray(user_rows, dtype=float).reshape(-1, 3)
        idx = cons.user_row(u[:, 0].astype(int), u[:, 1].astype(int))
        active[idx] = True
        lam[idx] = u[:, 2]
    return active, lam
