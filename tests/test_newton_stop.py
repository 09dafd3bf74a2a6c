"""The stopping rule for a Newton run that is not converging (``deflation.stalled``; docs/discovery.md "Speed",
studies/bench_newton_stop.py).  The rule may only stop a run early, so its one requirement is that no run that
would converge is stopped: the references are (a) step histories measured in discovers (the bench's trace), (b)
two probe starts from bead runs of a discover (tent h/g = 1.2, N = 30; tests/data/stuck_probe_starts_tent30.npz)
that Newton never converges from - checked here by running them ten times the probe's cap without the rule - and
(c) starts Newton does converge from, whose runs must be identical with the rule and without."""

from pathlib import Path

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.deflation import STALL_ALPHA, STALL_WINDOW, deflated_newton, stalled
from eqopt.discovery.starts import NEWTON_PROBE_HALVINGS, NEWTON_PROBE_ITER, probe_newton, warm_start

DATA = Path(__file__).parent / "data" / "stuck_probe_starts_tent30.npz"


def _tent30():
    return scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.2)


def _probe(sc, X, T, **kw):
    return deflated_newton(sc, X, T, np.zeros((0, 2), dtype=int), [], max_iter=kw.pop("max_iter", NEWTON_PROBE_ITER),
                           max_halvings=NEWTON_PROBE_HALVINGS, **kw)


def _first_stop(merits, alphas):
    return next((k for k in range(1, len(merits) + 1) if stalled(merits[:k], alphas[:k - 1])), None)


def test_stalled_on_measured_histories():
    # a stuck probe of the N = 30 search: the step cap holds every step at 2.9e-4 of Newton's, the merit creeps
    stuck_a = [2.9e-4] * 29
    stuck_m = list(np.linspace(1.2e8, 1.19e8, 30))
    assert _first_stop(stuck_m, stuck_a) == STALL_WINDOW + 1   # stopped as soon as the window is full
    # the slowest converging run measured (a probe of the N = 100 search, converged at iteration 17): seven
    # steps below 1e-2 of Newton's, but the fraction growing as the step shrinks into the basin
    conv_a = [2e-4, 2e-4, 2e-4, 6e-4, 8e-4, 2e-3, 7e-3, 2e-2, 3e-2, 9e-2, 5e-1, 1, 1, 1, 1, 1]
    conv_m = [31.8, 31.8, 31.8, 31.8, 31.8, 31.8, 31.7, 31.5, 31.2, 30.6, 28.8, 22.0, 6.01, 1.18, 5.91e-2, 1.42e-4]
    assert _first_stop(conv_m, conv_a) is None
    # the same fractions without the growth: stopped
    assert _first_stop(conv_m, [2e-4] * 15) is not None
    # short steps whose merit halves over the window are headway, not a stall
    assert not stalled([8.0, 4.0, 2.0, 1.0, 0.5, 0.25], [1e-3] * 5)
    # one step of STALL_ALPHA or more in the window: not stalled; window 0: never
    assert not stalled([1.0] * 6, [1e-3, 1e-3, STALL_ALPHA, 1e-3, 1e-3])
    assert not stalled([1.0] * 40, [1e-5] * 39, window=0)


@pytest.mark.parametrize("k", [0, 1])
def test_stuck_probe_is_stopped_and_would_not_have_converged(k):
    sc, data = _tent30(), np.load(DATA)
    X, T = data["nodes"][k], data["tension"][k]
    d = _probe(sc, X, T)
    assert not d.converged and d.message.startswith("not converging")
    assert d.iterations <= STALL_WINDOW + 2 < NEWTON_PROBE_ITER   # stopped when the window first fills
    # without the rule the run reaches the probe's cap; ten times the cap does not converge either
    full = _probe(sc, X, T, stall_window=0, max_iter=10 * NEWTON_PROBE_ITER)
    assert not full.converged
    assert probe_newton(sc, X, T) is None


def _zigzag(sc, sign):
    """Every link taut, the nodes alternately on the chord and sign * (one link's rise) off it: far from any
    root, Newton's first steps are cut short (measured: one step at 7e-4 of Newton's) before it converges."""
    N, l = sc.segments, sc.link_length
    x = np.linspace(0.0, 1.0, N + 1)
    y = np.where(np.arange(N + 1) % 2 == 1, sign * np.sqrt(l * l - (x[1] - x[0]) ** 2), 0.0)
    return np.c_[x, y]


@pytest.mark.parametrize("start", ["zigzag+", "zigzag-", "state"])
def test_converging_runs_are_untouched(start):
    sc = _tent30()
    if start == "state":
        # the default solve's state, every node moved 0.02 x0 (a sine along the string, zero at the supports)
        X = eqopt.solve(sc).nodes + 0.02 * np.sin(np.linspace(0.0, 3.0 * np.pi, sc.segments + 1))[:, None]
    else:
        X = _zigzag(sc, 1.0 if start == "zigzag+" else -1.0)
    T = warm_start(sc, X, "start").tension
    on, off = _probe(sc, X, T), _probe(sc, X, T, stall_window=0)
    assert off.converged   # the reference: Newton converges from this start
    # the rule only ever stops a run: a converging run is the same run, step for step
    assert on.converged and on.iterations == off.iterations and on.alphas == off.alphas
    np.testing.assert_array_equal(on.nodes, off.nodes)


@pytest.mark.slow
def test_discover_state_set_unchanged(monkeypatch):
    """A whole discover (N = 30) with the rule and without: the same states (mirror images allowed; the
    duplicate distance of the search) - the bench's A/B at N = 50 - 100 in small."""
    from eqopt.discovery import deflation, search
    from eqopt.discovery.distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
    from eqopt.discovery.replay import MEMO
    sc = _tent30()
    MEMO.clear()
    on = eqopt.discover(sc)
    real = deflation.deflated_newton

    def off_rule(*a, **kw):
        return real(*a, **dict(kw, stall_window=0))
    monkeypatch.setattr(deflation, "deflated_newton", off_rule)
    monkeypatch.setattr(search, "deflated_newton", off_rule)
    MEMO.clear()
    off = eqopt.discover(sc)
    MEMO.clear()
    tol, mirror = duplicate_distance(sc), scene_is_mirror_symmetric(sc)
    a, b = [s.result.nodes for s in on.states], [s.result.nodes for s in off.states]
    assert len(a) == len(b) > 0
    for x in a:
        assert min(state_distance(sc, x, y, mirror=mirror) for y in b) <= tol
    for y in b:
        assert min(state_distance(sc, x, y, mirror=mirror) for x in a) <= tol
