"""The constraint model (eqopt.constraints): every form of every row kind against an independent evaluation.

Reference values are computed independently of the code under test: finite differences of the numpy
values (gradients, Hessians, the Newton matrix), the closed-form row definitions of the module docstring
(g = (l^2 - |d|^2) / (2 l), ...), and CasADi's evaluation of the symbolic rows.

Tolerances: central differences with step h = 1e-6 on O(1) quantities have truncation error
~h^2 |g'''| ~ 1e-12 and round-off ~eps |g| / h ~ 1e-10, so 1e-7 (the bound the existing Newton-matrix
test uses) leaves a wide margin while a wrong entry (an O(1) error) fails.  Rows evaluated by two
transcriptions of the same formula (numpy, CasADi, the NLP's scaled rows) agree to round-off: 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt.constraints import OBSTACLE_KINDS, ConstraintSet, Disk, Ground, HalfPlane, LinkRows, PairRows, RowKind
from eqopt.loads import Bridge, Gravity, Pressure, Wind
from eqopt.scene import Scene
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.newton import NewtonOptions, kkt_system

H = 1e-6
FD_ATOL = 1e-7
ROUNDOFF = 1e-12
PAIRS = np.array([[2, 6], [3, 8], [1, 9]])


def _problem(load=Gravity(1.0), N=10):
    sc = Scene(1.5, (1.0, 0.0), load, segments=N, ground=Ground(-0.9, 0.2),
               obstacles=(Disk((0.5, -2.0), 0.3), HalfPlane((0.0, 1.5), (0.3, -1.0))))
    return DiscreteProblem.from_scene(sc)


def _state(pr, seed=0):
    rng = np.random.default_rng(seed)
    r = np.cumsum(np.column_stack([np.full(pr.N + 1, 0.09), rng.normal(size=pr.N + 1) * 0.05]), axis=0)
    r[0], r[-1] = pr.start, pr.end
    return r


def _fd(f, r):
    """Central differences of f (vector-valued) w.r.t. the interior coordinates of r."""
    cols = []
    for i in range(1, r.shape[0] - 1):
        for c in range(2):
            e = np.zeros_like(r)
            e[i, c] = H
            cols.append((f(r + e) - f(r - e)) / (2 * H))
    return np.column_stack(cols)


def test_row_blocks_and_kinds():
    pr = _problem()
    cons = ConstraintSet.build(pr, PAIRS)
    N = pr.N
    assert cons.size == N + 3 * (N - 1) + len(PAIRS)
    assert np.all(cons.kind[:N] == RowKind.LINK)
    assert np.all(cons.kind[N:cons.pair_start] == RowKind.OBSTACLE)
    assert np.all(cons.kind[cons.pair_start:] == RowKind.PAIR)
    assert cons.obstacle_row(4, 2) == N + 2 * (N - 1) + 3
    assert cons.kind[cons.obstacle_row(4, 2)] == RowKind.OBSTACLE and cons.a[cons.obstacle_row(4, 2)] == 4
    # pairs are stored sorted: (1, 9), (2, 6), (3, 8)
    assert list(cons.pair_rows([[6, 2], [4, 7]])) == [cons.pair_start + 1, -1]


def test_values_match_the_row_definitions():
    """g of every row against the table of the module docstring, written out here."""
    pr = _problem()
    cons = ConstraintSet.build(pr, PAIRS)
    r = _state(pr)
    g = cons.values(r)
    N, l, D = pr.N, pr.l, cons.contact_distance
    d = np.diff(r, axis=0)
    np.testing.assert_allclose(g[:N], (l * l - np.sum(d * d, axis=1)) / (2 * l), atol=ROUNDOFF)
    ground, disk, plane = pr.obstacles
    inner = r[1:-1]
    np.testing.assert_allclose(g[N:2 * N - 1], (inner - ground.point) @ np.asarray(ground.normal), atol=ROUNDOFF)
    u = inner - np.asarray(disk.center)
    np.testing.assert_allclose(g[2 * N - 1:3 * N - 2], (np.sum(u * u, axis=1) - disk.radius ** 2) / (2 * disk.radius),
                               atol=ROUNDOFF)
    np.testing.assert_allclose(g[3 * N - 2:4 * N - 3], plane.signed_distance(inner), atol=ROUNDOFF)
    v = r[PAIRS[:, 0]] - r[PAIRS[:, 1]]
    order = np.lexsort((PAIRS[:, 1], PAIRS[:, 0]))
    np.testing.assert_allclose(g[cons.pair_start:], ((np.sum(v * v, axis=1) - D * D) / (2 * D))[order],
                               atol=ROUNDOFF)


def test_gradients_and_hessians_match_finite_differences():
    pr = _problem()
    cons = ConstraintSet.build(pr, PAIRS)
    r = _state(pr, 1)
    rows = np.arange(cons.size)
    G = cons.gradient_matrix(rows, r).toarray()
    np.testing.assert_allclose(G, _fd(cons.values, r), atol=FD_ATOL)
    lam = np.random.default_rng(2).uniform(-1.0, 1.0, cons.size)
    Hs = cons.hessian_matrix(rows, lam, r).toarray()
    np.testing.assert_allclose(Hs, _fd(lambda x: cons.gradient_matrix(rows, x).T @ lam, r), atol=FD_ATOL)
    # the multiplier forces are G^T lam on the interior nodes
    F = cons.multiplier_forces(r, lam)
    np.testing.assert_allclose(F[1:-1].ravel(), G.T @ lam, atol=ROUNDOFF)


def test_newton_forms_are_the_scaled_rows():
    """Newton equations: links -g/l, pairs g/D, obstacles the true distance; forces along unit gradients."""
    pr = _problem()
    cons = ConstraintSet.build(pr, PAIRS)
    r = _state(pr, 3)
    g, nA, vA, _, _, _ = cons.values_and_gradients(r)
    N, l, D = pr.N, pr.l, cons.contact_distance
    ln, e = LinkRows.newton(np.diff(r, axis=0))
    np.testing.assert_allclose(LinkRows.newton_equation(np.diff(r, axis=0), l), -g[:N] / l, atol=ROUNDOFF)
    # the link force on node j is +T e_j: along the gradient of g on node j (d_j / l)
    np.testing.assert_allclose(e, vA[:N] / np.hypot(*vA[:N].T)[:, None], atol=ROUNDOFF)
    np.testing.assert_allclose(ln, np.hypot(*np.diff(r, axis=0).T), atol=ROUNDOFF)
    s = cons.pair_start
    u = r[cons.a[s:]] - r[cons.b[s:]]
    rho, uu = PairRows.newton(u)
    np.testing.assert_allclose(rho, np.hypot(*u.T), atol=ROUNDOFF)
    np.testing.assert_allclose(PairRows.newton_equation(rho, D), g[s:] / D, atol=ROUNDOFF)
    np.testing.assert_allclose(uu, vA[s:] / np.hypot(*vA[s:].T)[:, None], atol=ROUNDOFF)
    for k, ob in enumerate(pr.obstacles):
        sl = slice(N + k * (N - 1), N + (k + 1) * (N - 1))
        dist, n, _curv = ob.contact_terms(r[1:-1])
        n = np.broadcast_to(n, r[1:-1].shape)  # a half-plane returns its one normal
        np.testing.assert_allclose(dist, ob.signed_distance(r[1:-1]), atol=ROUNDOFF)
        np.testing.assert_allclose(n, ob.normal_at(r[1:-1]), atol=ROUNDOFF)
        np.testing.assert_allclose(n, vA[sl] / np.hypot(*vA[sl].T)[:, None], atol=ROUNDOFF)


def test_newton_matrix_with_a_disk_matches_finite_differences():
    """The active-set Newton matrix (links, pairs, half-planes and a disk, all non-dead loads) by central
    differences of its residual (the disk's curvature term is only exercised here)."""
    rng = np.random.default_rng(4)
    pr = _problem(Gravity(1) - Bridge(0.6) - Wind(0.5) - Pressure(0.2))
    cons = ConstraintSet.build(pr, PAIRS[:2])
    r = _state(pr, 5)
    lam = rng.uniform(0.1, 1.0, cons.size)
    active = rng.uniform(size=cons.size) < 0.6
    active[pr.N + 2 * (pr.N - 1) - 4:pr.N + 2 * (pr.N - 1)] = True  # some disk rows
    J = kkt_system(pr, cons, r, lam, active)[1].toarray()
    rows = np.flatnonzero(active)
    # unknowns in kkt_system's order: interior coordinates, then the active multipliers in row order
    z0 = np.concatenate([r[1:-1].ravel(), lam[rows]])
    interior = np.zeros(r.shape, dtype=bool)
    interior[1:-1] = True

    def f(z):
        rr, ll = r.copy(), lam.copy()
        rr[interior] = z[:interior.sum()]
        ll[rows] = z[interior.sum():]
        return kkt_system(pr, cons, rr, ll, active, jacobian=False)[0]

    Jfd = np.column_stack([(f(z0 + H * e) - f(z0 - H * e)) / (2 * H) for e in np.eye(z0.size)])
    np.testing.assert_allclose(J, Jfd, atol=FD_ATOL)


def test_casadi_rows_match_numpy():
    ca = pytest.importorskip("casadi")
    pr = _problem()
    cons = ConstraintSet.build(pr, PAIRS)
    r = _state(pr, 6)
    lam = np.random.default_rng(7).uniform(-1.0, 1.0, cons.size)
    gexpr, Ax, Ay = cons.casadi_rows(ca.DM(r), ca.DM(lam))
    ev = lambda xs: np.array([float(ca.evalf(x)) for x in xs])  # noqa: E731
    np.testing.assert_allclose(ev(gexpr), cons.values(r), atol=ROUNDOFF)
    F = cons.multiplier_forces(r, lam)
    np.testing.assert_allclose(ev(Ax), F[:, 0], atol=ROUNDOFF)
    np.testing.assert_allclose(ev(Ay), F[:, 1], atol=ROUNDOFF)


def test_nlp_rows_are_positive_multiples_of_g_and_forces_match():
    """The NLP's rows: links -2g/l (<= 0), pairs 2g/D, half-planes g/l, disks 2g/R; the NLP force of a
    multiplier is l lam |grad row| (grad by central differences)."""
    pr = _problem()
    cons = ConstraintSet.build(pr, PAIRS)
    r = _state(pr, 8)
    g = cons.values(r)
    N, l, D = pr.N, pr.l, cons.contact_distance
    d = np.diff(r, axis=0)
    np.testing.assert_allclose(LinkRows.nlp_row(d[:, 0], d[:, 1], 1.0 / l), -2.0 * g[:N] / l, atol=ROUNDOFF)
    s = cons.pair_start
    u = r[cons.a[s:]] - r[cons.b[s:]]
    np.testing.assert_allclose(PairRows.nlp_row(u[:, 0], u[:, 1], 1.0 / l), 2.0 * g[s:] / D, atol=ROUNDOFF)
    lam = np.linspace(0.1, 1.0, N - 1)
    for k, ob in enumerate(pr.obstacles):
        sl = slice(N + k * (N - 1), N + (k + 1) * (N - 1))
        p = np.asarray(ob.nlp_parameters())
        assert p.size == type(ob).nlp_parameter_count and OBSTACLE_KINDS[ob.kind] is type(ob)
        row = lambda xy: ob.nlp_row(xy[:, 0], xy[:, 1], p, 1.0 / l)  # noqa: E731
        c = 1.0 / l if ob.is_convex else 2.0 / ob.radius
        np.testing.assert_allclose(row(r[1:-1]), c * g[sl], atol=ROUNDOFF)
        grad = np.column_stack([(row(r[1:-1] + H * e) - row(r[1:-1] - H * e)) / (2 * H) for e in np.eye(2)])
        np.testing.assert_allclose(ob.nlp_force(lam, r[1:-1], l), l * lam * np.hypot(*grad.T), rtol=1e-8)


def test_cone_rows_match_the_values():
    """SOCP rows s = b - A x: link cones (s_t, s_u) = (l, d_j), so g_j = (s_t^2 - |s_u|^2) / (2 s_t);
    a half-plane row n . r - offset equals its g; a disk has no cone row."""
    pr = _problem()
    cons = ConstraintSet.build(pr)
    r = _state(pr, 9)
    N, l = pr.N, pr.l
    rows, cols, vals = LinkRows.cone_matrix(N)
    import scipy.sparse as sp
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * N, 2 * (N - 1)))
    s = LinkRows.cone_offset(N, l, pr.start, pr.end) - A @ r[1:-1].ravel()
    s = s.reshape(N, 3)
    np.testing.assert_allclose(s[:, 0], l, atol=ROUNDOFF)
    np.testing.assert_allclose(s[:, 1:], np.diff(r, axis=0), atol=ROUNDOFF)
    g = cons.values(r)
    np.testing.assert_allclose((s[:, 0] ** 2 - np.sum(s[:, 1:] ** 2, axis=1)) / (2 * s[:, 0]), g[:N], atol=ROUNDOFF)
    for k, ob in enumerate(pr.obstacles):
        sl = slice(N + k * (N - 1), N + (k + 1) * (N - 1))
        if not ob.is_convex:
            with pytest.raises(ValueError, match="not convex"):
                ob.cone_row()
            continue
        n, offset = ob.cone_row()
        np.testing.assert_allclose(r[1:-1] @ n - offset, g[sl], atol=ROUNDOFF)


@pytest.mark.parametrize("ob", [Ground(-0.4, 0.3), HalfPlane((0.2, 0.1), (1.0, 2.0)), Disk((0.3, -0.2), 0.15)],
                         ids=["ground", "halfplane", "disk"])
def test_obstacle_transformations(ob):
    """scaled(a) scales distances by a; mirrored(x0, y0) is the obstacle seen from the other support
    (x -> x0 - x, y -> y - y0); normal_at is the unit gradient of signed_distance (central differences)."""
    pts = np.random.default_rng(10).normal(size=(7, 2))
    np.testing.assert_allclose(ob.scaled(2.5).signed_distance(2.5 * pts), 2.5 * ob.signed_distance(pts),
                               atol=ROUNDOFF)
    x0, y0 = 1.3, 0.4
    mirror = np.column_stack([x0 - pts[:, 0], pts[:, 1] - y0])
    np.testing.assert_allclose(ob.mirrored(x0, y0).signed_distance(mirror), ob.signed_distance(pts), atol=ROUNDOFF)
    grad = np.column_stack([(ob.signed_distance(pts + H * e) - ob.signed_distance(pts - H * e)) / (2 * H)
                            for e in np.eye(2)])
    np.testing.assert_allclose(ob.normal_at(pts), grad, atol=FD_ATOL)
    assert OBSTACLE_KINDS[ob.to_dict()["kind"]] is type(ob)


def test_newton_options_validated():
    with pytest.raises(ValueError, match="tol"):
        NewtonOptions(tol=0.0)
    with pytest.raises(ValueError, match="max_step"):
        NewtonOptions(max_step=-1.0)
