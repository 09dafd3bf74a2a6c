"""The SOCP back-end (method "socp"): reference cases, tension profile, symmetry, scale
invariance, non-uniform weight, half-plane ground, caching, status map.

Reference values: closed forms written in ``tests/cases.py`` / below, or the
shooting ODE solve in ``tests/cases.py``; every tolerance says where it comes from.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import pytest
from scipy.optimize import brentq

import eqopt
from eqopt import Gravity, Ground, Pressure, Scene, Status, Weight
from eqopt.solvers.base import DiscreteProblem, SolveOptions
from eqopt.solvers.conic import STATUS_MAP, ConicBackend, plain_cvxpy_solve
from eqopt.solvers.newton import polish
from eqopt.scene import Disk

from cases import catenary, cases_for, relative_errors
from kkt import assert_kkt


# ---------------------------------------------------------------------------
# the shared reference cases
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("case", cases_for("socp"), ids=lambda c: c.id)
def test_reference_cases(case):
    scene = case.scene(case.segments)
    res = eqopt.solve(scene, method="socp")
    assert res.status is Status.SOLVED, res.message
    assert_kkt(res)
    errors = relative_errors(res, case.reference(scene))
    worst = max(errors, key=errors.get)
    assert errors[worst] <= case.tol, f"{case.id}: {worst} error {errors[worst]:.2e} > {case.tol} ({case.reason})"


def test_auto_chooses_socp_for_dead_loads():
    for load in (Gravity(2.0), Weight(lambda s: 1 + s)):
        res = eqopt.solve(Scene(1.4, (1.0, 0.1), load, segments=60))
        assert res.method == "socp" and "dead load" in res.method_reason


# ---------------------------------------------------------------------------
# tension profile
# ---------------------------------------------------------------------------
def test_tension_profile_matches_closed_form_catenary():
    """T_j at link midpoints vs T(s) = g sqrt(a^2 + (s - L/2)^2) (symmetric supports).

    Midpoint sampling is second order; at N = 200, L/x0 = 1.5 the measured max
    relative error is ~1e-5 (O(1/N^2) with C ~ 0.5); tolerance 1e-4.  A
    dual read with the wrong scale (e.g. z/l or 2z) or sign fails by O(1).
    """
    L, N, g = 1.5, 200, 1.0
    res = eqopt.solve(Scene(L, (1.0, 0.0), Gravity(g), segments=N), method="socp")
    cat = catenary(L)
    assert abs(cat.s_low - L / 2) < 1e-12
    s_mid = (np.arange(N) + 0.5) * L / N
    ref = g * np.sqrt(cat.a ** 2 + (s_mid - L / 2) ** 2)
    assert np.max(np.abs(res.tension - ref)) / ref.max() < 1e-4
    # the raw cone duals (before polish) carry the same tension to interior-point accuracy
    raw = ConicBackend().solve(DiscreteProblem.from_scene(res.scene), SolveOptions())
    assert np.max(np.abs(raw.tension - ref)) / ref.max() < 1e-4


def test_plain_cvxpy_formulation_agrees():
    """The independently written cvxpy programme (default Clarabel settings) gives the same state.

    cvxpy's default tolerances (1e-8 gap) leave ~1e-5 position error
    (sqrt of the gap, measured 4e-6 at N = 100); tolerance 1e-4 in x0 and in T.
    """
    scene = Scene(1.7, (1.0, -0.3), Gravity(1.0), segments=100, ground=Ground(-0.6))
    res = eqopt.solve(scene, method="socp")
    base = plain_cvxpy_solve(DiscreteProblem.from_scene(scene))
    assert base.status is Status.SOLVED
    assert np.max(np.abs(base.nodes - res.nodes)) < 1e-4
    assert np.max(np.abs(base.tension - res.tension)) < 1e-4 * res.tension.max()


# ---------------------------------------------------------------------------
# symmetry and scale invariance
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("load", [Gravity(1.0), Weight(lambda s: 1.0 + 3.0 * s ** 2)], ids=["gravity", "weight"])
def test_mirror_symmetry(load):
    """Solving the mirrored scene gives the mirrored state: node k <-> (x0 - x_{N-k}, y_{N-k} - y0).

    Both are polished to ~1e-12; the only difference is rounding: tolerance 1e-9.
    """
    scene = Scene(1.6, (1.0, 0.35), load, segments=120, ground=Ground(-0.5, 0.2))
    a = eqopt.solve(scene, method="socp")
    b = eqopt.solve(scene.mirrored(), method="socp")
    assert a.success and b.success
    x0, y0 = scene.span
    mirrored = np.column_stack([x0 - a.nodes[::-1, 0], a.nodes[::-1, 1] - y0])
    assert np.max(np.abs(b.nodes - mirrored)) < 1e-9
    assert np.max(np.abs(b.tension - a.tension[::-1])) < 1e-9 * a.tension.max()


def test_scale_invariance():
    """x0 = 100, g = 50 is the x0 = 1, g = 1 problem in other units (DiscreteProblem scales it away).

    Same Clarabel iteration count and Newton steps; nodes scale by 100,
    tensions by g x0 = 5000, energy by g x0^2; relative differences 1e-10 (rounding).
    """
    base = Scene(1.5, (1.0, 0.2), Gravity(1.0), segments=150, ground=Ground(-0.45))
    big = base.scaled(100.0, 50.0)
    a = eqopt.solve(base, method="socp")
    b = eqopt.solve(big, method="socp")
    assert a.success and b.success
    assert b.stats.iterations == a.stats.iterations
    assert b.stats.polish_iterations == a.stats.polish_iterations
    assert np.max(np.abs(b.nodes / 100.0 - a.nodes)) < 1e-10
    assert np.max(np.abs(b.tension / 5000.0 - a.tension)) < 1e-10 * a.tension.max()
    assert abs(b.energy / (50.0 * 100.0 ** 2) - a.energy) < 1e-10 * abs(a.energy)


# ---------------------------------------------------------------------------
# non-uniform weight
# ---------------------------------------------------------------------------
def test_array_weight_profile_matches_callable():
    """An array weight profile sampled densely from a linear g(s) is the same discrete load.

    Linear interpolation of samples of a linear function is exact, so both
    scenes have identical link weights: states agree to 1e-10.
    """
    f = lambda s: 0.5 + 1.5 * np.asarray(s)  # noqa: E731
    samples = f(np.linspace(0.0, 1.0, 11))
    a = eqopt.solve(Scene(1.4, (1.0, 0.0), Weight(f), segments=80), method="socp")
    b = eqopt.solve(Scene(1.4, (1.0, 0.0), Weight(samples), segments=80), method="socp")
    assert np.max(np.abs(a.nodes - b.nodes)) < 1e-10
    # heavier right half: the lowest point moves right of midspan
    assert a.nodes[np.argmin(a.nodes[:, 1]), 0] > 0.5


# ---------------------------------------------------------------------------
# half-plane ground
# ---------------------------------------------------------------------------
def _resting_catenary(L: float, x0: float, H: float, g: float):
    """A string on level supports (0,0), (x0,0) resting on the ground y = -H.

    Each free part is a half-catenary with its vertex on the ground at the
    touchdown point x_t (tangent there: the ground carries no tangential
    force and the flat part has constant tension g a):
      H = a (cosh(x_t / a) - 1),  L = 2 a sinh(x_t / a) + (x0 - 2 x_t).
    Eliminating x_t = a acosh(1 + H/a):
      L = 2 sqrt(H^2 + 2 a H) + x0 - 2 a acosh(1 + H/a).
    Returns (x_t, flat tension g a, support tension g (a + H)).
    """
    f = lambda a: 2 * math.sqrt(H * H + 2 * a * H) + x0 - 2 * a * math.acosh(1 + H / a) - L  # noqa: E731
    a = brentq(f, 1e-6 * x0, 1e3 * x0, xtol=1e-15)
    return a * math.acosh(1 + H / a), g * a, g * (a + H)


def test_catenary_resting_on_ground():
    """Touchdown point, flat-part tension, support tension and ground reaction vs the closed form.

    N = 400, l = 1/200: the touchdown node is resolved to about one link
    (tolerance 2 l); the flat-part and support tensions are O(1/N^2)-accurate
    away from the touchdown singularity of the curvature (measured 1e-4
    relative; tolerance 1e-3); the total ground reaction equals the weight of
    the part lying on the ground up to the partially supported touchdown
    nodes (tolerance 2 nodal loads).
    """
    L, x0, H, g, N = 2.0, 1.0, 0.6, 2.0, 400  # free sag would be 0.80 > H, and L < x0 + 2H
    scene = Scene(L, (x0, 0.0), Gravity(g), segments=N, ground=Ground(-H))
    res = eqopt.solve(scene, method="socp")
    assert res.status is Status.SOLVED, res.message
    assert res.regime is eqopt.Regime.GROUND_CONTACT
    assert_kkt(res)
    xt, T_flat, T_sup = _resting_catenary(L, x0, H, g)
    l = L / N
    on = sorted(oc.node for oc in res.obstacle_contacts)
    assert abs(res.nodes[on[0], 0] - xt) < 2 * l
    assert abs(res.nodes[on[-1], 0] - (x0 - xt)) < 2 * l
    mid_link = N // 2
    assert abs(res.tension[mid_link] - T_flat) < 1e-3 * T_flat
    T0 = 1.5 * res.tension[0] - 0.5 * res.tension[1]
    assert abs(T0 - T_sup) < 1e-3 * T_sup
    reaction = sum(oc.force for oc in res.obstacle_contacts)
    assert abs(reaction - g * (x0 - 2 * xt)) < 2 * g * l
    # every node stays on or above the ground
    assert np.min(res.nodes[:, 1]) >= -H - 1e-9


def test_sloped_ground_is_respected():
    """A sloped ground line: the string rests on it, never below (check and KKT helper agree)."""
    scene = Scene(1.5, (1.0, 0.2), Gravity(1.0), segments=150, ground=Ground(-0.35, 0.2))
    res = eqopt.solve(scene, method="socp")
    assert res.success and len(res.obstacle_contacts) > 0
    assert_kkt(res)
    assert np.min(scene.ground.signed_distance(res.nodes)) > -1e-9


def test_string_piling_up_on_a_slope_is_not_reported_solved():
    """On a frictionless slope a long string slides down and piles up against the lower support:
    the SOCP optimum then folds links back onto each other (tension 0, overlapping links).  The
    SOCP cannot model self-contact, so the independent check must reject it, never SOLVED."""
    scene = Scene(2.0, (1.0, 0.2), Gravity(1.0), segments=150, ground=Ground(-0.4, 0.3))
    res = eqopt.solve(scene, method="socp")
    # the folded links lie on each other (zero thickness): a touch, not a crossing, but closer than the
    # self-contact distance of the scene asked for
    assert res.residuals.self_intersections > 0 or res.residuals.self_contact > 0.5
    assert res.status is Status.CHECK_FAILED and not res.success


# ---------------------------------------------------------------------------
# back-end mechanics
# ---------------------------------------------------------------------------
def test_cached_structure_reused_and_correct():
    """A second solve with the same N and obstacle count updates q, b (and A) in the cached solver;
    it must solve the new problem, not the stale one.  Clarabel keeps the first problem's
    equilibration, so raw iterates differ from a fresh solver's at interior-point accuracy
    (measured 1.5e-7; tolerance 1e-5, while the two problems differ by O(0.1)); after the
    Newton polish both are the same equilibrium to roundoff (1e-11)."""
    be = ConicBackend()
    opts = SolveOptions()
    first = be.solve(DiscreteProblem.from_scene(Scene(1.3, (1.0, 0.0), Gravity(1.0), segments=50,
                                                      ground=Ground(-0.2))), opts)
    scene2 = Scene(1.8, (1.0, 0.4), Weight(lambda s: 1 + s), segments=50, ground=Ground(-0.5, -0.2))
    again = be.solve(DiscreteProblem.from_scene(scene2), opts)
    fresh = ConicBackend().solve(DiscreteProblem.from_scene(scene2), opts)
    assert first.evidence.structure_reused is False
    assert again.evidence.structure_reused is True and fresh.evidence.structure_reused is False
    assert np.max(np.abs(again.nodes - fresh.nodes)) < 1e-5
    assert np.max(np.abs(again.tension - fresh.tension)) < 1e-5
    p2 = DiscreteProblem.from_scene(scene2)
    a, b = polish(p2, again, opts), polish(p2, fresh, opts)
    assert a.evidence.polish.accepted and b.evidence.polish.accepted
    assert np.max(np.abs(a.nodes - b.nodes)) < 1e-11
    assert np.max(np.abs(a.tension - b.tension)) < 1e-11


def test_status_map_covers_every_clarabel_status():
    names = [n for n in dir(clarabel.SolverStatus) if not n.startswith("_") and n[0].isupper()]
    assert names, "no Clarabel statuses found"
    for name in names:
        assert name in STATUS_MAP, name
        assert isinstance(STATUS_MAP[name][0], Status)
    assert STATUS_MAP["Solved"][0] is Status.SOLVED
    assert STATUS_MAP["MaxIterations"][0] is Status.ITERATION_LIMIT


def test_iteration_limit_reported_not_raised():
    res = eqopt.solve(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=100), method="socp", max_iter=2)
    assert res.status is Status.ITERATION_LIMIT
    assert res.stats.native_status == "MaxIterations"
    assert not res.success


def test_applicable_refuses_non_dead_loads_and_disks():
    be = ConicBackend()
    p = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(0.3), segments=20))
    assert "dead load" in be.applicable(p)
    p = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=20,
                                         obstacles=(Disk((0.5, -1.0), 0.2),)))
    assert "half-plane" in be.applicable(p)
    p = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=20, ground=Ground(-1)))
    assert be.applicable(p) is None


def test_polish_removes_interior_point_error():
    """Without polish the interior-point positions are off by ~sqrt(gap) (measured ~1e-5 at N = 1000);
    with polish the state is an equilibrium to roundoff (force residual < 1e-8 nodal loads) and
    the difference to the raw state is what the raw state was missing (> 1e-7)."""
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=1000)
    raw = eqopt.solve(scene, method="socp", polish=False)
    pol = eqopt.solve(scene, method="socp", polish=True)
    assert pol.success and pol.residuals.force < 1e-8
    assert raw.residuals.force > 1e3 * pol.residuals.force
    assert 1e-7 < np.max(np.abs(raw.nodes - pol.nodes)) < 1e-3


@pytest.mark.parametrize("ground", [None, Ground(-0.45)], ids=["free", "on-ground"])
def test_warm_start_newton_path_gives_the_cold_answer(ground):
    """With warm_start, the back-end tries Newton on the previous active set; a converged,
    sign-feasible state is a KKT point of the convex SOCP, i.e. the same optimum Clarabel finds:
    agreement to 1e-10 (both polished).  A far-away warm start (active set wrong) must fall back
    to Clarabel and still give the cold answer."""
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=200, ground=ground)
    prev = eqopt.solve(scene)
    near = scene.replace(length=1.503)
    warm = eqopt.solve(near, warm_start=prev)
    cold = eqopt.solve(near)
    assert warm.success and cold.success
    assert warm.stats.solver == "newton (warm start)" and warm.evidence.warm_newton
    assert np.max(np.abs(warm.nodes - cold.nodes)) < 1e-10
    assert np.max(np.abs(warm.tension - cold.tension)) < 1e-10 * cold.tension.max()
    assert len(warm.obstacle_contacts) == len(cold.obstacle_contacts)
    assert_kkt(warm)
    far = scene.replace(length=2.4, span=(1.0, 0.5))
    got = eqopt.solve(far, warm_start=prev)
    ref = eqopt.solve(far)
    assert got.success
    assert np.max(np.abs(got.nodes - ref.nodes)) < 1e-9


# ---------------------------------------------------------------------------
# the shared Newton step (eqopt.solvers.newton) and the KKT helper itself
# ---------------------------------------------------------------------------
def _problem(load=Gravity(1.0), N=60, **kw):
    return DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.1), load, segments=N, **kw))


@pytest.mark.parametrize("load", [Gravity(1.0), Gravity(1.0) - Pressure(0.3), Weight(lambda s: 1 + s)],
                         ids=["gravity", "gravity-pressure", "weight"])
def test_newton_from_arc_reaches_equilibrium(load):
    """All links taut, started from the feasible circular arc: Newton converges to roundoff and the
    state passes the KKT helper (the pressure case exercises the load Jacobian)."""
    from eqopt.solvers.base import initial_guess
    from eqopt.solvers.newton import solve_active_set
    p = _problem(load)
    res = solve_active_set(p, initial_guess(p), np.full(p.N, 0.5))
    assert res.converged, res.message
    assert res.residual < 1e-10 and res.iterations <= 15
    assert np.all(res.tension > 0)


def test_newton_degenerate_systems_do_not_crash():
    """No taut link at all: the positions are undetermined and gravity cannot be balanced; one slack
    link in a hanging chain: its end nodes cannot carry their weight.  Both must come back as
    converged=False with a message (regularised least-squares steps), never an exception."""
    from eqopt.solvers.base import initial_guess
    from eqopt.solvers.newton import solve_active_set
    p = _problem()
    r0 = initial_guess(p)
    for taut in (np.zeros(p.N, bool), np.arange(p.N) != p.N // 2):
        res = solve_active_set(p, r0, np.full(p.N, 0.5), taut=taut, max_iter=10)
        assert not res.converged and res.message
        assert np.all(np.isfinite(res.nodes))


def test_polish_upgrades_inaccurate_and_rejects_inconsistent_states():
    from eqopt.solvers.newton import polish
    p = _problem()
    opts = SolveOptions()
    raw = ConicBackend().solve(p, opts)
    assert raw.status is Status.SOLVED
    out = polish(p, raw.with_(status=Status.INACCURATE), opts)
    assert out.status is Status.SOLVED and out.evidence.polish.accepted and out.polish_iterations >= 1
    # a state whose every link is claimed slack (T = 0, lengths 0.9 l) cannot be an equilibrium:
    # polish must hand back the raw state unchanged, with the reason
    shrunk = raw.nodes.copy()
    shrunk[1:-1, 1] *= 0.5
    bad = raw.with_(nodes=shrunk, tension=np.zeros(p.N), status=Status.INACCURATE)
    out = polish(p, bad, opts)
    assert not out.evidence.polish.accepted and out.evidence.polish.reason
    assert out.status is Status.INACCURATE and out.nodes is bad.nodes


def test_kkt_helper_catches_each_violation():
    """The helper must be able to fail: tension off by 0.1%, a compressive link, a stretched link."""
    import dataclasses
    from kkt import kkt_report
    res = eqopt.solve(Scene(1.5, (1.0, 0.1), Gravity(1.0), segments=60, ground=Ground(-0.4)))
    assert kkt_report(res).ok
    assert "force balance" in kkt_report(dataclasses.replace(res, tension=res.tension * 1.001)).failures[0]
    T = res.tension.copy(); T[3] = -0.1 * T.max()
    assert any("compression" in f for f in kkt_report(dataclasses.replace(res, tension=T)).failures)
    nodes = res.nodes.copy(); nodes[1:-1] *= 1.01
    assert any("stretch" in f for f in kkt_report(dataclasses.replace(res, nodes=nodes)).failures)
    nodes = res.nodes.copy(); nodes[30, 1] = -0.45
    assert any("penetration" in f for f in kkt_report(dataclasses.replace(res, nodes=nodes)).failures)


def test_threads_share_the_backend_safely():
    """eqopt.grid may solve in threads of one process: concurrent solves with the same N (one cached
    Clarabel solver) must each get their own scene's answer (compared with serial solves, 1e-10)."""
    from concurrent.futures import ThreadPoolExecutor
    scenes = [Scene(1.2 + 0.1 * k, (1.0, 0.05 * k), Gravity(1.0), segments=150) for k in range(6)]
    serial = [eqopt.solve(s) for s in scenes]
    with ThreadPoolExecutor(max_workers=3) as pool:
        parallel = list(pool.map(eqopt.solve, scenes))
    for a, b in zip(serial, parallel):
        assert b.success and np.max(np.abs(a.nodes - b.nodes)) < 1e-10
