"""The shooting along the exact discrete recursion (eqopt.solvers.shooting) and the critical-range answers.

References:

* the recursion is exact: a state the active-set Newton converged to (independent code: the banded
  Newton on the full system, then the independent residual check) is reproduced by shooting from
  its first (or last) link to round-off -- the only tolerance is the Newton state's own residual
  (~1e-12 nodal loads) amplified along N links;
* the closed-form link loads of the shooting are transcriptions of ``link_forces``; their
  a-derivatives are compared with ``link_jacobian`` contracted with dd/da = l (-sin a, cos a);
* the kinked V of gravity against wind exists for every w/g > 1 (eqopt.families, the families
  analysis of the paper's equations: two catenary arcs meeting where T = 0 at the critical slopes
  -+theta_w, cos theta_w = g/w); inside the exact range (1, cosh z) the paper's Corollaries exclude
  only *smooth* states;
* inside (1, L/x0) for g - p no smooth state exists (Corollary 1); issue 9 requires every such point
  to end no_equilibrium or degenerate (kinked where the discrete model has one), never at an
  iteration limit.
"""

from __future__ import annotations

import contextlib
import json
import math

import numpy as np
import pytest

from eqopt.loads import Bridge, Gravity, Pressure, Wind
from eqopt.result import Regime, Status
from eqopt.scene import Disk, Scene
from eqopt.solve import solve
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.bridge_claim import CLAIM_NAME
from eqopt.solvers.settings import SHOOTING
from eqopt.solvers.shooting import _closed_form, shoot, shooting_applicable, shooting_search
from eqopt.solvers.symmetric_shooting import symmetric_search


def scene(load, N=100, L=1.5, **kw):
    return Scene(L, (1.0, 0.0), load, segments=N, **kw)


def _first_last(res, problem):
    T = res.tension / problem.tension_unit
    d = np.diff(res.nodes / problem.length_unit, axis=0)
    a = np.arctan2(d[:, 1], d[:, 0])
    return T, a


@pytest.mark.parametrize("load", [Gravity(1) - Bridge(1.2) + Pressure(0.3) - Wind(0.4),
                                  Gravity(1) - Wind(2.5), Gravity(1) - Bridge(0.7)])
def test_closed_form_link_loads_match_link_forces_and_jacobian(load):
    problem = DiscreteProblem.from_scene(scene(load, N=30))
    l = problem.l
    a = np.linspace(-3.1, 3.1, 41) + 1e-3   # off the |cos a| kinks at +-pi/2
    c, s = np.cos(a), np.sin(a)
    d = l * np.column_stack([c, s])
    for t in problem.model.terms:
        if t.is_dead:
            continue
        fx, fy, gx, gy = _closed_form(t)(c, s, np.abs(c))
        f = t.link_forces(d, l)
        J = t.link_jacobian(d, l)
        dfa = np.einsum("mij,mj->mi", J, np.column_stack([-d[:, 1], d[:, 0]]))
        scale = 1.0 + np.max(np.abs(f))
        np.testing.assert_allclose(l * np.broadcast_to(fx, a.shape), f[:, 0], atol=1e-15 * scale)
        np.testing.assert_allclose(l * np.broadcast_to(fy, a.shape), f[:, 1], atol=1e-15 * scale)
        np.testing.assert_allclose(l * np.broadcast_to(gx, a.shape), dfa[:, 0], atol=1e-14 * scale)
        np.testing.assert_allclose(l * np.broadcast_to(gy, a.shape), dfa[:, 1], atol=1e-14 * scale)


@pytest.mark.parametrize("load", [Gravity(1) - Wind(0.5), Gravity(1) - Bridge(0.5), Gravity(1) - Pressure(0.4)])
def test_shooting_reproduces_a_newton_equilibrium_from_either_end(load):
    sc = scene(load, N=80, self_contact=False)
    res = solve(sc, method="equations")
    assert res.status is Status.SOLVED and res.residuals.ok
    problem = DiscreteProblem.from_scene(sc)
    T, a = _first_last(res, problem)
    fwd = shoot(problem, T[:1], a[:1])
    back = shoot(problem, T[-1:], a[-1:], backward=True)
    for sh in (fwd, back):
        assert sh.alive[0]
        # round-off of a converged Newton state (~1e-12 nodal loads) grows along N links; 1e-7 rad
        # and 1e-6 link lengths are far below one grid step of any scan (0.13 rad) and above it
        np.testing.assert_allclose(sh.angles[0], a, atol=1e-7)
        np.testing.assert_allclose(sh.tension[0], T, rtol=1e-6, atol=1e-9)
        assert np.hypot(*sh.miss[0]) < 1e-6


def test_shooting_is_applicable_only_where_the_recursion_is_exact():
    free = DiscreteProblem.from_scene(scene(Gravity(1) - Wind(1.2)))
    assert shooting_applicable(free) is None
    assert "self-contact" in shooting_applicable(free, np.array([[3, 7]]))
    disk = DiscreteProblem.from_scene(scene(Gravity(1), obstacles=(Disk((0.5, -0.3), 0.1),)))
    assert "obstacles" in shooting_applicable(disk)


def test_two_d_scan_finds_the_smooth_sag_and_reports_its_resolution():
    """g - w at w/g = 0.5: the hanging catenary, a root of the 2-D shooting map."""
    problem = DiscreteProblem.from_scene(scene(Gravity(1) - Wind(0.5)))
    rep = shooting_search(problem)
    assert rep.kind == "2-D scan" and rep.roots and rep.best_miss < 1e-6
    assert rep.samples == SHOOTING.tension_samples * SHOOTING.angle_samples and 0 < rep.alive <= rep.samples
    assert "samples" in rep.describe() and "link lengths" in rep.describe()


@pytest.mark.parametrize("lam, N", [(1.2, 40), (1.6181818181818182, 100), (1.0909090909090908, 100)])
def test_kinked_v_of_gravity_against_wind_is_found_inside_the_exact_range(lam, N):
    """1 < w/g < cosh z: no smooth state, the kinked V (eqopt.families) - found by the symmetric
    shooting, returned SOLVED and KINKED after Newton and the independent check (at N = 100 these
    two ratios were no_equilibrium before the shooting)."""
    res = solve(scene(Gravity(1) - Wind(lam), N=N))
    assert res.status is Status.SOLVED and res.residuals.ok, res.summary()
    assert res.regime is Regime.KINKED
    # the shooting's V, or the same V by Newton from the theory's own (tried first: tests/test_theory_window.py)
    assert res.evidence.start.startswith(("Newton from shooting root", "Newton from the theory's V")), res.evidence.start
    k = int(res.kinks[0])
    a = res.slopes
    assert len(res.kinks) == 1 and k == N // 2
    # the kink's sides leave at -+theta_w within the discretisation (0.4-1 degree at N = 30-100)
    assert abs(abs(a[k]) - math.acos(1.0 / lam)) < math.radians(3.0)
    # the kink carries less than a nodal load (a kink of the discrete model)
    assert res.tension[k] < res.scene.link_length * res.scene.load.scale


# (2.145, 200) in the slow set: the same blunted V and the same sweep at twice the resolution of (2.145, 100)
@pytest.mark.parametrize("lam, N", [pytest.param(2.145, 200, marks=pytest.mark.slow), (2.3, 50), (2.145, 100)])
def test_sharp_v_of_gravity_against_wind_is_blunted_by_self_contact(lam, N):
    """Higher in the exact range (w/g up to 2.63 at L/x0 = 1.5) the kinked V turns by more than 120
    degrees, sharper than a string of one link's thickness allows: the equilibrium is the V blunted by the
    (N/2 - 1, N/2 + 1) contact (eqopt.solvers.blunting; at N = 100 every shooting state crosses itself and
    the start is the N/2 solution, eqopt.solvers.equations.coarse_seed).  The cold solve finds it (it said
    NO_EQUILIBRIUM before) and it is the state an independent path reaches: continuation from the kinked V
    at w/g = 2.0 (a sweep, warm starts all the way), to 1e-9 x0."""
    from eqopt.continuation.sweeps import sweep

    res = solve(scene(Gravity(1) - Wind(lam), N=N), verify=False)   # the discrete back-end's own answer
    assert res.status is Status.SOLVED and res.residuals.ok, res.summary()
    assert res.regime is Regime.SELF_CONTACT and list(res.kinks) == [N // 2]
    assert [(c.i, c.j) for c in res.contacts] == [(N // 2 - 1, N // 2 + 1)]
    path = sweep(scene(Gravity(1) - Wind(2.0), N=N), "w", np.linspace(2.0, lam, 7), directions="up",
                 progress=False, verify=False)
    end = path.points[-1]
    assert end.ok and end.record.regime == "self_contact"
    assert float(np.max(np.hypot(*(end.nodes - res.nodes).T))) < 1e-9


def test_symmetric_search_is_skipped_for_asymmetric_scenes():
    sloped = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.2), Gravity(1) - Wind(1.2), segments=60))
    assert symmetric_search(sloped) is None
    level = DiscreteProblem.from_scene(scene(Gravity(1) - Wind(1.2), N=60))
    rep = symmetric_search(level)
    assert rep is not None and rep.kind == "symmetric" and rep.roots
    assert "mirror-symmetric states only" in rep.describe()


#: g - p at p/g = 1.073 (inside Corollary 1's range), N = 100: the no-equilibrium answer three tests read
#: (its certificate costs ~4 s of CPU; one solve per worker, shared through the module fixture below)
BRIDGE_NO_EQ = 1.0727272727272728


@contextlib.contextmanager
def full_search():
    """The whole cascade before a claim in the g - p range (the searches these tests read), not the closed-form
    claim of eqopt.solvers.bridge_claim (tests/test_bridge_claim.py)."""
    from dataclasses import replace
    from eqopt.solvers import settings
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(settings, "ZERO_TENSION", replace(settings.ZERO_TENSION, closed_form_claim=False))
        yield


@pytest.fixture(scope="module")
def bridge_no_equilibrium():
    with full_search():
        return solve(scene(Gravity(1) - Bridge(BRIDGE_NO_EQ)))


def _critical_bridge_point(r, N, res=None):
    res = solve(scene(Gravity(1) - Bridge(r), N=N)) if res is None else res
    assert res.status in (Status.NO_EQUILIBRIUM, Status.SOLVED), (r, N, res.summary())
    if res.status is Status.NO_EQUILIBRIUM and res.evidence.no_equilibrium.ipopt_status == CLAIM_NAME:
        # the closed-form claim (tests/test_bridge_claim.py): what it proves and what it leaves, in words
        ne = res.evidence.no_equilibrium
        assert "proved" in ne.certificate and "not excluded" in ne.certificate
        json.dumps(res.evidence.as_dict(), default=str)
    elif res.status is Status.NO_EQUILIBRIUM:
        ne = res.evidence.no_equilibrium
        assert ne.best_force_residual >= 1e-4
        assert ne.shooting is not None and ne.shooting_samples > 0 and ne.shooting_best_miss > 0
        assert "not a proof" in ne.certificate
        json.dumps(res.evidence.as_dict(), default=str)
    else:
        assert res.residuals.ok and res.regime in (Regime.DEGENERATE, Regime.KINKED)
    return res


@pytest.mark.parametrize("r", [BRIDGE_NO_EQ, 1.2272727272727273, 1.25])
def test_bridge_inside_corollary_1_never_ends_at_an_iteration_limit(r, request):
    """N = 100: p/g = 1.073 ended ITERATION_LIMIT (IPOPT Maximum_Iterations_Exceeded), 1.25 too (issue 9)."""
    _critical_bridge_point(r, 100, request.getfixturevalue("bridge_no_equilibrium") if r == BRIDGE_NO_EQ else None)


def test_bridge_just_outside_the_range_keeps_its_kinked_arch():
    """p/g = 1.536 > L/x0: the discrete upward V (tension ~1.6 nodal loads on every link, out of the
    2-D scan's reach) - found by the symmetric shooting, not reported as no equilibrium."""
    res = solve(scene(Gravity(1) - Bridge(1.5363636363636364)))
    assert res.status is Status.SOLVED and res.residuals.ok and res.discrete_regime is Regime.KINKED
    assert res.regime is Regime.SMOOTH   # the string: the smooth arch, Corollary 1's range ends at L/x0 = 1.5


@pytest.mark.slow
@pytest.mark.parametrize("N", [100, 200])
def test_bridge_critical_grid_never_ends_at_an_iteration_limit(N):
    for r in np.arange(1.05, 1.5, 0.05):
        _critical_bridge_point(float(r), N)


def test_no_equilibrium_evidence_names_the_scan(bridge_no_equilibrium):
    """p/g = 1.073, N = 100: no zero-tension chain fits without self-contact (the construction says so) and
    no taut state exists in the scan.  (p/g = 1.227 was used here before the construction: the discrete
    model has the zero-tension family there, see test_bridge_zero_tension_family_is_degenerate.)"""
    res = bridge_no_equilibrium
    assert res.status is Status.NO_EQUILIBRIUM
    ne = res.evidence.no_equilibrium
    assert "shooting" in ne.certificate and "not excluded" in ne.certificate
    assert len(ne.shooting_resolution) >= 1


def test_no_equilibrium_certificate_is_the_fb_least_squares(bridge_no_equilibrium):
    """p/g = 1.073, N = 100: the residual of the sign-constrained equations stays bounded away from 0
    from both arcs (measured 3.9e-3 nodal loads; IPOPT's capped run reported 0.24), and the evidence says
    which method, how many starts, and what the zero-tension construction tried.  (Moved here from
    test_zero_tension.py to share the solve with the two tests above.)"""
    res = bridge_no_equilibrium
    assert res.status is Status.NO_EQUILIBRIUM
    ne = res.evidence.no_equilibrium
    assert ne.best_force_residual >= 1e-4
    assert "Fischer-Burmeister" in ne.ipopt_status and "2 start(s)" in ne.ipopt_status
    assert "zero-tension (H = 0) states" in ne.certificate and "not a proof" in ne.certificate
    # at this ratio no chain fits at all (1.10, 1.15 build folded chains that the contact distance rejects)
    assert ne.zero_tension is not None and "no chain" in ne.zero_tension


def test_no_equilibrium_message_names_states_set_aside_for_self_contact():
    """g - p at p/g = 1.1, N = 100, L/x0 = 1.5 (inside Corollary 1's range): the states Newton reaches (folded
    zero-tension chains) cross themselves, so with self-contact on the answer is no_equilibrium - and its
    message must say that such states were found and set aside (they are in evidence.attempts), not only that
    nothing was found.  (This used g - w at w/g = 2.145, N = 100, until that case was found: the V blunted by
    self-contact, test_sharp_v_of_gravity_against_wind_is_blunted_by_self_contact.)"""
    from eqopt import Bridge, Gravity, Scene, solve
    from eqopt.result import Status
    with full_search():    # the closed-form claim proves the folded chains too close and does not build them
        r = solve(Scene(1.5, load=Gravity(1) - Bridge(1.1), segments=100))
    assert r.status is Status.NO_EQUILIBRIUM
    assert "set aside" in r.message
    assert any("... skipped:" in a for a in r.evidence.attempts)


def test_a_claim_of_no_equilibrium_tries_the_theorys_states_first(monkeypatch):
    """g - w at w/g = 4.308, L/x0 = 2, N = 200: with the symmetric shooting's plain bracket order the back-end's
    own starts end without an equilibrium (its certificate said NO_EQUILIBRIUM), but a warm start from the
    solution at w/g = 4.108 converges (force residual 2.5e-13: measured when the issue was filed).  Before a
    claim stands the pipeline hands the continuum's non-smooth state (the V of two bent legs ending at theta_w,
    eqopt.families) to Newton: the answer is SOLVED and passes the independent check, with or without the
    verdict, and the start says so.  With the default order (the sign change nearest theta_w first,
    eqopt.solvers.equations.searches._kink_slope) the back-end's shooting finds that same state itself: the
    same nodes to Newton's accuracy (measured 1e-16; 1e-9 allows for the two starts' different last steps)."""
    from eqopt.solvers.equations import searches
    sc = Scene(2.0, (1.0, 0.0), Gravity(1) - Wind(4.308), segments=200)
    with monkeypatch.context() as m:
        m.setattr(searches, "_kink_slope", lambda problem, context: None)
        plain = solve(sc, verify=False)
        for res in (plain, solve(sc, verify=True)):
            assert res.status is Status.SOLVED and res.residuals.ok, res.summary()
    assert "non-smooth state" in plain.evidence.start
    own = solve(sc, verify=False)   # the shooting's V, or the same V from the theory's own (tried before it)
    assert own.status is Status.SOLVED and own.evidence.start.startswith(("Newton from shooting root",
                                                                           "Newton from the theory's V"))
    np.testing.assert_allclose(own.nodes, plain.nodes, rtol=0, atol=1e-9)


def test_restart_false_follows_the_warm_start_only():
    """restart=False (a sweep's probe, a start the certificate check hands over) with the equations back-end:
    Newton from the warm start and nothing else (SolveOptions' documented meaning).  g - p at 0.8 from the
    state at 0.78 converges at once; from that state mirrored above the chord (an arch: under a load acting
    down, no equilibrium lies near it) the branch ends, ITERATION_LIMIT with a message saying what to pass,
    where restart=True searches on and finds the hanging state."""
    from dataclasses import replace
    sc = Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.8), segments=60)
    near = solve(sc.replace(load=Gravity(1) - Bridge(0.78)), verify=False)
    ok = solve(sc, warm_start=near, restart=False, verify=False, method="equations")
    assert ok.success and ok.evidence.start == "Newton from warm start"
    arch = replace(near, nodes=near.nodes * np.array([1.0, -1.0]))
    lost = solve(sc, warm_start=arch, restart=False, verify=False, method="equations")
    assert lost.status is Status.ITERATION_LIMIT and "restart=True" in lost.message
    found = solve(sc, warm_start=arch, restart=True, verify=False, method="equations")
    assert found.success and found.sag > 0.4
