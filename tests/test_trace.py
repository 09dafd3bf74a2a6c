"""Pseudo-arclength continuation (eqopt.continuation.trace): folds, branch points, unstable branches.

Reference values come from a closed form, not from eqopt:

**The three-link toy.**  A string of three links of length l = L/3 (L/x0 = 1.5, l = 0.5) between
supports (0, 0) and (1, y0), under its weight (g = 1, nodal weight g l at the two interior nodes) and a
pressure h against gravity, with all three links held at length l (``signs=False``: the equations of
the taut active set whatever the tensions' signs), is a one-degree-of-freedom mechanism: the angle
theta of the first link fixes node 1 = l (cos theta, sin theta), and node 2 is the intersection of the
circles of radius l about node 1 and about (1, y0) (the lower one: the hanging configuration).  The
potential is U = V(theta) - h A(theta) with V = g l (y1 + y2) (dead weight) and A the area between the
polygon and the chord (the pressure's potential, g = 1), so the equilibria are h(theta) = V'/A' and
the folds of the branch are the extrema of h(theta).  The test evaluates h(theta) by central
differences (step 1e-6: error ~1e-12) and finds the extremum with scipy's Brent minimiser (tol
1e-12): for y0 = 0.1 the fold is at h/g = 0.91933775..., theta = -0.407.  For y0 = 0 the symmetric
configuration (theta = -pi/3, node 1 at (l/2, -l sqrt(3)/2)) is an equilibrium for every
h (V' = A' = 0 by symmetry); the asymmetric branch h(theta) crosses it where theta -> the symmetric
angle, h* = V''/A'', a symmetric pitchfork: h* = 5/6 (evaluated the same way).  Tolerance 1e-8 on
both (the brief's location accuracy; the references are good to ~1e-10).

**The tent arch** (L/x0 = 1.5): the continuum symmetric arch family has its fold at h/g = 1.29519
(eqopt.theory.arch.pressure_arch_end, Chebyshev collocation); the discrete fold at N = 50 must lie
within 5e-4 of it: the study (studies/tent_diagram.py) measures |fold(N) - continuum| = 5e-5 at N = 50 and
100, then O(1/N^2) (3e-6 at N = 400); 5e-4 leaves a factor 10 and still fails a fold that is only known to
a sweep step (0.02) or a fold of another branch.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import eqopt
from eqopt.check import check_equilibrium
from eqopt.continuation import trace

L_RATIO, L_LINK = 1.5, 0.5


def toy_geometry(y0):
    q = np.array([1.0, y0])

    def nodes(th):
        p1 = L_LINK * np.array([np.cos(th), np.sin(th)])
        d = q - p1
        dd = np.hypot(*d)
        h = np.sqrt(L_LINK ** 2 - dd * dd / 4)
        n = np.array([-d[1], d[0]]) / dd
        return np.array([[0.0, 0.0], p1, (p1 + q) / 2 - h * n, q])

    def VA(th):
        P = nodes(th)
        area = -0.5 * np.sum(P[:-1, 0] * P[1:, 1] - P[1:, 0] * P[:-1, 1])
        return L_LINK * (P[1, 1] + P[2, 1]), area

    def h_of(th, e=1e-6):
        a, b = VA(th + e), VA(th - e)
        return (a[0] - b[0]) / (a[1] - b[1])

    return nodes, VA, h_of


def toy_scene(y0):
    return eqopt.Scene(L_RATIO, (1.0, y0), eqopt.Load(g=1.0), segments=3)


def test_fold_of_the_three_link_toy_matches_the_closed_form():
    nodes, _, h_of = toy_geometry(0.1)
    ref = minimize_scalar(h_of, bracket=(-0.6, -0.4, -0.2), tol=1e-12)
    th0 = -0.7
    res = trace(toy_scene(0.1), "h", h_of(th0), 0.8, initial=nodes(th0), ds=0.02, signs=False)
    assert len(res.folds) == 1
    fold = res.folds[0]
    assert abs(fold.value - ref.fun) < 1e-8
    # through the fold: the branch turns back and comes back to the start value on the other side
    assert res.status == "left range"
    vals = res.column("value")
    assert vals.min() >= ref.fun - 1e-8
    # a saddle-node: unstable before, stable after (one eigenvalue crosses zero at the fold)
    st = res.column("stability")
    assert st[0] == "unstable" and st[-1] == "stable"
    # the branch beyond the fold is the other configuration at the start value
    assert np.max(np.abs(res.points[-1].nodes - res.points[0].nodes)) > 0.05


def test_symmetric_pitchfork_of_the_three_link_toy():
    _, VA, _ = toy_geometry(0.0)
    th_s, e = -np.pi / 3, 1e-4
    d2 = [(VA(th_s + e)[k] - 2 * VA(th_s)[k] + VA(th_s - e)[k]) / e ** 2 for k in (0, 1)]
    h_star = d2[0] / d2[1]
    assert abs(h_star - 5 / 6) < 1e-6      # the closed form's value
    sym = np.array([[0, 0], [0.25, -np.sqrt(0.1875)], [0.75, -np.sqrt(0.1875)], [1, 0]])
    res = trace(toy_scene(0.0), "h", 0.5, 1.0, initial=sym, ds=0.05, signs=False)
    assert res.status == "stop" and not res.folds
    assert len(res.branch_points) == 1
    bp = res.branch_points[0]
    assert abs(bp.value - 5 / 6) < 1e-8
    # the null vector is the antisymmetric mode (the mirror image of the motion is its negative: equal x moves,
    # opposite y moves); 1e-5: inverse iteration at a point located to ~1e-10 in h (observed error ~3e-6)
    m = bp.mode
    assert abs(m[0, 0] - m[1, 0]) < 1e-5 and abs(m[0, 1] + m[1, 1]) < 1e-5
    st = res.column("stability")
    assert st[0] == "stable" and st[-1] == "unstable"


def test_bad_input_is_refused_before_solving():
    sc = toy_scene(0.0)
    with pytest.raises(ValueError, match="parameter"):
        trace(sc, "q", 0.0, 1.0)
    with pytest.raises(ValueError, match="ds"):
        trace(sc, "h", 0.0, 1.0, ds=-1.0)
    with pytest.raises(ValueError, match="start and stop"):
        trace(sc, "h", 1.0, 1.0)


@pytest.fixture(scope="module")
def tent_arch():
    # the smooth family (self-contact off: members past the self-intersection are followed), whose fold
    # is the continuum fold's discrete counterpart; with self-contact the curled arch touches itself first
    sc = eqopt.builtin_scene("tent").replace(segments=50, self_contact=False)
    return trace(sc, "h", 2.5, 1.25, ds=0.1, ds_max=0.2, max_points=60, max_folds=1)


def test_tent_arch_fold_near_the_continuum_fold(tent_arch):
    from eqopt.theory.arch import pressure_arch_end
    ref = pressure_arch_end(L_RATIO).fold
    assert tent_arch.folds, tent_arch.message
    assert abs(tent_arch.folds[0].value - ref) < 5e-4


def test_unstable_arch_point_passes_the_independent_check(tent_arch):
    unstable = [p for p in tent_arch.points if p.row.stability == "unstable" and p.row.check_ok]
    assert unstable
    p = unstable[0]
    eq = p.equilibrium
    res = check_equilibrium(eq.scene, p.nodes, p.tension, eq.contacts, eq.obstacle_contacts)
    assert res.ok and p.row.smallest_eigenvalue < 0


def test_branch_switching_at_the_pitchfork_finds_the_asymmetric_branch():
    """Both senses of the null vector at the pitchfork h* = 5/6 lead onto the asymmetric branch h(theta):
    every point on it whose node 2 is the lower circle intersection (the closed form's choice) has
    h = h(theta(node 1)) to 1e-8 (the equilibrium curve of the mechanism; references ~1e-10)."""
    nodes, _, h_of = toy_geometry(0.0)
    sym = np.array([[0, 0], [0.25, -np.sqrt(0.1875)], [0.75, -np.sqrt(0.1875)], [1, 0]])
    bp = trace(toy_scene(0.0), "h", 0.5, 1.0, initial=sym, ds=0.05, signs=False).branch_points[0]
    angles = []
    for sense in (1, -1):
        other = trace(toy_scene(0.0), "h", 0.5, 1.0, ds=0.02, signs=False, branch_from=bp, sense=sense,
                      max_points=30)
        checked = 0
        for p in other.points[1:]:
            th = np.arctan2(p.nodes[1, 1], p.nodes[1, 0])
            if abs(th + np.pi / 3) > 0.05 and np.allclose(p.nodes, nodes(th), atol=1e-9):
                assert abs(h_of(th) - p.value) < 1e-8
                checked += 1
        assert checked >= 3
        angles.append(np.arctan2(other.points[3].nodes[1, 1], other.points[3].nodes[1, 0]) + np.pi / 3)
    assert angles[0] * angles[1] < 0   # the two senses go to the two mirror-image branches
    with pytest.raises(ValueError, match="branch_from"):
        trace(toy_scene(0.0), "h", 0.5, 1.0, branch_from="not a point")


def test_arch_loses_stability_at_the_symmetry_breaking_branch_point(tent_arch):
    """Before its fold the symmetric arch meets a branch point where one eigenvalue of the reduced Hessian
    crosses zero (stable above, unstable below) with an antisymmetric null vector (mirror x -> 1 - x:
    the move of node i is minus the mirrored move of node N - i).  Its location is compared with nothing
    external here (the study measures it against N); only the structure is asserted."""
    assert tent_arch.branch_points
    bp = tent_arch.branch_points[0]
    assert bp.value > tent_arch.folds[0].value
    m = bp.mode
    assert np.max(np.abs(m + m[::-1] * np.array([-1.0, 1.0]))) < 1e-4
    above = [p for p in tent_arch.points if p.value > bp.value + 0.02]
    below = [p for p in tent_arch.points if tent_arch.folds[0].value + 0.01 < p.value < bp.value - 0.02]
    assert above and below
    assert all(p.row.stability == "stable" for p in above)
    assert all(p.row.negative_eigenvalues == 1 for p in below)


def test_cli_trace_writes_table_special_points_and_diagram(tmp_path):
    from eqopt.cli import main
    toml = tmp_path / "toy.toml"
    toml.write_text('length = 1.5\nspan = [1.0, 0.1]\nsegments = 20\n[load]\ngravity = 1.0\n')
    out = tmp_path / "out"
    assert main(["trace", str(toml), "--from", "0", "--to", "0.3", "--max-points", "8", "--out", str(out)]) == 0
    for name in ("points.csv", "special.json", "shapes.npz", "state.npz", "trace.png"):
        assert (out / name).stat().st_size > 0
    with pytest.raises(SystemExit):
        main(["trace", "--from", "0"])        # --to is required


def test_trace_written_per_point_resumes_after_an_interruption(tmp_path, monkeypatch):
    """An interrupted trace (an exception after 5 points) continues with resume=True and ends with the same
    points as an uninterrupted run (same arithmetic from the stored state: 1e-12)."""
    from eqopt.continuation import arclength
    nodes, _, h_of = toy_geometry(0.1)
    args = (toy_scene(0.1), "h", h_of(-0.7), 0.8)
    kw = dict(initial=nodes(-0.7), ds=0.02, signs=False, stability=False)
    whole = trace(*args, **kw)
    real, calls = arclength._Tracer.record, []

    def flaky(self, *a, **k):
        calls.append(1)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return real(self, *a, **k)
    monkeypatch.setattr(arclength._Tracer, "record", flaky)
    with pytest.raises(KeyboardInterrupt):
        trace(*args, out=tmp_path / "t", **kw)
    monkeypatch.setattr(arclength._Tracer, "record", real)
    with pytest.raises(ValueError, match="already holds a trace"):
        trace(*args, out=tmp_path / "t", **kw)
    again = trace(*args, out=tmp_path / "t", resume=True, **kw)
    assert len(again) == len(whole) and again.status == whole.status
    assert np.allclose(again.column("value"), whole.column("value"), atol=1e-12, rtol=0)
    assert [s.kind for s in again.special] == [s.kind for s in whole.special]
    done = trace(*args, out=tmp_path / "t", resume=True, **kw)       # a finished trace is returned as stored
    assert len(done) == len(whole)
