"""The closed form on the lumped g - p model inside Corollary 1's range and the claim built on it
(eqopt.solvers.bridge_claim; issue 24 goal 2: p/g = 1.073 and 1.13 at N = 100 and 400, L/x0 = 1.5).

References: the two facts of the module docstring, each checked against an independent computation (the fold
geometry sampled over the whole band; the lumped recursion against eqopt's own nodal forces; the stripes by brute
force over a grid of tensions and first slopes), and the answers of the whole cascade (the searches the claim leaves
out, ZERO_TENSION.closed_form_claim = False) at the same scenes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from eqopt.loads import Bridge, Gravity
from eqopt.result import Regime, Status
from eqopt.scene import Scene
from eqopt.solve import solve
from eqopt.verdict import Confidence
from eqopt.solvers import settings
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.bridge_claim import (CLAIM_NAME, fold_free_chain, fold_gap_bound, lumped_exclusion,
                                        taut_tension_bound)
from eqopt.solvers.zero_tension import zero_tension_states

#: the bench's ratios (studies/bench_grid.py: linspace(0.3, 2, 12)[5]) and the issue's 1.13
P1073, P113 = 0.3 + 5 * 1.7 / 11, 1.13


def problem(r, N, L=1.5, **kw):
    return DiscreteProblem.from_scene(Scene(L, (1.0, 0.0), Gravity(1) - Bridge(r), segments=N, **kw))


def full_search(monkeypatch):
    monkeypatch.setattr(settings, "ZERO_TENSION", dataclasses.replace(settings.ZERO_TENSION, closed_form_claim=False))


@pytest.mark.parametrize("rho", [0.87, 1 / 1.13, 1 / P1073, 0.99])
def test_fold_gap_bound_is_the_largest_gap_across_a_chain_fold(rho):
    """Two consecutive zero-tension links of opposite dx, projections u and 2 rho - u (u over the whole band
    [2 rho - 1, 1], both rise signs): the nodes either side are at most 2 sin theta_p link lengths apart, attained
    at u = rho (reference: the sampled geometry; tolerance: round-off of the sampled distances, and the band sampled
    finely enough that its maximum is within 1e-6 of the attained one)."""
    u = np.linspace(2 * rho - 1, 1.0, 20001)
    w = 2 * rho - u
    hu, hw = np.sqrt(1 - u * u), np.sqrt(1 - w * w)
    gaps = [np.hypot(u - w, hu + sw * hw) for sw in (1.0, -1.0)]      # link j+1 rising with j, or against it
    worst = max(float(np.max(g)) for g in gaps)
    bound = fold_gap_bound(rho)
    assert worst <= bound * (1 + 1e-12)
    assert worst >= bound - 1e-6
    assert math.isclose(bound, 2 * math.sin(math.acos(rho)), rel_tol=1e-14)
    assert (bound < 1.0) is (rho > math.sqrt(3) / 2)                  # below the contact distance iff p/g < 2/sqrt 3


def _taut_chain(h, v1, N, rho):
    """The lumped taut recursion from v_1 at horizontal tension h (units |q| l), solved by bisection (unique for
    h >= the bound: both sides increasing)."""
    def c(v):
        return h / np.hypot(h, v)
    v = [np.asarray(v1, dtype=float)]
    for _ in range(N - 1):
        target = v[-1] - 0.5 * c(v[-1]) + rho
        lo, hi = target - 2.0, target + 2.0                           # F(v) = v + c(v)/2 is within [v, v + 1/2]
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            below = mid + 0.5 * c(mid) < target
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        v.append(0.5 * (lo + hi))
    v = np.array(v)                                                   # (N, ...) over the first slopes given
    return c(v), v / np.hypot(h, v)


def test_the_recursion_is_the_lumped_model_and_monotone_above_the_bound():
    """The node balance v_{j+1} + c_{j+1}/2 = v_j - c_j/2 + rho the second fact rests on is eqopt's own lumped
    model: a chain built from it has zero net force at every interior node by LoadModel.forces (tolerance: round-off
    of O(N) sums of O(1) forces, and the bisection's 2^-80).  And the map's monotonicity bound is sharp: the
    derivative of v + c(v)/2 is >= 0 for h >= 1/(3 sqrt 3), negative somewhere at 0.95 of it."""
    r, N = 1.13, 24
    pr = problem(r, N)
    l = pr.l
    W = float(pr.model.link_weight[0])
    qabs = W * r / l                                        # |q| in the problem's units: rho = W / (|q| l) = g/p
    rho = W / (qabs * l)
    hb = taut_tension_bound(qabs, l) / (qabs * l)
    assert math.isclose(hb, 1 / (3 * math.sqrt(3)), rel_tol=1e-14)
    for h, v1 in [(0.5, -3.0), (hb, -1.0), (2.0, 0.3)]:
        c, s = _taut_chain(h, v1, N, rho)
        nodes = np.vstack([[0.0, 0.0], np.cumsum(np.column_stack([c, s]) * l, axis=0)])
        T = qabs * l * h / c                               # T_j = H / cos a_j
        e = np.column_stack([c, s])
        F = pr.model.forces(nodes)
        net = T[1:, None] * e[1:] - T[:-1, None] * e[:-1] + F[1:-1]
        assert np.max(np.abs(net)) <= 1e-12 * W * N
    x = np.linspace(-5, 5, 200001)
    for h, ok in [(hb, True), (0.95 * hb, False)]:
        Fv = x * h + 0.5 / np.hypot(1.0, x)                # v + c(v)/2 at v = x h
        assert bool(np.min(np.diff(Fv)) >= -1e-15) is ok


def test_no_taut_state_at_or_above_the_bound_brute_force():
    """Fact 2 by brute force: on a grid of h >= 1/(3 sqrt 3) and first link slopes, every taut chain of the lumped
    recursion lies in one stripe - all links steeper up than theta_p (sum of sines > 0), all steeper down (< 0), or
    all within theta_p (sum of cosines >= N rho > X0) - so none closes on level supports with p/g < L/x0."""
    N, rho = 40, 1 / 1.13
    X0 = N / 1.5
    hb = 1 / (3 * math.sqrt(3))
    for h in hb * np.array([1.0, 1.5, 4.0, 20.0]):
        c, s = _taut_chain(h, h * np.linspace(-6, 6, 241), N, rho)
        up, down = np.all(s > 0, axis=0), np.all(s < 0, axis=0)
        flat = np.sum(c, axis=0) >= N * rho * (1 - 1e-12)
        assert np.all(up | down | flat) and N * rho > X0


@pytest.mark.parametrize("r, N", [(P1073, 100), (P113, 100), (P113, 400), (1.08, 30)])
def test_exclusion_holds_where_no_chain_fits_and_the_construction_agrees(r, N):
    """Where the closed form applies, the zero-tension construction (an independent enumeration, up to 3 folds)
    builds only folded chains, and every one of them has a node pair closer than the contact distance l."""
    pr = problem(r, N)
    ex = lumped_exclusion(pr)
    assert ex is not None and ex.fold_gap < 1.0
    # the bound in the scene's units: p l / (3 sqrt 3) with g = 1, p = r, l = L / N
    assert math.isclose(ex.tension_bound, r * (1.5 / N) / (3 * math.sqrt(3)), rel_tol=1e-12)
    for st in zero_tension_states(pr):
        assert st.folds
        d = np.hypot(*(st.nodes[:, None, :] - st.nodes[None, :, :]).transpose(2, 0, 1))
        far = np.abs(np.subtract.outer(np.arange(N + 1), np.arange(N + 1))) >= 2
        assert np.min(d[far]) < pr.l * (1 - 1e-9)


def test_exclusion_does_not_apply_where_a_state_may_exist():
    """No claim where a fold-free chain fits (p/g = 1.2, N = 50: 40 links at +-theta_p span x0 exactly, the
    degenerate family), where folds may honour the contact distance (p/g = 1.16 > 2/sqrt 3), off level supports,
    without self-contact, or outside the range."""
    assert fold_free_chain(50, 50 / 1.5, 1 / 1.2, 1e-8) == 40
    assert lumped_exclusion(problem(1.2, 50)) is None
    assert lumped_exclusion(problem(1.16, 100)) is None
    assert lumped_exclusion(problem(P113, 100, self_contact=False)) is None
    tilted = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.1), Gravity(1) - Bridge(P113), segments=100))
    assert lumped_exclusion(tilted) is None
    assert lumped_exclusion(problem(0.9, 100)) is None


def test_claim_at_the_issue_point_is_closed_form_and_cheap():
    """p/g = 1.13, N = 100 (issue 24): NO_EQUILIBRIUM by the closed form right after the theory's starts (no
    shooting, no least squares, no N/2 seed, no smooth homotopy), the string's verdict degenerate by the theory."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(P113), segments=100))
    assert res.status is Status.NO_EQUILIBRIUM and res.discrete_regime is Regime.NONE
    assert res.stats.native_status == CLAIM_NAME
    ne = res.evidence.no_equilibrium
    assert "proved" in ne.certificate and "not excluded" in ne.certificate
    assert set(res.evidence.theory_starts_failed) == {"strands + upward V of legs at theta_p",
                                                      "strands + downward V of legs at theta_p"}
    assert not any("shooting" in a or "Levenberg" in a or "N/2" in a for a in res.evidence.attempts)
    # each theory start: one active-set round of at most ZERO_TENSION.theory_start_stagnation flat steps
    starts = [a for a in res.evidence.attempts if a.startswith("Newton from the theory's")]
    assert len(starts) == 2 and all(a.endswith(", 1 rounds)") for a in starts)
    assert res.regime is Regime.DEGENERATE and res.verdict.confidence is Confidence.THEORY


@pytest.mark.parametrize("r, N", [(1.12, 60), (1.04, 100)])
def test_claim_gives_the_full_searchs_answer(r, N, monkeypatch):
    """The same status, N-link regime and verdict as the whole cascade (every search run, none finds a state)."""
    sc = Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(r), segments=N)
    fast = solve(sc)
    full_search(monkeypatch)
    full = solve(sc)
    assert fast.stats.native_status == CLAIM_NAME and full.stats.native_status != CLAIM_NAME
    for res in (fast, full):
        assert res.status is Status.NO_EQUILIBRIUM and res.discrete_regime is Regime.NONE
    assert (fast.regime, fast.verdict.confidence) == (full.regime, full.verdict.confidence)


def test_claim_keeps_a_state_the_theory_start_reaches():
    """p/g = 1.073, N = 400: the theory's upward V converges to the kinked small-tension state (H ~ 0.004 |q| l,
    below the bound: the closed form does not exclude it) before any claim."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(P1073), segments=400), verify=False)
    assert res.status is Status.SOLVED and res.residuals.ok
    l = res.scene.link_length
    H = res.tension * np.diff(res.nodes[:, 0]) / l          # physical units: g = 1, p = P1073
    assert 0 < float(np.median(H)) < taut_tension_bound(P1073, l)


@pytest.mark.parametrize("r, N", [(1.06, 100), (1.02, 60)])
def test_verdict_on_a_kinked_lumped_state_inside_the_range_is_degenerate(r, N):
    """p/g = 1.06 at N = 100 and 1.02 at N = 60 (L/x0 = 1.5): the theory's upward V converges at N and N/2 to kinked
    small-tension states (strands + legs near theta_p).  The verdict called the string smooth (weak, "the theory
    allows only degenerate") - but Corollary 1 excludes a smooth state there (a theorem): the string's state is the
    degenerate family, of which these are the lumped form."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(r), segments=N))
    assert res.status is Status.SOLVED and res.discrete_regime is Regime.KINKED
    assert res.regime is Regime.DEGENERATE and res.verdict.confidence is Confidence.THEORY
    assert res.verdict.agrees_with_theory
