"""Regime verdicts about the string (eqopt.verdict): resolution-robust and consistent with the theory.

Reference facts come from the continuum theory, not from eqopt's discrete answers:
* the exact ranges (eqopt.theory.nonsmooth_range, closed forms for g - p and g - w, Theorem 1 for the
  g - h lower end) say where no smooth state exists;
* the non-smooth families (docs/regimes.md, eqopt.families): g - p strands + zero-tension legs
  (degenerate) inside [1, L/x0]; g - w two catenary arcs meeting at a downward kink for every
  w/g > 1; g - h no kinked state except the wedge at h/g = x0/L, self-contact inside its range;
* eqopt.theory.smooth_solution's minimum tension for the smooth g - h sags (0.015, 0.008, 0.0016
  at h/g = 0.62, 0.64, 0.66, L/x0 = 1.5).
The default run holds the issue's listed cases (each with its physical reason) and unit tests; the
full grid over p, w, h x N in {50, 100, 200, 400} is marked slow.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, Regime, Scene, SolveOptions, Wind, solve
from eqopt.families import candidate_starts, theory_statement
from eqopt.testing import assert_verdict
from eqopt.theory import catenary_parameter, smooth_solution
from eqopt.verdict import Confidence, LevelEvidence, _track_kinks

SECOND = {"p": Bridge, "w": Wind, "h": Pressure}


def _scene(kind, lam, ratio=1.5, N=100):
    load = Gravity(1.0) if kind == "g" else Gravity(1.0) - SECOND[kind](lam)
    return Scene(length=ratio, span=(1.0, 0.0), load=load, segments=N)


def _verdict(kind, lam, ratio=1.5, N=100):
    return solve(_scene(kind, lam, ratio, N), verify=True)


# ---------------------------------------------------------------------------
# the cases
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("lam, continuum_tmin", [(0.62, 0.015), (0.64, 0.008), (0.66, 0.0016)])
def test_pressure_below_wedge_onset_is_smooth(lam, continuum_tmin):
    """g - h below x0/L = 2/3 (L/x0 = 1.5): Theorem 1 gives the smooth sag, and no kinked state exists
    (only straight legs reach T = 0: the wedge at h/g = x0/L alone).  At N = 100 one nodal load is
    0.015 g x0, above the continuum minimum tension at 0.66, so the discrete answer looks kinked; the
    verdict must still be smooth and report the continuum minimum tension (smooth_solution: 0.015,
    0.008, 0.0016; the extrapolated/continuum value must match it to 25 %, the N = 50/100
    Richardson step's remaining O(l^2) error for the near-kink)."""
    r = _verdict("h", lam)
    v = assert_verdict(r, Regime.SMOOTH, require_theory=True)
    ref = smooth_solution(r.scene).min_tension
    assert ref == pytest.approx(continuum_tmin, rel=0.1, abs=5e-4)
    assert v.min_tension_extrapolated == pytest.approx(ref, rel=0.25)


def test_gravity_alone_deep_catenary_is_not_kinked():
    """Gravity alone at L/x0 = 10: the catenary is smooth with T >= H > 0; its tight vertex turns by
    a large angle per link at N = 100 and looked kinked.  Between N = 50 and 100 the vertex tension
    converges (does not halve) and the turning angle halves: smooth."""
    v = assert_verdict(_verdict("g", 0.0, ratio=10.0), Regime.SMOOTH, require_theory=True)
    assert not any(k.physical for k in v.kinks)
    assert v.kinks and all(k.fall > 0.7 or k.persist < 0.75 for k in v.kinks)


def test_taut_string_is_not_degenerate():
    """g - 0.5p at L/x0 = 1 + 1e-4: a taut smooth sag (minimum tension ~10 g x0, hundreds of nodal
    loads) with no zero-tension link; a singular active-set Jacobian is not a family of equilibria."""
    r = _verdict("p", 0.5, ratio=1.0 + 1e-4)
    v = assert_verdict(r, Regime.SMOOTH, require_theory=True)
    assert all(lv.zero_tension_links == 0 for lv in v.levels)
    assert min(lv.min_tension_nodal for lv in v.levels) > 100


def test_sharp_wind_kink_is_kinked_not_self_contact():
    """g - w at w/g = 2.4, L/x0 = 1.5 (inside the exact range (1, cosh z)): no smooth state, but two
    inverted catenary arcs meet at a downward kink whose sides leave at +-theta_w = arccos(1/2.4)
    (65.4 degrees, an opening of 49 degrees).  The discrete contact distance l between nodes two
    links apart forbids openings below 60 degrees, so the raw answer is a self-contact with forces
    the string does not have (or no_equilibrium); the verdict re-solves without self-contact (no
    crossing) and finds the kink at both resolutions: tension halving, angle persisting.  That V is the
    verdict's evidence (``verdict.results``); the state returned stays one of the scene as asked for, which
    keeps non-adjacent nodes the contact distance apart (a SOLVED state breaking it would be a wrong answer)."""
    r = _verdict("w", 2.4, N=100)
    v = assert_verdict(r, Regime.KINKED, require_theory=True)
    k = [t for t in v.kinks if t.physical]
    assert len(k) == 1 and abs(k[0].s - 0.75) < 0.05  # the kink at mid-length
    theta = math.acos(1.0 / 2.4)
    free = v.results[0]                                # the V without self-contact, at N = 100
    slopes = free.slopes
    assert abs(abs(slopes[len(slopes) // 2]) - theta) < 0.05  # the arcs leave the kink at the critical root
    assert not free.contacts or all(c.force == 0 for c in free.contacts)
    # no pair inside the contact distance beyond round-off: pairs resting at exactly l (active contacts)
    # measure depths of ~1e-15 l, a hundred-fold margin below stays far under the check's own limit
    assert r.residuals.ok and r.residuals.self_contact < 1e-13


def test_pressure_inside_range_is_self_contact():
    """g - h at h/g = 0.8 (inside [x0/L, upper end]): no smooth and no kinked state; the paper's
    double strand in self-contact, at both resolutions."""
    assert_verdict(_verdict("h", 0.8), Regime.SELF_CONTACT, require_theory=True)


# ---------------------------------------------------------------------------
# unit tests: the kink tracking, the theory statements, the candidates, the option
# ---------------------------------------------------------------------------
def _level(N, kinks, nodal):
    return LevelEvidence(N, "solved", "kinked", 0.0, nodal, tuple(kinks), 0, "", None)


def test_kink_tracking_separates_kinks_from_bends():
    """A kink keeps its angle and its tension halves with N (one nodal load); a smooth bend's discrete
    turning halves and its tension converges.  Synthetic levels, numbers by construction."""
    f = _level(100, [(0.75, 0.01, 0.8), (0.3, 0.05, 0.02)], 0.015)
    c = _level(50, [(0.76, 0.02, 0.8), (0.31, 0.05, 0.04)], 0.03)
    kink, bend = _track_kinks(f, c, 0.03)
    assert kink.physical and kink.fall == pytest.approx(0.5) and kink.persist == pytest.approx(1.0)
    assert not bend.physical and bend.persist == pytest.approx(0.5)
    lone = _track_kinks(_level(100, [(0.2, 0.01, 0.8)], 0.015), c, 0.03)[0]
    assert not lone.physical  # no kink near s = 0.2 at the other resolution


@pytest.mark.parametrize("kind, lam, allowed", [
    ("p", 0.9, {Regime.SMOOTH}), ("p", 1.2, {Regime.DEGENERATE}), ("p", 1.6, {Regime.SMOOTH}),
    ("w", 0.9, {Regime.SMOOTH}), ("w", 1.2, {Regime.KINKED}), ("w", 2.4, {Regime.KINKED}),
    ("w", 3.0, {Regime.SMOOTH, Regime.KINKED}), ("h", 0.6, {Regime.SMOOTH}), ("h", 0.8, {Regime.SELF_CONTACT}),
    ("h", 1.5, {Regime.SMOOTH, Regime.SELF_CONTACT}),
])
def test_theory_statements(kind, lam, allowed):
    """The regimes the theory allows at L/x0 = 1.5 (cosh z = 2.63, h upper end 1.2967: ranges)."""
    st = theory_statement(_scene(kind, lam))
    assert set(st.allowed) == allowed


def test_theory_is_silent_at_range_ends_and_off_the_pairs():
    """At a range end the discrete answer depends on the side N falls on; with y0 != 0 or another load
    the theory here does not decide."""
    assert theory_statement(_scene("p", 1.5)) is None
    assert theory_statement(_scene("w", math.cosh(catenary_parameter(1.5)))) is None
    assert theory_statement(Scene(length=1.5, span=(1.0, 0.2), load=Gravity(1) - Wind(1.2))) is None


def test_candidates_are_exact_continuum_states():
    """The g - p candidate (strands + V of legs at theta_p) has length L, meets both supports, carries
    T = 0 on the legs and T = g x depth on the strands; the g - w candidate ends at theta_w at its kink."""
    sc = _scene("p", 1.2, N=200)
    for cand in candidate_starts(sc):
        d = np.diff(cand.nodes, axis=0)
        assert np.hypot(*d.T).sum() == pytest.approx(1.5, rel=1e-12)
        assert np.allclose(cand.nodes[[0, -1]], [[0, 0], [1, 0]], atol=1e-12)
        legs = np.abs(d[:, 0]) > 1e-9
        assert np.all(cand.tension[legs] == 0) and np.all(cand.tension >= 0)
        inner = legs & (np.abs(np.arctan2(d[:, 1], d[:, 0])) > 0)
        assert np.allclose(np.abs(np.cos(np.arctan2(d[inner, 1], d[inner, 0]))), 1 / 1.2, atol=1e-9)
    (w,) = candidate_starts(_scene("w", 2.0, N=200))
    slopes = np.arctan2(*np.diff(w.nodes, axis=0).T[::-1])
    assert abs(slopes[99]) == pytest.approx(math.acos(0.5), abs=1e-9)


def test_verify_option_is_validated():
    with pytest.raises(ValueError, match="verify"):
        SolveOptions(verify="yes")
    assert solve(_scene("g", 0.0, ratio=1.2, N=40)).verdict is not None   # the default: a verdict
    assert solve(_scene("g", 0.0, ratio=1.2, N=40), verify=False).verdict is None


def test_verdict_record_is_plain_data():
    v = _verdict("h", 0.6, N=60).verdict
    d = v.as_dict()
    assert d["regime"] == "smooth" and d["levels"][0]["segments"] == 60 and d["levels"][1]["segments"] == 30
    assert v.confidence is Confidence.THEORY_AND_RESOLUTIONS and v.cost > 0


# ---------------------------------------------------------------------------
# the regime-consistency grid (slow)
# ---------------------------------------------------------------------------
GRID = [("p", 0.9), ("p", 1.1), ("p", 1.3), ("p", 2.0),
        ("w", 0.8), ("w", 1.2), ("w", 2.0), ("w", 2.4), ("w", 3.0),
        ("h", 0.6), ("h", 0.64), ("h", 0.66), ("h", 0.7), ("h", 0.9), ("h", 1.2), ("h", 1.5)]


@pytest.mark.slow
@pytest.mark.parametrize("kind, lam", GRID)
def test_verdict_does_not_flip_with_N(kind, lam):
    """At L/x0 = 1.5 across and around the critical ranges (p: [1, 1.5]; w: (1, 2.63); h: [2/3, 1.2967]):
    the verdict at N = 50, 100, 200, 400 is one regime, and one the theory allows."""
    seen = {}
    for N in (50, 100, 200, 400):
        r = _verdict(kind, lam, N=N)
        assert r.verdict.agrees_with_theory, (N, r.verdict.regime, r.verdict.note, r.verdict.levels)
        seen[N] = r.verdict.regime
    assert len(set(seen.values())) == 1, seen


def test_no_equilibrium_needs_a_residual_bounded_away_from_zero():
    """no_equilibrium about the string needs >= 1e-2 nodal loads at both resolutions, not falling faster
    than 0.4x per halving (the issue's certificates rested on 0.004 nodal loads; a residual falling
    like 1/N^2 is a lumping effect).  Synthetic levels, numbers by construction."""
    from eqopt.verdict import _no_equilibrium

    def lv(N, res):
        return LevelEvidence(N, "no_equilibrium", "no_equilibrium", float("nan"), 1.0 / N, (), 0, "", res)

    assert _no_equilibrium(lv(100, 0.1), lv(50, 0.12))[0]
    assert not _no_equilibrium(lv(100, 0.004), lv(50, 0.005))[0]
    assert not _no_equilibrium(lv(100, 0.02), lv(50, 0.08))[0]
    assert not _no_equilibrium(lv(100, None), lv(50, 0.1))[0]


def test_a_small_n_verdict_compares_three_distinct_resolutions():
    """N = 20 (below 2 MIN_SEGMENTS): the comparison level is 2N = 40; where a third resolution is needed it
    is 4N, not 2N again (the two levels compared were both 40 links, and the Richardson step divided by zero:
    the fuzz pass's bridge load on a sloped span, L = 1.665, span (0.5, -0.241), N = 20)."""
    from eqopt import Bridge, Scene
    res = solve(Scene(1.66521, (0.5, -0.241047), Bridge(1), segments=20))
    assert res.success and res.verdict is not None
    sizes = [lv.segments for lv in res.verdict.levels]
    assert len(set(sizes[:2])) == 2, sizes


def test_one_resolution_suffices_where_the_theory_allows_only_the_smooth_state():
    """g - p at p/g = 0.5, L/x0 = 1.5: outside Corollary 1's range [1, L/x0] the theory allows the smooth sag
    only (no kinked, contact or zero-tension state of the string).  A smooth discrete state there is the smooth
    string whatever its smallest tension: the default verdict needs no second resolution (issue 19's cost
    target for smooth points).  Its smallest tension is below the tension-only threshold (16 nodal loads), so
    this is the theory's path, not the clear-tension one.  Where the theory allows more than the smooth state
    (g - h above its range: the arch or the contact branch) a low-tension state still gets two resolutions."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.5), segments=100))
    v = res.verdict
    assert res.regime is Regime.SMOOTH and v.confidence is Confidence.THEORY_ONE_RESOLUTION
    assert len(v.levels) == 1 and v.levels[0].min_tension_nodal < 16
    arch = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(1.9), segments=100))
    assert arch.regime is Regime.SMOOTH
    assert arch.verdict.confidence is not Confidence.THEORY_ONE_RESOLUTION
