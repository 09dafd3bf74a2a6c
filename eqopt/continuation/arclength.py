"""Pseudo-arclength continuation of discrete equilibria in one parameter: :func:`trace`.

``trace(scene, "h", start, stop)`` follows one branch of equilibria of ``scene_at(scene, "h", lam)``
(a load ratio against gravity, or "L" for L/x0) from ``lam = start`` towards ``stop`` - through folds,
where a sweep can only jump - with the unknowns ``u = (z, lam)``: the interior nodes and active
multipliers of :class:`~eqopt.solvers.newton.ActiveSystem` and the parameter (see
:mod:`eqopt.continuation.bordered` for the equations and the fixed units).

* Predictor: ``u + ds t``, ``t`` the unit tangent (null vector of ``[J | dR/dlam]``, weighted norm).
* Corrector: the project's damped Newton (:func:`~eqopt.solvers.newton.iterate`) on the active-set
  equations bordered by the pseudo-arclength equation.
* Step length: halved on a failed corrector or a tangent turning by more than :data:`MAX_TURN`; grown
  by :data:`GROWTH` after an easy corrector, up to ``ds_max``.
* Special points, located by root finding on the arclength between two points: folds (the parameter
  component of the tangent changes sign) and branch points (the sign of the bordered determinant
  changes without a fold) by :class:`~eqopt.continuation.locate.StepLocator` (regula falsi on smooth
  test functions, correctors started from interpolated states), active-set events
  (:mod:`eqopt.continuation.events`: a tension or contact force of an active row goes negative: the
  row is dropped; an inactive link, obstacle or self-contact row is violated: it is added).  An event
  cuts the step (folds and branch points are looked for before it); the state is re-solved on the new active
  set and continues in the sense the toggled row's sign condition admits (a corner when that turns it back).
* Self-contact: the pairs :mod:`eqopt.solvers.contact` would constrain are inactive rows at every point
  (:func:`~eqopt.continuation.events.candidate_pairs`): a pair reaching the contact distance is an event.
* Every point is assembled into an :class:`~eqopt.result.Equilibrium` the way :func:`eqopt.solve`
  does (independent check, kinks, regime) and its stability taken from :mod:`eqopt.stability`.

With ``self_contact=False`` a state that crosses itself is flagged ``self_intersecting`` and fails the
independent check (``check_ok`` False): such members are followed, e.g. to locate the folds of the
smooth family (the continuum arch fold is defined the same way).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .. import tolerances as tol
from ..result import Equilibrium, Status
from ..constraints.validation import SceneError
from ..scene import Scene
from ..solvers.base import RawSolution
from ..solvers.newton import NewtonOptions, NewtonResult, iterate, solve_constraints
from .bordered import Bordered, Family, null_tangent, null_vector, tangent, weights
from .events import (CORNER, candidate_pairs, closed_loop, contact_multipliers, group_label, locate_from_zero,
                     retraces, row_slope, row_values, simultaneous_rows, state_of)
from .locate import StepLocator, bracket_root as _locate
from .branches import BRANCH_POINT, EVENT, FOLD, PointRow, SpecialPoint, TracePoint, TraceResult
from .trace_files import closes_trace_folders
from .sweeps import PARAMETERS

__all__ = ["trace", "TraceResult", "MAX_TURN", "GROWTH"]

#: largest angle (rad) between consecutive unit tangents before the step is halved: keeps the predictor
#: inside Newton's basin and makes two sign changes of a test function in one step unlikely
MAX_TURN = 0.3
#: step growth after a corrector of at most EASY_ITERATIONS Newton steps
GROWTH = 1.5
EASY_ITERATIONS = 3
#: corrector iteration limit (a good predictor converges in 2-4)
CORRECTOR_MAX_ITER = 15
#: ds_min = ds * MIN_STEP_FACTOR unless given
MIN_STEP_FACTOR = 1e-4

#: a step whose tangent's parameter component is below this at one of its ends runs along a family of
#: equilibria at one parameter value (a degenerate state, e.g. g - p's zero-tension legs; |t_lam| ~ 1e-13
#: there): sign changes of the fold / branch-point tests are round-off, nothing is located.  A true fold or
#: branch point has |t_lam| of the order of the step at both ends of the step crossing it.
FAMILY_TANGENT_FLOOR = 1e-9
#: floor of a located point's reported accuracy: the parameter's own round-off
_ROUNDOFF = 4 * np.finfo(float).eps
#: the corrector: the Newton core's default tolerance (and round-off floor), a short iteration limit
_CORRECTOR = NewtonOptions(max_iter=CORRECTOR_MAX_ITER)


def _validate(scene, parameter, start, stop, ds, ds_max, max_points):
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt.Scene, got {type(scene).__name__}")
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {sorted(PARAMETERS)}, got {parameter!r}")
    for name, v in (("start", start), ("stop", stop)):
        if not isinstance(v, (int, float, np.floating, np.integer)) or not np.isfinite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    if start == stop:
        raise ValueError(f"start and stop must differ, got {start!r} twice")
    if not (np.isfinite(ds) and ds > 0):
        raise ValueError(f"ds must be a positive number, got {ds!r}")
    if ds_max is not None and not (np.isfinite(ds_max) and ds_max >= ds):
        raise ValueError(f"ds_max must be >= ds, got {ds_max!r}")
    if int(max_points) < 2:
        raise ValueError(f"max_points must be >= 2, got {max_points!r}")
    if parameter == "L" and min(start, stop) * scene.x0 <= scene.chord:
        raise ValueError(f"L/x0 must stay above the chord ratio {scene.chord / scene.x0:g}, got {min(start, stop)!r}")


class _Tracer:
    """State of one trace (the loop of :func:`trace`, split into steps)."""

    def __init__(self, scene, parameter, stability):
        self.scene, self.parameter, self.stability = scene, parameter, stability
        self.fam = Family(scene, parameter)
        self.x0, self.q = scene.x0, self.fam.q
        #: self-contact rows are grown along the branch (eqopt.continuation.selfcontact)
        self.contact = bool(scene.self_contact)

    def tag(self, special: list) -> None:
        """Attach the current self-contact pairs to the last special point (its state's rows refer to them)."""
        if self.contact and special and special[-1].pairs is None:
            special[-1] = replace(special[-1], pairs=self.fam.pairs.copy())

    def grow(self, u, active) -> np.ndarray:
        """Add the candidate self-contact pairs of state ``u`` as inactive rows; ``active`` on the new rows."""
        if not self.contact:
            return active
        prob = self.fam.at(u[-1])[0]
        new = candidate_pairs(prob, self.full_multipliers(u, active)[0], self.fam.pairs)
        if len(new):
            self.fam, active = self.fam.with_pairs(new, active)
        return active

    # ---- states -------------------------------------------------------
    def initial(self, start, initial) -> tuple[np.ndarray, np.ndarray, str]:
        """(u, active, message) of the first point, Newton-corrected at fixed ``start``."""
        if initial is None:
            from .sweeps import scene_at
            from ..solve import solve
            initial = solve(scene_at(self.scene, self.parameter, start), verify=False)   # the N-link start
            if not initial.success:
                raise RuntimeError(f"trace: no equilibrium at {self.parameter} = {start} to start from "
                                   f"({initial.status.value}: {initial.message}); pass initial=")
        start_eq = initial if isinstance(initial, Equilibrium) else None
        if start_eq is not None:
            nodes = np.asarray(initial.nodes, float) / self.x0
            T = np.asarray(initial.tension, float) / (self.q * self.x0)
            if self.contact and initial.contacts:   # start on a self-contact branch: its pairs are active rows
                self.fam = Family(self.scene, self.parameter, np.array([(c.i, c.j) for c in initial.contacts]))
        prob, cons = self.fam.at(start)
        N = prob.N
        if start_eq is None:
            nodes = np.asarray(initial, float)
            if nodes.shape != (N + 1, 2):
                raise ValueError(f"initial must be an Equilibrium or nodes of shape {(N + 1, 2)}, got {nodes.shape}")
            nodes = nodes / self.x0
            T = np.full(N, prob.l)
        active = np.zeros(cons.size, dtype=bool)   # taut links (a slack one is shorter than l by SLACK_RTOL)
        active[:N] = np.hypot(*np.diff(nodes, axis=0).T) >= prob.l * (1 - tol.SLACK_RTOL)
        lam = np.zeros(cons.size)
        lam[:N] = T
        if start_eq is not None:   # its contacts (pairs, obstacle nodes) are active rows with their forces: else a
            # start touching an obstacle reads as a penetration
            rows, vals = contact_multipliers(cons, start_eq, self.q * self.x0, pairs=self.contact)
            active[rows], lam[rows] = True, vals
        r, lam, run = solve_constraints(prob, cons, nodes, lam, active, _CORRECTOR)
        if not run.converged:
            raise RuntimeError(f"trace: the initial state does not converge at {self.parameter} = {start}: "
                               f"{run.message}")
        sysm = self.fam.system(start, active)
        return np.append(sysm.pack(r, lam[sysm.rows]), float(start)), active, run.message

    def correct(self, u, t, w, active, s):
        """The branch point at arclength ``s`` from ``u`` along ``t``: (u_s, t_s, det sign, iterations) or None."""
        pred = u + s * t
        try:
            run = iterate(Bordered(self.fam, active, pred, t, w), pred, _CORRECTOR)
        except SceneError:   # an iterate's parameter left the scenes that exist (e.g. L below the chord)
            return None
        if not run.converged:
            return None
        try:
            t_s, sign = tangent(self.fam, active, run.z, t, w)
        except RuntimeError:
            return None
        return run.z, t_s, sign, run.iterations

    def full_multipliers(self, u, active) -> tuple[np.ndarray, np.ndarray]:
        """(nodes (N+1, 2) scaled, multipliers (M,) in constraint-set order) of a state."""
        return state_of(self.fam, u, active)

    def row_values(self, u, active, margin: bool = True) -> np.ndarray:
        """The rows' sign quantities (:func:`eqopt.continuation.events.row_values`)."""
        return row_values(self.fam, u, active, margin)

    def switch(self, u, active, rows):
        """Toggle ``rows`` (one event, or several at once) and re-solve at fixed parameter: (u, active) or None."""
        prob, cons = self.fam.at(u[-1])
        nodes, lam = self.full_multipliers(u, active)
        new = active.copy()
        new[rows] = ~new[rows]
        lam[rows] = 0.0
        r, lam, run = solve_constraints(prob, cons, nodes, lam, new, _CORRECTOR)
        if not run.converged:
            return None
        sysm = self.fam.system(u[-1], new)
        return np.append(sysm.pack(r, lam[sysm.rows]), u[-1]), new

    # ---- records ------------------------------------------------------
    def record(self, index, s, u, t, sign, active, iterations) -> TracePoint:
        from ..pipeline.core import assemble
        from ..stability import assess_stability, neutral_threshold
        prob, cons = self.fam.at(u[-1])
        nodes, lam = self.full_multipliers(u, active)
        nr = NewtonResult.from_rows(cons, nodes, lam, active, True, iterations, 0.0, "")
        energy = prob.model.energy(nodes) if self.scene.load.is_conservative else None
        raw = RawSolution(nodes, nr.tension, Status.SOLVED, "trace", iterations, 0.0, "trace", energy=energy,
                          contacts=nr.contact_forces, obstacle_forces=nr.obstacle_forces)
        eq = assemble(prob, raw, "trace", "pseudo-arclength continuation", 0.0)
        st = assess_stability(eq) if self.stability else None
        if st is not None:
            eq = replace(eq, stability=st)
        ev = np.real(st.eigenvalues) if st is not None and st.eigenvalues.size else np.zeros(0)
        row = PointRow(index, float(s), float(u[-1]), eq.sag, eq.rise, np.nan if eq.energy is None else eq.energy,
                       eq.min_tension, st.verdict if st is not None else "unknown",
                       float(ev[0]) if ev.size else np.nan,
                       int(np.sum(ev < -neutral_threshold(max(np.max(np.abs(ev), initial=0), 1e-300), cons.N))),
                       eq.regime.value, bool(eq.residuals.ok), bool(eq.residuals.self_intersections),
                       int(np.sum(active[:cons.N])), len(eq.contacts), len(eq.obstacle_contacts), int(iterations),
                       float(t[-1]), int(sign))
        return TracePoint(row, eq.nodes, eq.tension, eq)

    def null_vector(self, u, t, active) -> np.ndarray:
        """Null vector of J (size of z) at a nearly singular state (:func:`~eqopt.continuation.bordered.null_vector`)."""
        return null_vector(self.fam, u, active, t[:-1])

    def mode(self, u, t, active, kind) -> np.ndarray:
        """Null vector of J at a special point as node displacements (N-1, 2), largest move 1."""
        nx = self.fam.system(u[-1], active).nx
        v = t[:nx] if kind == FOLD else self.null_vector(u, t, active)[:nx]
        m = v.reshape(-1, 2)
        return m / max(float(np.max(np.hypot(m[:, 0], m[:, 1]))), 1e-300)


def _switch_start(tr: _Tracer, bp: SpecialPoint, sense: float):
    """(u, t, active, sign) to leave a branch point along the other branch (see :func:`trace`)."""
    if not isinstance(bp, SpecialPoint) or bp.kind != BRANCH_POINT or bp.state is None:
        raise ValueError(f"branch_from must be a branch point of a trace, got {bp!r}")
    if sense not in (1, -1, 1.0, -1.0):
        raise ValueError(f"sense must be +1 or -1, got {sense!r}")
    u, t_p, active = (np.array(x) for x in bp.state)
    if bp.pairs is not None:   # the self-contact rows of the traced branch at the point
        tr.fam = Family(tr.scene, tr.parameter, bp.pairs)
    if active.size != tr.fam.at(u[-1])[1].size:
        raise ValueError("branch_from: the branch point's state has self-contact rows whose pairs it does not "
                         "store (a branch point of a resumed trace): switching there is not supported")
    w = weights(u.size)
    phi = np.append(tr.null_vector(u, t_p, active), 0.0)
    phi -= np.dot(w * t_p, phi) * t_p
    phi *= float(sense) / np.sqrt(np.sum(w * phi * phi))
    return u, phi, active, 0


@closes_trace_folders
def trace(scene: Scene, parameter: str, start: float, stop: float, *, ds: float = 0.02,
          ds_max: float | None = None, ds_min: float | None = None, max_points: int = 500, initial=None,
          stability: bool = True, locate: bool = True, signs: bool = True,
          max_folds: int | None = None, branch_from: SpecialPoint | None = None, sense: float = 1.0, out=None,
          resume: bool = False, progress: bool = False) -> TraceResult:
    """Follow one branch of equilibria from ``start`` towards ``stop`` (see the module docstring).

    ``initial``: an Equilibrium or nodes (N+1, 2) near the branch at ``start`` (default: ``solve`` there);
    ``ds``: first arclength step (weighted norm: the parameter counts 1, the whole state 1); ``ds_max``
    (default 5 ds), ``ds_min`` (default ds * MIN_STEP_FACTOR); ``max_points`` points at most;
    ``locate``: locate folds / branch points / events (else only flag them by the step that crossed);
    ``signs``: act on the sign conditions (active-set events); ``signs=False`` follows the equations of
    the starting active set whatever the multipliers' signs (compressive states fail the check: ``check_ok``).
    ``branch_from``: a branch point of an earlier trace of the same scene and parameter: start there and
    follow the OTHER branch (predictor along the null vector of J, orthogonalised against the traced
    branch's tangent, in the sense ``sense`` = +1 or -1); ``start`` / ``stop`` then only bound the range.
    ``max_folds``: end the trace (status "folds") after this many located folds (None: no limit).
    ``out``: a folder each point is appended to (:mod:`eqopt.continuation.trace_files`: a save's cost does
    not grow with the trace; a folder holding a trace is refused unless ``resume``); ``resume=True``
    continues the trace stored there (same scene, parameter, start and stop) from its last point, or
    returns it if it had ended.
    The trace ends at ``stop``, where the branch leaves [start, stop], at ``max_points`` or when
    the step falls below ``ds_min`` (``status`` says which).
    """
    _validate(scene, parameter, start, stop, ds, ds_max, max_points)
    ds_max = 5 * ds if ds_max is None else ds_max
    ds_min = ds * MIN_STEP_FACTOR if ds_min is None else ds_min
    if resume and out is None:
        raise ValueError("resume: needs out= (the folder of the trace to continue)")
    t0 = time.perf_counter()
    tr = _Tracer(scene, parameter, stability)
    lo, hi = min(start, stop), max(start, stop)
    writer = None
    if out is not None:
        from .trace_files import TraceWriter
        writer = TraceWriter(out, resume, scene, parameter, start, stop)
    s_total, h, status, message = 0.0, float(ds), "max points", f"{max_points} points reached"
    special: list[SpecialPoint] = []
    fresh = branch_from is not None  # no sign test on the first step away from a branch point
    if resume:
        points, special, st = writer.load()
        if bool(st["done"]):
            return TraceResult(scene, parameter, float(start), float(stop), tuple(points), tuple(special),
                               str(st["status"]), str(st["message"]), float(st["elapsed"]), str(out))
        u, t, active, sign = st["u"], st["t"], st["active"].astype(bool), int(st["sign"])
        tr.fam = Family(scene, parameter, st.get("pairs"))   # the self-contact rows the trace had grown
        if active.size != tr.fam.at(u[-1])[1].size:
            raise ValueError(f"resume: the stored state has {active.size} constraint rows, not "
                             f"{tr.fam.at(u[-1])[1].size}: a trace with self-contact rows needs its pairs stored")
        s_total, h, fresh = float(st["s"]), float(st["h"]), bool(st["fresh"])
        w = weights(u.size)
    elif branch_from is not None:
        u, t, active, sign = _switch_start(tr, branch_from, sense)
        w = weights(u.size)
        active = tr.grow(u, active)
    else:
        u, active, _msg = tr.initial(float(start), initial)
        active = tr.grow(u, active)
        if signs and np.any(tr.row_values(u, active) < 0):
            raise ValueError(f"initial: the state at {parameter} = {start:g} violates a sign condition (a compressed "
                             "link or a penetration); start elsewhere, or pass signs=False to follow its equations")
        w = weights(u.size)
        t_guess = np.zeros(u.size)
        t_guess[-1] = np.sign(stop - start)
        try:
            t_null = null_tangent(tr.fam, u, active, w)
            t, sign = tangent(tr.fam, active, u, t_guess if t_null is None else t_null, w)
            if t_null is not None:   # the bordered solution is round-off there: the null vector is the tangent
                t = t_null
        except RuntimeError as exc:  # e.g. a zero-tension chain with slack links: a family of dimension > 1
            raise ValueError(f"initial: the equilibrium curve through the state at {parameter} = {start:g} has no "
                             f"unique tangent ({exc}): the state lies on a family of more than one dimension at "
                             "fixed parameter (zero-tension links free to move); start from another state") from exc
    if not resume:
        points = [tr.record(0, 0.0, u, t, sign, active, 0)]
    bar = None

    def save(done):
        if writer is not None:
            writer.write(points, special, dict(u=u, t=t, active=active, sign=sign, s=s_total, h=h, fresh=fresh,
                                               done=done, status=status, message=message, pairs=tr.fam.pairs,
                                               elapsed=time.perf_counter() - t0), status if done else "running",
                         message if done else "", time.perf_counter() - t0)
    save(False)
    if progress:
        from ..progress import progress_bar
        bar = progress_bar(total=max_points, desc=f"trace {parameter}")

    def add_special(kind, uu, tt, s_at, width, detail=""):
        nodes = tr.full_multipliers(uu, active)[0] * tr.x0
        mode = tr.mode(uu, tt, active, kind) if kind in (FOLD, BRANCH_POINT) else None
        stab, tr.stability = tr.stability, False   # a special point stores no stability: skip the eigenvalues
        try:
            pt = tr.record(-1, s_at, uu, tt, 0, active, 0)
        finally:
            tr.stability = stab
        special.append(SpecialPoint(kind, float(uu[-1]), float(s_at), float(width), nodes, mode, detail,
                                    pt.row.sag, pt.row.rise, pt.row.check_ok, (uu.copy(), tt.copy(), active.copy())))

    visited = [(u.copy(), t.copy(), active.copy(), 0.0)]   # the traced points: state, tangent, active set, s
    while len(points) < max_points:
        if signs:   # the candidate pairs of the step's start (new after an event's re-solve)
            active = tr.grow(u, active)
        step = None
        while h >= ds_min:
            step = tr.correct(u, t, w, active, h)
            if step is not None and (np.dot(w * t, step[1]) >= np.cos(MAX_TURN) or h <= 2 * ds_min):
                break
            step, h = None, 0.5 * h
        if step is None:
            status, message = "step too small", f"the corrector failed down to ds_min = {ds_min:g} at " \
                                                f"{parameter} = {u[-1]:.8g}"
            break
        u1, t1, sign1, its = step
        first = fresh   # the first step away from a branch point: its parameter is extremal there (a
        if fresh:       # pitchfork's branch), not a fold of the branch, so no fold test on this step
            sign, fresh = sign1, False
        # ---- active-set events: the first row to change sign cuts the step at its located root ----
        if signs:   # new self-contact candidates at the step's end, as inactive rows (their gaps are tested)
            active = tr.grow(u1, active)
        vals = tr.row_values(u1, active) if signs else np.zeros(0)
        bad = np.flatnonzero(vals < 0)
        k = found_ev = h_full = group = None
        act_step = active   # the active set of this step (an event switches ``active`` at its end)
        if bad.size:
            v0 = tr.row_values(u, active)
            k = int(bad[np.argmin(vals[bad] / np.maximum(v0[bad] - vals[bad], 1e-300))])  # first to cross

            def f_ev(s):
                o = tr.correct(u, t, w, active, s)
                return None if o is None else (float(tr.row_values(o[0], active, False)[k]), o)
            r0, r1 = (float(tr.row_values(x, active, False)[k]) for x in (u, u1))
            found_ev = _locate(f_ev, 0.0, h, r0, r1) if r0 > 0 else \
                locate_from_zero(_locate, f_ev, row_slope(tr.fam, u, t, active, k), u, t, sign, h, r1)
            if found_ev is not None:
                s_e, o, _width = found_ev
                u1, t1, sign1, its = o
                h, h_full = s_e, h   # the next step starts from the uncut length (s_e may be ~0)
            # rows crossing at the same point (a symmetric scene's mirror rows): one event, toggled together,
            # so that round-off does not pick one of them (and with it one of two mirror branches)
            group = simultaneous_rows(tr.row_values(u1, active, False), bad, k)
        # ---- special points inside the (possibly cut) step ----
        loc = StepLocator(tr.fam, active, u, t, w, h, u1, _CORRECTOR)
        look = locate and min(abs(t[-1]), abs(t1[-1])) >= FAMILY_TANGENT_FLOOR   # not along a family
        if look and not first and t[-1] * t1[-1] < 0:
            found = loc.root(lambda z: (lambda o: None if o is None else o[0][-1])(loc.tangent(z)), t[-1], t1[-1])
            tf = None if found is None else loc.tangent(found[1])
            if tf is not None:
                s_f, z_f, _its, width = found
                add_special(FOLD, z_f, tf[0], s_total + s_f, max(abs(width * tf[0][-1]) + width ** 2,
                                                                  _ROUNDOFF * max(1.0, abs(z_f[-1]))),
                            "parameter turns back")
                tr.tag(special)
        elif look and sign1 != sign:
            test = loc.branch_test(u1)
            found = None if test is None else loc.root(*test)
            if found is None:   # the test function did not bracket it: bisect on the determinant's sign
                found = loc.sign_change(sign)
            if found is not None:
                s_b, z_b, _its, width = found
                # the bordered matrix is singular at a branch point: keep the regular tangent of the step's start
                add_special(BRANCH_POINT, z_b, t, s_total + s_b, max(width * abs(t[-1]),
                                                                     _ROUNDOFF * max(1.0, abs(z_b[-1]))),
                            "bordered determinant changes sign")
                tr.tag(special)
        if k is not None:
            what = group_label(tr.fam.at(u1[-1])[1], group, active)
            add_special(EVENT, u1, t1, s_total + h, 0.0 if found_ev is None else found_ev[2], what)
            tr.tag(special)
            if closed_loop(special, tr.x0):
                status, message = "closed loop", f"'{what}' at {parameter} = {u1[-1]:.8g} again: the branch closed"
                points.append(tr.record(len(points), s_total + h, u1, t1, sign1, active, its))
                break
            sw = tr.switch(u1, active, group)
            if sw is None:
                status, message = "event failed", f"re-solve after '{what}' at {parameter} = {u1[-1]:.8g} failed"
                break
            if np.any(tr.row_values(*sw)[group] < 0):
                # a toggled row is violated at once on the other side (a dropped link stretches, an added
                # row pulls): neither active set continues the branch, which ends at this non-smooth point
                status, message = "active-set end", (f"'{what}' at {parameter} = {u1[-1]:.8g}: the re-solved state "
                                                     "violates the same row, so neither active set continues "
                                                     "the branch (it ends at a zero-multiplier state)")
                points.append(tr.record(len(points), s_total + h, u1, t1, sign1, active, its))
                break
            nx = tr.fam.system(u1[-1], active).nx
            u1, active = sw
            w = weights(u1.size)
            guess = np.concatenate([t1[:nx], np.zeros(u1.size - nx - 1), t1[-1:]])   # sense of the old tangent ...
            t_in = t1[-1]
            try:
                t1, sign1 = tangent(tr.fam, active, u1, guess, w)
            except RuntimeError:
                # e.g. the equal tensions of a grounded stretch vanishing together: after the switch the
                # state lies on a family at fixed parameter (slack links free to move), no unique tangent
                status, message = "no unique tangent", (f"'{what}' at {parameter} = {u1[-1]:.8g}: after the switch "
                                                        "the equilibria form a family at fixed parameter (the "
                                                        "Jacobian is singular), so no unique branch continues")
                points.append(tr.record(len(points), s_total + h, u1, t1, sign1, active, its))
                break
            if row_slope(tr.fam, u1, t1, active, k) < 0:
                # ... unless the toggled row's sign condition fails that way: the admissible continuation
                # on the new active set is the other sense (complementarity picks the branch's direction;
                # rows toggled together are mirror images of row k, with the same slope)
                t1, sign1 = -t1, -sign1
            if t1[-1] * t_in < 0:   # the parameter turns back at the event
                special[-1] = replace(special[-1], detail=special[-1].detail + CORNER)
            if retraces(visited, u1, active, t1, w):
                # back onto a stretch already traced, backwards (the g - w inverted catenary past T = 0 at its
                # supports, N = 50, cycled through three events at w/g = 2.5799 and retraced its whole path)
                status, message = "active-set end", (f"'{what}' at {parameter} = {u1[-1]:.8g}: the events here "
                                                     "lead back onto the branch already traced, backwards, so no "
                                                     "new branch continues (it ends at a zero-multiplier state)")
                points.append(tr.record(len(points), s_total + h, u1, t1, sign1, active, its))
                break
        s_total += h
        # ---- end of the range ----
        # a step's parameter change below FAMILY_TANGENT_FLOOR per unit arclength is round-off (a step along a
        # family at fixed parameter, started at the range's end): it does not leave the range
        slack = max(1e-12, FAMILY_TANGENT_FLOOR * h) * max(1.0, abs(u1[-1]))
        if not (lo - slack <= u1[-1] <= hi + slack):
            end = hi if u1[-1] > hi else lo
            found = _locate(lambda s: (lambda o: None if o is None else (o[0][-1] - end, o))(
                tr.correct(u, t, weights(u.size), act_step, s)), 0.0, h, u[-1] - end, u1[-1] - end)
            if found is not None:
                u1, t1, sign1, its = found[1]
                s_total += found[0] - h
                active = act_step   # the end lies before the step's event, if it had one
            points.append(tr.record(len(points), s_total, u1, t1, sign1, active, its))
            status = "stop" if end == stop else "left range"
            message = f"reached {parameter} = {end:g}" + ("" if end == stop else " (the branch turned back)")
            break
        points.append(tr.record(len(points), s_total, u1, t1, sign1, active, its))
        visited.append((u1.copy(), t1.copy(), active.copy(), s_total))
        if max_folds is not None and sum(sp_.kind == FOLD for sp_ in special) >= max_folds:
            status, message = "folds", f"{max_folds} fold(s) located"
            break
        if bar is not None:
            bar.update(1)
        u, t, sign = u1, t1, sign1
        h = h if h_full is None else h_full
        h = min(h * GROWTH, ds_max) if its <= EASY_ITERATIONS else h
        save(False)
    if bar is not None:
        bar.close()
    save(True)
    return TraceResult(scene, parameter, float(start), float(stop), tuple(points), tuple(special), status, message,
                       time.perf_counter() - t0, None if out is None else str(out))
