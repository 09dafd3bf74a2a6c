"""The Newton core's reused matrix structure (eqopt.solvers.newton.linalg / system): the same matrices and steps
as building them afresh.

References: scipy's own COO -> CSC conversion (duplicates summed) and its sparse LU / spsolve of the same
system; ``LoadModel.force_jacobian`` (the CSR form the triplets replace).  Tolerances: the assembled entries are
sums of the same few terms (2-4 per entry) in possibly another order, so they agree to a few ulps of the largest
entry (1e-14 relative); two backward-stable solves of one system agree to ~cond x eps (cond of J for the LU step,
of J^T J + mu I, ~cond(J)^2, for the least-squares step, computed densely here), with a factor 100 of margin.
"""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from eqopt.constraints import ConstraintSet, RowKind
from eqopt.loads import Bridge, Gravity, Wind
from eqopt.scene import Scene
from eqopt.solvers.base import DiscreteProblem, initial_guess
from eqopt.solvers.newton.iteration import NewtonOptions
from eqopt.solvers.newton.linalg import NewtonMatrix, lm_step
from eqopt.solvers.newton.system import ActiveSystem


def _system(load, N=24, pairs=None):
    problem = DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), load, segments=N))
    cons = ConstraintSet.build(problem, None if pairs is None else np.asarray(pairs, int))
    active = np.ones(cons.size, dtype=bool)
    sysm = ActiveSystem(problem, cons, active)
    rng = np.random.default_rng(3)
    r = initial_guess(problem, 1.0) + 1e-3 * rng.standard_normal((N + 1, 2))
    r[0], r[-1] = problem.start, problem.end
    z = sysm.pack(r, 0.1 + rng.random(sysm.rows.size))
    return problem, sysm, z


def test_csc_structure_reuse_equals_scipy_assembly():
    """Random triplets with duplicates: the cached structure gives scipy's matrix, also on a second call
    with new values (only the values change, the structure is reused)."""
    rng = np.random.default_rng(0)
    n, m = 60, 900
    r, c = rng.integers(0, n, m), rng.integers(0, n, m)
    lin = NewtonMatrix(n, None)
    for _ in range(2):
        v = rng.standard_normal(m)
        A, B = lin.matrix(r, c, v), sp.csc_matrix((v, (r, c)), shape=(n, n))
        assert A.nnz == B.nnz
        assert abs(A - B).max() <= 1e-14 * abs(B).max()


@pytest.mark.parametrize("load", [Gravity(1) - Bridge(1.13), Gravity(1) - Wind(1.5)], ids=["g-p", "g-w"])
def test_load_jacobian_triplets_equal_the_csr_form(load):
    problem, sysm, z = _system(load)
    nodes = sysm.unpack(z)[0]
    rows, cols, vals = problem.model.force_jacobian_entries(nodes)
    n = 2 * (problem.N + 1)
    J = problem.model.force_jacobian(nodes)
    assert abs(sp.csr_matrix((vals, (rows, cols)), shape=(n, n)) - J).max() <= 1e-14 * max(abs(J).max(), 1e-300)
    # the positions do not depend on the state: the Newton core keeps them for the whole solve
    r2, c2, _ = problem.model.force_jacobian_entries(nodes * 1.01)
    assert np.array_equal(rows, r2) and np.array_equal(cols, c2)
    # and the system returns the same row/column arrays every step (its factorisation caches key on them)
    a, b = sysm.jacobian(z), sysm.jacobian(z * 1.001)
    assert a[0] is b[0] and a[1] is b[1]


def test_local_pairs_keep_the_band_and_give_the_sparse_lu_step():
    """Pairs 2 nodes apart (a fold) keep a band order; the banded LU step and the banded Cholesky
    least-squares step equal scipy's sparse LU / spsolve on the same matrix.  Far pairs fall back."""
    N = 24
    _, sysm, z = _system(Gravity(1) - Bridge(1.13), N, pairs=[(10, 12), (11, 13)])
    order = sysm.band_order()
    assert order is not None and sorted(order) == list(range(sysm.size))
    r, c, v = sysm.jacobian(z)
    R = sysm.residual(z)
    banded, sparse = NewtonMatrix(sysm.size, order), NewtonMatrix(sysm.size, None)
    J = sparse.matrix(r, c, v)
    eps = np.finfo(float).eps
    Jd = J.toarray()
    cond_j = np.linalg.cond(Jd)
    ref = spla.splu(J).solve(-R)
    got = banded.solve(r, c, v, -R)
    assert np.linalg.norm(got - ref) <= 100 * cond_j * eps * np.linalg.norm(ref)
    A = Jd.T @ Jd
    cond_n = np.linalg.cond(A + 1e-12 * max(A.diagonal().max(), 1.0) * np.eye(A.shape[0]))
    ls_ref, ls = lm_step(J, R), banded.least_squares(r, c, v, R)
    assert cond_n * eps < 1e-3   # the comparison means something
    assert np.linalg.norm(ls - ls_ref) <= 100 * cond_n * eps * np.linalg.norm(ls_ref)
    # one node touching every other node of the string: any order of the nodes puts some pair's nodes far
    # apart (a breadth-first level holds all of them), the band would be as wide as the string: sparse LU
    # (N = 60: the string's order puts node 30's pairs up to 30 nodes apart, beyond band_pair_span = 16)
    _, far, _ = _system(Gravity(1) - Bridge(1.13), 60, pairs=[(30, k) for k in range(61) if abs(k - 30) >= 2])
    assert far.K == 58 and far.band_order() is None


def _band_width(sysm, order):
    r, c, _ = sysm.jacobian(sysm.pack(*_packed(sysm)))
    pos = np.empty(sysm.size, dtype=int)
    pos[order] = np.arange(sysm.size)
    return int(np.max(np.abs(pos[r] - pos[c])))


def _packed(sysm):
    nodes = initial_guess(sysm.p, 1.0)
    return nodes, 0.1 + np.zeros(sysm.rows.size)


def test_string_order_kept_where_pairs_are_local():
    """Without pairs, and with pairs that the string's own order already keeps together (a fold's tip pairs
    two nodes apart), the band order is the string's order (x_i, y_i, link i's tension midway, a pair's force
    midway between its nodes): the order, and so every banded solve, of the string-ordered layout."""
    N = 24
    for pairs in (None, [(10, 12)], [(10, 12), (11, 13)]):
        _, sysm, _ = _system(Gravity(1) - Bridge(1.13), N, pairs=pairs)
        nodes = np.arange(1, N, dtype=float)
        keys = np.concatenate([np.column_stack([nodes, nodes + 0.1]).ravel(), sysm.taut + 0.5,
                               0.5 * (sysm.pairs[:, 0] + sysm.pairs[:, 1]) + 0.3])
        assert np.array_equal(sysm.band_order(), np.argsort(keys, kind="stable"))


def test_double_strand_is_banded_in_fold_order():
    """A fold held by contact pairs (i, 40 - i) for i = 10 ... 19 (the two strands side by side, 20 nodes
    apart at the open end): in the string's order the band would span 20 nodes (beyond band_pair_span: the
    sparse LU; its half-bandwidth would be 71 unknowns); in the fold order (breadth-first from the fold's tip)
    the strands alternate and the Newton matrix's half-bandwidth is a few nodes' unknowns (measured 9: two
    nodes a place, x, y, a tension and a pair force each; bound 16, about two places).  The banded LU step
    equals scipy's sparse LU on the same matrix to ~cond x eps (module docstring)."""
    N = 40
    pairs = [(i, N - i) for i in range(10, 20)]
    _, sysm, z = _system(Gravity(1) - Bridge(1.13), N, pairs=pairs)
    order = sysm.band_order()
    assert order is not None and sorted(order) == list(range(sysm.size))
    assert _band_width(sysm, order) <= 16
    r, c, v = sysm.jacobian(z)
    R = sysm.residual(z)
    J = NewtonMatrix(sysm.size, None).matrix(r, c, v)
    ref = spla.splu(J).solve(-R)
    got = NewtonMatrix(sysm.size, order).solve(r, c, v, -R)
    cond_j = np.linalg.cond(J.toarray())
    assert np.linalg.norm(got - ref) <= 100 * cond_j * np.finfo(float).eps * np.linalg.norm(ref)


def test_newton_options_stagnation_is_validated():
    with pytest.raises(ValueError, match="stagnation"):
        NewtonOptions(stagnation=0)
    assert NewtonOptions().stagnation >= 1


def test_rows_are_pairs_after_links():
    """The pair rows the band order places are the constraint set's PAIR rows (a guard on the block layout
    the ordering relies on)."""
    _, sysm, _ = _system(Gravity(1) - Bridge(1.13), 24, pairs=[(10, 12)])
    assert sysm.K == 1 and sysm.pairs.tolist() == [[10, 12]]
    assert RowKind.PAIR in set(ConstraintSet.build(sysm.p, np.array([[10, 12]])).kind.tolist())


@pytest.mark.parametrize("load", [Gravity(1) - Bridge(1.13), Gravity(1) - Wind(1.5)], ids=["g-p", "g-w"])
def test_jacobian_is_the_residuals_derivative_on_every_step(load):
    """The Newton matrix (with a self-contact pair, a double strand's pairs and a live load) against central
    differences of the residual, on its first step (the load's entries and summing slots built) and on a later
    one (the values only; the pattern's links part and the slots then come from the caches, here also for a
    second system of the same problem).  Central differences with step h = 1e-6 have a truncation error
    ~h^2 |R'''| ~ 1e-12 and a round-off error ~eps |R| / h ~ 1e-10 on O(1) entries: tolerance 1e-6."""
    N = 24
    pairs = [(10, 12)] + [(i, 2 * 16 - i) for i in range(12, 16) if 2 * 16 - i - i >= 2]
    problem, sysm, z = _system(load, N, pairs=pairs)
    n = sysm.size

    def dense(system, zz):
        return NewtonMatrix(n, None).matrix(*system.jacobian(zz)).toarray()

    h = 1e-6
    fd = np.column_stack([(sysm.residual(z + h * e) - sysm.residual(z - h * e)) / (2 * h) for e in np.eye(n)])
    first, later = dense(sysm, z), dense(sysm, z)
    assert np.abs(first - fd).max() <= 1e-6 * max(1.0, np.abs(fd).max())
    assert np.array_equal(first, later)
    cons = ConstraintSet.build(problem, np.asarray(pairs))
    other = ActiveSystem(problem, cons, np.ones(cons.size, dtype=bool))
    assert np.array_equal(dense(other, z), first)
