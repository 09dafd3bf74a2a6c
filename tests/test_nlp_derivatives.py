"""The NLP's composed derivative functions (eqopt.solvers.nlp_derivatives) against CasADi's own differentiation.

Reference: the functions ``nlpsol`` generates itself for the same structure (CasADi's automatic differentiation
of the whole NLP).  The composed ones are sums of the same derivatives (the Lagrangian is linear in the
multipliers), so they agree to round-off: the tolerance, 1e-12 relative to the largest entry, is a few hundred
ulps of the O(1)-O(N^2) entries (link rows scale as 1/l^2), far below any difference a wrong row or a misplaced
multiplier would make (O(1) relative)."""

import numpy as np
import pytest

from eqopt import Gravity, Pressure, Scene
from eqopt.options import SolveOptions
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.nlp import NLPBackend, _build, _ipopt_options
from eqopt.solvers.nlp_derivatives import base_parts, composed

ca = pytest.importorskip("casadi")

RTOL = 1e-12


def _problem(N=24, h=1.0):
    return DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(h), segments=N))


def _dense(v):
    return np.asarray(ca.DM(v).full(), dtype=float)


@pytest.mark.parametrize("pairs", [((10, 14),), ((3, 20), (4, 19), (5, 18), (0, 12), (12, 24))])
def test_composed_functions_equal_casadi_autodiff(pairs):
    """Every function IPOPT calls, at a random point with random multipliers; pairs at the supports included
    (nodes 0 and N are fixed: their rows have fewer variables)."""
    problem = _problem()
    comp = _build(problem.model, pairs, ())
    base = _build(problem.model, (), ())
    ours = composed(base_parts(base.nlp), comp.nlp, comp.n_links, comp.n_pairs)
    theirs = ca.nlpsol("reference", "ipopt", comp.nlp, _ipopt_options(SolveOptions())).cache()
    rng = np.random.default_rng(1)
    x = NLPBackend._x0(problem, problem.start + np.zeros((problem.N + 1, 2)))
    x = x + rng.normal(scale=0.05, size=x.size)
    p = NLPBackend._params(problem)
    lam_f, lam_g = 1.0, rng.normal(size=comp.n_links + comp.n_pairs)
    for name, args in (("nlp_f", (x, p)), ("nlp_g", (x, p)), ("nlp_grad_f", (x, p)), ("nlp_jac_g", (x, p)),
                       ("nlp_grad", (x, p, lam_f, lam_g)), ("nlp_hess_l", (x, p, lam_f, lam_g))):
        a, b = ours[name](*args), theirs[name](*args)
        a, b = (a if isinstance(a, (list, tuple)) else [a]), (b if isinstance(b, (list, tuple)) else [b])
        assert len(a) == len(b), name
        for u, v in zip(a, b):
            u, v = _dense(u), _dense(v)
            assert u.shape == v.shape, name
            assert np.max(np.abs(u - v)) <= RTOL * max(1.0, float(np.max(np.abs(v)))), name


def test_ipopt_with_composed_derivatives_converges_where_plain_nlpsol_does():
    """IPOPT on a self-contact structure (the pair set of a cold g - h solve inside the exact range) from the same
    start - its state moved by 1e-3 link lengths - with the composed functions and with the ones nlpsol
    differentiates itself: both converge, to the same state within 1e-8 (IPOPT's tol = 1e-10 on the scaled KKT
    error; both runs evaluate the same derivatives up to round-off, so they end at the same KKT point)."""
    from eqopt.solvers.contact import solve_with_contact
    from eqopt.solvers.nlp import constraint_bounds
    backend = NLPBackend()
    problem = _problem(N=40, h=1.0)
    raw = solve_with_contact(backend, problem, SolveOptions())
    assert raw.warm.non_crossing and len(raw.contacts)
    pairs = tuple(map(tuple, raw.warm.contact_pairs))
    x0 = raw.nodes[1:-1].ravel() + 1e-3 * problem.l * np.random.default_rng(2).uniform(-1, 1, 2 * (problem.N - 1))
    states = []
    for use_composed in (True, False):
        comp = _build(problem.model, pairs, ())
        opts = _ipopt_options(SolveOptions())
        if use_composed:
            opts["cache"] = composed(base_parts(_build(problem.model, (), ()).nlp), comp.nlp, comp.n_links,
                                     comp.n_pairs)
        solver = ca.nlpsol("s", "ipopt", comp.nlp, opts)
        lbg, ubg = constraint_bounds(problem, comp)
        out = solver(x0=x0, p=NLPBackend._params(problem), lbg=lbg, ubg=ubg)
        assert solver.stats()["success"]
        states.append(np.asarray(out["x"]).ravel())
    assert np.max(np.abs(states[0] - states[1])) < 1e-8
