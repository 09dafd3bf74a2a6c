"""Traced branches of the g - p and g - w pairs (L/x0 = 1.5, x0 = 1, g = 1, level supports) against the
continuum theory of the paper's Section 3 and docs/regimes.md.

References (tests/reference_pairs.py, closed forms and one scipy root each, independent of eqopt):

* g - w, every smooth state is the catenary of length L (sag (cosh z - 1)/(2 z), sinh z / z = L/x0) with
  T = K g (sec a - w/g): the hanging one loses tension at its vertex at w/g = 1, the inverted one at its
  supports at w/g = cosh z (the exact range [1, cosh z] of eqopt.theory.ranges);
* g - w, w/g > 1: the kinked V of two catenary arcs meeting at a downward kink with sides at +-theta_w;
* g - p, the arch's limit at p/g = L/x0 (Corollary 1's upper end) is the upward wedge of length L,
  rise sqrt(L^2 - x0^2)/2, where all tension vanishes;
* g - p inside (1, L/x0): the non-smooth states form a family (zero-tension legs at +-theta_p, vertical
  strands) that a discrete model has only at isolated p/g (integer link counts), so the equilibrium
  curve through one is vertical: the parameter stays fixed while the shape moves.

The discrete model converges to these with observed orders (measured in studies/pair_diagrams.py at
N = 50 ... 400); each test asserts the order between N = 50 and 100 (error ratio within +-25 % of 4 for
O(1/N^2), of 2 for O(1/N)) and an error bound at N = 100 about 1.3x the observed one, so a change of
the branch followed, or a wrong limit, fails.
"""

import math

import numpy as np
import pytest

import eqopt
from eqopt.continuation import scene_at, trace
from reference_pairs import catenary_depth, catenary_z, kinked_v, wedge_rise

ELL = 1.5
STEP = dict(ds=0.05, ds_max=0.15, max_points=200)


def string(N):
    return eqopt.Scene(ELL, (1.0, 0.0), eqopt.Load(g=1.0), segments=N)


@pytest.fixture(scope="module")
def wind_up():
    """The g - w branch traced up from w/g = 0 to 2.2 at N = 50 and 100 (no stability: speed)."""
    return {N: trace(string(N), "w", 0.0, 2.2, stability=False, **STEP) for N in (50, 100)}


def test_hanging_catenary_is_the_catenary_until_its_vertex_goes_slack_at_w_equal_g(wind_up):
    dev, ends = {}, {}
    for N, tr in wind_up.items():
        first = tr.events[0]
        assert "goes slack" in first.detail
        ends[N] = first.value - 1.0
        before = [p for p in tr.points if p.value < first.value]
        assert all(p.row.check_ok and p.row.active_links == N for p in before)
        dev[N] = max(abs(p.row.sag - catenary_depth(ELL)) for p in before)
    # observed: vertex slack at w/g - 1 = 3.8e-3 (N = 50), 9.2e-4 (100); sag deviation 5.7e-4, 1.4e-4
    assert 0 < ends[100] < 1.2e-3 and 3.0 < ends[50] / ends[100] < 5.0
    assert dev[100] < 1.8e-4 and 3.0 < dev[50] / dev[100] < 5.0


def test_beyond_w_equal_g_the_trace_follows_the_kinked_v(wind_up):
    """After the vertex links go slack the branch continues (the discrete kink: a node between two slack
    links) through w/g = L/x0 to 2.2, every state passing the independent check, converging to the
    continuum kinked V (observed sag error at w/g = 2: -1.76e-2 at N = 50, -8.8e-3 at N = 100: O(1/N),
    the two slack links at the kink)."""
    err = {}
    for N, tr in wind_up.items():
        assert tr.status == "stop", tr.message
        kinked = [p for p in tr.points if p.row.active_links == N - 2]
        assert kinked and kinked[0].value < 1.01 and kinked[-1].value == pytest.approx(2.2, abs=1e-9)
        assert all(p.row.check_ok for p in kinked)
        v = np.array([p.value for p in kinked])
        err[N] = float(np.interp(2.0, v, [p.row.sag for p in kinked])) - kinked_v(ELL, 2.0)[0]
    assert abs(err[100]) < 0.012 and 1.5 < err[50] / err[100] < 2.5


@pytest.mark.slow  # slow: a long trace to the slack end (reference case)
def test_inverted_catenary_ends_where_its_supports_go_slack_near_cosh_z():
    """Traced down from w/g = 4: stable, the catenary's shape (rise to O(1/N^2)), until an end link goes
    slack below cosh z; observed cosh z - end = 4.5e-2 (N = 50), 2.3e-2 (100): O(1/N); the Richardson
    value 2 end(100) - end(50) is 1.9e-4 from cosh z."""
    ch = math.cosh(catenary_z(ELL))
    ends = {}
    for N in (50, 100):
        tr = trace(string(N), "w", 4.0, 1.0, stability=(N == 50), max_points=40, ds=0.05, ds_max=0.15)
        ev = tr.events[0]
        # both end links at once (symmetry), one event: before the rows were grouped, round-off (the BLAS
        # kernel) picked one end and with it the rest of the trace
        assert ev.detail.split(":")[0] == f"link 0 goes slack and link {N - 1} goes slack", ev.detail
        ends[N] = ev.value
        before = [p for p in tr.points if p.row.arclength < ev.arclength]
        assert max(abs(p.row.rise - catenary_depth(ELL)) for p in before) < 1e-4
        if N == 50:
            assert {p.row.stability for p in before if p.value > ev.value + 0.05} == {"stable"}
    assert 0 < ch - ends[100] < 0.03 and 1.6 < (ch - ends[50]) / (ch - ends[100]) < 2.4
    assert abs(2 * ends[100] - ends[50] - ch) < 1e-3


@pytest.mark.slow
def test_the_trace_past_the_inverted_catenarys_end_does_not_retrace_its_branch():
    """Issue 19 section 4 (g - w near 2.6).  Traced up from w/g = 1 at N = 20, the branch passes the hanging V,
    turns at a fold and comes back as the inverted catenary, whose end links then go slack one pair after the
    other (corners, folds and branch points of the N-link problem, all near the string's end of family cosh z:
    observed 2.47..2.79 at N = 20, 2.58..2.70 at N = 50, closing in on cosh z = 2.63).  At w/g = 2.4688 three
    events cycle back onto the stretch already traced: before, the trace then retraced its whole branch,
    reporting every special point a second time (twenty in all at N = 50) and ending back at w/g = 1."""
    ch = math.cosh(catenary_z(ELL))
    tr = trace(string(20), "w", 1.0, 4.0, stability=False, ds=0.05, ds_max=0.15, max_points=300)
    assert tr.status == "active-set end", tr.message
    assert "lead back onto the branch already traced" in tr.message
    # no fold or branch point is reported twice (same kind at the same parameter and shape; several events
    # may share one point, the rows changing there in turn)
    smooth = [sp for sp in tr.special if sp.kind != "event"]
    assert smooth
    for i, a in enumerate(smooth):
        for b in smooth[:i]:
            same = a.kind == b.kind and abs(a.value - b.value) < 1e-8 and np.max(np.abs(a.nodes - b.nodes)) < 1e-8
            assert not same, (a.kind, a.value, a.detail)
    late = [sp for sp in tr.special if sp.arclength > tr.folds[0].arclength]   # after the V's fold
    assert late and all(abs(sp.value - ch) < 0.25 for sp in late), [(sp.kind, sp.value) for sp in late]


# N = 100 in the slow set (the same assertions at the finer resolution, ~1 s of CPU); N = 50 by default
@pytest.mark.parametrize("N", [50, pytest.param(100, marks=pytest.mark.slow)])
def test_bridge_arch_ends_at_the_wedge_where_tension_vanishes(N):
    """Traced down from p/g = 3: stable above p/g = 2; the smooth arch ends at its first special point (an
    event: a link at the apex goes slack) at p/g = L/x0 to 1e-5 with the wedge's rise (observed gap below
    1e-7 at N = 50 and 100), its tensions having fallen below 5 % of those at p/g = 3.  (What the trace
    does after that, at the tensionless wedge, is not asserted: corners and contact events at p/g = 1.5.)"""
    tr = trace(string(N), "p", 3.0, 1.0, stability=(N == 50), max_points=40, ds=0.05, ds_max=0.15)
    end = tr.special[0]
    before = [p for p in tr.points if p.row.arclength < end.arclength]
    if N == 50:
        assert {p.row.stability for p in before if p.value > 2.0} == {"stable"}
    assert end.kind == "event" and abs(end.value - ELL) < 1e-5
    assert abs(end.rise - wedge_rise(ELL)) < 2e-3
    assert before[-1].row.min_tension < 0.05 * before[0].row.min_tension


def test_degenerate_bridge_state_is_traced_along_its_family_at_fixed_p():
    """The discrete degenerate state at p/g = 1.2, N = 50 of strands and a downward V of legs at +-theta_p
    (eqopt.families' candidate, converged by the trace's corrector; family dimension 1) starts a trace that
    never leaves p/g = 1.2 (to 1e-9) while its shape moves (sag over > 1e-2), and locates nothing on it
    (before FAMILY_TANGENT_FLOOR it reported 7 'folds' at 1.2 in 10 points).  The state `solve` returns there
    is the constructed zero-tension chain with two slack links (degenerate too), whose family at fixed p/g
    has more than one dimension: no unique tangent, so the trace refuses it with a clear error."""
    from eqopt.families import candidate_starts
    sc = string(50)
    eq = eqopt.solve(scene_at(sc, "p", 1.2))
    assert eq.regime.value == "degenerate"
    with pytest.raises(ValueError, match="no unique tangent"):
        trace(sc, "p", 1.2, 1.5, initial=eq, ds=0.05, ds_max=0.15, max_points=10, stability=False)
    legs = [c for c in candidate_starts(scene_at(sc, "p", 1.2)) if "downward V" in c.name]
    tr = trace(sc, "p", 1.2, 1.5, initial=legs[0].nodes, ds=0.05, ds_max=0.15, max_points=10, stability=False)
    assert np.ptp(tr.column("value")) < 1e-9
    assert np.ptp(tr.column("sag")) > 1e-2
    assert all(tr.column("check_ok"))
    # the tangent's parameter component is round-off there: no fold or branch point is reported
    assert not tr.folds and not tr.branch_points


@pytest.mark.slow  # slow: traces at four resolutions up to N = 400 (a convergence reference case)
def test_kinked_v_fold_converges_to_the_continuum_fold():
    """The kinked V turns back at a fold where the two roots of the continuum family merge
    (tests/reference_pairs.kinked_v_fold: 3.2573118 at L/x0 = 1.5); observed traced fold - continuum:
    3.3e-3 (N = 50), 1.7e-3 (100), 8.7e-4 (200), 4.4e-4 (400; studies/pair_diagrams.md): O(1/N).  The bounds
    are those of N = 50 and 100 with margin; a fold of another branch fails them."""
    from reference_pairs import kinked_v_fold
    ref = kinked_v_fold(ELL)
    err = {}
    for N in (50, 100):
        tr = trace(string(N), "w", 0.0, 4.0, stability=False, max_folds=1, **STEP)
        assert tr.status == "folds", tr.message
        err[N] = tr.folds[0].value - ref
    assert 0 < err[100] < 2.3e-3 and 1.5 < err[50] / err[100] < 2.5
