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
from dataclasses import dataclass

import numpy as np

from ..cache import BoundedCache
from ..evidence import Evidence
from ..result import Status
from .base import DiscreteProblem, SolveOptions
from .ipopt import ipopt_status
from .nlp import (NLPBackend, WARM_OPTIONS, _build, _ipopt_options, _normalise_pairs, constraint_bounds,
                  structure_key)

__all__ = ["ProximalStep", "proximal_step", "PROXIMAL_CACHE_SIZE"]

#: compiled proximal structures kept (a flow uses one per pair set; a sweep's landings a handful)
PROXIMAL_CACHE_SIZE = 16

_CACHE = BoundedCache(PROXIMAL_CACHE_SIZE, "proximal: compiled steps")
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


def extended_instance(problem: DiscreteProblem, pairs: tuple, options: SolveOptions, name: str, extend,
                      cache: BoundedCache):
    """(the NLP's compiled structure for ``problem``'s structure and ``pairs``, a warm IPOPT instance of that NLP
    extended by ``extend(casadi, nlp, n_x)`` -> nlp dict), kept in ``cache`` (per structure, tolerance and
    iteration limit).  The proximal step's and :mod:`.restrained`'s instances."""
    base, (kinds, rows, points) = structure_key(problem, pairs)
    key = base + (float(options.tol), int(options.max_iter))

    def build():
        import casadi as ca
        comp = _build(problem.model, pairs, kinds, rows, problem.ea is not None, points)
        opts = _ipopt_options(options)
        opts.update({f"ipopt.{k}": v for k, v in WARM_OPTIONS.items()})
        return comp, ca.nlpsol(name, "ipopt", extend(ca, comp.nlp, 2 * comp.n_inner), opts)
    return cache.get_or_build(key, build)


def run_instance(solver, args: dict):
    """(IPOPT's output, its return status, iterations) of one call, or (None, why, 0) when CasADi raised (an
    evaluation error: NaN in a function)."""
    try:
        out = solver(**args)
    except RuntimeError as exc:
        return None, f"CasADi/IPOPT raised: {exc}", 0
    st = solver.stats()
    return out, str(st.get("return_status", "unknown")), int(st.get("iter_count", 0))


def _proximal(ca, nlp, n_x):
    xk = ca.SX.sym("xk", n_x)
    itau = ca.SX.sym("itau")
    return {"x": nlp["x"], "p": ca.vertcat(nlp["p"], xk, itau), "g": nlp["g"],
            "f": nlp["f"] + 0.5 * itau * ca.sumsqr(nlp["x"][:n_x] - xk)}


def _compiled(problem: DiscreteProblem, pairs: tuple, options: SolveOptions):
    """(the NLP's compiled structure, the proximal IPOPT instance) for ``problem``'s structure and ``pairs``."""
    return extended_instance(problem, pairs, options, "eqopt_proximal", _proximal, _CACHE)


def proximal_step(problem: DiscreteProblem, nodes: np.ndarray, tau: float, pairs, options: SolveOptions,
                  lam_g: np.ndarray | None = None) -> ProximalStep:
    """The proximal step from ``nodes`` ((N+1, 2), scaled) with step ``tau`` (scaled time, see the module
    docstring), the self-contact ``pairs`` constrained; ``lam_g`` the previous step's multipliers (same pairs)
    as the dual start.  Conservative scenes only (:meth:`NLPBackend.applicable`)."""
    why = _BACKEND.applicable(problem)
    if why:
        raise ValueError(f"a proximal energy step needs an energy: {why}")
    if not tau > 0.0:
        raise ValueError(f"tau must be positive, got {tau!r}")
    pairs = _normalise_pairs(sorted(pairs) if isinstance(pairs, (set, frozenset)) else pairs)
    t0 = time.perf_counter()
    comp, solver = _compiled(problem, pairs, options)
    nodes = np.asarray(nodes, dtype=float)
    x0 = _BACKEND._x0(problem, nodes)
    p = np.concatenate([_BACKEND._params(problem), nodes[1:-1].ravel(), [1.0 / tau]])
    lbg, ubg = constraint_bounds(problem, comp)
    n_g = lbg.size
    args = {"x0": x0, "p": p, "lbg": lbg, "ubg": ubg, "lam_x0": np.zeros_like(x0),
            "lam_g0": lam_g if lam_g is not None and np.size(lam_g) == n_g else np.zeros(n_g)}
    if comp.elastic:
        args["lbx"] = np.concatenate([np.full(2 * (comp.n_inner + comp.n_points), -np.inf), np.zeros(comp.n_links)])
    out, native, iters = run_instance(solver, args)
    if out is None:
        return ProximalStep(nodes, np.zeros(n_g), np.zeros(problem.N), np.zeros((0, 3)), Status.NUMERICAL_ERROR,
                            native, 0, time.perf_counter() - t0)
    raw = _BACKEND._unpack(problem, comp, pairs, out, native, iters, 0.0, 0.0, Evidence())
    return ProximalStep(raw.nodes, np.asarray(out["lam_g"], dtype=float).ravel(), raw.tension, raw.contacts,
                        ipopt_status(native), native, iters, time.perf_counter() - t0)

