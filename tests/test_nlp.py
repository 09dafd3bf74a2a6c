"""The NLP back-end (CasADi + IPOPT energy minimisation) against closed forms and an ODE reference.

Reference values and why each tolerance is what it is:

* circular arc under pressure alone: the *discrete* optimum is a regular polygon
  inscribed in a circle (closed form below), so the NLP must match it to solver
  accuracy (1e-8); the continuum arc (sin t / t = x0 / L, T = h R) is then
  matched to O(1/N^2);
* gravity against pressure below h/g = x0/L: the smooth boundary value problem
  (paper eqs. 2-3) shot with scipy at rtol 1e-12; the discrete error must
  converge at order 2 in N (ratio between N = 50 and 100 close to 4);
* the downward wedge at h/g = x0/L: straight arms at cos(theta) = x0/L, the
  kink node's balance gives T_kink = sqrt(5)/(4 N) g x0 exactly for L/x0 = 1.5
  (derivation in ``test_wedge_kink_tension_closed_form``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

from eqopt import Bridge, Disk, Gravity, Ground, Pressure, Scene, Status, Weight, solve
from eqopt.solvers import get_backend
from eqopt.solvers.base import DiscreteProblem, SolveOptions, initial_guess
from eqopt.warm import WarmState
from eqopt.solvers.nlp import STATUS_MAP, NLPBackend, cold_bulge, cold_guess, ipopt_status

from cases import cases_for, relative_errors
from kkt import assert_kkt

L_OVER_X0 = 1.5


def _kkt_check(result):
    """SOLVED, the library's independent check and the shared KKT helper (tests/kkt.py)."""
    assert result.status is Status.SOLVED, (result.status, result.residuals.failures)
    assert result.residuals.ok
    assert_kkt(result)


# ---------------------------------------------------------------------------
# the shared reference cases (tests/cases.py), through method="nlp"
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("case", cases_for("nlp"), ids=lambda c: c.id)
def test_reference_cases(case):
    scene = case.scene(case.segments)
    res = solve(scene, method="nlp")
    _kkt_check(res)
    errors = relative_errors(res, case.reference(scene))
    worst = max(errors, key=errors.get)
    assert errors[worst] <= case.tol, f"{case.id}: {worst} error {errors[worst]:.2e} > {case.tol} ({case.reason})"


# ---------------------------------------------------------------------------
# circular arc under pressure alone
# ---------------------------------------------------------------------------
def _discrete_arc(L, x0, N, h):
    """Regular polygon of N chords l = L/N spanning x0: x0 = 2R sin t, l = 2R sin(t/N)."""
    l = L / N
    t = brentq(lambda t: math.sin(t) / math.sin(t / N) - x0 / l, 1e-9, math.pi - 1e-12)
    R = x0 / (2 * math.sin(t))
    sag = R * (1 - math.cos(t))
    # node balance: 2 T sin(delta/2) = h l cos(delta/2), delta = 2t/N
    T = h * l / (2 * math.tan(t / N))
    return R, sag, T


def _continuum_arc(L, x0, h):
    t = brentq(lambda t: math.sin(t) / t - x0 / L, 1e-9, math.pi - 1e-12)
    R = L / (2 * t)
    return R, R * (1 - math.cos(t)), h * R


@pytest.mark.parametrize("h", [1.0, -2.0])
def test_circular_arc_pressure_alone(h):
    N, L, x0 = 80, 1.5, 1.0
    scene = Scene(L, (x0, 0.0), Pressure(h), segments=N)
    res = solve(scene, method="nlp", polish=False)
    _kkt_check(res)
    R, sag, T = _discrete_arc(L, x0, N, abs(h))
    # h > 0 acts like gravity (sags), h < 0 arches above the chord
    depth = res.sag if h > 0 else -float(np.min(-res.nodes[:, 1]))
    assert abs(depth - sag) < 1e-8
    centre_y = -(sag - R) if h > 0 else (sag - R)
    radii = np.hypot(res.nodes[:, 0] - 0.5, res.nodes[:, 1] - centre_y)
    assert np.max(np.abs(radii - R)) < 1e-8
    assert np.max(np.abs(res.tension - T)) < 1e-8 * abs(T)
    # and the continuum closed form to O(1/N^2): |T - hR| ~ (t/N)^2 hR / 3 with t < pi
    Rc, sagc, Tc = _continuum_arc(L, x0, abs(h))
    assert abs(T - Tc) < 4.0 / N**2 * Tc and abs(sag - sagc) < 4.0 / N**2


def test_arc_from_a_perturbed_start_and_the_multiplier_factor():
    """Started away from the answer; T = 2 lam |d| / l is verified by the independent force balance."""
    N = 60
    scene = Scene(1.5, (1.0, 0.0), Pressure(1.0), segments=N)
    problem = DiscreteProblem.from_scene(scene)
    rng = np.random.default_rng(7)
    start = initial_guess(problem, -1.0)
    start[1:-1] += 0.3 * problem.l * rng.standard_normal((N - 1, 2))
    raw = NLPBackend().solve(problem, SolveOptions(), warm=WarmState(nodes=start))
    assert raw.status is Status.SOLVED and raw.iterations > 1
    _, _, T = _discrete_arc(1.5, 1.0, N, 1.0)
    assert np.max(np.abs(raw.tension - T)) < 1e-8
    from eqopt.check import force_residual
    R = force_residual(scene, raw.nodes, raw.tension)
    assert np.max(np.abs(R)) < 1e-9 * problem.l  # nodal loads are O(l): the factor 2|d|/l is right


# ---------------------------------------------------------------------------
# gravity against pressure vs the smooth ODE
# ---------------------------------------------------------------------------
def _smooth_reference(L, x0, g, h_load, a0, T0):
    """Shoot the BVP dalpha/ds = (g cos a + h)/T, dT/ds = g sin a from (0, 0) to (x0, 0)."""
    def rhs(s, u):
        a, T = u[0], u[1]
        return [(g * np.cos(a) + h_load) / T, g * np.sin(a), np.cos(a), np.sin(a)]

    def end_miss(v):
        sol = solve_ivp(rhs, (0, L), [v[0], v[1], 0.0, 0.0], rtol=1e-12, atol=1e-13)
        return [sol.y[2, -1] - x0, sol.y[3, -1]]

    v, info, ier, msg = fsolve(end_miss, [a0, T0], xtol=1e-13, full_output=True)
    assert ier == 1, msg

    def at(s):
        return solve_ivp(rhs, (0, L), [v[0], v[1], 0.0, 0.0], rtol=1e-12, atol=1e-13, t_eval=s).y
    return at


def _error_vs_smooth(ratio, N, reference=None):
    """Position and relative tension errors of the N-link solve against the shooting; ``reference`` (the
    ``at`` of an earlier call at the same ratio: the same continuum BVP) saves the second shooting."""
    scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(ratio), segments=N)
    res = solve(scene, method="nlp", polish=False)
    _kkt_check(res)
    d = res.nodes[1] - res.nodes[0]
    # the shooting needs only a starting guess; it converges to its own rtol 1e-12 independently of it
    at = reference or _smooth_reference(L_OVER_X0, 1.0, 1.0, -ratio, math.atan2(d[1], d[0]), res.tension[0])
    s = np.arange(N + 1) * L_OVER_X0 / N
    ref = at(s)
    pos = float(np.max(np.hypot(res.nodes[:, 0] - ref[2], res.nodes[:, 1] - ref[3])))
    smid = (np.arange(N) + 0.5) * L_OVER_X0 / N
    Tref = at(smid)[1]
    ten = float(np.max(np.abs(res.tension - Tref)) / np.max(Tref))
    return pos, ten, at


@pytest.mark.parametrize("ratio", [0.1, 0.4, 0.6])
def test_gravity_against_pressure_second_order(ratio):
    """Measured: position error * N^2 ~ 0.34, 0.50, 1.7 and tension ~ 0.03, 0.6, 3.3 (N = 50..200)."""
    p50, t50, at = _error_vs_smooth(ratio, 50)
    p100, t100, _ = _error_vs_smooth(ratio, 100, reference=at)   # one continuum reference for both N
    assert 3.5 < p50 / p100 < 4.5
    assert 3.5 < t50 / t100 < 4.5
    assert p100 < 2e-4 and t100 < 5e-4


def test_gravity_against_pressure_just_below_critical():
    """h/g = 0.65 < x0/L = 2/3: still smooth, pre-asymptotic (measured error 7.6e-4 at N = 100)."""
    pos, ten, _ = _error_vs_smooth(0.65, 100)
    assert pos < 2e-3 and ten < 3e-3


#: h/g -> (position, relative tension) bounds at N = 100: ~3x the O(1/N^2) errors measured against the
#: shooting above (positions 3.4e-5, 5.0e-5, 1.7e-4, 7.6e-4; tensions 2.7e-6, 6.1e-5, 3.4e-4, 1.1e-3).
_SMOOTH_BOUNDS = {0.1: (1e-4, 1e-5), 0.4: (1.5e-4, 2e-4), 0.6: (5e-4, 1e-3), 0.65: (2.5e-3, 3.5e-3)}


@pytest.mark.parametrize("ratio", sorted(_SMOOTH_BOUNDS))
def test_reference_smooth_solver(ratio):
    """Against the theory engineer's eqopt.theory.smooth_solution (homotopy + shooting, rtol 1e-12)."""
    from eqopt.theory import smooth_solution
    N = 100
    scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(ratio), segments=N)
    ref = smooth_solution(scene)
    assert ref.ok, ref.message
    res = solve(scene, method="nlp", polish=False)
    _kkt_check(res)
    s = np.arange(N + 1) * L_OVER_X0 / N
    x, y, _, _ = ref.evaluate(s)
    pos = float(np.max(np.hypot(res.nodes[:, 0] - x, res.nodes[:, 1] - y)))
    Tref = ref.evaluate((np.arange(N) + 0.5) * L_OVER_X0 / N)[3]
    ten = float(np.max(np.abs(res.tension - Tref)) / np.max(Tref))
    bound_pos, bound_ten = _SMOOTH_BOUNDS[ratio]
    assert pos < bound_pos and ten < bound_ten


# ---------------------------------------------------------------------------
# the downward wedge at h/g = x0/L
# ---------------------------------------------------------------------------
def test_wedge_kink_tension_closed_form():
    """At h/g = x0/L the arms are straight at cos(theta) = x0/L; the kink node carries the
    weight g l minus the pressure's vertical push h l cos(theta), so 2 T sin(theta) = g l (1 - cos^2 theta)
    and T = g l sin(theta) / 2 = sqrt(5)/(4N) g x0 for L/x0 = 1.5 (sin theta = sqrt(5)/3)."""
    tk = []
    for N in (50, 100, 200):
        scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(1 / L_OVER_X0), segments=N)
        res = solve(scene, method="nlp", polish=False)
        _kkt_check(res)
        assert list(res.kinks) == [N // 2]
        T = min(res.tension[N // 2 - 1], res.tension[N // 2])
        assert abs(T * N - math.sqrt(5) / 4) < 1e-6
        tk.append(T)
        assert res.tension.max() > 0.5 * N * T  # T_kink = O(1/N), the rest of the string carries O(1)
    assert 1.9 < tk[0] / tk[1] < 2.1 and 1.9 < tk[1] / tk[2] < 2.1


# ---------------------------------------------------------------------------
# other conservative scenes, method agreement
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("scene", [
    Scene(1.5, (1.0, 0.3), Gravity(2.0), segments=100, name="asymmetric catenary"),
    Scene(2.0, (1.0, 0.0), Gravity(1.0), segments=100, ground=Ground(-0.5), name="catenary on the ground"),
    Scene(1.4, (1.0, 0.0), Gravity(1.0) + Weight(lambda s: 1.0 + s), segments=80, name="non-uniform weight"),
])
def test_nlp_agrees_with_socp_on_dead_loads(scene):
    """Both are exact for dead loads; after polish they agree far below the O(1/N^2) error
    (measured 2e-7 with the touchdown point, 1e-16 without)."""
    a = solve(scene, method="nlp")
    b = solve(scene, method="socp")
    _kkt_check(a)
    _kkt_check(b)
    assert np.max(np.abs(a.nodes - b.nodes)) < 1e-6 * scene.x0
    assert np.max(np.abs(a.tension - b.tension)) < 1e-6 * a.max_tension
    assert len(a.obstacle_contacts) == len(b.obstacle_contacts)


def test_disk_obstacle():
    """A catenary (sag ~0.5) draped over a disk it would otherwise cut."""
    disk = Disk((0.5, -0.6), 0.2)
    scene = Scene(1.5, (1.0, 0.0), Gravity(1), segments=100, obstacles=(disk,))
    res = solve(scene)
    assert res.method == "nlp"
    _kkt_check(res)
    assert res.residuals.penetration <= 1e-6
    assert len(res.obstacle_contacts) >= 5
    for oc in res.obstacle_contacts:
        assert oc.force >= 0.0 and oc.obstacle == 0
        r = math.hypot(res.nodes[oc.node, 0] - 0.5, res.nodes[oc.node, 1] + 0.6)
        assert abs(r - 0.2) < 1e-6  # contact nodes lie on the circle
    free = solve(scene.replace(obstacles=()), method="nlp")
    assert res.energy > free.energy  # the constraint costs energy
    assert np.min(np.hypot(free.nodes[:, 0] - 0.5, free.nodes[:, 1] + 0.6)) < 0.2  # it was needed


# ---------------------------------------------------------------------------
# warm starts, caching, statuses
# ---------------------------------------------------------------------------
def test_warm_start_reduces_iterations_and_reuses_the_compiled_solver():
    backend = get_backend("nlp")
    scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(0.5), segments=100, self_contact=False)
    first = solve(scene, method="nlp", polish=False)
    builds = backend.builds
    nxt = scene.replace(load=Gravity(1) - Pressure(0.52))
    cold = solve(nxt, method="nlp", polish=False)
    warm = solve(nxt, method="nlp", polish=False, warm_start=first)
    _kkt_check(cold)
    _kkt_check(warm)
    assert warm.stats.iterations < cold.stats.iterations
    assert np.max(np.abs(warm.nodes - cold.nodes)) < 1e-8
    assert backend.builds == builds  # same structure: no rebuild for new loads


def test_the_contact_distance_is_part_of_the_compiled_problem(monkeypatch):
    # the pair rows carry 1 / CONTACT_DISTANCE^2 (constraints.rows.nlp_row): a problem compiled for one contact
    # distance must not be reused for another (a thickness study changes it in-process); back at the old value
    # the first compiled problem is found again.
    import eqopt.tolerances as tolerances
    backend = get_backend("nlp")
    scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1), segments=20, self_contact=True)
    problem = DiscreteProblem.from_scene(scene)
    first = backend._compiled(problem, ((3, 9),), SolveOptions())
    monkeypatch.setattr(tolerances, "CONTACT_DISTANCE", 1.4)
    other = backend._compiled(problem, ((3, 9),), SolveOptions())
    assert other is not first
    monkeypatch.setattr(tolerances, "CONTACT_DISTANCE", 1.0)
    assert backend._compiled(problem, ((3, 9),), SolveOptions()) is first


def test_status_map_and_applicability():
    assert ipopt_status("Solve_Succeeded") is Status.SOLVED
    assert ipopt_status("Solved_To_Acceptable_Level") is Status.INACCURATE
    assert ipopt_status("Maximum_Iterations_Exceeded") is Status.ITERATION_LIMIT
    assert ipopt_status("Infeasible_Problem_Detected") is Status.INFEASIBLE
    assert ipopt_status("Restoration_Failed") is Status.NUMERICAL_ERROR
    assert ipopt_status("something new") is Status.NUMERICAL_ERROR
    assert all(isinstance(v[0], Status) and v[1] for v in STATUS_MAP.values())
    bridge = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.5), segments=20))
    assert "conservative" in NLPBackend().applicable(bridge)
    with pytest.raises(ValueError, match="cannot solve"):
        solve(bridge.scene, method="nlp")


def test_iteration_limit_is_reported_not_hidden():
    scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(0.5), segments=60, self_contact=False)
    res = solve(scene, method="nlp", max_iter=2, polish=False)
    assert res.status is Status.ITERATION_LIMIT and not res.success
    assert res.stats.native_status == "Maximum_Iterations_Exceeded"


def test_cold_guess_sign():
    up = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Pressure(-1.0), segments=20))
    down = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(1.2), segments=20))
    assert cold_guess(up)[10, 1] > 0 and cold_guess(down)[10, 1] < 0


def test_scale_invariance_and_mirror_symmetry():
    """x0 = 100, g = 50 is the same scaled problem as x0 = 1, g = 1: same iterations, shape scales by 100,
    tensions by g x0 = 5000.  Symmetric supports give a mirror-symmetric shape (to solver accuracy)."""
    unit = Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(0.5), segments=80, self_contact=False)
    big = Scene(150.0, (100.0, 0.0), Gravity(50) - Pressure(25), segments=80, self_contact=False)
    a = solve(unit, method="nlp", polish=False)
    b = solve(big, method="nlp", polish=False)
    _kkt_check(a)
    _kkt_check(b)
    assert a.stats.iterations == b.stats.iterations
    assert np.max(np.abs(b.nodes / 100.0 - a.nodes)) < 1e-10
    assert np.max(np.abs(b.tension / 5000.0 - a.tension)) < 1e-10
    mirrored = np.column_stack([1.0 - a.nodes[::-1, 0], a.nodes[::-1, 1]])
    assert np.max(np.abs(mirrored - a.nodes)) < 1e-8
    assert np.max(np.abs(a.tension[::-1] - a.tension)) < 1e-8


def test_overhanging_arc():
    """L/x0 = 3: the arc's half-angle t (sin t / t = 1/3, t = 2.28) exceeds pi/2, the string bulges past
    the supports; still the inscribed regular polygon."""
    N = 60
    res = solve(Scene(3.0, (1.0, 0.0), Pressure(1.0), segments=N), method="nlp", polish=False)
    _kkt_check(res)
    R, sag, T = _discrete_arc(3.0, 1.0, N, 1.0)
    assert abs(res.sag - sag) < 1e-8 and np.max(np.abs(res.tension - T)) < 1e-8
    assert res.nodes[:, 0].min() < -0.1 and res.nodes[:, 0].max() > 1.1


def test_infeasible_scene_and_the_other_side_of_an_obstacle():
    """Ground y >= 0 with a disk (centre (0.5, 0), R = 0.45) between the supports: going over the disk
    needs 0.05 + pi 0.45 + 0.05 = 1.51 x0 of string.  L = 1.2 cannot: INFEASIBLE, not a failure to hide.
    L = 1.8 can (over the disk, the excess folded on the ground); when a cold start from the sagging arc
    (under the ground, through the disk) ends locally infeasible the backend retries from the arch."""
    scene = Scene(1.2, (1.0, 0.0), Gravity(1), segments=40, ground=Ground(0.0), obstacles=(Disk((0.5, 0.0), 0.45),))
    res = solve(scene)
    assert res.status is Status.INFEASIBLE and not res.success
    assert res.method == "geometry"   # decided before any solver: no path around the disk is 1.2 long
    # ... and IPOPT, asked directly, detects it too (the status map's INFEASIBLE)
    raw = get_backend("nlp").solve(DiscreteProblem.from_scene(scene), SolveOptions(), None)
    assert raw.status is Status.INFEASIBLE and raw.native_status == "Infeasible_Problem_Detected"
    ok = solve(scene.replace(length=1.8))
    _kkt_check(ok)
    assert ok.residuals.penetration <= 1e-6 and len(ok.obstacle_contacts) > 0
    assert cold_bulge(DiscreteProblem.from_scene(scene)) == -1.0


def test_a_disk_the_free_catenary_passes_through_solves_from_a_start_outside_it():
    """L = 1.2 x0 under gravity with Disk((0.5, -0.15), 0.2): the free catenary (sag 0.292) runs through the
    disk.  From the plain sagging arc IPOPT ended at its iteration limit after ~3.4 s with nodes 2.4 x0 below
    the supports (deeper than the string is long); the cold start now lies outside the obstacles
    (nlp.cold_guess).  The answer must pass the independent check, touch the disk (its contact forces push
    along the disk's normal, outward) and keep every node outside it, in a few hundred iterations at most."""
    sc = Scene(1.2, (1.0, 0.0), Gravity(1), segments=100, obstacles=(Disk((0.5, -0.15), 0.2),))
    res = solve(sc, verify=False, stability=False)
    assert res.success and res.residuals.ok, res.summary()
    assert res.obstacle_contacts and res.stats.iterations < 500
    d = np.hypot(res.nodes[:, 0] - 0.5, res.nodes[:, 1] + 0.15)
    assert np.min(d) >= 0.2 * (1 - 1e-6)
    assert np.min(res.nodes[:, 1]) > -1.2      # nothing below the string's own length
    for c in res.obstacle_contacts:
        n = (res.nodes[c.node] - np.array([0.5, -0.15])) / 0.2
        assert np.allclose(c.direction, n, atol=1e-6) and c.force > 0
