"""A bead run left alone in its batch is suspended and stepped on with the next batch (issue 20 speed:
``eqopt.discovery.relaxation.relax_jobs`` ``tail``, ``eqopt.discovery.search.SOLO_TAIL``).

Reference: each run's own unbatched relaxation (``starts.relax``, one ``BeadState``) in the same process.  Where a
run is stepped, and with which other runs, changes none of its floating-point operations (``BeadBatch`` does
``BeadState.step``'s operations run by run, the time step adjusted at each run's own every 100th step), so the
trajectories agree to the last bit; the 1e-12 x0 tolerance is tests/test_bead_batch.py's (room for a platform that
fuses an elementwise path differently, far below the bead model's own resolution, ~1e-3 x0).  Steps, stop reason
and the probe's calls are compared exactly."""

import re

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import starts
from eqopt.discovery.relaxation import Suspended, relax_jobs
from eqopt.discovery.replay import RelaxationMemo
from eqopt.dynamics import BeadState, DynamicsError
from eqopt.dynamics.batch import BeadBatch
from relaxations import assert_same_relaxation

OPTS = starts.RELAX_OPTIONS
CAP = 6000   # bounds the test's runs (the curled-end seed at N = 20 would creep on); one run ends on it


def _tent(N, h=1.2):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)


class _Probe:
    """Stops its run at its ``stop_at``-th call (None: never); logs (name, call) to ``log`` (the calls' order)."""

    def __init__(self, name, stop_at, log):
        self.name, self.stop_at, self.log, self.calls = name, stop_at, log, []

    def __call__(self, X, T):
        self.calls.append((X.copy(), T.copy()))
        self.log.append((self.name, len(self.calls)))
        return "stop" if self.stop_at is not None and len(self.calls) >= self.stop_at else None


def _shapes(sc):
    rng = np.random.default_rng(5)
    base = eqopt.solve(sc, verify=False).nodes
    seeds = [n for _name, n in starts.contact_seeds(sc)]
    return [seeds[1], seeds[2], seeds[3]], [starts.perturbed(sc, base, rng, 0.1), seeds[0]]   # runs of 2240,
    # 4440, 3080 steps (settled; the first stopped earlier by its probe below): the second alone for ~1300


def _two_batches(sc, first, second, probes, memo=None):
    """``first`` relaxed with tail 0 (its lone run suspended), then the suspended run with ``second`` (no tail:
    every run ends there)."""
    a = relax_jobs(sc, first, options=OPTS, probes=probes[:len(first)], max_steps=CAP, memo=memo, tail=0)
    held = [(k, r) for k, r in enumerate(a) if isinstance(r, Suspended)]
    b = relax_jobs(sc, [r for _k, r in held] + second, options=OPTS, probes=[None] * len(held) + probes[len(first):],
                   max_steps=CAP, memo=memo)
    it = iter(b[:len(held)])
    return [next(it) if isinstance(r, Suspended) else r for r in a] + b[len(held):], held


def test_a_suspended_run_ends_as_its_own_relaxation():
    """The tent at N = 20: three seeds in a batch (one stopped by its probe), the one left alone suspended and
    stepped on with two new starts; every run ends where, when and why starts.relax ends it."""
    sc = _tent(20)
    first, second = _shapes(sc)
    stops = (2, None, None, None, None)
    ref_probes = [_Probe(k, s, []) for k, s in enumerate(stops)]
    ref = [starts.relax(sc, x, options=OPTS, probe=p, max_steps=CAP) for x, p in zip(first + second, ref_probes)]
    probes = [_Probe(k, s, []) for k, s in enumerate(stops)]
    got, held = _two_batches(sc, first, second, probes)
    [(k, h)] = held
    assert 0 < h.steps < ref[k].steps and h.steps % OPTS.dt_adjust_every == 0   # carried mid-run, at an adjustment
    for a, b, pa, pb in zip(ref, got, ref_probes, probes):
        assert_same_relaxation(a, b, pa, pb)


def test_a_replayed_search_suspends_and_resumes_where_the_cold_one_did():
    """With a memo: the same two batches replayed (no bead steps) give the same outcomes, suspend the same run at
    the same step and call the probes with the same shapes in the same order; a replayed suspension carried into
    a batch that must run (a start not remembered) is stepped again from its start and still ends as its own."""
    sc = _tent(20)
    first, second = _shapes(sc)
    stops = (2, None, None, None, None)
    memo = RelaxationMemo()
    log_cold, log_warm = [], []
    cold_probes = [_Probe(k, s, log_cold) for k, s in enumerate(stops)]
    cold, held = _two_batches(sc, first, second, cold_probes, memo)
    hits = memo.hits
    warm_probes = [_Probe(k, s, log_warm) for k, s in enumerate(stops)]
    warm, warm_held = _two_batches(sc, first, second, warm_probes, memo)
    assert memo.hits == hits + 2   # both batches replayed
    assert [(k, h.steps) for k, h in warm_held] == [(k, h.steps) for k, h in held] and warm_held[0][1].state is None
    assert log_warm == log_cold
    for a, b, pa, pb in zip(cold, warm, cold_probes, warm_probes):
        assert_same_relaxation(a, b, pa, pb)
    # the replayed suspension, carried into a batch with a new (unrecorded) start: its beads stepped again
    a = relax_jobs(sc, first, options=OPTS, probes=[_Probe(k, s, []) for k, s in enumerate(stops[:3])],
                   max_steps=CAP, memo=memo, tail=0)
    [h] = [r for r in a if isinstance(r, Suspended)]
    new = starts.perturbed(sc, second[0], np.random.default_rng(9), 0.05)
    ref_probe = _Probe("new", None, [])
    ref = starts.relax(sc, new, options=OPTS, probe=ref_probe, max_steps=CAP)
    new_probe = _Probe("new", None, [])
    end, got = relax_jobs(sc, [h, new], options=OPTS, probes=[None, new_probe], max_steps=CAP, memo=memo)
    k = held[0][0]
    assert (end.steps, end.stopped, end.settled) == (cold[k].steps, cold[k].stopped, cold[k].settled)
    assert np.max(np.abs(end.nodes - cold[k].nodes)) <= 1e-12
    assert_same_relaxation(ref, got, ref_probe, new_probe)


def test_relax_jobs_checks_its_input():
    sc = _tent(20)
    first, _second = _shapes(sc)
    with pytest.raises(ValueError, match="tail"):
        relax_jobs(sc, first, options=OPTS, tail=-1)
    a = relax_jobs(sc, first, options=OPTS, max_steps=CAP, tail=0)
    held = [r for r in a if isinstance(r, Suspended)]
    assert held
    with pytest.raises(ValueError, match="suspended run"):
        relax_jobs(sc, held, options=OPTS, max_steps=CAP + 1)
    # a batch's runs adjust their time step together: their steps must be a multiple of that period apart
    s = BeadState(sc, OPTS, first[0])
    for _ in range(30):
        s.step()
    with pytest.raises(DynamicsError, match="dt_adjust_every"):
        BeadBatch([s, BeadState(sc, OPTS, first[1])])


def _recorded_steps(found):
    return sum(int(m) for r in found.searched for m in re.findall(r"(\d+) bead steps", r.note))


def test_discover_counts_a_carried_run_in_a_record_of_its_own_source():
    """A default discover of the tent at N = 20 (h/g = 1.2) carries runs (measured: two random bead runs of
    round 1, each left alone in its batch); each has a record of its own source saying where it was suspended
    and where it ended, and the records' bead steps add up to the search's (every step counted once)."""
    from eqopt.discovery.replay import MEMO
    from eqopt.discovery.result import Source
    MEMO.clear()
    found = eqopt.discover(_tent(20), verify=False)
    carried = [r for r in found.searched if "suspended at bead step" in r.note]
    assert carried and all(r.starts == 1 and r.source in (Source.CONTACT_SEED, Source.SOFT_MODE, Source.BEADS)
                           for r in carried)
    assert all("it ended" in r.note for r in carried)
    assert _recorded_steps(found) == found.bead_steps


@pytest.mark.slow
def test_carrying_loses_no_state_of_stepping_alone():
    """Cold discovers of the tent at N = 30 (h/g = 1.2) with SOLO_TAIL = None (main: a lone run stepped alone) and
    the default: every state of the first is found by the second (mirror-aware, within the duplicate distance;
    the offers' order differs, so the searches may take other paths - studies/solo_tail.py measures the
    issue's cases), and a warm repeat replays every bead run, suspensions included (no bead step taken)."""
    from eqopt.discovery import search
    from eqopt.discovery.distance import state_distance
    from eqopt.discovery.replay import MEMO
    from eqopt.dynamics import batch as batch_mod
    sc = _tent(30)
    saved = search.SOLO_TAIL
    try:
        search.SOLO_TAIL = None
        MEMO.clear()
        alone = eqopt.discover(sc, verify=False)
    finally:
        search.SOLO_TAIL = saved
    MEMO.clear()
    carried = eqopt.discover(sc, verify=False)
    assert any("suspended at bead step" in r.note for r in carried.searched)
    tol = carried.duplicate_distance
    for s in alone.states:
        assert any(state_distance(sc, s.result.nodes, t.result.nodes, mirror=True) <= tol for t in carried.states)
    steps = []
    step = batch_mod.BeadBatch.step
    batch_mod.BeadBatch.step = lambda self: (steps.append(1), step(self))[1]
    try:
        warm = eqopt.discover(sc, verify=False)
    finally:
        batch_mod.BeadBatch.step = step
    assert not steps and len(warm.states) == len(carried.states)
