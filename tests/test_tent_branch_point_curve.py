"""The arch's symmetry-breaking branch point followed in L/x0 (eqopt.continuation.branch_point_curve).

Reference: the closed form of the continuum tent (g - h, self-contact off): the smooth symmetric arch loses
its symmetry at h/g = L/x0, where its end tangents turn horizontal (docs/tent_complete.md, "the branch point
in two parameters").  The discrete branch point approaches it exponentially fast in N (measured in
studies/tent_branch_point.py: at L/x0 = 1.5 the error is 1.7e-3, 2.3e-4, 3.0e-5, 7.7e-10, 6e-15 at N = 30,
40, 50, 100, 200; at L/x0 = 2.0 it is 7e-6 at N = 30, 1e-14 at N = 200; at L/x0 = 1.2 3.7e-7 at N = 200), so
the tolerances below are the measured discretisation error at the test's N with a margin of 2-25, not
round-off.  A second, independent reference is the branch point that ``trace`` locates at one L/x0.
"""

import numpy as np
import pytest

import eqopt
from eqopt.continuation import trace
from eqopt.continuation.branches import BRANCH_POINT, FOLD, SpecialPoint
from eqopt.continuation.branch_point_curve import branch_point_curve
from eqopt.continuation.fold_system import Plane


def arch(N, ell=1.5):
    return eqopt.builtin_scene("tent").replace(segments=N, length=ell, self_contact=False)


def _trace(N, ell, hi, lo):
    tr = trace(arch(N, ell), "h", hi, lo, ds=0.05, max_points=40, max_folds=1, stability=False)
    assert tr.branch_points, (tr.status, tr.message)
    return tr


def _branch_point(N, ell, hi, lo):
    return _trace(N, ell, hi, lo).branch_points[0]


@pytest.fixture(scope="module")
def arch30():
    """The N = 30 arch traced down from h/g = 1.6 through its branch point (1.5) to its fold (~1.29)."""
    return _trace(30, 1.5, 1.6, 1.0)


@pytest.mark.slow
def test_branch_point_curve_follows_L_over_x0_and_matches_a_trace(arch30):
    N = 30
    bp = arch30.branch_points[0]
    curve = branch_point_curve(arch(N), "h", "L", (1.45, 2.05), branch_point=bp, at=(1.5, 2.0))
    assert [leg.status.value for leg in curve.legs] == ["bound reached", "bound reached"]
    got = {p.second: p for p in curve.located}
    plane = Plane(arch(N), "h", "L", bp.pairs)
    # the closed form h/g = L/x0, to the discretisation error at N = 30 (1.7e-3 at 1.5, 7e-6 at 2.0)
    assert abs(got[1.5].first - 1.5) < 3e-3
    assert abs(got[2.0].first - 2.0) < 1e-4
    for p in curve.points:
        # a pitchfork of a symmetric branch: the state mirror-symmetric, the mode antisymmetric, and the load
        # direction orthogonal to the left null vector (transversality 0 up to the Newton residual, ~1e-11)
        mirrored = np.column_stack([1.0 - p.nodes[::-1, 0], p.nodes[::-1, 1]])
        assert np.max(np.abs(mirrored - p.nodes)) < 1e-9
        m = p.mode
        assert np.max(np.abs(m + np.column_stack([-m[::-1, 0], m[::-1, 1]]))) < 1e-6
        assert p.transversality < 1e-6
        # an equilibrium: the unfolding parameter mu is 0, so the plain active-set residual vanishes there
        # (to the Newton tolerance of the corrector, ~1e-10 in these scaled units)
        u, active = p.state
        R = plane.system(u[-2], u[-1], active).residual(u[:-2])
        assert np.max(np.abs(R)) < 1e-8
    # independent: the trace at L/x0 = 2.0 locates its branch point where the curve passes (to the trace's
    # bisection accuracy, plus the curve's Newton tolerance)
    direct = _branch_point(N, 2.0, 2.1, 1.9)
    assert abs(direct.value - got[2.0].first) < max(10 * direct.accuracy, 1e-7)


def test_branch_point_curve_refuses_bad_input_before_any_solve():
    N = 30
    fold = SpecialPoint(FOLD, 1.3, 0.0, 0.0, np.zeros((N + 1, 2)))
    with pytest.raises(ValueError, match="branch_point must be a branch point"):
        branch_point_curve(arch(N), "h", "L", (1.4, 1.6), branch_point=fold)
    with pytest.raises(ValueError, match="bounds"):
        branch_point_curve(arch(N), "h", "L", (1.6, 1.8), branch_point=fold)
    with pytest.raises(ValueError, match="pass branch_point="):
        branch_point_curve(arch(N), "h", "L", (1.4, 1.6))
    with pytest.raises(ValueError, match="second must be one of"):
        branch_point_curve(arch(N), "h", "width", (1.4, 1.6), branch_point=fold)


@pytest.mark.slow
def test_branch_point_curve_refuses_a_symmetric_fold_with_a_state(arch30):
    """A fold relabelled as a branch point: its null vector is symmetric, so it is refused (not followed)."""
    f = arch30.folds[0]
    fake = SpecialPoint(BRANCH_POINT, f.value, f.arclength, f.accuracy, f.nodes, f.mode, state=f.state,
                        pairs=f.pairs)
    with pytest.raises(ValueError, match="does not break the mirror symmetry"):
        branch_point_curve(arch(30), "h", "L", (1.4, 1.6), branch_point=fake)


@pytest.mark.slow
def test_branch_point_curve_at_three_L_over_x0_N200():
    N = 200
    bp = _branch_point(N, 1.5, 1.7, 1.3)
    curve = branch_point_curve(arch(N), "h", "L", (1.15, 2.05), branch_point=bp, at=(1.2, 1.5, 2.0))
    got = {p.second: p.first for p in curve.located}
    assert sorted(got) == [1.2, 1.5, 2.0]
    for ell, h in got.items():
        # closed form; measured discretisation error at N = 200 at most 3.7e-7 (L/x0 = 1.2)
        assert abs(h - ell) < 1e-5, (ell, h)
