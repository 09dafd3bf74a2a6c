"""User row kinds (issue 18 item 5): a new kind of constraint row defined in this test file, outside the
package, through the row-kind protocol of :mod:`eqopt.constraints.rows`.

Two kinds: a one-node bound on the sag ``y_i >= -depth`` (its multiplier: the bound's upward force on the
node) and a two-node tie ``|r_a - r_b| <= length`` between two chosen nodes (its multiplier: the tie's
tension).  They work in ``Scene``, in ``solve`` on the NLP back-end (``auto`` picks it for conservative loads)
and the equations back-end (any load), in the Newton polish, in the independent check, and in the constraint
model's forms (numpy, AD, CasADi).

References: a sag bound at every interior node is the same constraint as a ground line at ``y = -depth``
(a built-in obstacle, solved by another back-end and polished by Newton); the tie's geometry (its length
when taut) is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Ground, Scene, SceneError, solve
from eqopt.check import check_equilibrium
from eqopt.constraints import ConstraintRows, ConstraintSet, dim, register_row_kind
from eqopt.result import RowForce
from eqopt.solvers.base import DiscreteProblem


@register_row_kind
@dataclass(frozen=True)
class SagLimit(ConstraintRows):
    """Every interior node at most ``depth`` below the supports: ``g = y + depth >= 0``."""

    kind = "test_sag_limit"
    multiplier = "upward force of the sag limit on the node"
    depth: float = dim(1)

    @staticmethod
    def g(x, y, p):
        return y + p[0]


@register_row_kind
@dataclass(frozen=True)
class Tie(ConstraintRows):
    """A tie of length ``length`` between the nodes nearest the fractions ``a`` and ``b`` of the string's length
    (fractions, not node numbers: the verdict solves the scene at other N too): ``g = (c^2 - |u|^2) / (2 c)``."""

    kind = "test_tie"
    multiplier = "tension of the tie"
    arity = 2
    length: float = dim(1)
    a: float = dim(0)
    b: float = dim(0)

    @staticmethod
    def g(x, y, p):
        return (p[0] * p[0] - x * x - y * y) / (2 * p[0])

    def nodes(self, N):
        return np.array([[round(self.a * N), round(self.b * N)]])


def _scene(load=None, **kw):
    base = dict(segments=40, self_contact=False)
    base.update(kw)
    return Scene(1.5, (1.0, 0.0), Gravity(1.0) if load is None else load, **base)


def test_sag_limit_equals_a_ground_line():
    """The bound at every interior node is the constraint of a ground line at y = -depth: the NLP with the
    user rows (polished by the Newton core, which takes user rows through their AD gradient and Hessian) and
    the built-in obstacle route (SOCP + Newton polish) must give the same state: both are Newton states to
    round-off (residual ~1e-14), so nodes agree to 1e-10 x0 and forces to 1e-8 relative (the conditioning of
    the grounded run's contact forces, measured ~1e-12)."""
    depth = 0.3
    user = solve(_scene(constraints=[SagLimit(depth)]))
    ref = solve(_scene(ground=Ground(-depth)))
    assert user.success and ref.success, (user.message, ref.message)
    assert user.method == "nlp" and user.evidence.polish.accepted
    np.testing.assert_allclose(user.nodes, ref.nodes, atol=1e-10)
    np.testing.assert_allclose(user.tension, ref.tension, rtol=1e-8)
    on_ground = {oc.node: oc.force for oc in ref.obstacle_contacts}
    mine = {rf.nodes[0]: rf.force for rf in user.row_forces}
    assert set(mine) == set(on_ground) and len(mine) > 3
    for node, f in on_ground.items():
        assert mine[node] == pytest.approx(f, rel=1e-8)
    assert user.stability is None   # not assessed for user rows (says so by None)


def test_non_conservative_load_on_the_equations_back_end():
    """Gravity + wind (no potential: the NLP cannot) with the sag bound: auto takes the equations back-end,
    whose Newton core takes the user rows; the state is the ground line's (both Newton states: 1e-10 x0)."""
    from eqopt import Wind
    load = Gravity(1.0) + Wind(0.4)
    user = solve(_scene(load=load, constraints=[SagLimit(0.3)]))
    ref = solve(_scene(load=load, ground=Ground(-0.3)))
    assert user.success and ref.success and user.method == "equations", user.message
    np.testing.assert_allclose(user.nodes, ref.nodes, atol=1e-10)
    assert {rf.nodes[0] for rf in user.row_forces} == {oc.node for oc in ref.obstacle_contacts}


def test_the_check_uses_the_row_forces():
    """The check adds the rows' forces to the balance: without them, with a wrong sign, or with a node
    pushed through the bound, the same state fails."""
    res = solve(_scene(constraints=[SagLimit(0.3)]))
    sc, args = res.scene, (res.nodes, res.tension, res.contacts, res.obstacle_contacts)
    assert check_equilibrium(sc, *args, res.row_forces).ok
    missing = check_equilibrium(sc, *args, ())
    assert not missing.ok and any(f.startswith("force balance") for f in missing.failures)
    flipped = tuple(RowForce(rf.constraint, rf.row, rf.nodes, -rf.force) for rf in res.row_forces)
    bad = check_equilibrium(sc, *args, flipped)
    assert any("negative multiplier of constraints[0]" in f for f in bad.failures)
    nodes = res.nodes.copy()
    nodes[5, 1] = -0.31
    assert any("violated by" in f for f in check_equilibrium(sc, nodes, *args[1:], res.row_forces).failures)
    # a force on a row whose node is off the bound is a force at a distance (complementarity)
    far = (RowForce(0, 0, (1,), 1e-2 * sc.load.scale),)
    assert check_equilibrium(sc, *args, res.row_forces + far).complementarity > 1e-6


def test_tie_between_two_nodes():
    """A two-node kind: a tie shorter than the free distance of nodes 10 and 30 ends taut (its length exact to
    1e-8 x0, the NLP's feasibility) with a positive tension, and the check passes."""
    free = solve(_scene())
    c = 0.8 * float(np.hypot(*(free.nodes[10] - free.nodes[30])))
    res = solve(_scene(constraints=[Tie(c, 0.25, 0.75)]))
    assert res.success, res.message
    assert float(np.hypot(*(res.nodes[10] - res.nodes[30]))) == pytest.approx(c, abs=1e-8)
    assert len(res.row_forces) == 1 and res.row_forces[0].nodes == (10, 30) and res.row_forces[0].force > 0


def test_forms_agree():
    """The block's numpy rows (AD of g), their finite differences and the CasADi rows agree (the forms the
    solvers consume).  Finite differences with h = 1e-6: error O(h^2 |g''|) ~ 1e-12, limit 1e-7."""
    import casadi as ca
    sc = _scene(segments=12, constraints=[SagLimit(0.3), Tie(0.4, 2 / 12, 9 / 12)])
    pr = DiscreteProblem.from_scene(sc)
    cons = ConstraintSet.build(pr, [[2, 7]])
    rng = np.random.default_rng(3)
    r = np.column_stack([np.linspace(0, 1, 13), -0.2 * np.sin(np.linspace(0, np.pi, 13))]) + 0.01 * rng.normal(size=(13, 2))
    g, nA, vA, nB, vB, _ = cons.values_and_gradients(r)
    user = np.flatnonzero(cons.kind == eqopt.constraints.RowKind.USER)
    assert user.size == 11 + 1 and cons.pair_stop == user[0]
    np.testing.assert_allclose(g[user[:11]], r[1:12, 1] + 0.3 / 1.0, atol=1e-15)
    h = 1e-6
    for k in user[[0, 5, 11]]:
        for node, vec in ((nA[k], vA[k]), (nB[k], vB[k])):
            if node < 0:
                continue
            for c in (0, 1):
                rp, rm = r.copy(), r.copy()
                rp[node, c] += h
                rm[node, c] -= h
                fd = (cons.values(rp)[k] - cons.values(rm)[k]) / (2 * h)
                assert fd == pytest.approx(vec[c], abs=1e-7)
    lam = rng.uniform(size=cons.size)
    gexpr, Ax, Ay = cons.casadi_rows(ca.DM(r), ca.DM(lam))
    np.testing.assert_allclose([float(v) for v in gexpr], g, atol=1e-13)
    F = cons.multiplier_forces(r, lam)
    np.testing.assert_allclose(np.column_stack([[float(v) for v in Ax], [float(v) for v in Ay]]), F, atol=1e-12)


def test_other_back_ends_refuse_and_bad_input_is_named():
    sc = _scene(constraints=SagLimit(0.3))
    with pytest.raises(ValueError, match="user constraint rows"):
        solve(sc, method="socp")
    with pytest.raises(SceneError, match="constraints"):
        _scene(constraints=[object()])
    with pytest.raises(SceneError, match="depth"):
        SagLimit(float("nan"))
    with pytest.raises(SceneError, match="constraints"):
        sc.to_toml()
    with pytest.raises(TypeError, match="multiplier"):
        @register_row_kind
        @dataclass(frozen=True)
        class NoMeaning(ConstraintRows):
            kind = "test_no_meaning"
            depth: float = dim(1)

            @staticmethod
            def g(x, y, p):
                return y
    with pytest.raises(TypeError, match="must declare how it scales"):
        @register_row_kind
        @dataclass(frozen=True)
        class NoDim(ConstraintRows):
            kind = "test_no_dim"
            multiplier = "m"
            depth: float = 1.0

            @staticmethod
            def g(x, y, p):
                return y


def test_scaled_scene_keeps_the_rows():
    """Units: a scene scaled by 2 in length has the bound at twice the depth (a dim(1) field)."""
    sc = _scene(constraints=[SagLimit(0.3)]).scaled(2.0)
    assert sc.constraints[0].depth == pytest.approx(0.6)


@register_row_kind
@dataclass(frozen=True)
class GuideX(ConstraintRows):
    """An equality row (bilateral): the node nearest the fraction ``at`` of the length runs on the vertical
    line x = ``x``; its multiplier (either sign) is the guide's horizontal push."""

    kind = "test_guide_x"
    multiplier = "horizontal push of the guide on the node"
    bilateral = True
    x: float = dim(1)
    at: float = dim(0)

    @staticmethod
    def g(x, y, p):
        return x - p[0]

    def nodes(self, N):
        return np.array([[round(self.at * N)]])


def test_bilateral_guide():
    """An equality row: the node sits on the line (1e-9 x0: IPOPT's and Newton's tolerance) and the guide's
    push may point either way.  The NLP (equality constraint) and the equations back-end (Newton with the row
    always active) are independent formulations: they agree to 1e-9 x0.  Pushing the node at s = L/4 to the
    right of where it hangs freely takes a positive push, to the left a negative one."""
    free = solve(_scene())
    x_free = float(free.nodes[10, 0])
    for shift, sign in ((0.05, 1.0), (-0.05, -1.0)):
        sc = _scene(constraints=[GuideX(x_free + shift, 0.25)])
        a, b = solve(sc, method="nlp"), solve(sc, method="equations")
        assert a.success and b.success, (a.message, b.message)
        assert abs(a.nodes[10, 0] - (x_free + shift)) < 1e-9
        np.testing.assert_allclose(a.nodes, b.nodes, atol=1e-9)
        assert len(a.row_forces) == 1 and np.sign(a.row_forces[0].force) == sign
        assert b.row_forces[0].force == pytest.approx(a.row_forces[0].force, rel=1e-7)
