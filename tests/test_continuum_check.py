"""The independent check of a continuum answer (eqopt.solvers.continuum_check): both routes must reject
wrong answers and agree with each other.

The answers checked are eqopt's continuum answers (closed forms, collocation); the checks integrate the
paper's equations afresh from every node, so the reference is the equations themselves, not the engine:

* perturbations of a correct answer by 1e-7 (a node moved by 1e-7 x0, a tension scaled by 1 + 1e-7, a
  slope off by 1e-7 rad) are ten times the accepted mismatch CONTINUUM_CHECK_RTOL = 1e-8, so both routes
  must reject them and measure them to 1 % (the routes' own errors are ~1e-10 and below);
* a wrong touchdown (moved by 5 % of a link) makes the piecewise integration of its link miss;
* the two routes agree on the integrated end states to 2e-10 (relative to x0 / the largest tension):
  the RK4 route stops when its Richardson estimate is below 1e-10 (CHECK_REFINE_RTOL * 1e-8), the
  Gauss route is exact in slope and tension for a uniform load and settles its positions far below that.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import eqopt
from eqopt import Bridge, Gravity, Ground, Pressure, Scene, SlopeLoad, Weight, Wind
from eqopt.geometry import crossing_link_pairs
from eqopt.tolerances import CHECK_PENETRATION_RTOL
from eqopt.solvers import continuum_check as cc
from eqopt.solvers import continuum_links
from eqopt.solvers.continuum_check import check_continuum
from eqopt.theory import closed

RTOL = eqopt.tolerances.CONTINUUM_CHECK_RTOL
#: how closely both routes must agree (see the module docstring)
AGREE = 2e-10

FREE = Scene(1.5, (1.0, 0.2), Gravity(1.0), segments=40)
#: the seabed line of tests/test_continuum_ground.py: both touchdowns inside the string
SEABED = Scene(2.0, (1.0, 0.3), Gravity(1.0), segments=40, ground=Ground(-0.4))
WEIGHT = Scene(1.5, (1.0, 0.0), Weight(lambda s: 2.0 - s), segments=40)


def _answer(scene):
    res = eqopt.solve(scene, method="continuum")
    assert res.success, res.message
    return res.nodes.copy(), res.tension.copy(), res.evidence.continuum_state


def _ends(scene, nodes, tension, state):
    """Both routes' integrated end states (the check's internals), and the Gauss route's split count."""
    runs = tuple(state[2]) if len(state) > 2 else ()
    links = cc._Links(scene, nodes, np.asarray(state[0]), np.asarray(state[1]), runs)
    t_ref = max(float(np.max(np.abs(tension))), float(np.max(np.abs(state[1]))))
    dead = cc._dead_load_ends(scene, links, scene.x0, t_ref)
    return dead, cc._rk4_ends(scene, links, scene.x0, t_ref), t_ref


@pytest.mark.parametrize("scene", [FREE, SEABED, WEIGHT], ids=["catenary", "seabed", "weight"])
def test_the_routes_agree_on_correct_answers(scene):
    nodes, tension, state = _answer(scene)
    dead, rk4, t_ref = _ends(scene, nodes, tension, state)
    assert dead is not None, "gravity and a weight profile are dead loads: the Gauss route applies"
    assert cc._gap(dead[0], rk4, scene.x0, t_ref) < AGREE
    auto, slow = (check_continuum(scene, nodes, tension, state, route=r) for r in ("auto", "rk4"))
    # the closed forms and this collocation are exact to ~1e-15 (measured), the Gauss route's own error is
    # below that: 1e-12 leaves room for rounding; RK4 carries its own error of up to ~1e-10
    assert auto.ok and slow.ok and auto.force < 1e-12 and slow.force < AGREE


def _perturbed(scene, what):
    """The answer with one value off by 1e-7, and the mismatch that must be measured: the perturbation in the
    check's units (positions / x0, slopes in rad, tensions / the largest tension t_ref)."""
    nodes, tension, state = _answer(scene)
    a_n, T_n = (np.asarray(v, dtype=float).copy() for v in state[:2])
    t_ref = max(float(np.max(tension)), float(np.max(T_n)))
    k = scene.segments // 2
    expected = 1e-7
    if what == "node":
        nodes[k, 1] += 1e-7 * scene.x0
    elif what == "link tension":
        j = int(np.argmax(tension))
        expected = 1e-7 * tension[j] / t_ref
        tension[j] *= 1.0 + 1e-7
    elif what == "node tension":
        k = int(np.argmax(T_n[1:-1])) + 1
        expected = 1e-7 * T_n[k] / t_ref
        T_n[k] *= 1.0 + 1e-7
    elif what == "slope":
        a_n[k] += 1e-7
    return nodes, tension, (a_n, T_n) + tuple(state[2:]), expected


@pytest.mark.parametrize("scene", [FREE, SEABED, WEIGHT], ids=["catenary", "seabed", "weight"])
@pytest.mark.parametrize("what", ["node", "link tension", "node tension", "slope"])
def test_both_routes_reject_a_perturbation_of_1e_7(scene, what):
    nodes, tension, state, expected = _perturbed(scene, what)
    assert expected > 5 * RTOL
    got = {r: check_continuum(scene, nodes, tension, state, route=r) for r in cc.CHECK_ROUTES}
    for route, res in got.items():
        assert not res.ok and any("miss the next node" in f for f in res.failures), (route, res.failures)
        # the mismatch is the perturbation itself: the link ending at the moved node / slope / tension misses
        # it by exactly that, the next link (started from it) lands off by about as much or less
        assert res.force == pytest.approx(expected, rel=1e-2), route
    assert abs(got["auto"].force - got["rk4"].force) < AGREE


def test_both_routes_reject_a_wrong_touchdown():
    nodes, tension, state = _answer(SEABED)
    a_n, T_n, (run,) = state
    l = SEABED.link_length
    for moved in (run._replace(s_end=run.s_end + 0.05 * l), run._replace(s_start=run.s_start - 0.05 * l)):
        for route in cc.CHECK_ROUTES:
            res = check_continuum(SEABED, nodes, tension, (a_n, T_n, (moved,)), route=route)
            assert not res.ok and res.force > 10 * RTOL, (route, res.force)


def test_slack_and_steep_links_are_refined_not_passed_under_resolved():
    """Very slack (L/x0 = 20 on 4 links) and steep (y0 = 3 x0 on 3 links) catenaries: one Gauss pass per
    link is off by 1e-2 .. 1e-1 there, so the route must split the links until two orders agree; the
    settled answer agrees with RK4, and a node moved by 1e-7 x0 is still caught."""
    for scene in (Scene(20.0, (1.0, 0.2), Gravity(1.0), segments=4), Scene(5.0, (1.0, 3.0), Gravity(1.0), segments=3)):
        nodes, tension, state = _answer(scene)
        dead, rk4, t_ref = _ends(scene, nodes, tension, state)
        assert dead is not None and dead[1] >= 8                    # split into >= 8 parts per link
        links = cc._Links(scene, nodes, state[0], state[1], ())
        x, y, a, T, mid = cc._dead_pass(links, cc._dead_load_vector(scene.load), True, 1, (0, 1))
        assert float(np.max(np.hypot(x[:, 1] - dead[0][0], y[:, 1] - dead[0][1]))) > 100 * RTOL  # one pass: wrong
        assert cc._gap(dead[0], rk4, scene.x0, t_ref) < AGREE
        assert check_continuum(scene, nodes, tension, state).ok
        nodes[2, 0] += 1e-7 * scene.x0
        res = check_continuum(scene, nodes, tension, state)
        assert not res.ok and res.force == pytest.approx(1e-7, rel=1e-2)


class _FakeDead:
    """A load that claims to be dead but presses like a pressure (f_n constant): its vector turns with the
    slope, so the Gauss route must not be taken."""

    is_dead, is_slope_only, scale = True, True, 1.0

    @staticmethod
    def f_n(alpha, sigma=None):
        return np.ones(np.shape(alpha))

    @staticmethod
    def f_t(alpha, sigma=None):
        return np.zeros(np.shape(alpha))


@pytest.mark.parametrize("load, dead", [(Gravity(2.0), True), (Weight(lambda s: 1.0 + s), True),
                                        (Gravity(1.0) + Weight([1.0, 2.0]), True), (Gravity(1.0) - Pressure(0.3), False),
                                        (Gravity(1.0) - Wind(0.5), False), (Bridge(1.0), False),
                                        (SlopeLoad(np.cos, np.sin), False), (_FakeDead(), False)])
def test_the_gauss_route_is_taken_for_verified_dead_loads_only(load, dead):
    F = cc._dead_load_vector(load)
    assert (F is not None) is dead
    if dead:    # the load vector is the weight, straight down in eqopt's sign (positive like gravity)
        sigma = np.linspace(0.0, 1.0, 5)
        fx, fy = (np.broadcast_to(v, sigma.shape) for v in F(sigma))
        assert np.allclose(fx, 0.0, atol=1e-15) and np.allclose(fy, load.weight_density(sigma), rtol=1e-15)


def test_a_non_positive_tension_goes_to_rk4():
    """The Gauss route writes the tangent as v / |v|, which needs T > 0: with a reported T <= 0 it steps aside
    (and the check fails on the compression)."""
    nodes, tension, state = _answer(FREE)
    T_n = np.asarray(state[1]).copy()
    T_n[5] = -T_n[5]
    dead, _, _ = _ends(FREE, nodes, tension, (state[0], T_n))
    assert dead is None
    res = check_continuum(FREE, nodes, tension, (state[0], T_n))
    assert not res.ok and res.compression > 0


def test_the_crossing_shortcut_matches_the_pairwise_test():
    """Link directions within an arc narrower than pi cannot cross (monotone projection); otherwise the
    k-d tree test decides.  Checked on a catenary, a looping trochoid and a hairpin that does not."""
    s = np.linspace(0.0, 4 * math.pi, 120)
    loops = np.column_stack([0.3 * s + np.cos(s), np.sin(s)])       # a prolate trochoid: two loops
    t = np.linspace(-1.0, 1.0, 41)
    hairpin = np.column_stack([1 - t ** 2, t])
    nodes, _, _ = _answer(FREE)
    for r, crossing in ((nodes, False), (loops, True), (hairpin, False)):
        assert cc._crossings(r) == crossing_link_pairs(r, CHECK_PENETRATION_RTOL).shape[0]
        assert (cc._crossings(r) > 0) is crossing


@pytest.mark.parametrize("load", [Gravity(1.0), Gravity(2.0) - Wind(0.5), Bridge(1.5), Pressure(0.7),
                                  Gravity(1.0) - Pressure(0.3), Gravity(1.0) + Bridge(0.4) - Wind(0.2)])
def test_identify_from_the_terms_is_the_least_squares_fit(load):
    """The classical coefficients guessed from the built-in terms and verified equal the least-squares fit
    of the same f_n, f_t written as a user's SlopeLoad (no terms to read), to rounding."""
    fast, fit = closed.identify(load), closed.identify(SlopeLoad(load.f_n, load.f_t))
    for name in ("g", "p", "w", "h"):
        assert getattr(fast, name) == pytest.approx(getattr(fit, name), abs=1e-13)


def test_identify_verifies_its_guess(monkeypatch):
    """A wrong guess from the terms must not be believed: the fit decides."""
    monkeypatch.setattr(closed, "_term_intensities", lambda load: (5.0, 0.0, 0.0, 0.0))
    got = closed.identify(Gravity(1.0) - Pressure(0.3))
    assert got.g == pytest.approx(1.0, abs=1e-13) and got.h == pytest.approx(-0.3, abs=1e-13)


def test_links_are_cut_at_the_kinks_of_an_array_weight_profile(monkeypatch):
    """An array profile is interpolated linearly: g(s) has kinks at its samples (here at s/L = 1/3, 2/3, inside
    links at N = 5), where quadrature converges only algebraically.  Cut there, every piece is smooth and the
    Gauss route settles at once and agrees with RK4; without the cuts it needs >= 64 parts per link (or never
    settles).  The cuts come from the load model, not from the answer."""
    scene = Scene(1.5, (1.0, 0.0), Weight([1.0, 2.0, 2.0, 1.0]), segments=5)
    nodes, tension, state = _answer(scene)
    dead, rk4, t_ref = _ends(scene, nodes, tension, state)
    assert dead is not None and dead[1] <= 2 and cc._gap(dead[0], rk4, scene.x0, t_ref) < AGREE
    monkeypatch.setattr(continuum_links, "_weight_kinks", lambda scene: [])   # where the pieces are cut
    uncut, _, _ = _ends(scene, nodes, tension, state)
    assert uncut is None or uncut[1] >= 64


#: a slack line on 4 links, a steep one on 3 (both need 8+ Gauss splits), the seabed line, a nearly vertical
#: hang (x0 = 1e-3 L: the Gauss route never settles there) and an upward load
CLOSED_FORM_SCENES = [Scene(20.0, (1.0, 0.2), Gravity(1.0), segments=4), Scene(5.0, (1.0, 3.0), Gravity(1.0), segments=3),
                      SEABED, Scene(3.0, (0.003, 2.9), Gravity(1.0), segments=30), Scene(1.5, (1.0, 0.2), Gravity(-1.0),
                                                                                        segments=40)]


@pytest.mark.parametrize("scene", CLOSED_FORM_SCENES, ids=["slack", "steep", "seabed", "vertical", "upward"])
def test_the_closed_form_route_agrees_with_quadrature_and_rk4(scene):
    """For gravity alone the check integrates the tangent p / |p| (p = T_a t_a + F tau) exactly, link by link, from
    the reported node states.  References: the Gauss route where it settles (its own error far below its stopping
    gap of 1e-10: measured 1e-15 .. 4e-15, so 1e-12 leaves room for rounding) and RK4 (its Richardson target: AGREE).
    A node moved by 1e-7 x0 is measured as 1e-7 (to 1 %)."""
    nodes, tension, state = _answer(scene)
    runs = tuple(state[2]) if len(state) > 2 else ()
    links = cc._Links(scene, nodes, np.asarray(state[0]), np.asarray(state[1]), runs)
    exact = cc._uniform_ends(links)
    assert exact is not None
    dead, rk4, t_ref = _ends(scene, nodes, tension, state)
    if dead is not None:
        assert cc._gap(exact, dead[0], scene.x0, t_ref) < 1e-12
    if scene.x0 >= 0.1:     # RK4's step is fixed relative to L: at x0 = 1e-3 L it cannot resolve to 1e-10 x0
        assert cc._gap(exact, rk4, scene.x0, t_ref) < AGREE
    assert check_continuum(scene, nodes, tension, state).force < 1e-12
    nodes[1, 1] += 1e-7 * scene.x0
    res = check_continuum(scene, nodes, tension, state)
    assert not res.ok and res.force == pytest.approx(1e-7, rel=1e-2)


def test_the_closed_form_route_is_for_uniform_dead_loads_with_positive_tension():
    """A weight profile goes to the Gauss route, a reported T <= 0 to RK4 (the closed form needs |p| > 0)."""
    for scene in (WEIGHT, FREE):
        nodes, tension, state = _answer(scene)
        T_n = np.asarray(state[1]).copy()
        if scene is FREE:
            T_n[5] = -T_n[5]
        links = cc._Links(scene, nodes, np.asarray(state[0]), T_n, ())
        assert cc._uniform_ends(links) is None


def test_the_dead_load_verdict_is_remembered_per_load_value():
    """Equal loads (Loads compare by their terms) share one verdict; a different load gets its own."""
    cc._DEAD_VECTORS.clear()
    first = cc._dead_load_vector(Gravity(2.0))
    assert cc._dead_load_vector(Gravity(2.0)) is first and first(None) == (0.0, 2.0)
    assert cc._dead_load_vector(Gravity(3.0))(None) == (0.0, 3.0)
    assert cc._dead_load_vector(Gravity(1.0) - Pressure(0.3)) is None


@pytest.mark.parametrize("n", [1, 2, 6, 10, 17])
def test_gauss_legendre_rule_is_numpy_s_and_exact_to_degree_2n_minus_1(n):
    """The check's own Gauss-Legendre rule (Golub-Welsch, eqopt/solvers/gauss.py) against numpy's leggauss (an
    independent construction: Newton on the Legendre polynomial) to 1e-14 (round-off of an n x n eigen-
    decomposition, ~n eps), and exact for the monomials x^k, k <= 2n - 1, on [0, 1] (integral 1 / (k + 1))."""
    from eqopt.solvers.gauss import gauss_legendre
    x, w = gauss_legendre(n)
    X, W = np.polynomial.legendre.leggauss(n)
    assert np.allclose(x, 0.5 * (X + 1.0), rtol=0, atol=1e-14) and np.allclose(w, 0.5 * W, rtol=0, atol=1e-14)
    for k in range(2 * n):
        assert abs(np.dot(w, x ** k) - 1.0 / (k + 1)) < 1e-14
    # and not beyond: x^(2n) misses by the rule's error constant (n!)^4 / ((2n + 1) ((2n)!)^2) (the classical
    # remainder on [-1, 1], 2^(2n+1) (n!)^4 / ((2n + 1) ((2n)!)^3) f^(2n), mapped to [0, 1]); checked where it
    # is far above round-off
    miss = 1.0 / (2 * n + 1) - np.dot(w, x ** (2 * n))
    expected = math.factorial(n) ** 4 / ((2 * n + 1) * math.factorial(2 * n) ** 2)
    if expected > 1e-10:
        assert abs(miss / expected - 1.0) < 1e-4


def test_gauss_legendre_refuses_a_bad_order():
    from eqopt.solvers.gauss import gauss_legendre
    with pytest.raises(ValueError, match="n must be a positive integer"):
        gauss_legendre(0)
