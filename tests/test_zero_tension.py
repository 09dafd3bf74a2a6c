"""The constructed zero-tension (H = 0) states of gravity against bridge load, and the Levenberg-Marquardt
no-equilibrium certificate (eqopt.solvers.zero_tension, eqopt.solvers.fb_certificate).

References (independent of the construction):

* the discrete equations themselves, evaluated by the independent check (eqopt.check: nodal force
  balance with the lumped loads of eqopt.discrete, inextensibility, T >= 0): a constructed state must
  pass it as built, to round-off of N links (1e-9 nodal loads at N = 1000);
* the physics of H = 0: the bridge and gravity loads are vertical, so T cos a is the same in every link;
  where a zero-tension link exists it is 0, so every tensioned link is vertical (strands), and the top
  strand link carries the weight g l m of its m links less half the first zero-tension link's bridge
  load p |dx| / 2 (the balance of the strand's bottom node);
* the family: the two slack links at the V's bottom trade their lengths - moving the node between them
  vertically keeps every balance (a slack link carries no tension and the bridge load sees only |dx|),
  so the moved state passes the same check: the discrete model is degenerate there;
* Corollary 1: no smooth state for 1 < p/g < L/x0; the construction builds none outside that range.
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt.check import check_equilibrium
from eqopt.constraints import ConstraintSet
from eqopt.loads import Bridge, Gravity, Wind
from eqopt.result import Regime, Status
from eqopt.scene import Scene
from eqopt.solve import solve
from eqopt.solvers.base import DiscreteProblem, initial_guess
from eqopt.solvers.fb_certificate import fb_applicable, fb_least_squares
from eqopt.solvers.zero_tension import zero_tension_applicable, zero_tension_states


def scene(r, N=100, L=1.5, **kw):
    return Scene(L, (1.0, 0.0), Gravity(1) - Bridge(r), segments=N, **kw)


@pytest.mark.parametrize("r, N", [(1.2272727272727273, 100), (1.382, 100), (1.3, 400), (1.2272727272727273, 1000)])
def test_constructed_states_are_equilibria_as_built(r, N):
    sc = scene(r, N)
    problem = DiscreteProblem.from_scene(sc)
    states = zero_tension_states(problem)
    assert states
    for st in states:
        nodes = st.nodes * problem.length_unit
        T = st.tension * problem.tension_unit
        res = check_equilibrium(sc, nodes, T)
        # round-off of the cumulative node sum over N links, closed onto the support (the last link takes
        # the sum's error: ~ N eps N = 2e-10 at N = 1000 in link lengths, in nodal loads the same)
        assert res.ok and res.force < 1e-8, (st.describe(), res)
        assert res.stretch < 1e-9 and np.min(T) >= 0.0
        d = np.diff(nodes, axis=0)
        ln = np.hypot(d[:, 0], d[:, 1])
        assert len(st.slack) == 2 and np.all(ln[list(st.slack)] < sc.link_length * (1 - 1e-6))
        # H = 0: only vertical links carry tension (to the same round-off: the closing strand link's dx is
        # the node sum's error, 1.3e-14 x0 at N = 1000)
        assert np.max(np.abs(T * d[:, 0] / ln)) < 1e-9 * T.max()


def test_strand_tension_is_the_weight_below_less_half_the_bridge_load():
    sc = scene(1.2272727272727273)
    problem = DiscreteProblem.from_scene(sc)
    st = zero_tension_states(problem)[0]
    mL = st.strands[0]
    assert mL >= 1
    l = sc.link_length
    dx1 = st.nodes[mL + 1, 0] - st.nodes[mL, 0]
    T_top = st.tension[0] * problem.tension_unit
    expected = 1.0 * l * mL - 0.5 * 1.2272727272727273 * abs(dx1) * problem.length_unit
    assert T_top == pytest.approx(expected, rel=1e-12)


def test_bridge_zero_tension_family_is_degenerate():
    """p/g = 1.227, N = 100 was NO_EQUILIBRIUM (IPOPT at its cap, 0.95 s) before the construction."""
    sc = scene(1.2272727272727273)
    res = solve(sc)
    assert res.status is Status.SOLVED and res.residuals.ok, res.summary()
    assert res.regime is Regime.DEGENERATE
    ev = res.regime_evidence
    assert ev["family_dimension"] >= 1 and len(ev["slack_links"]) == 2 and len(ev["zero_tension_links"]) > 50
    assert "constructed zero-tension V" in res.evidence.start
    # the family: move the node between the two slack links vertically; every balance still holds
    a, b = ev["slack_links"]
    assert b == a + 1
    moved = res.nodes.copy()
    lengths = np.hypot(*np.diff(res.nodes, axis=0).T)
    room = min(sc.link_length - lengths[a], sc.link_length - lengths[b])
    moved[b, 1] += 0.3 * room
    check = check_equilibrium(sc, moved, res.tension)
    assert check.ok, check


def test_large_n_inside_corollary_1_is_answered_in_seconds():
    """Issue 9, item 3: N = 1000, p/g = 1.227 ended at iteration_limit after 32 s (IPOPT's wall cap)."""
    res = solve(scene(1.2272727272727273, N=1000))
    assert res.status is Status.SOLVED and res.residuals.ok and res.regime is Regime.DEGENERATE


@pytest.mark.parametrize("r", [0.5, 0.95, 1.55, 2.0])
def test_nothing_is_constructed_outside_the_critical_range(r):
    """Corollary 1: smooth states exist for p/g < 1 and p/g > L/x0; no zero-tension chain spans x0 there
    (rho = g/p >= 1 leaves no band for the projections; rho < x0/L makes N links too short)."""
    assert zero_tension_states(DiscreteProblem.from_scene(scene(r))) == []


def test_construction_applies_only_to_weight_and_bridge_load():
    wind = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(1.2), segments=50))
    assert "bridge" in zero_tension_applicable(wind)
    down = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) + Bridge(0.5), segments=50))
    assert "push up" in zero_tension_applicable(down)


def _arcs(problem, cons):
    from eqopt.constraints import RowKind
    from eqopt.solvers.equations import least_squares_multipliers
    out = []
    for bulge in (-1.0, 1.0):
        r0 = initial_guess(problem, bulge)
        lam = np.maximum(least_squares_multipliers(problem, cons, r0, cons.kind == RowKind.LINK), 0.0)
        out.append((r0, lam[:problem.N]))
    return out


def test_fb_least_squares_reaches_the_smooth_equilibrium():
    """g - w at w/g = 0.5: a hanging catenary exists, so the merit has a zero next to the sagging arc."""
    problem = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(0.5), segments=100))
    cons = ConstraintSet.build(problem, None)
    assert fb_applicable(cons)
    out = fb_least_squares(problem, cons, _arcs(problem, cons))
    assert out.status is Status.SOLVED and out.force_residual < 1e-8 and "zero residual" in out.native_status


@pytest.mark.parametrize("span, N", [((1.0, 0.2), 100), ((1.0, -0.3), 100), ((1.0, 0.2), 101)])
def test_sloped_supports_have_the_family_with_unequal_strands(span, N):
    """y0 != 0: the strands differ in length by about y0 / l (the chain's rise is closed by the two slack
    links); the construction runs after the first cold start (a smooth state would come first)."""
    sc = Scene(1.5, span, Gravity(1) - Bridge(1.3), segments=N)
    res = solve(sc)
    assert res.status is Status.SOLVED and res.residuals.ok and res.regime is Regime.DEGENERATE, res.summary()
    # H = 0 in the answer too: only vertical links carry tension (round-off as above)
    d = np.diff(res.nodes, axis=0)
    H = res.tension * d[:, 0] / np.hypot(d[:, 0], d[:, 1])
    assert np.max(np.abs(H)) < 1e-9 * res.tension.max()
    assert len(res.regime_evidence["slack_links"]) == 2
