"""Where the theory constructs the string's state, a claim of no equilibrium at N decides the verdict alone.

References: the decision rules of eqopt.verdict (``_decide`` gives NONE or UNKNOWN whenever the finer level has no
state, and the theory's constructed regime then replaces either), so the verdict without the second resolution
must equal the verdict with it.  Checked on a hand-made claim (no solve may run) and end to end on g - p at
p/g = 1.13, L/x0 = 1.5 (inside Corollary 1's degenerate range; the discrete model at N = 60 has no equilibrium)
against the two-resolution verdict (the N/2 level solved cold and handed in, as the verdict did before) - an exact
comparison of regime, confidence, agreement and kinks: the same deterministic rules on the same claim.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from eqopt import verdict as verdict_module
from eqopt.families import candidate_starts, theory_statement
from eqopt.loads import Bridge, Gravity
from eqopt.options import SolveOptions
from eqopt.pipeline.certificate import start_state
from eqopt.result import Regime, Status
from eqopt.scene import Scene


def _scene(N):
    return Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(1.13), segments=N)


def test_claim_where_the_theory_constructs_needs_no_second_resolution(monkeypatch):
    sc = _scene(40)
    theory = theory_statement(sc)
    assert theory.decides and theory.allowed == (Regime.DEGENERATE,)   # the premise: Corollary 1's range
    base = start_state(sc, np.zeros((41, 2)), np.zeros(40), "x")
    # every theory candidate already exhausted by the claim's certificate: the verdict solves nothing at N
    claim = replace(base, status=Status.NO_EQUILIBRIUM, evidence=base.evidence.replace(
        certified_starts=tuple(c.name for c in candidate_starts(sc))))

    def no_solve(*a, **k):
        raise AssertionError("a resolution was solved")

    monkeypatch.setattr(verdict_module, "solve_discrete", no_solve)
    v = verdict_module.verify(claim, options=SolveOptions())
    assert v.regime is Regime.DEGENERATE and v.confidence is verdict_module.Confidence.THEORY
    assert v.agrees_with_theory is True and v.state is None
    assert [lv.segments for lv in v.levels] == [40] and v.levels[0].status == Status.NO_EQUILIBRIUM.value
    assert "no second resolution" in v.note and theory.reason in v.note


def test_a_state_at_n_still_gets_two_resolutions(monkeypatch):
    # a candidate that converges at N is a state, not a claim: the verdict compares resolutions as before
    sc = _scene(40)
    claim = replace(start_state(sc, np.zeros((41, 2)), np.zeros(40), "x"), status=Status.NO_EQUILIBRIUM)
    solved = []

    def fake(scene, opts, warm_start=None):
        solved.append(scene.segments)
        return replace(claim, scene=scene, status=Status.ITERATION_LIMIT)

    monkeypatch.setattr(verdict_module, "solve_discrete", fake)
    monkeypatch.setattr(verdict_module, "_with_candidates", lambda r, o, t: r if r.scene.segments != 40 else
                        replace(r, status=Status.ITERATION_LIMIT))
    verdict_module.verify(claim, options=SolveOptions())
    assert verdict_module.comparison_segments(40) in solved


@pytest.mark.slow
def test_shortcut_equals_the_two_resolution_verdict():
    from eqopt.pipeline.core import solve_discrete
    from eqopt.pipeline.stages import verdict_stage
    opts = SolveOptions(stability=False)
    sc = _scene(60)
    result = solve_discrete(sc, opts.replace(verify=False))
    assert result.status is Status.NO_EQUILIBRIUM
    fast = verdict_stage(result, opts)
    assert len(fast.verdict.levels) == 1
    inner = verdict_module._inner_options(result, opts)
    coarse = solve_discrete(sc.replace(segments=verdict_module.comparison_segments(60)), inner)
    full = verdict_stage(result, opts, coarse=coarse)      # a given second resolution: the full comparison
    assert len(full.verdict.levels) == 2
    a, b = fast.verdict, full.verdict
    assert (a.regime, a.confidence, a.agrees_with_theory) == (b.regime, b.confidence, b.agrees_with_theory)
    assert fast.status is full.status and np.array_equal(fast.kinks, full.kinks)
    assert fast.regime is full.regime and fast.discrete_regime is full.discrete_regime
