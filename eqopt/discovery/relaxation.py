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
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics import BeadState, DynamicsOptions
from ..dynamics.batch import BeadBatch
from ..dynamics.model import REST_GROWTH_TOL, load_scale
from ..scene import Scene
from .replay import Recording, RelaxationMemo, replay
from .starts import (JAM_DT_FRACTION, JAM_FRACTION, JAM_STEPS, MAX_RELAX_STEPS, PROBE_INTERVAL, PROBE_START,
                     PROBE_VELOCITY, RELAX_TIME, Relaxed, diverged, jammed)

__all__ = ["relax_many"]


class _Run:
    """The run loop's bookkeeping of one relaxation (:meth:`BeadState.run`'s locals and the probe's clock)."""

    def __init__(self, index: int, start: np.ndarray, probe):
        self.index = index
        self.start = start
        self.probe = probe
        self.last_probe = PROBE_START - PROBE_INTERVAL
        self.quiet_since = None
        self.settled_at = None
        self.t_kick = -math.inf
        self.escapes = 0
        self.result: Relaxed | None = None
        self.events: list = []   # (steps, time, nodes, tension) of each probe call (a recording's, .replay)


def relax_many(scene: Scene, starts, *, max_time: float = RELAX_TIME, options: DynamicsOptions | None = None,
               probes=None, max_steps: int | None = None, memo: RelaxationMemo | None = None) -> list[Relaxed]:
    """:func:`.starts.relax` of every shape in ``starts`` (the beads at rest there), integrated together; one
    :class:`~.starts.Relaxed` per start, in order.  ``probes``: one probe (or None) per start, as
    :func:`.starts.relax`'s ``probe``.  ``memo``: replay the batch from its recordings where every run has
    one, else run it and record its runs (:mod:`.replay`)."""
    opts = DynamicsOptions() if options is None else options
    starts = [np.asarray(s, dtype=float) for s in starts]
    probes = [None] * len(starts) if probes is None else list(probes)
    if len(probes) != len(starts):
        raise ValueError(f"probes: one per start ({len(starts)}), got {len(probes)}")
    if not starts:
        return []
    cap = MAX_RELAX_STEPS if max_steps is None else max_steps
    keys = []
    if memo is not None:
        rules = (PROBE_INTERVAL, PROBE_START, PROBE_VELOCITY, JAM_STEPS, JAM_FRACTION, JAM_DT_FRACTION,
                 REST_GROWTH_TOL)
        keys = [memo.key(scene, opts, max_time, cap, s, p is not None, rules) for s, p in zip(starts, probes)]
        recs = [memo.get(k) for k in keys]
        if all(r is not None for r in recs):
            out = replay(recs, probes)
            if out is not None:
                memo.hits += 1
                return out
            memo.stale += 1
        memo.misses += 1
    out = _run(scene, opts, starts, probes, cap, max_time)
    for key, (res, events) in zip(keys, out):
        memo.put(key, Recording(tuple(events), None if res.stopped == "probe" and res.found is not None else res))
    return [res for res, _events in out]


def _run(scene, opts, starts, probes, cap, max_time) -> list[tuple[Relaxed, list]]:
    """The batch run of :func:`relax_many`: (Relaxed, its probe events) per start, in order."""
    q = load_scale(scene) * scene.x0
    runs = [_Run(k, s, p) for k, (s, p) in enumerate(zip(starts, probes))]
    done = []
    batch = BeadBatch([BeadState(scene, opts, s) for s in starts])
    t_end = max_time   # every run starts at t = 0
    while runs:
        for _ in range(opts.check_every):
            batch.step()
        vmax = batch.max_velocity()
        for k, run in enumerate(runs):
            if k in batch.blown:   # as starts.relax: a ValueError of finite, bounded beads is a bug, not a divergence
                message, X, t, steps = batch.blown[k]
                if not diverged(X * scene.x0, scene):
                    raise ValueError(message)
                run.result = Relaxed(run.start, False, t, steps, f"beads diverged: {message}")
                continue
            _check(scene, opts, batch, k, run, float(vmax[k]), cap, q, t_end)
        batch.blown = {}
        alive = [r.result is None for r in runs]
        if not all(alive):
            done += [r for r in runs if r.result is not None]
            batch.keep(alive)
            runs = [r for r in runs if r.result is None]
    return [(r.result, r.events) for r in sorted(done, key=lambda r: r.index)]


def _check(scene, opts, batch: BeadBatch, k: int, run: _Run, vmax: float, cap: int, q: float, t_end: float):
    """One check of run ``k`` after a block of steps: :meth:`BeadState.run`'s check with :func:`.starts.relax`'s
    monitor, in their order; sets ``run.result`` when the run ends."""
    t, steps = float(batch.t[k]), batch.steps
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
        run.result = Relaxed(batch.nodes(k), run.settled_at is not None, t, batch.steps)
