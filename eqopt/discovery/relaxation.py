"""Several relaxations of one scene at once: :func:`relax_many`, the batched form of :func:`.starts.relax`.

The starts of one discovery source (the contact seeds, a round's soft-mode moves, a round's random perturbations)
are independent bead runs of one scene.  :func:`relax_many` integrates them in lockstep
(:class:`~eqopt.dynamics.batch.BeadBatch`: one numpy call serves every run) and applies to each run exactly the
rules :func:`.starts.relax` applies to one (the bead model's settling rule with its check off saddles, the step
cap, the jam tests, the probe every :data:`~.starts.PROBE_INTERVAL` while the beads creep), at the same steps: a
run's trajectory, where it stops and why, are those of its own :func:`.starts.relax` to the last bit.  A run
that stops leaves the batch; the others go on.  Each run has its own probe (called in run order at a check).
With a ``memo`` (:mod:`.replay`) a batch whose runs are all remembered is replayed without bead steps, and the
runs of a batch that ran are remembered.

:func:`relax_jobs` is the same with a ``tail``: a run left alone in its batch (the others ended) for ``tail``
steps is *suspended* (:class:`Suspended`, at a step that is a multiple of the time step's adjustment period)
instead of stepped alone, and a later call takes it as one of its jobs and steps it on, to its end, together
with its new runs - a run alone costs a numpy call sequence a step (~27 us at N = 100), a run added to a batch ~3 us.  A
suspended run's trajectory, stop and reason are still those of its own :func:`.starts.relax`: where and with
whom it is stepped changes neither.  The memo replays a suspension too (the same step, the same probe calls in
the same order), so a replayed search suspends and resumes where the search it replays did.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics import BeadState, DynamicsOptions
from ..dynamics.batch import BeadBatch
from ..dynamics.model import REST_GROWTH_TOL, load_scale
from ..scene import Scene
from .replay import Recording, RelaxationMemo, replay, suspension_step
from .starts import (JAM_DT_FRACTION, JAM_FRACTION, JAM_STEPS, MAX_RELAX_STEPS, PROBE_INTERVAL, PROBE_START,
                     PROBE_VELOCITY, RELAX_TIME, Relaxed, diverged, jammed)

__all__ = ["relax_many", "relax_jobs", "Suspended"]


class _Run:
    """The run loop's bookkeeping of one relaxation (:meth:`BeadState.run`'s locals and the probe's clock)."""

    def __init__(self, index: int, start: np.ndarray, probe, key=None):
        self.index = index
        self.start = start
        self.probe = probe
        self.key = key           # its memo key (.replay), or None
        self.last_probe = PROBE_START - PROBE_INTERVAL
        self.quiet_since = None
        self.settled_at = None
        self.t_kick = -math.inf
        self.escapes = 0
        self.result: Relaxed | None = None
        self.held: BeadState | None = None   # the beads where the run was suspended
        self.fresh = True        # not suspended before (a run is suspended once at most)
        self.events: list = []   # (steps, time, nodes, tension) of each probe call (a recording's, .replay)


class Suspended:
    """A relaxation :func:`relax_jobs` stopped stepping at step ``steps`` (alone in its batch for ``tail`` steps):
    a job of a later :func:`relax_jobs` of the same scene, options and caps, which steps it on from there with
    the probe it started with.  ``state``: its beads (None where the suspension was replayed from ``recording``:
    a later call replays it on, or steps it again from its start without probe calls up to ``steps``)."""

    def __init__(self, run: _Run, steps: int, setting: tuple, state: BeadState | None,
                 recording: Recording | None = None):
        self.run, self.steps, self.setting, self.state, self.recording = run, steps, setting, state, recording

    @property
    def probe(self):
        return self.run.probe


def relax_many(scene: Scene, starts, *, max_time: float = RELAX_TIME, options: DynamicsOptions | None = None,
               probes=None, max_steps: int | None = None, memo: RelaxationMemo | None = None) -> list[Relaxed]:
    """:func:`.starts.relax` of every shape in ``starts`` (the beads at rest there), integrated together; one
    :class:`~.starts.Relaxed` per start, in order.  ``probes``: one probe (or None) per start, as
    :func:`.starts.relax`'s ``probe``.  ``memo``: replay the batch from its recordings where every run has
    one, else run it and record its runs (:mod:`.replay`)."""
    starts = [np.asarray(s, dtype=float) for s in starts]
    return relax_jobs(scene, starts, max_time=max_time, options=options, probes=probes, max_steps=max_steps,
                      memo=memo)


def relax_jobs(scene: Scene, jobs, *, max_time: float = RELAX_TIME, options: DynamicsOptions | None = None,
               probes=None, max_steps: int | None = None, memo: RelaxationMemo | None = None,
               tail: int | None = None) -> list:
    """:func:`relax_many` of ``jobs``: start shapes ((N+1, 2) arrays) and runs suspended by an earlier call
    (:class:`Suspended`, of this scene, options and caps; their entry of ``probes`` is not used: each keeps
    its own), stepped together.  ``tail``: a run alone in the batch for this many steps is suspended (None:
    never; a run suspended before is not suspended again: it ends in this batch); one
    :class:`~.starts.Relaxed` or :class:`Suspended` per job, in order."""
    opts = DynamicsOptions() if options is None else options
    jobs = [j if isinstance(j, Suspended) else np.asarray(j, dtype=float) for j in jobs]
    probes = [None] * len(jobs) if probes is None else list(probes)
    if len(probes) != len(jobs):
        raise ValueError(f"probes: one per start ({len(jobs)}), got {len(probes)}")
    if tail is not None and (isinstance(tail, bool) or not isinstance(tail, (int, np.integer)) or tail < 0):
        raise ValueError(f"tail: must be an integer >= 0 or None, got {tail!r}")
    if not jobs:
        return []
    cap = MAX_RELAX_STEPS if max_steps is None else max_steps
    setting = (scene, opts, float(max_time), cap)
    for j in jobs:
        if isinstance(j, Suspended) and not (j.setting[0] is scene and j.setting[1] is opts
                                             and j.setting[2:] == setting[2:]):
            raise ValueError("jobs: a suspended run goes on with the scene, options, max_time and max_steps it "
                             "started with")
    runs = []
    for k, (j, p) in enumerate(zip(jobs, probes)):
        if isinstance(j, Suspended):
            j.run.index, j.run.fresh = k, False
            runs.append(j.run)
        else:
            key = None if memo is None else memo.key(scene, opts, max_time, cap, j, p is not None, _rules())
            runs.append(_Run(k, j, p, key))
    align = math.lcm(opts.check_every, opts.dt_adjust_every)
    if memo is not None:
        recs = [(j.recording if isinstance(j, Suspended) and j.recording is not None else None)
                or memo.get(r.key) for j, r in zip(jobs, runs)]
        if all(r is not None for r in recs):
            joined = [j.steps if isinstance(j, Suspended) else 0 for j in jobs]
            out = replay(recs, [r.probe for r in runs], joined=joined, tail=tail, check=opts.check_every,
                         align=align)
            if out is not None:
                memo.hits += 1
                return [Suspended(r, o, setting, None, rec) if isinstance(o, int) else o
                        for r, o, rec in zip(runs, out, recs)]
            memo.stale += 1
        memo.misses += 1
    states = [_resumed(scene, opts, j, cap, max_time) if isinstance(j, Suspended) else BeadState(scene, opts, j)
              for j in jobs]
    _run(scene, opts, runs, states, cap, max_time, tail, align)
    out = []
    for r in runs:
        if r.held is not None:
            held, r.held = r.held, None
            out.append(Suspended(r, held.steps, setting, held))
            continue
        if memo is not None:
            end = None if r.result.stopped == "probe" and r.result.found is not None else r.result
            memo.put(r.key, Recording(tuple(r.events), end))
        out.append(r.result)
    return out


def _rules() -> tuple:
    """The run rules' constants a memo key holds (.replay)."""
    return (PROBE_INTERVAL, PROBE_START, PROBE_VELOCITY, JAM_STEPS, JAM_FRACTION, JAM_DT_FRACTION, REST_GROWTH_TOL)


def _resumed(scene, opts, job: Suspended, cap, max_time) -> BeadState:
    """The beads of a suspended run: its own, or (a suspension replayed) its start stepped again up to the step
    where it was suspended, with a probe that stops nothing (the replay had its probe stop nothing there); the
    probe points it passes are the recording's."""
    if job.state is not None:
        return job.state
    ghost = _Run(0, job.run.start, lambda X, T: None)
    _run(scene, opts, [ghost], [BeadState(scene, opts, job.run.start)], cap, max_time, None, 1, hold=job.steps)
    recorded = [e[0] for e in job.recording.events if e[0] <= job.steps]
    if ghost.held is None or [e[0] for e in ghost.events] != recorded:
        raise RuntimeError(f"a replayed suspension did not repeat: its run stepped again from its start did not "
                           f"reach step {job.steps} through its recorded probe points (the bead steps differ)")
    job.run.events = ghost.events
    for name in ("last_probe", "quiet_since", "settled_at", "t_kick", "escapes"):
        setattr(job.run, name, getattr(ghost, name))
    return ghost.held


def _run(scene, opts, runs: list[_Run], states: list[BeadState], cap, max_time, tail, align, hold=None) -> None:
    """The batch run of :func:`relax_jobs`: sets each run's ``result``, or its ``held`` beads where it is
    suspended (``tail``: alone for that many steps, at a step that is a multiple of ``align``; ``hold``: the one
    run at that step)."""
    q = load_scale(scene) * scene.x0
    batch = BeadBatch(states)
    t_end = max_time   # every run starts at t = 0
    live = list(runs)
    lone_since = None
    several = len(live) > 1
    while live:
        for _ in range(opts.check_every):
            batch.step()
        vmax = batch.max_velocity()
        for k, run in enumerate(live):
            if k in batch.blown:   # as starts.relax: a ValueError of finite, bounded beads is a bug, not a divergence
                message, X, t, steps = batch.blown[k]
                if not diverged(X * scene.x0, scene):
                    raise ValueError(message)
                run.result = Relaxed(run.start, False, t, steps, f"beads diverged: {message}")
                continue
            _check(scene, opts, batch, k, run, float(vmax[k]), cap, q, t_end)
        batch.blown = {}
        alive = [r.result is None for r in live]
        if not all(alive):
            batch.keep(alive)
            live = [r for r in live if r.result is None]
        if len(live) == 1:
            g = batch.steps_of(0)
            if hold is not None and g == hold:
                live[0].held = batch.sync(0)
                return
            if tail is not None and several and live[0].fresh:
                lone_since = g if lone_since is None else lone_since
                if g == suspension_step(lone_since, tail, align):
                    live[0].held = batch.sync(0)
                    return


def _check(scene, opts, batch: BeadBatch, k: int, run: _Run, vmax: float, cap: int, q: float, t_end: float):
    """One check of run ``k`` after a block of steps: :meth:`BeadState.run`'s check with :func:`.starts.relax`'s
    monitor, in their order; sets ``run.result`` when the run ends."""
    t, steps = float(batch.t[k]), batch.steps_of(k)
    if not math.isfinite(vmax):
        run.result = Relaxed(run.start, False, t, steps, f"bead model diverged at t = {t:.6g} (dt = "
                             f"{float(batch.dt[k]):.3g}); lower dt_safety or raise damping")
        return
    # the monitor (starts.relax's guard)
    if steps > cap:
        run.result = Relaxed(batch.nodes(k), False, t, steps, f"step cap {cap}")
        return
    if jammed(t, float(batch.dt[k]), steps, batch.s0.dt_stable):
        run.result = Relaxed(batch.nodes(k), False, t, steps, f"jammed: t = {t:.3g} after {steps} steps")
        return
    if run.probe is not None and t - run.last_probe >= PROBE_INTERVAL and vmax < PROBE_VELOCITY:
        run.last_probe = t
        X = batch.nodes(k)
        strain = np.hypot(*np.diff(X, axis=0).T) / scene.link_length - 1.0
        T = np.maximum(opts.axial_stiffness * strain, 0.0) * q
        run.events.append((steps, t, X.copy(), T.copy()))
        got = run.probe(X, T)
        if got is not None:
            run.result = Relaxed(X, False, t, steps, "probe", got)
            return
    # the settling rule (BeadState.run, stop_when_settled)
    if t >= opts.min_time and t - run.t_kick >= opts.min_time and vmax < opts.velocity_tol:
        run.quiet_since = t if run.quiet_since is None else run.quiet_since
        if t - run.quiet_since >= opts.settle_window and run.settled_at is None:
            state = batch.sync(k)
            rest = state._rest_growth() if opts.rest_check else None
            batch.load(k)   # the linearisation's force calls rebuilt the run's neighbour list where they went
            if rest is not None and rest[0] > REST_GROWTH_TOL:
                if run.escapes == opts.max_escapes:   # kicked off max_escapes times: resting on a saddle
                    run.result = Relaxed(batch.nodes(k), False, t, steps)
                    return
                run.escapes += 1
                state._kick(rest[1], rest[2])
                batch.load(k)
                run.t_kick, run.quiet_since = t, None
                return _end_of_time(batch, k, run, t_end)
            run.settled_at = t
            run.result = Relaxed(batch.nodes(k), True, t, steps)
            return
    else:
        run.quiet_since = None
        run.settled_at = None
    _end_of_time(batch, k, run, t_end)


def _end_of_time(batch: BeadBatch, k: int, run: _Run, t_end: float) -> None:
    t = float(batch.t[k])
    if run.result is None and not t < t_end:
        run.result = Relaxed(batch.nodes(k), run.settled_at is not None, t, batch.steps_of(k))
