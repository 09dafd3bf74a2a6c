"""Regime classification: every result gets a regime with its evidence.

Unit tests of :func:`eqopt.regime.classify` / :func:`detect_kinks` on synthetic
inputs (where the right answer is known by construction), then one solved
representative per regime through the public API.
"""

from __future__ import annotations

import math

import numpy as np

from eqopt.evidence import Degeneracy, Evidence, NoEquilibrium
from eqopt.loads import Bridge, Gravity, Pressure, Wind
from eqopt.regime import classify, detect_kinks
from eqopt.result import Contact, ObstacleContact, Regime, Status
from eqopt.scene import Ground, Scene
from eqopt.solve import solve
from eqopt.solvers.bridge_claim import CLAIM_NAME


def _polyline(angles, l):
    steps = np.column_stack([np.cos(angles), np.sin(angles)]) * l
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


# ---------------------------------------------------------------------------
# classify on synthetic inputs
# ---------------------------------------------------------------------------
def _no_eq(best, compressive):
    return Evidence(no_equilibrium=NoEquilibrium(best, best ** 2, 0.0, "Solve_Succeeded", compressive is not None,
                                                 compressive, None, None, None, "local"))


def test_precedence_and_evidence():
    c = (Contact(3, 7, 0.5, (1.0, 0.0)),)
    o = (ObstacleContact(4, 0, 0.2, (0.0, 1.0)),)
    k = np.array([5])
    assert classify(Status.NO_EQUILIBRIUM, k, c, o, _no_eq(0.1, None))[0] is Regime.NONE
    assert classify(Status.ITERATION_LIMIT, k, c, o)[0] is Regime.UNKNOWN
    reg, ev = classify(Status.SOLVED, k, c, o, Evidence(degeneracy=Degeneracy((4, 5), 2, (), None, 2)))
    assert reg is Regime.DEGENERATE and ev["family_dimension"] == 2 and ev["zero_tension_links"] == [4, 5]
    reg, ev = classify(Status.SOLVED, k, c, o)
    assert reg is Regime.SELF_CONTACT and ev["contact_pairs"] == [(3, 7, 0.5)]
    reg, ev = classify(Status.SOLVED, k, (), o)
    assert reg is Regime.GROUND_CONTACT and ev["touchdown"] == {0: (4, 4)}
    assert classify(Status.SOLVED, k, (), ())[0] is Regime.KINKED
    assert classify(Status.SOLVED, np.zeros(0, int), (), ())[0] is Regime.SMOOTH


def test_contacts_without_force_do_not_count():
    c = (Contact(3, 7, 1e-15, (1.0, 0.0)),)
    reg, ev = classify(Status.SOLVED, np.zeros(0, int), c, (), force_floor=1e-12)
    assert reg is Regime.SMOOTH and ev["self_contacts"] == 0


def test_no_equilibrium_evidence_is_kept():
    reg, ev = classify(Status.NO_EQUILIBRIUM, np.zeros(0, int), (), (), _no_eq(0.07, (0, 1, 38, 39)))
    assert reg is Regime.NONE
    assert ev["best_force_residual"] == 0.07 and list(ev["compressive_links"]) == [0, 1, 38, 39]


# ---------------------------------------------------------------------------
# kinks on synthetic shapes
# ---------------------------------------------------------------------------
def test_v_wedge_has_one_kink_at_the_apex():
    """A V of straight links with vanishing tension at the apex: exactly one kink, at the apex node."""
    N, L = 20, 1.5
    th = math.acos(1 / L)
    nodes = _polyline(np.r_[np.full(10, -th), np.full(10, th)], L / N)
    T = np.abs(np.arange(N) - 9.5) * 0.01  # falls linearly to ~0 at the apex
    sc = Scene(L, (1.0, 0.0), Gravity(1) - Wind(L), segments=N)
    assert list(detect_kinks(sc, nodes, T)) == [10]


def test_smooth_catenary_has_no_kink_and_zigzag_has_many():
    sc = Scene(1.5, (1.0, 0.0), Gravity(1), segments=40)
    res = solve(sc)
    assert len(detect_kinks(sc, res.nodes, res.tension)) == 0
    # a zero-tension sawtooth: alternating turns, each node a separate kink
    N = 40
    ang = np.where(np.arange(N) % 2 == 0, 0.35, -0.35)
    nodes = _polyline(ang, 1.5 / N)
    ks = detect_kinks(sc, nodes, np.zeros(N))
    assert len(ks) >= N - 3


def test_a_collapsed_link_is_one_point_whatever_round_off_makes_its_direction():
    """A double strand's tip with its slack link folded to a point (the main job at h/g = 1.76 / 1.80 up: link
    50 of 100 is 0 or 1e-15 l long; kinks were [51] at one and [50, 51] at the other, by round-off).

    By construction: a hairpin of 10 + 10 links (the two strands 1e-3 apart, a tip turn of ~pi) with link 10 of
    length 0 or 1e-15 l in four directions.  The string has one point there, so exactly one kink, at node 10
    (the run's first node), and the same answer for every direction of the collapsed link."""
    N, l = 21, 0.05
    sc = Scene(N * l, (0.5, 0.0), Gravity(1) - Pressure(1), segments=N)
    down = _polyline(np.full(10, -0.5 * math.pi + 1e-4), l)
    tip = down[-1]
    T = np.r_[np.linspace(1.0, 0.0, 10), 0.0, np.linspace(0.0, 1.0, 10)]
    answers = set()
    for eps, phi in ((0.0, 0.0), (1e-15, 0.3), (1e-15, 2.0), (1e-15, -2.5), (5e-16, 1.0)):
        second = tip + eps * l * np.array([math.cos(phi), math.sin(phi)])
        up = second + _polyline(np.full(10, 0.5 * math.pi + 1e-4), l)[1:] + [1e-3, 0.0]
        nodes = np.vstack([down, second, up])
        answers.add(tuple(detect_kinks(sc, nodes, T)))
    assert answers == {(10,)}


# ---------------------------------------------------------------------------
# one representative per regime, through solve()
# ---------------------------------------------------------------------------
def test_regime_smooth():
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.5), segments=40))
    assert res.regime is Regime.SMOOTH and res.regime_evidence["kinks"] == []


def test_regime_kinked_near_the_upper_wedge():
    """p/g = 1.52 just above L/x0 = 1.5: an upward wedge whose apex carries about one nodal load - at N = 100
    links.  The string is the smooth arch (Corollary 1's range ends at p/g = L/x0): the verdict says so."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(1.52), segments=100))
    assert res.success
    assert res.discrete_regime is Regime.KINKED
    assert res.regime is Regime.SMOOTH and not len(res.kinks)
    (kink,) = res.regime_evidence["kink_details"]
    assert kink["node"] == 50
    assert kink["tension"] < 1.0 * (1.5 / 100)  # below one link weight g l
    assert kink["turning_angle"] < 0            # turning clockwise: an upward apex


def test_regime_self_contact_double_strand():
    """Gravity against pressure inside Corollary 3's range (h/g = 0.85): the self-contact double strand."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(0.85), segments=60))
    assert res.success
    assert res.residuals.self_intersections == 0
    assert res.regime is Regime.SELF_CONTACT
    assert res.regime_evidence["contact_pairs"]
    assert all(f > 0 for _, _, f in res.regime_evidence["contact_pairs"])


def test_regime_ground_contact():
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.5), segments=40, ground=Ground(-0.35)))
    assert res.regime is Regime.GROUND_CONTACT
    (lo, hi), = res.regime_evidence["touchdown"].values()
    assert 0 < lo < hi < 40


def test_regime_degenerate_and_no_equilibrium():
    deg = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(1.2), segments=50))
    assert deg.regime is Regime.DEGENERATE and deg.regime_evidence["family_dimension"] >= 1
    # (g - w at w/g = 2.0, N = 30 has the kinked V of eqopt.families, found by the symmetric shooting;
    # g - p at p/g = 1.25, N = 30 the zero-tension family of eqopt.solvers.zero_tension; 1.08 has neither)
    none = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(1.08), segments=30))
    assert none.status is Status.NO_EQUILIBRIUM and none.discrete_regime is Regime.NONE
    # ... but the string has the degenerate family there (1 < p/g < L/x0; eqopt.families): the verdict
    assert none.regime is Regime.DEGENERATE
    # the claim is the closed form of eqopt.solvers.bridge_claim (no least squares ran: no residual) ...
    assert none.regime_evidence["ipopt_status"] == CLAIM_NAME and "proved" in none.regime_evidence["certificate"]
