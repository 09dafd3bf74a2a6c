"""Bead relaxations remembered and replayed: a second discovery of one scene without its bead steps.

A relaxation (:func:`.relaxation.relax_many`) is a deterministic function of the scene, its start, the bead
options and the caps - up to where its probe stops it: the beads' trajectory does not depend on what a probe
returns, only on whether the run stops there.  A run is therefore recorded (:class:`Recording`) as the points
where it called its probe (step, time, shape, tensions) and, where it ended on its own after the last of them
(settled, time or step cap, jammed, diverged), that end.  A replay (:func:`replay`) calls each run's probe - the
live search's, with its own Newton runs and its own known states - at the recorded points, in the order the
batch called them (by step, then run order), and stops a run where its probe stops it now: the outcome, the
probes' calls and their order are those of a new bead run, to the last bit, without its steps.  Where a
recording ends on a probe that does not stop the run now (a search in another state: other known states, other
starts before), the replay gives up and the caller runs the beads (all of the batch's runs, recording them
anew); so does it on any run of a batch not remembered.  A batch is walked check by check, so that a run
suspended in the cold search (alone in its batch, :func:`.relaxation.relax_jobs` ``tail``) is suspended at the
same step in the replay and resumed, with its remaining probe points, among the next batch's runs - in the order
the cold search called them.

:data:`MEMO` holds the recordings of the last :data:`MEMO_RUNS` runs of the process (most recent first out);
``MEMO.clear()`` makes the next discovery cold.  Measured (tent h/g = 1.2, N = 100): the bead runs are ~60 % of a
discovery's CPU time; a second discovery of the scene replays all of them (docs/discovery.md, *Speed*).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np

from .starts import Relaxed

__all__ = ["Recording", "RelaxationMemo", "MEMO", "MEMO_RUNS", "replay"]

#: recorded runs kept (a discovery at N = 100 makes ~30; a recording holds ~25 probe points of (N+1, 2) nodes)
MEMO_RUNS = 256


@dataclass(frozen=True, eq=False)
class Recording:
    """One bead run: ``events`` (steps, time, nodes, tension) of each probe call in order; ``end`` the run's own
    end after the last event, or None when a probe stopped it at its last event (what follows is unknown)."""

    events: tuple
    end: Relaxed | None


class RelaxationMemo:
    """The recordings of bead runs by :meth:`key` (an OrderedDict, most recent last); ``hits`` / ``misses``
    count the batches replayed / run, ``stale`` those of the misses whose runs were all recorded but a recording
    ended on a probe that did not stop the run again."""

    def __init__(self, size: int = MEMO_RUNS):
        self.size = size
        self._runs: OrderedDict = OrderedDict()
        self.hits = 0
        self.misses = 0
        self.stale = 0

    @staticmethod
    def key(scene, options, max_time: float, cap: int, start: np.ndarray, probed: bool, rules: tuple):
        """Everything a run reads: the scene (hashable, by value), the bead options, the caps, the start's
        bytes, whether it has a probe, and the run rules' constants (``rules``); None if the scene or options do
        not hash (such a run is not remembered)."""
        try:
            key = (scene, options, float(max_time), int(cap), start.shape, start.tobytes(), bool(probed), rules)
            hash(key)
        except TypeError:
            return None
        return key

    def get(self, key) -> Recording | None:
        rec = self._runs.get(key) if key is not None else None
        if rec is not None:
            self._runs.move_to_end(key)
        return rec

    def put(self, key, rec: Recording) -> None:
        if key is None or self.size <= 0:
            return
        self._runs[key] = rec
        self._runs.move_to_end(key)
        while len(self._runs) > self.size:
            self._runs.popitem(last=False)

    def clear(self) -> None:
        self._runs.clear()

    def __len__(self) -> int:
        return len(self._runs)


MEMO = RelaxationMemo()


def _copy(r: Relaxed) -> Relaxed:
    return replace(r, nodes=np.array(r.nodes, dtype=float))


def replay(recordings: list[Recording], probes: list, *, joined=None, tail: int | None = None, check: int = 1,
           align: int = 1) -> list | None:
    """The runs of ``recordings`` replayed with ``probes`` (one per run, or None; module docstring): one Relaxed
    per run, in order, or None where a recording does not reach the run's end (the beads must run).

    The batch is walked check by check (every ``check`` steps), the runs in order at each: ``joined`` (default
    0 each) the step at which each run joins the batch (a run suspended before: its probe points up to there
    are replayed already), and with ``tail``, as :func:`.relaxation.relax_jobs`: a run left alone for ``tail``
    steps is suspended at the first step that is a multiple of ``align`` (unless it joined suspended) - its entry
    is that step (an int)."""
    n = len(recordings)
    joined = [0] * n if joined is None else [int(j) for j in joined]
    out: list = [None] * n
    nxt = []
    for k, rec in enumerate(recordings):
        e = next((i for i, ev in enumerate(rec.events) if ev[0] > joined[k]), len(rec.events))
        if e < len(rec.events) and probes[k] is None:   # probe points replayed without a probe
            return None
        if e == len(rec.events) and rec.end is None:    # ... or none left and no end
            return None
        nxt.append(e)
    alive = list(range(n))
    lone_since = None
    while alive:
        due = []   # the next step (batch-relative) at which each live run has a probe point or its end
        for k in alive:
            ev = recordings[k].events
            due.append((ev[nxt[k]][0] if nxt[k] < len(ev) else recordings[k].end.steps) - joined[k])
        b = min(due)
        if lone_since is not None and suspension_step(lone_since, tail, align) - joined[alive[0]] < b:
            out[alive[0]] = suspension_step(lone_since, tail, align)   # suspended before its next probe point
            return out
        if b <= 0 or b % check:
            return None   # not a check step of this batch: recorded with other rules
        for k in list(alive):
            g = joined[k] + b
            rec = recordings[k]
            if nxt[k] < len(rec.events) and rec.events[nxt[k]][0] == g:
                steps, t, X, T = rec.events[nxt[k]]
                nxt[k] += 1
                got = probes[k](np.array(X), np.array(T))
                if got is not None:
                    out[k] = Relaxed(np.array(X), False, t, steps, "probe", got)
                    alive.remove(k)
                    continue
            if nxt[k] == len(rec.events):
                if rec.end is None:
                    return None
                if rec.end.steps == g:
                    out[k] = _copy(rec.end)
                    alive.remove(k)
        if tail is not None and n > 1 and len(alive) == 1 and joined[alive[0]] == 0:   # suspended once at most
            k = alive[0]
            lone_since = joined[k] + b if lone_since is None else lone_since
            if suspension_step(lone_since, tail, align) == joined[k] + b:
                out[k] = joined[k] + b
                return out
    return out


def suspension_step(lone_since: int, tail: int, align: int) -> int:
    """The step at which a run alone in its batch since step ``lone_since`` is suspended: the first multiple of
    ``align`` at least ``tail`` steps later (:func:`.relaxation.relax_jobs`'s rule, and the replay's)."""
    return -(-(lone_since + tail) // align) * align
