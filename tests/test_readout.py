"""What engineers read: support reactions, tension along the string, touchdown points.

References are closed forms written out here: the catenary (tests/cases.py) and the catenary resting
on a flat frictionless seabed (two catenaries with the same horizontal tension H, each tangent to the
seabed at its touchdown).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import eqopt
from eqopt import Gravity, Scene

from cases import catenary, catenary_positions  # noqa: F401


def _catenary_scene(N, y0=0.2):
    return Scene(1.5, (1.0, y0), Gravity(2.0), segments=N)


def _reaction_errors(N):
    res = eqopt.solve(_catenary_scene(N))
    cat = catenary(1.5, 1.0, 0.2, 2.0)
    g = 2.0
    # the support's force on the string: along the tangent into the string, magnitude T(s)
    a0, a1 = float(cat.slope(0.0)), float(cat.slope(1.5))
    left = -cat.tension(0.0) * np.array([math.cos(a0), math.sin(a0)])
    right = cat.tension(1.5) * np.array([math.cos(a1), math.sin(a1)])
    R = res.reactions
    err = max(np.max(np.abs(np.array(R.left) - left)), np.max(np.abs(np.array(R.right) - right)))
    # the end-link tension (what users used to read) for comparison: O(l)
    end_link = abs(res.tension[-1] - float(cat.tension(1.5)))
    assert R.tension[1] == pytest.approx(float(np.hypot(*R.right)))
    return err / g, end_link / g, res, cat


def test_reactions_are_second_order_and_beat_the_end_link_tension():
    e50, link50, _, _ = _reaction_errors(50)
    e100, link100, res, cat = _reaction_errors(100)
    # O(l^2): halving l divides the error by ~4 (3 allows for the pre-asymptotic part)
    assert e50 / e100 > 3.0
    # the end-link tension sits at s = L - l/2: first order, far worse
    assert link50 / link100 == pytest.approx(2.0, rel=0.15)
    assert e100 < link100 / 50
    # global balance: the two reactions carry the whole weight g L
    R = res.reactions
    assert R.left[1] + R.right[1] == pytest.approx(2.0 * 1.5, rel=1e-12)
    assert R.left[0] + R.right[0] == pytest.approx(0.0, abs=1e-12)


def test_tension_along_the_string_is_second_order():
    errs = []
    for N in (50, 100):
        res = eqopt.solve(_catenary_scene(N))
        cat = catenary(1.5, 1.0, 0.2, 2.0)
        s = np.linspace(0.0, 1.5, 1001)
        errs.append(float(np.max(np.abs(res.tension_at(s) - cat.tension(s)))))
    # linear interpolation through the midpoint tensions: O(l^2) (T'' is bounded)
    assert errs[0] / errs[1] > 3.0 and errs[1] < 5e-4
    with pytest.raises(ValueError, match="s must lie in"):
        res.tension_at(1.6)


def _moored_closed_form(L=2.0, x0=1.0, y0=0.3, depth=0.4):
    """Anchor (0, 0) and fairlead (x0, y0) above a seabed y = -depth: a = H/g from the total length."""
    def parts(a):
        xa = a * math.acosh(1.0 + depth / a)
        xb = x0 - a * math.acosh(1.0 + (depth + y0) / a)
        return xa, xb, a * math.sinh(xa / a), a * math.sinh((x0 - xb) / a)

    a = brentq(lambda a: (lambda xa, xb, s1, s2: s1 + (xb - xa) + s2 - L)(*parts(a)), 1e-4, 10.0, xtol=1e-15)
    xa, xb, s1, s2 = parts(a)
    return {"s_left": s1, "s_right": L - s2, "grounded": xb - xa, "H": a, "V_left": s1, "V_right": s2}


def test_touchdown_interpolated_within_the_contact_node_share():
    """The built-in mooring line (g = 1) at N = 60 ... 160.  The discrete model puts whole nodes on
    the seabed, so the lumped solution itself is off by a fraction of a link (measured: the
    interpolated touchdown within 0.125 l of the closed form, the last contact node - what eqopt
    reported before - up to 0.55 l off).  Bounds: 0.15 l, and 3x better than the node in the worst
    case.  The vertical reaction equals the weight of the free piece: checked with the same bound."""
    ref = _moored_closed_form()
    worst_td = worst_node = 0.0
    for N in range(60, 161, 20):
        res = eqopt.solve(eqopt.builtin_scene("mooring").replace(segments=N))
        l = res.scene.link_length
        left, right = sorted(res.touchdowns, key=lambda t: t.s)
        assert left.interpolated and right.interpolated
        for td, exact in ((left, ref["s_left"]), (right, ref["s_right"])):
            assert abs(td.s - exact) < 0.15 * l
            assert td.point[1] == pytest.approx(-0.4, abs=1e-12)          # on the seabed
            worst_td = max(worst_td, abs(td.s - exact) / l)
            worst_node = max(worst_node, abs(td.node * l - exact) / l)
        assert res.grounded_length == pytest.approx(ref["grounded"], abs=0.3 * l)
        R = res.reactions
        assert R.left[1] == pytest.approx(ref["V_left"], abs=0.15 * l)
        assert R.right[1] == pytest.approx(ref["V_right"], abs=0.15 * l)
        assert -R.left[0] == pytest.approx(ref["H"], rel=0.05)
    assert worst_node > 3 * worst_td


def test_no_touchdown_without_contact():
    res = eqopt.solve(_catenary_scene(40))
    assert res.touchdowns == () and res.grounded_length == 0.0
    assert "reactions" in res.summary() and "touchdown" not in res.summary()


def _seabed_closed_form(L=1.4, X=1.0, Z=0.6, w=1.0):
    """Anchor (0, 0) on a frictionless flat seabed y = 0, fairlead (X, Z): the grounded part is straight with
    tension H, the suspended part of length Ls a catenary a = H / w tangent to the seabed at the touchdown,
    Z = a (cosh(xs / a) - 1), Ls = a sinh(xs / a), X = (L - Ls) + xs (MoorPy's inextensible seabed case)."""
    def parts(a):
        xs = a * math.acosh(1.0 + Z / a)
        return xs, a * math.sinh(xs / a)

    a = brentq(lambda a: (L - parts(a)[1]) + parts(a)[0] - X, 1e-6, 100.0, xtol=1e-15, rtol=1e-15)
    H, Ls = a * w, parts(a)[1]
    return np.array([-H, 0.0]), np.array([H, w * Ls])


#: N = 50 ... 800, each the worst of four consecutive N: the touchdown falls at a different fraction of a link at
#: every N (the error of one N is not monotone in N: measured 5.6e-6 at N = 100, 2.2e-5 at N = 200), and the
#: worst of four fractions is a smooth envelope of the O(l^2) bound
_OCTAVES = (50, 100, 200, 400, 800)


def _reaction_envelope(scene, left_ref, right_ref):
    from eqopt.readout import nodal_reactions
    worst, worst_nodal = [], []
    for N0 in _OCTAVES:
        e = e_nodal = 0.0
        for N in range(N0, N0 + 4):
            res = eqopt.solve(scene.replace(segments=N))
            assert res.success and res.obstacle_contacts, res.message
            for R in (res.reactions, nodal_reactions(res.scene, res.nodes, res.tension, res.contacts)):
                err = max(np.max(np.abs(np.array(R.left) - left_ref)), np.max(np.abs(np.array(R.right) - right_ref)))
                if R is res.reactions:
                    e = max(e, err)
                else:
                    e_nodal = max(e_nodal, err)
        worst.append(e)
        worst_nodal.append(e_nodal)
    order = -np.polyfit(np.log(_OCTAVES), np.log(worst), 1)[0]
    order_nodal = -np.polyfit(np.log(_OCTAVES), np.log(worst_nodal), 1)[0]
    return np.array(worst), order, order_nodal, res


def test_grounded_anchor_reactions_are_second_order():
    """The anchor on a flat seabed (the bench_scaling seabed line): the seabed, not the anchor, carries the
    half link next to the anchor, so the reported reactions converge as O(l^2) (measured fitted order 2.18 over
    N = 50 ... 800; N^2 x error between 0.4 and 1.9), the anchor's vertical reaction exactly 0 (the first link
    lies on the seabed: round-off, 1e-12 w L allows for it).  The plain nodal balance (kept as
    ``eqopt.readout.nodal_reactions``) lumps half a link's weight on the anchor: order 1 exactly."""
    L, w = 1.4, 1.0
    scene = Scene(L, (1.0, 0.6), Gravity(w), segments=50, ground=eqopt.Ground(height=0.0))
    left, right = _seabed_closed_form(L, 1.0, 0.6, w)
    worst, order, order_nodal, res = _reaction_envelope(scene, left, right)
    assert 1.7 < order < 2.7, (order, worst)
    assert np.all(worst * np.array(_OCTAVES) ** 2 < 5.0 * w * L ** 3), worst
    assert order_nodal == pytest.approx(1.0, abs=0.1)
    l = res.scene.link_length
    assert abs(res.reactions.left[1]) < 1e-12 * w * L
    from eqopt.readout import nodal_reactions
    assert nodal_reactions(res.scene, res.nodes, res.tension).left[1] == pytest.approx(w * l / 2, rel=1e-9)
    # global balance: the supports and the seabed (the grounded nodes' contact forces) carry the weight w L,
    # the anchor's half link now in the seabed's share
    seabed = sum(c.force for c in res.obstacle_contacts) + w * l / 2
    assert res.reactions.left[1] + res.reactions.right[1] + seabed == pytest.approx(w * L, rel=1e-9)


def test_anchor_on_an_inclined_seabed_reactions_are_second_order():
    """Anchor on a frictionless seabed falling towards the fairlead (slope -0.1): the reaction lies along the
    seabed (the string leaves the anchor along it).  Reference: the continuum route (exact to its tolerance,
    ~1e-10; eqopt.theory.grounded: a straight grounded run and a catenary tangent to it).  Measured: fitted order
    1.94 (the nodal balance: 1.00)."""
    scene = Scene(1.4, (1.0, 0.6), Gravity(1.0), segments=200, ground=eqopt.Ground(0.0, -0.1))
    cont = eqopt.solve(scene, method="continuum")
    assert cont.success, cont.message
    R = cont.reactions
    worst, order, order_nodal, _ = _reaction_envelope(scene, np.array(R.left), np.array(R.right))
    assert 1.7 < order < 2.7, (order, worst)
    assert order_nodal == pytest.approx(1.0, abs=0.1)
