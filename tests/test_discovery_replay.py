"""Bead relaxations replayed (``eqopt.discovery.replay``): a second discover of a scene without its bead steps.

Reference: a cold search of the same scene in the same process.  A replay calls each run's probe with the recorded
arrays at the recorded points in the batch's order, so the search takes the same decisions on the same floating-point
numbers: its states must agree with the cold search's to the last bit (``array_equal``, no tolerance), on any CPU
(under the robustness check's perturbed starts: the same states to the duplicate distance, see PERTURBED).
"""

import os

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import discover
from eqopt.discovery import starts
from eqopt.discovery.distance import duplicate_distance, mirror_nodes, state_distance
from eqopt.discovery.relaxation import relax_many
from eqopt.discovery.replay import MEMO, Recording, RelaxationMemo, replay
from eqopt.discovery.starts import Relaxed


def _tent(N=12, h=1.2):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)


#: the robustness check (tests/robustness.sh) perturbs every solve's start by 1e-10, each call drawing its own
#: perturbation: the second search's solved states then differ from the first's in their last bits, a bead run
#: started from one no longer matches its recording and runs again, and on the mirror-symmetric tent round-off
#: picks either mirror image (measured, seed 1: the first state mirrored, 18 720 against 17 520 bead steps).
#: Then only the physics is the same: the same states, mirror-aware, to the duplicate distance, with the same
#: stability claims.
PERTURBED = bool(os.environ.get("EQOPT_TEST_PERTURB"))


def _same(a, b):
    if PERTURBED:
        # a search that stopped at max_rounds, not exhausted, returns what its paths reached, and a re-run bead
        # start (1e-10 off its recording) can take another path (measured, seed 1: a run from a 0.114 x0
        # perturbation at N = 12 - nearly a link - jams at step 100 in one search and runs 1940 steps in the other,
        # chaotic in the repulsion core; that search then finds one state more and stops at max_rounds = 1).  The
        # physics to compare: every state both return carries one claim; the solve's own states are in both; and
        # where both searches were exhausted by their own criterion, the same set
        sc, tol = a.scene, duplicate_distance(a.scene)

        def twin(x, pool):
            return next((y for y in pool if min(state_distance(sc, x.result.nodes, y.result.nodes),
                                                state_distance(sc, mirror_nodes(sc, x.result.nodes),
                                                               y.result.nodes)) <= tol), None)
        for x in a.states:
            y = twin(x, b.states)
            assert y is None or y.stable is x.stable
        for p, q in ((a, b), (b, a)):
            assert all(twin(x, q.states) is not None for x in p.states if x.source.value == "solve")
        if a.exhausted and b.exhausted:
            assert len(a.states) == len(b.states) and all(twin(x, b.states) is not None for x in a.states)
        return
    assert len(a.states) == len(b.states)
    for x, y in zip(a.states, b.states):
        assert np.array_equal(x.result.nodes, y.result.nodes)
        assert (x.stable, x.how, x.source) == (y.stable, y.how, y.source)
    assert a.bead_steps == b.bead_steps


def test_a_second_discover_of_a_scene_replays_its_bead_runs_and_finds_the_same_states():
    sc = _tent()
    MEMO.clear()
    cold = discover(sc, verify=False, max_rounds=1, bead_runs=2, shifts=False)
    hits = MEMO.hits
    warm = discover(sc, verify=False, max_rounds=1, bead_runs=2, shifts=False)
    assert MEMO.hits > hits and warm.bead_steps > 0
    _same(cold, warm)
    assert "replayed" in warm.reason and "replayed" not in cold.reason
    assert any("replayed from an earlier search" in r.note for r in warm.searched)


def test_a_recording_whose_probe_no_longer_stops_the_run_runs_the_beads_as_a_cold_batch():
    """A batch recorded with probes that stopped each run at its first probe point, replayed with probes that never
    stop: the recordings end there, so relax_many runs the beads - to the same ends as a batch without a memo."""
    sc = _tent(12)
    seeds = [n for _name, n in starts.contact_seeds(sc)[:2]]
    memo = RelaxationMemo()
    first = relax_many(sc, seeds, options=starts.RELAX_OPTIONS, probes=[lambda X, T: "here"] * 2, memo=memo)
    assert all(r.stopped == "probe" for r in first) and len(memo) == 2
    calls = []
    never = [lambda X, T, k=k: calls.append(k) for k in range(2)]
    again = relax_many(sc, seeds, options=starts.RELAX_OPTIONS, probes=never, memo=memo)
    assert memo.stale == 1 and memo.hits == 0
    ref = relax_many(sc, seeds, options=starts.RELAX_OPTIONS, probes=[lambda X, T: None] * 2)
    for a, b in zip(again, ref):
        assert np.array_equal(a.nodes, b.nodes) and (a.steps, a.settled, a.stopped) == (b.steps, b.settled, b.stopped)
    assert calls   # the probes were called (by the replay, then by the batch that ran)


def _rec(steps, end=None):
    return Recording(tuple((s, 0.01 * s, np.full((3, 2), float(s)), np.zeros(2)) for s in steps), end)


def test_replay_calls_the_probes_in_the_batch_order_and_stops_where_they_stop():
    calls = []

    def probe(k, stop_at=None):
        def p(X, T):
            calls.append((k, int(X[0, 0])))
            return "root" if int(X[0, 0]) == stop_at else None
        return p
    end = Relaxed(np.zeros((3, 2)), True, 3.0, 60)
    out = replay([_rec((20, 40), end), _rec((20, 40, 60), None)], [probe(0), probe(1, stop_at=40)])
    # the live batch checks every run at a step in run order: step 20 (runs 0, 1), step 40 (runs 0, 1)
    assert calls == [(0, 20), (1, 20), (0, 40), (1, 40)]
    assert out[0].settled and out[0].steps == 60 and out[0] is not end   # its own end, a copy
    assert out[1].found == "root" and out[1].steps == 40 and out[1].stopped == "probe"
    # a recording that ended on a probe which does not stop the run now: the beads must run
    assert replay([_rec((20,), None)], [probe(0)]) is None
    # probe points recorded, no probe now: not replayable
    assert replay([_rec((20,), end)], [None]) is None


def test_the_memo_is_bounded_and_skips_unhashable_keys():
    memo = RelaxationMemo(size=2)
    for k in range(3):
        memo.put(("run", k), _rec((), Relaxed(np.zeros((3, 2)), True, 1.0, 1)))
    assert len(memo) == 2 and memo.get(("run", 0)) is None and memo.get(("run", 2)) is not None
    assert memo.key({"unhashable": 1}, None, 1.0, 1, np.zeros(2), False, ()) is None
    memo.put(None, _rec(()))
    assert len(memo) == 2
    memo.clear()
    assert len(memo) == 0


@pytest.mark.parametrize("bad", [0])
def test_a_zero_size_memo_remembers_nothing(bad):
    memo = RelaxationMemo(size=bad)
    memo.put(("run", 0), _rec(()))
    assert len(memo) == 0
