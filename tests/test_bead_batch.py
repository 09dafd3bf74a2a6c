"""Batched bead runs (issue 20 speed): K runs of one scene stepped in lockstep (``eqopt.dynamics.batch.BeadBatch``)
and discover's batched relaxations (``eqopt.discovery.relaxation.relax_many``).

Reference: each run's own unbatched integration (``BeadState.step``, ``starts.relax``) in the same process.  The
batch does the same floating-point operations on every run in the same order (the repulsion summed per bead in
the run's own pair order), so the trajectories agree to the last bit on any CPU; the 1e-12 x0 tolerance only
leaves room for a BLAS-free elementwise path that a platform might fuse differently, far below the bead model's
own resolution (the stretch bias, ~1e-3 x0)."""

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import starts
from eqopt.discovery.relaxation import relax_many
from eqopt.dynamics import BeadState, DynamicsError, DynamicsOptions
from eqopt.dynamics.batch import BeadBatch
from relaxations import assert_same_relaxation

OPTS = starts.RELAX_OPTIONS


def _tent(N, h=1.2):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)


def test_batched_runs_follow_their_unbatched_trajectories():
    """3 starts of the tent at h/g = 1.2, N = 50 (the arcs below and above the chord, the curled-end seed: free
    falls into contact, neighbour lists rebuilt, time steps adjusted at every 100th step), 600 steps."""
    sc = _tent(50)
    seeds = [n for _name, n in starts.contact_seeds(sc)[:3]]
    single = [BeadState(sc, OPTS, s) for s in seeds]
    batch = BeadBatch([BeadState(sc, OPTS, s) for s in seeds])
    for _ in range(600):
        for s in single:
            s.step()
        batch.step()
    assert batch.steps == 600
    for k, s in enumerate(single):
        assert np.max(np.abs(batch.X[k] - s.X)) <= 1e-12
        assert np.max(np.abs(batch.V[k] - s.V)) <= 1e-12
        assert batch.t[k] == pytest.approx(s.t, abs=1e-12) and batch.dt[k] == pytest.approx(s.dt, abs=1e-15)
    assert any(s.n_contacts for s in single)   # the repulsion took part (beads fell into contact)


def test_a_diverging_run_leaves_the_others_alone():
    """One run's positions made non-finite: its velocity check sees it, the other runs keep their trajectories."""
    sc = _tent(30)
    seeds = [n for _name, n in starts.contact_seeds(sc)[:2]]
    single = BeadState(sc, OPTS, seeds[0])
    batch = BeadBatch([BeadState(sc, OPTS, s) for s in seeds])
    for _ in range(50):
        single.step()
        batch.step()
    batch.X[1, 5] = np.nan
    for _ in range(150):
        single.step()
        batch.step()
    v = batch.max_velocity()
    assert np.isfinite(v[0]) and not np.isfinite(v[1])
    assert np.max(np.abs(batch.X[0] - single.X)) <= 1e-12


def test_a_batch_takes_runs_of_one_scene_and_options_only():
    sc = _tent(20)
    a = BeadState(sc, OPTS, starts.contact_seeds(sc)[0][1])
    with pytest.raises(DynamicsError, match="states"):
        BeadBatch([a, BeadState(sc, DynamicsOptions(), starts.contact_seeds(sc)[1][1])])
    with pytest.raises(DynamicsError, match="states"):
        BeadBatch([])


class _CountingProbe:
    """A probe that stops its run at its ``stop_at``-th call (None: never), recording the times it was called."""

    def __init__(self, stop_at):
        self.stop_at, self.calls = stop_at, []

    def __call__(self, X, T):
        self.calls.append((X.copy(), T.copy()))
        return "stop" if self.stop_at is not None and len(self.calls) >= self.stop_at else None


def test_relax_many_ends_each_run_as_its_own_relaxation():
    """The tent at N = 20, 4 starts (three seeds and a random perturbation of the solve's state), one run
    stopped by its probe, the step cap cutting another: every run ends where, when and why starts.relax ends
    it, its probes called with the same shapes and tensions."""
    sc = _tent(20)
    rng = np.random.default_rng(3)
    base = eqopt.solve(sc, verify=False).nodes
    shapes = [n for _name, n in starts.contact_seeds(sc)[:3]] + [starts.perturbed(sc, base, rng, 0.1)]
    stops = (2, None, None, None)
    cap = 3000
    seq_probes = [_CountingProbe(s) for s in stops]
    seq = [starts.relax(sc, x, options=OPTS, probe=p, max_steps=cap) for x, p in zip(shapes, seq_probes)]
    bat_probes = [_CountingProbe(s) for s in stops]
    bat = relax_many(sc, shapes, options=OPTS, probes=bat_probes, max_steps=cap)
    assert {r.stopped for r in seq} >= {"probe", f"step cap {cap}"}   # both early ends are exercised
    for a, b, pa, pb in zip(seq, bat, seq_probes, bat_probes):
        assert_same_relaxation(a, b, pa, pb)


def test_relax_many_checks_its_probes():
    sc = _tent(20)
    with pytest.raises(ValueError, match="probes"):
        relax_many(sc, [starts.contact_seeds(sc)[0][1]], probes=[None, None])
    assert relax_many(sc, []) == []
