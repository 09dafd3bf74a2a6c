"""The verdict's second resolution of a degenerate g - p state (issue 24 goal 2: the g - p critical points).

Inside Corollary 1's range (1 < p/g < L/x0) the N-link answer is the constructed H = 0 state (vertical strands
and a zero-tension V with two slack links, eqopt.solvers.zero_tension).  The verdict used to start its N/2 solve
from that state resampled to N/2; the strands and slack links placed for N links are no Newton start at N/2
(measured: 25-31 steps to the stagnation test, 40-120 ms, every degenerate result of the tests and of
studies/bench_critical.py), and the cold solve that followed starts from the construction at N/2 anyway and
converges in one Newton solve.  Now the verdict goes there directly.  Asserted: one N/2 solve, cold, and the
verdict it gave before (the theory decides degenerate; both resolutions degenerate).  A kinked N-link state there
(the theory's upward V converged at N) gets no second resolution at all: none can change its verdict.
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


@pytest.mark.parametrize("p, n", [(1.02, 60), (1.06, 100), (1.073, 400)])
def test_a_kinked_state_where_the_theory_decides_the_family_needs_no_second_resolution(p, n, monkeypatch):
    """Inside Corollary 1's range a kinked N-link state (the theory's upward V converged at N: tests/test_bridge_claim.py
    at p/g = 1.02 and 1.06, studies/bench_critical.py at 1.073, N = 400) is the lumped form of the degenerate family
    whatever N/2 gives: ``_decide`` says SMOOTH (a bend there too) or UNKNOWN (the regime changes with N), both the
    family by the theory.  Reference: the two-resolution verdict (the N/2 level solved cold and handed in, as
    tests/test_verdict_theory_claim.py does for the claim) - regime, confidence, agreement and kinks compared
    exactly: the same deterministic rules on the same state."""
    import numpy as np

    from eqopt.options import SolveOptions
    from eqopt.pipeline.core import solve_discrete
    from eqopt.pipeline.stages import verdict_stage

    opts = SolveOptions(stability=False)
    sc = Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(p), segments=n)
    result = solve_discrete(sc, opts.replace(verify=False))
    assert result.discrete_regime is Regime.KINKED
    inner = V._inner_options(result, opts)
    coarse = solve_discrete(sc.replace(segments=V.comparison_segments(n)), inner)
    full = verdict_stage(result, opts, coarse=coarse)
    assert len(full.verdict.levels) >= 2

    def no_solve(*a, **k):
        raise AssertionError("a resolution was solved")

    monkeypatch.setattr(V, "solve_discrete", no_solve)
    fast = verdict_stage(result, opts)
    assert [lv.segments for lv in fast.verdict.levels] == [n] and "no second resolution" in fast.verdict.note
    a, b = fast.verdict, full.verdict
    assert (a.regime, a.confidence, a.agrees_with_theory) == (b.regime, b.confidence, b.agrees_with_theory)
    assert a.regime is Regime.DEGENERATE and a.confidence is V.Confidence.THEORY
    assert fast.status is full.status and np.array_equal(fast.kinks, full.kinks)
    assert fast.regime is full.regime and fast.discrete_regime is full.discrete_regime
