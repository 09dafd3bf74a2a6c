"""Extremes (issue 9, item 5): the taut limit, large N, warm against cold.

Each test states the physical reason for its expected answer; reference values are exact
geometric bounds or closed forms written out here, independent of the solver.

* Near the taut limit the slack L - chord is shared by all N links: a check whose stretch or
  complementarity limits are absolute (1e-7 l, 1e-6) accepts states whose links are short by
  more than the whole slack allows while carrying tension.  The check's limits are relative to
  the slack (tolerances.CHECK_SLACK_FRACTION) and to the round-off floor of N links
  (tolerances.CHECK_ROUNDOFF_FACTOR).
* Max distance from the chord: a string of length L through a point at distance h from its
  chord c is at least 2 sqrt((c/2)^2 + h^2) long (triangle inequality, equality for the
  symmetric two-segment path), so h <= sqrt((L/2)^2 - (c/2)^2) for every feasible shape.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eqopt.check import check_equilibrium
from eqopt.loads import Bridge, Gravity, Pressure, Wind
from eqopt.result import Regime, Status
from eqopt.scene import Scene
from eqopt.solve import solve


def _chord_distance(nodes, end):
    """Largest distance of the nodes from the chord from (0, 0) to ``end``."""
    e = np.asarray(end, dtype=float) / math.hypot(*end)
    return float(np.max(np.abs(nodes[:, 0] * e[1] - nodes[:, 1] * e[0])))


def test_check_rejects_tensioned_links_shorter_than_the_slack_allows():
    """L/x0 = 1 + 1e-8, g - h at h/g = x0/L: the straight line with every link 1e-8 l short and tensioned.

    That state (what the solver returned before issue 9) has sag 0 instead of the wedge's
    0.5 sqrt(L^2 - x0^2) = 7.07e-5 x0: each link is short by the slack / N yet carries tension,
    so complementarity T (l - |d|) / (T_max l) = 1e-8 is the whole relative slack.  The old
    absolute limit (1e-6) passed it; the limit relative to the slack (1 % of 1e-8) must not.
    """
    L, N = 1.0 + 1e-8, 100
    scene = Scene(L, (1.0, 0.0), Gravity(1) - Pressure(1 / L), segments=N)
    nodes = np.column_stack([np.linspace(0.0, 1.0, N + 1), np.zeros(N + 1)])
    res = check_equilibrium(scene, nodes, np.full(N, 1.0))
    assert not res.ok
    assert any(f.startswith("complementarity") for f in res.failures), res.failures
    # the same check accepts an ordinary string: the slack limit only binds near the taut limit
    ok = solve(Scene(1.5, (1.0, 0.0), Gravity(1), segments=N))
    assert ok.status is Status.SOLVED and ok.residuals.ok


def test_taut_pressure_wedge_is_found():
    """L/x0 = 1 + 1e-8, h/g = x0/L: the downward wedge, sag sqrt(L^2 - x0^2)/2 = 7.07e-5 x0.

    h/g = x0/L is the wedge's load ratio (paper, Sec. on pressure), so the wedge is the
    equilibrium; the closed-form sag is the reference, to 1 % (the lumped wedge's apex sits on a
    node for even N, so its sag differs from the continuum one only by O(l^2) in the slack).  The
    default method's IPOPT answer cannot resolve a slack of 1e-8 (it came back INACCURATE with a
    sag of 2.75e-7); ``auto`` then re-solves with the equations back-end, whose Newton starts from
    the shooting search reach the wedge.  The answer passes the slack-relative check.
    """
    L = 1.0 + 1e-8
    res = solve(Scene(L, (1.0, 0.0), Gravity(1) - Pressure(1 / L), segments=100))
    assert res.status is Status.SOLVED, res.summary()
    assert res.residuals.ok
    sag = float(res.nodes[0, 1] - res.nodes[:, 1].min())
    assert sag == pytest.approx(0.5 * math.sqrt(L * L - 1.0), rel=1e-2)
    # the paper's limiting wedge has a kink at its apex (zero tension there): labelled so at every N,
    # although the whole turning is only 2.8e-4 rad (below the absolute KINK_MIN_ANGLE) and the apex's own
    # net nodal load cancels to 2e-10 (the load scale is taken over the node's neighbours)
    for n in (50, 100, 200):
        r = res if n == 100 else solve(Scene(L, (1.0, 0.0), Gravity(1) - Pressure(1 / L), segments=n))
        assert r.regime is Regime.KINKED and list(r.kinks) == [n // 2], (n, r.regime, r.kinks)
    # and the verdict (a second resolution) says so: every link carries < 0.01 nodal loads here (gravity and
    # pressure cancel), so "zero tension" is judged against the string's own largest tension
    verdict = solve(Scene(L, (1.0, 0.0), Gravity(1) - Pressure(1 / L), segments=100), verify=True).verdict
    assert verdict.regime is Regime.KINKED and not verdict.artefact, verdict


@pytest.mark.parametrize("load", [Gravity(1) - Bridge(0.5), Gravity(1) - Wind(0.5)], ids=["g-0.5p", "g-0.5w"])
def test_near_taut_inclined_span_is_solved_not_infeasible(load):
    """L/chord = 1 + 1e-6, y0 = 0.3 x0: the geometry is feasible (L > chord), so the answer is an equilibrium.

    Both loads are tensile at these ratios (f_n > 0 at every slope: p/g, w/g = 0.5 < 1), so the
    near-taut string is a tensioned curve close to the chord: SOLVED, every link tensioned (no
    zero-tension link, hence not DEGENERATE), and within the exact bound on the chord distance.
    Before issue 9 both came back INFEASIBLE.
    """
    end = (1.0, 0.3)
    c = math.hypot(*end)
    L = c * (1.0 + 1e-6)
    res = solve(Scene(L, end, load, segments=100))
    assert res.status is Status.SOLVED, res.summary()
    assert res.regime is not Regime.DEGENERATE
    assert float(np.min(res.tension)) > 0.0
    assert _chord_distance(res.nodes, end) <= math.sqrt((L / 2) ** 2 - (c / 2) ** 2) * (1 + 1e-6)


@pytest.mark.parametrize("slack", [1e-7, 1e-4])
def test_taut_bridge_is_not_degenerate(slack):
    """g - 0.5p at L/x0 = 1 + 1e-7 and 1 + 1e-4: a taut string with minimum tension of hundreds of nodal loads.

    Its active-set Jacobian is ill-conditioned (the slack is shared by N links) but every link
    carries tension, so no link can fold: there is no degenerate family (issue 9 found
    `degenerate` from a relative SVD threshold).
    """
    res = solve(Scene(1.0 + slack, (1.0, 0.0), Gravity(1) - Bridge(0.5), segments=100))
    assert res.status is Status.SOLVED, res.summary()
    nodal = res.scene.link_length  # nodal load of unit g
    assert float(np.min(res.tension)) > 5 * nodal
    assert res.regime is not Regime.DEGENERATE


@pytest.mark.slow  # slow: N = 10^5 (~2 s of CPU alone; the scaling benchmarks time it)
def test_gravity_at_a_hundred_thousand_links_solves():
    """N = 10^5: the force residual's round-off floor eps X T / (q l^2) is ~6e-7 nodal loads.

    That is above the absolute CHECK_FORCE_RTOL = 1e-6 only by a small factor, so before issue 9
    a round-off-limited answer came back INACCURATE; the check's limit is at least
    CHECK_ROUNDOFF_FACTOR times the floor.  The catenary's sag (closed form, x0 = 1,
    2 a sinh(1 / (2 a)) = L, sag = a (cosh(1 / (2 a)) - 1)) is met to the O(1/N^2) lumping error.
    """
    from scipy.optimize import brentq
    N, L = 100_000, 1.5
    res = solve(Scene(L, (1.0, 0.0), Gravity(1), segments=N))
    assert res.status is Status.SOLVED, res.summary()
    a = brentq(lambda a: 2 * a * math.sinh(0.5 / a) - L, 0.05, 100.0, xtol=1e-15)
    sag = float(res.nodes[0, 1] - res.nodes[:, 1].min())
    assert sag == pytest.approx(a * (math.cosh(0.5 / a) - 1.0), rel=1e-6)


@pytest.mark.parametrize("N", [100, 4000])
def test_warm_and_cold_solves_agree_to_round_off(N):
    """A warm re-solve after L + 1 % and a cold solve of the same scene give the same state.

    The equilibrium is unique (gravity: a convex problem), so the two differ only by the
    solvers' stopping errors; with round-off-aware Newton stopping both are at round-off:
    nodes within 1e-12 x0, and links not stretched beyond the check's round-off floor
    (before issue 9 the warm answer at N >= 4000 had links stretched 1.24e-8 l, 0 polish steps).
    """
    first = solve(Scene(1.5, (1.0, 0.0), Gravity(1), segments=N))
    scene = Scene(1.515, (1.0, 0.0), Gravity(1), segments=N)
    warm = solve(scene, warm_start=first)
    cold = solve(scene)
    assert warm.status is Status.SOLVED and cold.status is Status.SOLVED
    assert float(np.max(np.abs(warm.nodes - cold.nodes))) < 1e-12
    assert warm.residuals.stretch < 1e-11 and cold.residuals.stretch < 1e-11
