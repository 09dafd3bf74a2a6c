"""Two-parameter continuation of folds (eqopt.fold_curve): the fold of a branch followed in a second parameter.

References, none from the code under test:

**The three-link toy** (as in test_trace.py): three links of length l = L/3 between (0, 0) and (1, 0.1)
under weight g = 1 (nodal weight g l) and pressure h against gravity, all links held taut (``signs=False``).
The angle theta of the first link fixes the configuration, the equilibria are h(theta; L) = V'/A' (V the
weight's potential, A the area under the chord, both closed forms differentiated by central differences,
error ~1e-12) and the folds are the extrema of h(theta; L) in theta (scipy's Brent, tol 1e-12): for each
L a closed-form value h_f(L).  Tolerance 1e-8: the references are good to ~1e-10 and the fold system is
solved to Newton's round-off floor (~1e-12 in the residual, the fold is a regular root of it).

**The trace's own fold locator** at another L/x0: an independent route (regula falsi on the tangent's
parameter component of a one-parameter trace, located to ~1e-8 relative) to the same discrete fold.

**The continuum arch fold** (eqopt.theory.arch.pressure_arch_end: Chebyshev collocation of the half arm,
lambda good to ~1e-10): the discrete folds at N = 50, 100, 200 converge to it as 1/N^2 (the measured error
ratios are 3.9-8.0 for 50 -> 100, 4.00-4.03 for 100 -> 200 at L/x0 = 1.7, 2.0, 2.5; studies/fold_curves.py),
and Richardson's (4 f_200 - f_100) / 3 is within 2e-7 of the continuum (the next term, O(1/N^4) with the
measured 1/N^2 coefficient ~1.6, is ~1e-8; 1e-6 allows a factor 5 over the measured misfit and still fails
an O(1/N) convergence, whose extrapolation error would be ~1e-5).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import eqopt
from eqopt.continuation import trace
from eqopt.continuation.fold_continuation import FoldCurveStatus, fold_curve

Y0 = 0.1


def toy_h(L):
    """h(theta) of the three-link toy at L/x0 = L (see the module docstring)."""
    l, q = L / 3.0, np.array([1.0, Y0])

    def VA(th):
        p1 = l * np.array([np.cos(th), np.sin(th)])
        d = q - p1
        dd = np.hypot(*d)
        hh = np.sqrt(l * l - dd * dd / 4)
        n = np.array([-d[1], d[0]]) / dd
        P = np.array([[0.0, 0.0], p1, (p1 + q) / 2 - hh * n, q])
        area = -0.5 * np.sum(P[:-1, 0] * P[1:, 1] - P[1:, 0] * P[:-1, 1])
        return l * (P[1, 1] + P[2, 1]), area, P

    def h_of(th, e=1e-6):
        a, b = VA(th + e), VA(th - e)
        return (a[0] - b[0]) / (a[1] - b[1])

    return h_of, lambda th: VA(th)[2]


def toy_fold(L):
    h_of, _ = toy_h(L)
    return minimize_scalar(h_of, bracket=(-0.6, -0.4, -0.2), tol=1e-12).fun


@pytest.fixture(scope="module")
def toy_curve():
    h_of, nodes = toy_h(1.5)
    sc = eqopt.Scene(1.5, (1.0, Y0), eqopt.Load(g=1.0), segments=3)
    tr = trace(sc, "h", h_of(-0.7), 0.8, initial=nodes(-0.7), ds=0.02, signs=False)
    assert len(tr.folds) == 1, tr.message
    return fold_curve(sc, "h", "L", (1.4, 1.7), fold=tr.folds[0], at=(1.4, 1.6, 1.7), signs=False, ds=0.02)


def test_toy_fold_curve_matches_the_closed_form(toy_curve):
    assert [leg.status for leg in toy_curve.legs] == [FoldCurveStatus.STOP, FoldCurveStatus.STOP]
    located = {p.second: p.first for p in toy_curve.located}
    assert sorted(located) == [1.4, 1.6, 1.7]
    for L, h in located.items():
        assert abs(h - toy_fold(L)) < 1e-8, (L, h, toy_fold(L))
    # every point of the curve, not only the located ones, is the closed form's fold at its own L
    for p in toy_curve.points[::3]:
        assert abs(p.first - toy_fold(p.second)) < 1e-8
    # the curve spans the bounds and is ordered along them
    L = toy_curve.second_values
    assert L[0] == pytest.approx(1.4, abs=1e-12) and L[-1] == pytest.approx(1.7, abs=1e-12)
    assert np.all(np.diff(L) > 0)
    # a simple fold all along: the load direction is transversal and the quadratic coefficient non-zero
    assert np.all(toy_curve.column("transversality") > 0.1) and np.all(np.abs(toy_curve.column("curvature")) > 1e-3)


@pytest.fixture(scope="module")
def arch40():
    sc = eqopt.builtin_scene("tent").replace(segments=40, self_contact=False, length=2.0)
    return sc, fold_curve(sc, "h", "L", (1.9, 2.3), search=(2.5, 1.0), at=(2.2,))


def test_arch_fold_curve_agrees_with_a_one_parameter_trace_elsewhere(arch40):
    sc, fc = arch40
    assert [leg.status for leg in fc.legs] == [FoldCurveStatus.STOP, FoldCurveStatus.STOP], fc.legs
    (p,) = fc.located
    ref = trace(sc.replace(length=2.2), "h", 2.5, 1.0, max_folds=1, stability=False).folds[0]
    assert abs(p.first - ref.value) < 1e-7, (p.first, ref.value)
    assert np.max(np.abs(p.nodes - ref.nodes)) < 1e-5


def test_arch_fold_curve_points_are_singular_symmetric_folds(arch40):
    sc, fc = arch40
    from eqopt.continuation.fold_system import Plane
    plane = Plane(sc, "h", "L")
    for p in fc.points:
        u, active = p.state
        J = plane.jacobian(u[:-2], u[-2], u[-1], active).toarray()
        s = np.linalg.svd(J, compute_uv=False)
        # singular at the fold: the smallest singular value is round-off next to the next one (O(1/N^2) at
        # least: the stiffness of the second mode), 1e-8 relative to the largest
        assert s[-1] < 1e-8 * s[0] and s[-2] > 1e-6 * s[0]
        # the mode is the symmetric one (the arch's own fold, not a symmetry-breaking branch point): mirror
        # x moves opposite, y moves equal (inverse-iteration accuracy ~1e-8)
        m = p.mode
        assert np.max(np.abs(m[:, 0] + m[::-1, 0])) < 1e-6 and np.max(np.abs(m[:, 1] - m[::-1, 1])) < 1e-6
        assert p.min_tension > 0
    # the fold rises with L/x0 (the continuum's fold: 1.546 at 2.0, 1.761 at 2.5)
    assert np.all(np.diff(fc.first_values) > 0)


def test_bad_input_is_refused_before_solving():
    sc = eqopt.builtin_scene("tent").replace(segments=20, self_contact=False)
    with pytest.raises(ValueError, match="parameter"):
        fold_curve(sc, "q", "L", (1.2, 2.0), search=(2.5, 1.0))
    with pytest.raises(ValueError, match="differ"):
        fold_curve(sc, "h", "h", (1.2, 2.0), search=(2.5, 1.0))
    with pytest.raises(ValueError, match="contain"):
        fold_curve(sc, "h", "L", (1.6, 2.0), search=(2.5, 1.0))
    with pytest.raises(ValueError, match="lo < hi"):
        fold_curve(sc, "h", "L", (2.0, 1.2), search=(2.5, 1.0))
    with pytest.raises(ValueError, match="chord"):
        fold_curve(sc, "h", "L", (0.9, 2.0), search=(2.5, 1.0))
    with pytest.raises(ValueError, match="fold= .* or search="):
        fold_curve(sc, "h", "L", (1.2, 2.0))
    with pytest.raises(ValueError, match="outside bounds"):
        fold_curve(sc, "h", "L", (1.2, 2.0), search=(2.5, 1.0), at=(2.5,))
    with pytest.raises(ValueError, match="fold must be a fold"):
        fold_curve(sc, "h", "L", (1.2, 2.0), fold="nonsense")


def test_a_range_without_a_fold_is_a_clear_error():
    # the inflated arch from h/g = 2.5 to 1.6 at L/x0 = 1.5 has no fold (its fold is at 1.2952)
    sc = eqopt.builtin_scene("tent").replace(segments=20, self_contact=False)
    with pytest.raises(ValueError, match="has no fold"):
        fold_curve(sc, "h", "L", (1.2, 2.0), search=(2.5, 1.6))


@pytest.mark.slow
def test_arch_fold_converges_to_the_continuum_as_one_over_n_squared():
    from eqopt.theory.arch import pressure_arch_end
    lengths = (1.7, 2.0, 2.5)
    theory = {L: pressure_arch_end(L).fold for L in lengths}
    folds = {}
    for N in (50, 100, 200):
        sc = eqopt.builtin_scene("tent").replace(segments=N, self_contact=False, length=2.0)
        fc = fold_curve(sc, "h", "L", (1.7, 2.5), search=(2.5, 1.0), at=lengths)
        assert [leg.status for leg in fc.legs] == [FoldCurveStatus.STOP, FoldCurveStatus.STOP], fc.legs
        folds[N] = {p.second: p.first for p in fc.located}
    for L in lengths:
        e = [folds[N][L] - theory[L] for N in (50, 100, 200)]
        assert e[0] / e[1] > 3.0, (L, e)                 # O(1/N^2) or better from 50 to 100
        assert 3.5 < e[1] / e[2] < 4.5, (L, e)           # O(1/N^2) from 100 to 200
        rich = (4 * folds[200][L] - folds[100][L]) / 3
        assert abs(rich - theory[L]) < 1e-6, (L, rich, theory[L])


@pytest.mark.slow
def test_arch_fold_curve_ends_where_a_link_goes_slack():
    # at N = 100 the curled arms of the discrete arch near the fold lose tension at a link as L/x0 falls to
    # ~1.14 (the continuum keeps T > 0 down to 1.05: a resolution effect, studies/fold_curves.py); the walk
    # must stop there with ACTIVE_SET, not follow compressed links
    sc = eqopt.builtin_scene("tent").replace(segments=100, self_contact=False)
    fc = fold_curve(sc, "h", "L", (1.05, 1.5), search=(2.5, 1.0))
    down = fc.legs[0]
    assert down.status == FoldCurveStatus.ACTIVE_SET, down
    assert 1.05 < fc.points[0].second < 1.3
    assert np.all(fc.column("min_tension") > 0)


def test_second_parameter_can_be_a_load_ratio():
    # the arch fold in h/g followed in a second load ratio (wind w/g against gravity, from the scene's 0): the
    # use of a collapse-load curve such as s_c vs h/g; the reference is a one-parameter trace in h at
    # w/g = 0.05 (measured agreement 5e-14; 1e-7 as in the arch test above)
    from eqopt.continuation.sweeps import scene_at
    sc = eqopt.builtin_scene("tent").replace(segments=30, self_contact=False, length=2.0)
    fc = fold_curve(sc, "h", "w", (0.0, 0.1), search=(2.5, 1.0), at=(0.05,))
    assert fc.legs[1].status == FoldCurveStatus.STOP and fc.second_values.max() == pytest.approx(0.1, abs=1e-12)
    (p,) = fc.located
    ref = trace(scene_at(sc, "w", 0.05), "h", 2.5, 1.0, max_folds=1, stability=False).folds[0]
    assert abs(p.first - ref.value) < 1e-7, (p.first, ref.value)
