"""One step of a constrained gradient flow: a proximal energy minimisation with IPOPT.

For a conservative scene the step from ``x_k`` with step ``tau`` is (scaled units of
:class:`~eqopt.solvers.base.DiscreteProblem`, the NLP back-end's objective and rows, :mod:`.nlp`)::

    minimise    E(r) / l  +  |x - x_k|^2 / (2 tau)        x: the interior node coordinates
    subject to  the NLP's rows (links, the given self-contact pairs, obstacles, user rows)

the implicit Euler step of ``dx/dt = -grad (E / l)`` on the constraint manifold (Moreau-Yosida / minimising
movements).  With equal nodal masses ``rho l`` this is the overdamped bead motion in the mass metric (time
rescaled); for small ``tau`` the step follows the steepest-descent path of the energy out of a saddle, for
large ``tau`` it is the plain energy minimisation.  The compiled structure is the NLP back-end's (its
:func:`~.nlp._build`) plus two parameter blocks (``x_k``, ``1 / tau``), cached per structure like the NLP's,
so a flow with a fixed pair set compiles once.  The driver (which ``tau``, which pairs, when to stop) is
:mod:`eqopt.discovery.flow`.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..constraints.rows import UserBlock
from ..evidence import Evidence
from ..result import Status
from .base import DiscreteProblem, SolveOptions
from .ipopt import ipopt_status
from .nlp import NLPBackend, WARM_OPTIONS, _build, _ipopt_options, _normalise_pairs, constraint_bounds

__all__ = ["ProximalStep", "proximal_step", "PROXIMAL_CACHE_SIZE"]

#: compiled proximal structures kept (a flow uses one per pair set; a sweep's landings a handful)
PROXIMAL_CACHE_SIZE = 16

_CACHE: OrderedDict = OrderedDict()
_BACKEND = NLPBackend()   # its parameter vector, start point and unpacking (no solves, no cache of its own used)


@dataclass(frozen=True)
class ProximalStep:
    """The minimiser of one proximal step: nodes (scaled), the IPOPT multipliers (the NLP's order), the link
    tensions and contact forces (scaled, :meth:`NLPBackend._unpack`'s reading), IPOPT's status and iterations."""

    nodes: np.ndarray
    lam_g: np.ndarray
    tension: np.ndarray
    contacts: np.ndarray
    status: Status
    native: str
    iterations: int
    seconds: float


def _compiled(problem: DiscreteProblem, pairs: tuple, options: SolveOptions, candidates: tuple = ()):
    """(the NLP's compiled structure, the proximal IPOPT instance, its pair rows) for ``problem``'s structure
    with rows for at least ``pairs``: a cached structure whose pair rows hold ``pairs`` (the most recent), else a
    new one with rows for ``pairs`` and ``candidates`` (the rows not in ``pairs`` are switched off by their
    bounds, :func:`_pair_bounds`)."""
    import casadi as ca
    blocks = [UserBlock(r, problem.N, len(problem.points)) for r in problem.rows]
    rows = tuple((type(b.rows), tuple(b.a.tolist()), tuple(b.b.tolist())) for b in blocks)
    kinds = tuple(ob.kind for ob in problem.obstacles)
    points = tuple(type(p) for p in problem.points)
    base = (problem.model.structure_key(), kinds, rows, problem.ea is not None, points,
            float(options.tol), int(options.max_iter))
    want = set(pairs)
    for key in reversed(_CACHE):
        if key[0] == base and want <= key[2]:
            _CACHE.move_to_end(key)
            return _CACHE[key]
    rows_of = _normalise_pairs(sorted(want | set(candidates)))
    comp = _build(problem.model, rows_of, kinds, rows, problem.ea is not None, points)
    nlp = comp.nlp
    n_x = 2 * comp.n_inner
    xk = ca.SX.sym("xk", n_x)
    itau = ca.SX.sym("itau")
    X = nlp["x"][:n_x]
    prox = {"x": nlp["x"], "p": ca.vertcat(nlp["p"], xk, itau), "g": nlp["g"],
            "f": nlp["f"] + 0.5 * itau * ca.sumsqr(X - xk)}
    opts = _ipopt_options(options)
    opts.update({f"ipopt.{k}": v for k, v in WARM_OPTIONS.items()})
    solver = ca.nlpsol("eqopt_proximal", "ipopt", prox, opts)
    _CACHE[(base, rows_of, frozenset(rows_of))] = (comp, solver, rows_of)
    while len(_CACHE) > PROXIMAL_CACHE_SIZE:
        _CACHE.popitem(last=False)
    return comp, solver, rows_of


def _pair_bounds(lbg: np.ndarray, comp, rows_of: tuple, pairs: tuple) -> np.ndarray:
    """``lbg`` with the pair rows not in ``pairs`` switched off (lower bound -inf: the row is free, its
    multiplier zero, the problem the one with only ``pairs``' rows)."""
    if len(pairs) == len(rows_of):
        return lbg
    want = set(pairs)
    off = np.array([pr not in want for pr in rows_of], dtype=bool)
    lbg = lbg.copy()
    lbg[comp.n_links:comp.n_links + comp.n_pairs][off] = -np.inf
    return lbg


def proximal_step(problem: DiscreteProblem, nodes: np.ndarray, tau: float, pairs, options: SolveOptions,
                  lam_g: np.ndarray | None = None, candidates=()) -> ProximalStep:
    """The proximal step from ``nodes`` ((N+1, 2), scaled) with step ``tau`` (scaled time, see the module
    docstring), the self-contact ``pairs`` constrained; ``lam_g`` the previous step's multipliers (the previous
    step's ``lam_g``, used when its size matches) as the dual start.  ``candidates``: pairs a flow may constrain
    later; a structure compiled now gets rows for them too, switched off, so that a later pair set inside them
    needs no new compilation (~75 ms at N = 100).  Conservative scenes only (:meth:`NLPBackend.applicable`)."""
    why = _BACKEND.applicable(problem)
    if why:
        raise ValueError(f"a proximal energy step needs an energy: {why}")
    if not tau > 0.0:
        raise ValueError(f"tau must be positive, got {tau!r}")
    pairs = _normalise_pairs(sorted(pairs) if isinstance(pairs, (set, frozenset)) else pairs)
    t0 = time.perf_counter()
    comp, solver, rows_of = _compiled(problem, pairs, options, _normalise_pairs(sorted(candidates)))
    nodes = np.asarray(nodes, dtype=float)
    x0 = _BACKEND._x0(problem, nodes)
    p = np.concatenate([_BACKEND._params(problem), nodes[1:-1].ravel(), [1.0 / tau]])
    lbg, ubg = constraint_bounds(problem, comp)
    lbg = _pair_bounds(lbg, comp, rows_of, pairs)
    n_g = lbg.size
    args = {"x0": x0, "p": p, "lbg": lbg, "ubg": ubg, "lam_x0": np.zeros_like(x0),
            "lam_g0": lam_g if lam_g is not None and np.size(lam_g) == n_g else np.zeros(n_g)}
    if comp.elastic:
        args["lbx"] = np.concatenate([np.full(2 * (comp.n_inner + comp.n_points), -np.inf), np.zeros(comp.n_links)])
    try:
        out = solver(**args)
        st = solver.stats()
        native, iters = str(st.get("return_status", "unknown")), int(st.get("iter_count", 0))
    except RuntimeError as exc:   # CasADi raises on evaluation errors (NaN in a function)
        return ProximalStep(nodes, np.zeros(n_g), np.zeros(problem.N), np.zeros((0, 3)), Status.NUMERICAL_ERROR,
                            f"CasADi/IPOPT raised: {exc}", 0, time.perf_counter() - t0)
    raw = _BACKEND._unpack(problem, comp, rows_of, out, native, iters, 0.0, 0.0, Evidence())
    return ProximalStep(raw.nodes, np.asarray(out["lam_g"], dtype=float).ravel(), raw.tension, raw.contacts,
                        ipopt_status(native), native, iters, time.perf_counter() - t0)

