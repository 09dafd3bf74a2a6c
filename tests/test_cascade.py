"""The equations back-end as a cascade of typed strategies (eqopt.solvers.equations.cascade).

The order is one tuple read top to bottom; each strategy declares ``applies`` and answers with a typed
outcome; the loop steers by outcome type only (no label prefixes); the searches run once; the coarse
seed's recursion depth is an argument of the inner solve.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from eqopt.loads import Bridge, Gravity, Wind
from eqopt.result import Status
from eqopt.scene import Scene
from eqopt.solvers.base import DiscreteProblem, SolveOptions, initial_guess
from eqopt.solvers.equations import CASCADE, EquationsBackend
from eqopt.solvers.equations.cascade import drive, new_context
from eqopt.solvers.equations.coarse_seed import CoarseSeed
from eqopt.solvers.equations.outcomes import Certificate, Failed, Found, NotApplicable
from eqopt.solvers.equations.searches import Cue, Shooting, ZeroTensionStates
from eqopt.solvers.equations.strategy import Strategy
from eqopt.solvers.newton_solves import active_set_solve
from eqopt.solvers.starts import StartKind, cold_starts

PACKAGE = Path(__file__).resolve().parents[1] / "eqopt" / "solvers" / "equations"


def problem(load, N=40, **kw):
    return DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), load, segments=N, **kw))


def test_the_cascade_reads_top_to_bottom():
    names = [s.name for s in CASCADE]
    assert names[0] == "NewtonFromStart(WARM)"
    # the theory's starts where it decides a degenerate family: after the construction, before the searches
    # (and, where they fail and the closed form of eqopt.solvers.bridge_claim applies, its claim)
    assert names[1:5] == ["ZeroTensionStates(LEVEL_SUPPORTS)", "TheoryStarts", "LumpedBridgeClaim",
                          "Shooting(NO_SMOOTH_STATE)"]
    cold = [n for n in names if n.startswith("NewtonFromStart(") and n != "NewtonFromStart(WARM)"]
    assert cold == ["NewtonFromStart(DEAD_LOAD_SOCP)", "NewtonFromStart(ARC)", "NewtonFromStart(ARC, 1)",
                    "NewtonFromStart(CRITICAL_POLYGON)"]
    # after every cold start: the searches (they run once, after the first cold start that fails)
    for n in cold:
        i = names.index(n)
        assert names[i + 1:i + 3] == ["ZeroTensionStates(COLD_START_FAILED)", "Shooting(COLD_START_FAILED)"]
    assert names[-4:] == ["FischerBurmeisterLeastSquares", "ComplementarityLeastSquares", "CoarseSeed",
                          "NoEquilibriumCertificate"]
    for s in CASCADE:
        assert isinstance(s, Strategy) and dataclasses.is_dataclass(s)
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(s, "x", 1)


def test_no_steering_by_label_or_stage_strings():
    """The package steers by StartKind, Cue and outcome types: no startswith/endswith on labels."""
    for f in PACKAGE.glob("*.py"):
        src = f.read_text(encoding="utf-8")
        assert ".startswith(" not in src and ".endswith(" not in src, f.name


def test_cold_starts_carry_their_kind():
    kinds = [s.kind for s in cold_starts(problem(Gravity(1) - Bridge(1.2)))]
    assert kinds[-3:] == [StartKind.ARC, StartKind.ARC, StartKind.CRITICAL_POLYGON]
    assert set(kinds[:-3]) <= {StartKind.DEAD_LOAD_SOCP}
    assert [s.kind for s in cold_starts(problem(Gravity(1) - Wind(0.5), N=20))][-2:] == [StartKind.ARC] * 2


@dataclass(frozen=True)
class _Fake(Strategy):
    answer: str
    when: bool = True
    iterations: int = 3

    def applies(self, problem, context):
        return None if self.when else "not here"

    def run(self, problem, context):
        context.tried.append(f"fake {self.answer}")
        if self.answer == "found":
            out = active_set_solve(problem, context.cons, initial_guess(problem, -1.0), None, None)
            assert out.converged
            return Found(out, context.cons, "the fake", self.iterations)
        return Failed("nothing", self.iterations)


@dataclass(frozen=True)
class _Once(Strategy):
    once = True

    def run(self, problem, context):
        context.tried.append("once")
        return Failed("nothing", 1)


def test_the_loop_steers_by_outcome_type():
    pr = problem(Gravity(1), N=20)
    ctx = new_context(pr, SolveOptions())
    raw = drive(pr, ctx, (_Fake("failed", when=False), _Once(), _Fake("failed"), _Once(), _Fake("found"),
                          _Fake("failed")))
    assert raw.status is Status.SOLVED and raw.evidence.start == "the fake"
    assert raw.evidence.attempts == ("once", "fake failed", "fake found")
    assert raw.iterations == ctx.iterations == 1 + 3 + 3   # the loop adds each outcome's iterations
    kinds = [type(o) for _, o in ctx.trace]
    assert kinds == [NotApplicable, Failed, Failed, NotApplicable, Found]   # the last fake is never asked
    assert ctx.trace[0][1].reason == "not here" and ctx.trace[3][1].reason == "has run"


def test_searches_run_once_at_the_first_cue_that_holds():
    pr = problem(Gravity(1) - Bridge(1.2), N=20)
    ctx = new_context(pr, SolveOptions())
    assert ZeroTensionStates(Cue.LEVEL_SUPPORTS).applies(pr, ctx) is None
    assert ZeroTensionStates(Cue.COLD_START_FAILED).applies(pr, ctx) is not None
    ctx.failed_starts.append(StartKind.ARC)
    assert Shooting(Cue.COLD_START_FAILED).applies(pr, ctx) is None
    assert Shooting.once and ZeroTensionStates.once
    gravity = problem(Gravity(1), N=20)
    assert ZeroTensionStates(Cue.LEVEL_SUPPORTS).applies(gravity, new_context(gravity, SolveOptions())) == \
        "the live load is not bridge load alone"


def test_coarse_seed_depth_is_an_argument_of_the_inner_solve():
    """The coarse seed asks the inner solve for N/2 at depth + 1 and does not apply below depth 1."""
    pr = problem(Gravity(1) - Wind(2.145), N=100)
    ctx = new_context(pr, SolveOptions())
    seen = []

    def inner(p, options, depth):
        seen.append((p.N, depth))
        return EquationsBackend().solve(p, options)

    ctx = dataclasses.replace(ctx, inner_solve=inner)
    assert CoarseSeed().applies(pr, ctx) is None
    out = CoarseSeed().run(pr, ctx)
    assert seen == [(50, 1)]
    assert isinstance(out, (Found, Failed))
    deeper = dataclasses.replace(ctx, depth=1)
    assert "depth 1" in CoarseSeed().applies(pr, deeper)
    assert CoarseSeed().applies(problem(Gravity(1), N=30), ctx) is not None   # N/2 < 20 links


@pytest.mark.parametrize("closed_form", [True, False])
def test_a_certificate_ends_the_cascade(closed_form, monkeypatch):
    """Gravity against bridge load in the no-equilibrium range: a certificate answers - the closed-form claim right
    after the theory's starts (eqopt.solvers.bridge_claim; the shooting never runs), or with
    ZERO_TENSION.closed_form_claim off the searches' certificate (N/2 < 20: no coarse seed)."""
    from eqopt.solvers import settings
    monkeypatch.setattr(settings, "ZERO_TENSION", dataclasses.replace(settings.ZERO_TENSION,
                                                                      closed_form_claim=closed_form))
    pr = problem(Gravity(1) - Bridge(1.0727272727272728), N=30)
    ctx = new_context(pr, SolveOptions())
    raw = drive(pr, ctx)
    assert raw.status is Status.NO_EQUILIBRIUM
    last = "LumpedBridgeClaim" if closed_form else "NoEquilibriumCertificate"
    assert isinstance(ctx.trace[-1][1], Certificate) and ctx.trace[-1][0] == last
    ran = [name for name, out in ctx.trace if not isinstance(out, NotApplicable)]
    assert ("Shooting(NO_SMOOTH_STATE)" in ran) is not closed_form
    assert raw.iterations == ctx.iterations and np.all(np.isfinite(raw.nodes))
