"""Extra unknowns (issue 18 item 5): free points - connection points and point masses - as unknowns of the
discrete string model (``Scene(points=...)``, :mod:`eqopt.constraints.points`), tied to the string by rows that
refer to point m as node N + 1 + m.  Two row kinds are written here, in the user's own file: a vertical rail and
a rigid leg from a point to a fixed anchor.

References (each test says which): closed forms of two-link strings (statics of a V), the discrete equations
of the same string with the point load applied directly on the node (an independent formulation, solved here by
a shooting recursion and scipy root), and the continuum's piecewise catenaries (closed form with one root, or a
5-unknown scipy root solve of the junction's balance).  The NLP's answers are polished by the Newton core (the
free points are unknowns of its active system too): Newton states to round-off, so positions are good to
~1e-12 and multipliers to ~1e-11 relative (the limits below leave a factor 10 or more); the continuum is
approached at O(1/N^2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.optimize import brentq, root

from eqopt import Gravity, Scene, SceneError, solve
from eqopt.check import check_equilibrium
from eqopt.constraints import (ConstraintRows, FreePoint, Hanger, PointMass, dim, force_dim, pin, point_node,
                               register_point_kind, register_row_kind)
from eqopt.result import RowForce


@register_row_kind
@dataclass(frozen=True)
class Rail(ConstraintRows):
    """Free point ``point`` runs on the vertical frictionless rail x = ``x`` (bilateral): its multiplier is the
    rail's horizontal push on the point."""

    kind = "test_rail"
    multiplier = "horizontal push of the rail on the point"
    bilateral = True
    x: float = dim(1)
    point: float = dim(0)

    @staticmethod
    def g(x, y, p):
        return x - p[0]

    def nodes(self, N):
        return np.array([[point_node(N, self.point)]])


@register_row_kind
@dataclass(frozen=True)
class Leg(ConstraintRows):
    """A rigid massless leg of length ``length`` from free point ``point`` to the fixed anchor (cx, cy):
    ``g = (c^2 - |z - C|^2) / (2 c) >= 0``; its multiplier is the leg's tension."""

    kind = "test_leg"
    multiplier = "tension of the leg"
    length: float = dim(1)
    cx: float = dim(1)
    cy: float = dim(1)
    point: float = dim(0)

    @staticmethod
    def g(x, y, p):
        dx, dy = x - p[1], y - p[2]
        return (p[0] * p[0] - dx * dx - dy * dy) / (2 * p[0])

    def nodes(self, N):
        return np.array([[point_node(N, self.point)]])


@register_point_kind
@dataclass(frozen=True)
class Spring(FreePoint):
    """A free point held by a linear spring of stiffness k (a force per length) to the fixed point (cx, cy)."""

    kind = "test_spring_point"
    load = "pull of the spring"
    k: float = force_dim(-1)
    cx: float = dim(1)
    cy: float = dim(1)

    @staticmethod
    def energy(x, y, p):
        return 0.5 * p[0] * ((x - p[1]) ** 2 + (y - p[2]) ** 2)


def _forces(res, q):
    return [rf.force for rf in res.row_forces if rf.constraint == q]


def _horizontal_tension(res):
    d = res.nodes[1] - res.nodes[0]
    return float(res.tension[0] * d[0] / np.hypot(*d))


# ---- the two-link V ---------------------------------------------------------------------------------------
L2, SPAN2, W2, M2 = 1.6, (1.0, 0.2), 1.0, 0.7


def _v_reference():
    """The V of two taut links of length l from A = 0 and B: node 1 is the intersection of the circles |r| = l and
    |r - B| = l (below the chord); the tensions solve node 1's balance -T0 e0 + T1 e1 = (0, W), W its load (the
    string's lumped weight w l plus the point mass)."""
    l = L2 / 2
    B = np.array(SPAN2)
    c = np.hypot(*B)
    mid, t = B / 2, np.array([B[1], -B[0]]) / c          # the chord's midpoint and its downward normal
    r1 = mid + np.sqrt(l * l - c * c / 4) * t
    e0, e1 = r1 / l, (B - r1) / l
    T = np.linalg.solve(np.column_stack([-e0, e1]), [0.0, W2 * l + M2])
    return r1, T


def test_two_bar_v_with_a_pinned_point_mass():
    """The classical two-bar problem: node 1 of a 2-link string is pinned to a free point mass M.  Reference: the
    closed form above.  Tolerances: a polished Newton state's, 1e-11 (positions, units x0) and 1e-10 relative.  The pin
    carries the mass: its force on the node is (0, -M), the point's load (0, -M) and the rows' force on it (0, M)."""
    r1, T = _v_reference()
    sc = Scene(L2, SPAN2, Gravity(W2), segments=2, self_contact=False, points=[PointMass(M2)], constraints=pin(0.5, 0))
    res = solve(sc, verify=False)
    assert res.success and res.method == "nlp" and res.evidence.polish.accepted, res.message
    np.testing.assert_allclose(res.nodes[1], r1, atol=1e-11)
    np.testing.assert_allclose(res.points[0].position, r1, atol=1e-11)
    np.testing.assert_allclose(res.tension, T, rtol=1e-10)
    assert [_forces(res, 0)[0], _forces(res, 1)[0]] == pytest.approx([0.0, -M2], abs=1e-10)
    pt = res.points[0]
    assert pt.load == pytest.approx((0.0, -M2), abs=1e-15) and pt.force == pytest.approx((0.0, M2), abs=1e-10)
    assert res.stability is None      # not assessed for free points (says so by None)


def test_two_bar_v_with_a_hanger():
    """The same V with the mass on a rigid hanger of length h from node 1: the hanger hangs vertically (the
    mass's balance), the mass h below node 1, the hanger's tension is M, the links' tensions as above."""
    r1, T = _v_reference()
    h = 0.25
    sc = Scene(L2, SPAN2, Gravity(W2), segments=2, self_contact=False, points=[PointMass(M2)],
               constraints=[Hanger(h, 0.5, 0)])
    res = solve(sc, verify=False)
    assert res.success and res.evidence.polish.accepted, res.message
    np.testing.assert_allclose(res.points[0].position, r1 - [0.0, h], atol=1e-11)
    np.testing.assert_allclose(res.tension, T, rtol=1e-10)
    assert _forces(res, 0) == [pytest.approx(M2, rel=1e-10)]


def test_slider_on_a_vertical_rail():
    """Node 1 of a 2-link string carries a slider (a free point of weight Ms pinned to it) on the frictionless
    vertical rail x = c, its height unknown.  Closed form: with c < x0/2 the link to B is the one that limits the
    fall: the slider sits at y = -sqrt(l^2 - (x0 - c)^2), link 1 taut with T1 = W l / |y| (W = w l + Ms), link 0
    slack (T0 = 0), and the rail pushes the slider back with -T1 (x0 - c) / l.  Tolerances as for the V."""
    L, x0, c, Ms = 1.6, 1.0, 0.3, 0.4
    l = L / 2
    y = -np.sqrt(l * l - (x0 - c) ** 2)
    W = 1.0 * l + Ms
    T1 = W * l / abs(y)
    sc = Scene(L, (x0, 0.0), Gravity(1.0), segments=2, self_contact=False, points=[PointMass(Ms)],
               constraints=pin(0.5, 0) + [Rail(c, 0)])
    res = solve(sc, verify=False)
    assert res.success and res.evidence.polish.accepted, res.message
    np.testing.assert_allclose(res.points[0].position, [c, y], atol=1e-11)
    np.testing.assert_allclose(res.tension, [0.0, T1], atol=1e-10 * T1)
    assert _forces(res, 2) == [pytest.approx(-T1 * (x0 - c) / l, rel=1e-10)]


# ---- a catenary with a point mass at its midpoint ---------------------------------------------------------
LC, X0, WC, P = 1.5, 1.0, 1.0, 0.6


def _direct_point_load(N):
    """The same discrete string with the point load P applied directly on node N/2 (an independent formulation:
    no free point, no row): the shooting recursion of the nodal balances, t_i = t_{i-1} - F_i with t_j = T_j e_j
    the link forces and F_i = (0, -w l) (+ (0, -P) at node N/2), r_{j+1} = r_j + l t_j / |t_j|, and scipy's root
    for the left link force t_0 that lands r_N on the support."""
    l = LC / N
    F = np.zeros((N + 1, 2))
    F[1:N, 1] = -WC * l
    F[N // 2, 1] -= P

    def shoot(t0):
        t = np.asarray(t0, dtype=float)
        r = [np.zeros(2)]
        for j in range(N):
            if j:
                t = t - F[j]
            r.append(r[-1] + l * t / np.hypot(*t))
        return np.array(r)

    sol = root(lambda t0: shoot(t0)[-1] - [X0, 0.0], [0.6, -(WC * LC + P) / 2], tol=1e-14)
    assert np.max(np.abs(shoot(sol.x)[-1] - [X0, 0.0])) < 1e-12
    return shoot(sol.x)


def _continuum_midpoint():
    """The continuum: by symmetry each half is a catenary with horizontal tension H whose vertical tension falls
    from V0 = (w L + P) / 2 at the support to P / 2 at the midpoint; x(L/2) = x0/2 fixes H (brentq), and
    y(L/2) = -(sqrt(H^2 + V0^2) - sqrt(H^2 + (P/2)^2)) / w."""
    V0, Vm = (WC * LC + P) / 2, P / 2
    H = brentq(lambda H: (H / WC) * (np.arcsinh(V0 / H) - np.arcsinh(Vm / H)) - X0 / 2, 1e-6, 100.0, xtol=1e-15)
    return H, -(np.hypot(H, V0) - np.hypot(H, Vm)) / WC


def test_midpoint_mass_equals_the_direct_point_load():
    """A free point mass pinned to the middle node is the point load applied on the node: the same discrete
    equilibrium (reference: the shooting recursion above, to 1e-12).  Tolerance 1e-10 x0: the reference's root
    (1e-12 at the far end, amplified along N = 40 links) and the polished state's round-off."""
    N = 40
    sc = Scene(LC, (X0, 0.0), Gravity(WC), segments=N, self_contact=False, points=[PointMass(P)],
               constraints=pin(0.5, 0))
    res = solve(sc, verify=False)
    assert res.success and res.evidence.polish.accepted, res.message
    np.testing.assert_allclose(res.nodes, _direct_point_load(N), atol=1e-10)
    np.testing.assert_allclose(res.points[0].position, res.nodes[N // 2], atol=1e-12)


def test_midpoint_mass_converges_to_the_piecewise_catenary():
    """The horizontal tension and the point's height converge to the continuum's at O(1/N^2): the errors fall by
    4 per doubling of N (measured 4.015, 4.004 (H) and 3.995, 3.999 (height) for N = 20 -> 40 -> 80; 4.001 and
    4.000 at 80 -> 160), asserted within 0.05 of 4; the solver's error (round-off) is far below the smallest
    discretisation error (9e-6 at N = 80)."""
    Hc, yc = _continuum_midpoint()
    errors = []
    for N in (20, 40, 80):
        sc = Scene(LC, (X0, 0.0), Gravity(WC), segments=N, self_contact=False, points=[PointMass(P)],
                   constraints=pin(0.5, 0))
        res = solve(sc, verify=False)
        assert res.success, res.message
        errors.append((_horizontal_tension(res) - Hc, res.points[0].position[1] - yc))
    errors = np.array(errors)
    ratios = errors[:-1] / errors[1:]
    assert np.all(np.abs(ratios - 4.0) < 0.05), ratios
    assert np.all(np.abs(errors[0]) < 5e-4)     # measured 1.4e-4 (H), 1.8e-4 (height) at N = 20


# ---- a Y-shaped bridle: a free junction of two strands and a leg -------------------------------------------
LY, SK, M, C, LEG = 1.5, 0.25, 0.2, np.array([-0.08, -0.47]), 0.15


def _arc(H, V, s):
    """Displacement along a catenary (weight w) from a point where its tension is (H, V), over arc length s."""
    return np.array([(H / WC) * (np.arcsinh((V + WC * s) / H) - np.arcsinh(V / H)),
                     (np.hypot(H, V + WC * s) - np.hypot(H, V)) / WC])


def _continuum_bridle():
    """The continuum's Y: strand 1 (arc length s_k = L/4) from A to the junction J, strand 2 (3L/4) from J to B,
    each a catenary (tension (H1, VA + w s) and (H2, V2 + w s) along it); J carries the mass M and the leg's
    tension T3 towards the anchor C.  Five unknowns (H1, VA, H2, V2, T3), five equations: strand 2 ends at B
    (2), J's balance (H2, V2) - (H1, VA + w s_k) + T3 (C - J) / |C - J| - (0, M) = 0 (2), the leg taut
    |J - C| = leg (1); scipy's root from a rough start (not from eqopt's answer), residual ~1e-16."""
    sk = SK * LY

    def F(u):
        H1, VA, H2, V2, T3 = u
        J = _arc(H1, VA, sk)
        e = (C - J) / np.hypot(*(C - J))
        bal = np.array([H2 - H1, V2 - (VA + WC * sk)]) + T3 * e - [0.0, M]
        return [*(J + _arc(H2, V2, LY - sk) - [X0, 0.0]), *bal, np.hypot(*(J - C)) - LEG]

    sol = root(F, [0.6, -0.6, 0.6, -0.2, 0.5], tol=1e-14)
    assert np.max(np.abs(F(sol.x))) < 1e-12
    H1, VA, _H2, _V2, T3 = sol.x
    return _arc(H1, VA, sk), T3


def _bridle(N):
    return Scene(LY, (X0, 0.0), Gravity(WC), segments=N, self_contact=False, points=[PointMass(M)],
                 constraints=pin(SK, 0) + [Leg(LEG, C[0], C[1], 0)])


def test_y_bridle_junction_balance_and_the_continuum():
    """A free junction (a point of weight M) joins the strands at s = L/4 and is held by a leg to an anchor.
    The junction's own balance, recomputed by the check from the row multipliers and its weight, holds to
    round-off (1e-12 of its load, a polished Newton state); the reported point state says the same.  Against the continuum's Y (the
    root solve above) the junction's position and the leg's tension converge at O(1/N^2): errors fall by 4
    per doubling (measured 3.991, 4.000 (position) and 4.002, 4.001 (tension) for N = 20 -> 40 -> 80), asserted
    within 0.1 of 4."""
    J, T3 = _continuum_bridle()
    errors = []
    for N in (20, 40, 80):
        res = solve(_bridle(N), verify=False)
        assert res.success, res.message
        pt = res.points[0]
        assert res.residuals.points < 1e-12 and res.evidence.polish.accepted
        np.testing.assert_allclose(np.add(pt.load, pt.force), 0.0, atol=1e-12 * M)
        (leg,) = _forces(res, 2)
        errors.append((np.hypot(*(np.array(pt.position) - J)), leg - T3))
    errors = np.array(errors)
    ratios = errors[:-1] / errors[1:]
    assert np.all(np.abs(ratios - 4.0) < 0.1), ratios
    assert errors[0, 0] < 2e-6 and abs(errors[0, 1]) < 4e-3 * T3   # measured 8.1e-7 and 1.6e-3 at N = 20


def test_the_default_pipeline_and_a_warm_start():
    """``solve`` with its verdict (a second resolution) takes free points; a warm start from the answer (its
    points included) returns the same state (1e-11 x0) in at most as many IPOPT iterations."""
    res = solve(_bridle(40))
    assert res.success and res.verdict is not None, res.message
    again = solve(_bridle(40), verify=False, warm_start=res)
    assert again.success
    np.testing.assert_allclose(again.points[0].position, res.points[0].position, atol=1e-11)
    assert again.stats.iterations <= res.stats.iterations


def test_the_equations_back_end_takes_free_points():
    """Force balance by Newton (the equations back-end: its start the NLP of the dead-load part) and energy
    minimisation (the NLP) are independent formulations: on the bridle under gravity they give the same Newton
    state (1e-11 x0, round-off).  Under gravity + wind (no potential: auto takes the equations back-end) a
    point mass on a hanger from the middle node carries its weight only (the wind acts on the string): the
    hanger hangs vertically, exactly h below its node (1e-11), with tension M (1e-10 relative), and the check
    balances the point."""
    from eqopt import Wind
    a, b = solve(_bridle(20), method="equations", verify=False), solve(_bridle(20), method="nlp", verify=False)
    assert a.success and b.success, (a.message, b.message)
    np.testing.assert_allclose(a.nodes, b.nodes, atol=1e-11)
    np.testing.assert_allclose(a.points[0].position, b.points[0].position, atol=1e-11)
    h = 0.2
    sc = Scene(LC, (X0, 0.0), Gravity(WC) + Wind(0.4), segments=40, self_contact=False, points=[PointMass(P)],
               constraints=[Hanger(h, 0.5, 0)])
    res = solve(sc, verify=False)
    assert res.success and res.method == "equations", res.message
    np.testing.assert_allclose(res.points[0].position, res.nodes[20] - [0.0, h], atol=1e-11)
    assert _forces(res, 0) == [pytest.approx(P, rel=1e-10)]
    assert res.residuals.points < 1e-12


def test_the_check_uses_the_points():
    """The check balances each free point: without the rows' multipliers the junction's balance fails, a point
    moved off its pin violates the pin's rows, and a state without point positions is rejected."""
    res = solve(_bridle(20), verify=False)
    sc, args = res.scene, (res.nodes, res.tension, res.contacts, res.obstacle_contacts)
    z = [p.position for p in res.points]
    assert check_equilibrium(sc, *args, res.row_forces, z).ok
    no_leg = tuple(rf for rf in res.row_forces if rf.constraint != 2)
    bad = check_equilibrium(sc, *args, no_leg, z)
    assert any(f.startswith("force balance at the free points") for f in bad.failures)
    moved = check_equilibrium(sc, *args, res.row_forces, np.add(z, [[0.01, 0.0]]))
    assert any("constraints[0]" in f and "violated" in f for f in moved.failures)
    assert not check_equilibrium(sc, *args, res.row_forces).ok          # no positions given
    flipped = tuple(RowForce(rf.constraint, rf.row, rf.nodes, -rf.force) if rf.constraint == 2 else rf
                    for rf in res.row_forces)
    assert any("negative multiplier of constraints[2]" in f for f in check_equilibrium(sc, *args, flipped, z).failures)


def test_other_back_ends_refuse_and_bad_input_is_named():
    """The back-ends without a form for free points name them; bad input names its field."""
    sc = _bridle(20)
    for method in ("socp", "continuum"):
        with pytest.raises(ValueError, match="free points"):
            solve(sc, method=method)
    with pytest.raises(SceneError, match="points"):
        Scene(LY, (X0, 0.0), Gravity(WC), points=[object()])
    with pytest.raises(SceneError, match="node indices"):       # pinned to a point that does not exist
        Scene(LY, (X0, 0.0), Gravity(WC), segments=20, points=[PointMass(M)], constraints=pin(0.5, 1))
    with pytest.raises(SceneError, match="weight"):
        PointMass(float("nan"))
    with pytest.raises(SceneError, match="points"):
        sc.to_toml()


def test_units_scale_the_point_loads():
    """Scene.scaled(a, b): a point's weight is a force, so it scales by a b (loads per length by b); the scaled
    scene's junction lies a times as far and its leg's tension is a b times the original's (to 1e-10, round-off)."""
    a, b = 2.0, 3.0
    sc = _bridle(20)
    big = sc.scaled(a, b)
    assert big.points[0].weight == pytest.approx(a * b * M)
    r0, r1 = solve(sc, verify=False), solve(big, verify=False)
    np.testing.assert_allclose(r1.points[0].position, a * np.array(r0.points[0].position), atol=1e-10 * a)
    assert _forces(r1, 2)[0] == pytest.approx(a * b * _forces(r0, 2)[0], rel=1e-10)


def test_the_newton_forms_of_free_points():
    """The Newton core's system with free points: its matrix equals central finite differences of its residual
    (h = 1e-7: error O(h^2) ~ 1e-13 on O(1) entries, limit 1e-6) at a random state of a bridle (pins, a leg, a
    hanger to a second point whose energy is non-linear: a spring to a fixed point, so -Hess E is in it); and
    the polish after the NLP is accepted and leaves a Newton state (force balance at the nodes and the points
    below 1e-12 nodal loads)."""
    import scipy.sparse as sp
    from eqopt.constraints import ConstraintSet
    from eqopt.solvers.base import DiscreteProblem
    from eqopt.solvers.newton.system import ActiveSystem
    sc = Scene(LY, (X0, 0.0), Gravity(WC), segments=8, self_contact=False, points=[PointMass(M), Spring(2.0, 0.7, -0.4)],
               constraints=pin(SK, 0) + [Leg(LEG, C[0], C[1], 0), Hanger(0.2, 0.75, 1)])
    pr = DiscreteProblem.from_scene(sc)
    cons = ConstraintSet.build(pr)
    sysm = ActiveSystem(pr, cons, np.ones(cons.size, dtype=bool))
    z = np.random.default_rng(5).normal(size=sysm.size) * 0.3
    J = sp.coo_matrix((sysm.jacobian(z)[2], sysm.jacobian(z)[:2]), shape=(sysm.size,) * 2).toarray()
    h = 1e-7
    fd = np.column_stack([(sysm.residual(z + h * e) - sysm.residual(z - h * e)) / (2 * h) for e in np.eye(sysm.size)])
    assert np.max(np.abs(J - fd)) < 1e-6
    res = solve(sc, verify=False)
    assert res.success and res.evidence.polish.accepted, (res.message, res.evidence.polish)
    assert res.residuals.force < 1e-12 and res.residuals.points < 1e-12

