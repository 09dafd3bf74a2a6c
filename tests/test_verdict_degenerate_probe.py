"""The verdict's second resolution of a degenerate g - p state (issue 24 goal 2: the g - p critical points).

Inside Corollary 1's range (1 < p/g < L/x0) the N-link answer is the constructed H = 0 state (vertical strands
and a zero-tension V with two slack links, eqopt.solvers.zero_tension).  The verdict used to start its N/2 solve
from that state resampled to N/2; the strands and slack links placed for N links are no Newton start at N/2
(measured: 25-31 steps to the stagnation test, 40-120 ms, every degenerate result of the tests and of
studies/bench_critical.py), and the cold solve that followed starts from the construction at N/2 anyway and
converges in one Newton solve.  Now the verdict goes there directly.  Asserted: one N/2 solve, cold, and the
verdict it gave before (the theory decides degenerate; both resolutions degenerate).
"""

from __future__ import annotations

import pytest

from eqopt import verdict as V
from eqopt.loads import Bridge, Gravity
from eqopt.result import Regime
from eqopt.scene import Scene
from eqopt.solve import solve


@pytest.mark.parametrize("p", [1.227, 1.382])
def test_the_degenerate_state_s_second_resolution_is_one_cold_solve(p, monkeypatch):
    calls = []
    inner = V.solve_discrete

    def counted(scene, opts, **kw):
        out = inner(scene, opts, **kw)
        calls.append((scene.segments, "warm_start" in kw, out.regime))
        return out

    monkeypatch.setattr(V, "solve_discrete", counted)
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(p), segments=100))
    assert res.discrete_regime is Regime.DEGENERATE
    assert calls == [(50, False, Regime.DEGENERATE)], calls
    assert res.verdict.regime is Regime.DEGENERATE
    assert res.verdict.confidence is V.Confidence.THEORY_AND_RESOLUTIONS
    assert [lv.regime for lv in res.verdict.levels] == ["degenerate", "degenerate"]


def test_a_kinked_state_inside_the_range_keeps_its_warm_probe(monkeypatch):
    """Not degenerate at N (p/g = 1.02 at N = 60: a kinked lumped state, tests/test_bridge_claim.py, whose N/2
    solve from the resampled state converges): the verdict still follows its branch from the resampled state."""
    calls = []
    inner = V.solve_discrete

    def counted(scene, opts, **kw):
        out = inner(scene, opts, **kw)
        calls.append(("warm_start" in kw, out.success))
        return out

    monkeypatch.setattr(V, "solve_discrete", counted)
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(1.02), segments=60))
    assert res.discrete_regime is Regime.KINKED and res.regime is Regime.DEGENERATE
    assert calls == [(True, True)], calls
