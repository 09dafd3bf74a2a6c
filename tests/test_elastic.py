"""Axial elasticity EA (issue 21 item 1): slack-capable elastic links, ``T = EA max(0, |d|/l - 1)``.

References: Irvine's elastic catenary in closed form (``eqopt.mooring.catenary``, its suspended case with the
seabed far below, CB < 0: the exact continuum line; its own tests check it against MoorPy and to 1e-10
against the profile equations), and the inextensible solves (EA -> infinity).  The discrete line lumps the
weight at the nodes and stretches each link by its midpoint tension, so its end forces converge to the
continuum's as O(1/N^2); the tests measure the order from the errors themselves.
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, Scene, SceneError, Wind, solve
from eqopt.check import check_equilibrium, link_measures
from eqopt.mooring import catenary

X0, Y0, W = 1.0, 0.1, 1.0


def _horizontal(res) -> float:
    """The horizontal tension, the same in every link of a line under vertical loads (read at link 0)."""
    d = res.nodes[1] - res.nodes[0]
    return float(res.tension[0] * d[0] / np.hypot(*d))


def _fairlead_vertical(res) -> float:
    """Vertical force of the right support on the line (the readout's reactions, O(l^2))."""
    return float(res.reactions.right[1])


@pytest.mark.parametrize("L, EA", [(1.2, 20.0), (0.98, 200.0)])
def test_irvine_elastic_catenary_second_order(L, EA):
    """Slack (L = 1.2 x0, strain ~2 %) and taut-short (L = 0.98 < chord 1.005: the line must stretch to reach)
    lines: the SOCP's horizontal tension and fairlead vertical force against Irvine's closed form.  Errors
    must fall by 4 (within 3.7-4.3: the next term of the expansion, O(1/N^4), is < 8 % of the leading one at
    N >= 25 here) per doubling of N, and the Richardson extrapolation of the last two levels must agree with
    the closed form to 1e-7 relative (the O(1/N^4) remainder at N = 200: ~1e-9)."""
    fAH, fAV, fBH, fBV, info = catenary(X0, Y0, L, EA, W * 1.0, CB=-10.0)
    H_ref, V_ref = -fBH, -fBV            # the line pulls the fairlead down and back: the support pushes back
    errs_h, errs_v, last = [], [], None
    for N in (25, 50, 100, 200):
        res = solve(Scene(L, (X0, Y0), Gravity(W), segments=N, ea=EA, self_contact=False), verify=False)
        assert res.success and res.method == "socp", res.message
        assert res.residuals.stretch < 1e-10          # the law holds (Newton polish: ~1e-14)
        h, v = _horizontal(res), _fairlead_vertical(res)
        errs_h.append(h - H_ref)
        errs_v.append(v - V_ref)
        last, prev = (h, v), last
    for errs in (errs_h, errs_v):
        ratios = np.array(errs[:-1]) / np.array(errs[1:])
        assert np.all((ratios > 3.7) & (ratios < 4.3)), (errs, ratios)
    h_rich = (4 * last[0] - prev[0]) / 3
    v_rich = (4 * last[1] - prev[1]) / 3
    assert h_rich == pytest.approx(H_ref, rel=1e-7)
    assert v_rich == pytest.approx(V_ref, rel=1e-7)


def test_stretched_length_matches_irvine():
    """The discrete line's stretched length sum |d_j| against the closed form's L_stretched: O(1/N^2)."""
    L, EA = 1.2, 20.0
    info = catenary(X0, Y0, L, EA, W, CB=-10.0, nNodes=50)[4]
    errs = []
    for N in (50, 100):
        res = solve(Scene(L, (X0, Y0), Gravity(W), segments=N, ea=EA, self_contact=False), verify=False)
        errs.append(float(np.sum(np.hypot(*np.diff(res.nodes, axis=0).T))) - info["L_stretched"])
    assert abs(errs[1]) < 1e-4 * L and 3.7 < errs[0] / errs[1] < 4.3, errs


def test_nlp_and_socp_agree_and_stiff_limit_is_inextensible():
    """The NLP (elastic energy with extensions as unknowns) and the SOCP give the same state (both exact for a
    dead load; 1e-8 x0: the NLP is at IPOPT's tolerance).  EA -> infinity: the elastic state approaches the
    inextensible one like 1/EA (the strain T/EA ~ 1e-4 ... 1e-6 moves the nodes by O(strain))."""
    sc = Scene(1.3, (X0, 0.0), Gravity(W), segments=60, ea=50.0, self_contact=False)
    a, b = solve(sc, method="socp", verify=False), solve(sc, method="nlp", verify=False)
    assert a.success and b.success
    np.testing.assert_allclose(a.nodes, b.nodes, atol=1e-8)
    np.testing.assert_allclose(a.tension, b.tension, rtol=1e-7)
    rigid = solve(sc.replace(ea=None), verify=False)
    gaps = []
    for EA in (1e3, 1e4, 1e5):
        el = solve(sc.replace(ea=EA), verify=False)
        gaps.append(float(np.max(np.abs(el.nodes - rigid.nodes))))
    assert gaps[2] < 1e-5 and 8.0 < gaps[0] / gaps[1] < 12.0 and 8.0 < gaps[1] / gaps[2] < 12.0, gaps


def test_live_load_elastic_on_the_nlp():
    """A conservative live load (gravity - pressure) with elastic links: auto picks the NLP; as EA grows the
    state approaches the inextensible NLP state like 1/EA."""
    base = Scene(1.3, (X0, 0.0), Gravity(1.0) - Pressure(0.5), segments=50, self_contact=False)
    rigid = solve(base, verify=False)
    gaps = []
    for EA in (1e3, 1e4):
        el = solve(base.replace(ea=EA), verify=False)
        assert el.success and el.method == "nlp", el.message
        gaps.append(float(np.max(np.abs(el.nodes - rigid.nodes))))
    assert 8.0 < gaps[0] / gaps[1] < 12.0, gaps


def test_equations_back_end_elastic():
    """The equations back-end (Newton with the law |d| = l (1 + T/EA) on the taut links): on a dead load it
    finds the SOCP's state (both exact: 1e-10 x0); under non-conservative loads (wind, bridge) its states
    approach the inextensible ones like 1/EA (ratios 8-12 per decade: the O(1/EA^2) term is < 5 % at
    EA >= 100 here); a line shorter than its chord under gravity and wind is solved and checked."""
    sc = Scene(1.3, (X0, Y0), Gravity(W), segments=60, ea=50.0, self_contact=False)
    a, b = solve(sc, method="socp", verify=False), solve(sc, method="equations", verify=False)
    assert b.success, b.message
    np.testing.assert_allclose(a.nodes, b.nodes, atol=1e-10)
    for load in (Gravity(1.0) + Wind(0.5), Bridge(1.0)):
        base = Scene(1.3, (X0, 0.0), load, segments=50, self_contact=False)
        rigid = solve(base, verify=False)
        gaps = []
        for EA in (1e2, 1e3, 1e4):
            el = solve(base.replace(ea=EA), verify=False)
            assert el.success and el.method == "equations", el.message
            gaps.append(float(np.max(np.abs(el.nodes - rigid.nodes))))
        assert 8.0 < gaps[0] / gaps[1] < 12.0 and 8.0 < gaps[1] / gaps[2] < 12.0, (load, gaps)
    short = solve(Scene(0.98, (X0, 0.0), Gravity(1.0) + Wind(0.3), segments=50, ea=100.0))
    assert short.success and short.method == "equations" and short.residuals.stretch < 1e-9   # Newton stops at SOLVER_TOL
    assert float(np.sum(np.hypot(*np.diff(short.nodes, axis=0).T))) > X0   # stretched past the chord


def test_the_check_knows_the_elastic_law():
    """The law's residual is the check's stretch: a correct state passes; the same state with the inextensible
    law, with tensions 1 % off, or with a tension on a slack link fails."""
    sc = Scene(1.2, (X0, Y0), Gravity(W), segments=40, ea=20.0, self_contact=False)
    res = solve(sc, verify=False)
    assert check_equilibrium(sc, res.nodes, res.tension).ok
    assert not check_equilibrium(sc.replace(ea=None), res.nodes, res.tension).ok   # links are stretched
    off = check_equilibrium(sc, res.nodes, res.tension * 1.01)
    assert not off.ok and any(f.startswith("stretch") for f in off.failures)
    # a slack link (shorter than l) carries nothing: a tension on it breaks the law / complementarity
    l = sc.link_length
    nodes = np.array([[0.0, 0.0], [0.5 * l, 0.0], [l, 0.0]])
    stretch, compl = link_measures(nodes, np.array([0.0, 0.0]), l, 1.0, ea=20.0)
    assert stretch == 0.0 and compl == 0.0
    stretch, compl = link_measures(nodes, np.array([0.1, 0.0]), l, 1.0, ea=20.0)
    assert compl > 0.0 and stretch == pytest.approx(0.1 / 20.0)


def test_short_line_valid_only_when_elastic_and_bad_ea_named():
    with pytest.raises(SceneError, match="length"):
        Scene(0.98, (1.0, 0.0), Gravity(1.0))
    assert Scene(0.98, (1.0, 0.0), Gravity(1.0), ea=100.0).ea == 100.0
    for bad in (0.0, -5.0, float("nan"), float("inf"), "stiff", True):
        with pytest.raises(SceneError, match="ea"):
            Scene(1.2, (1.0, 0.0), Gravity(1.0), ea=bad)


def test_ea_round_trips_and_scales(tmp_path):
    sc = Scene(1.2, (1.0, 0.1), Gravity(2.0), segments=30, ea=40.0)
    path = tmp_path / "line.toml"
    sc.to_toml(path)
    assert Scene.from_toml(path) == sc
    # units: lengths x 2 and loads x 3 make a force x 6 (EA is a force: load per length times length)
    assert sc.scaled(2.0, 3.0).ea == pytest.approx(240.0)


def test_back_ends_without_an_elastic_law_refuse_by_name():
    sc = Scene(1.2, (1.0, 0.0), Gravity(1.0), segments=20, ea=40.0)
    with pytest.raises(ValueError, match="elastic"):
        solve(sc, method="continuum")
    with pytest.raises(ValueError, match="SOCP needs a dead load"):
        solve(sc.replace(load=Gravity(1.0) + Wind(0.2)), method="socp")
