"""The energy minimised with one linear coordinate of the shape held: a reaction-coordinate scan's step.

For a conservative scene (scaled units of :class:`~eqopt.solvers.base.DiscreteProblem`, the NLP back-end's
objective and rows, :mod:`.nlp`)::

    minimise    E(r) / l                           x: the interior node coordinates
    subject to  the NLP's rows (links, the given self-contact pairs, obstacles, user rows)
                a . x = c                          (one more row: the coordinate along ``a`` held at ``c``)

With ``a = x_B - x_A`` of two neighbouring minima and ``c`` stepped from ``a . x_A`` to ``a . x_B``, the
minimisers form a path from A to B over the ridge between them (where they move continuously), and the largest
energy on it bounds the least energy barrier from above; where each is the hyperplane's global minimum it is the
barrier (every path from A to B crosses every hyperplane).  :mod:`eqopt.discovery.interlock` scans the
interlock of a shift family with it.  The compiled structure is the NLP back-end's (its :func:`~.nlp._build`)
plus the row and two parameter blocks (``a``, ``c``), cached per structure like :mod:`.proximal`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cache import BoundedCache
from ..result import Status
from .base import DiscreteProblem, SolveOptions
from .ipopt import ipopt_status
from .nlp import NLPBackend, _normalise_pairs, constraint_bounds
from .proximal import extended_instance, run_instance

__all__ = ["Restrained", "restrained_minimum", "RESTRAINED_CACHE_SIZE"]

#: compiled restrained structures kept (a scan uses one pair set)
RESTRAINED_CACHE_SIZE = 8

_CACHE = BoundedCache(RESTRAINED_CACHE_SIZE, "restrained: compiled minimisations")
_BACKEND = NLPBackend()   # its parameter vector, start point and unpacking (no solves, no cache of its own used)


@dataclass(frozen=True)
class Restrained:
    """The restrained minimiser: nodes (scaled), its energy (physical units, as :attr:`Equilibrium.energy`),
    the IPOPT multipliers (the NLP's order, the held row last; for the next step's dual start), IPOPT's status."""

    nodes: np.ndarray
    energy: float
    lam_g: np.ndarray
    status: Status
    native: str
    iterations: int


def _held(ca, nlp, n_x):
    a = ca.SX.sym("a", n_x)
    c = ca.SX.sym("c")
    return {"x": nlp["x"], "p": ca.vertcat(nlp["p"], a, c), "f": nlp["f"],
            "g": ca.vertcat(nlp["g"], ca.dot(a, nlp["x"][:n_x]) - c)}


def restrained_minimum(problem: DiscreteProblem, nodes: np.ndarray, pairs, direction: np.ndarray, value: float,
                       options: SolveOptions, lam_g: np.ndarray | None = None) -> Restrained:
    """The energy's minimum from ``nodes`` ((N+1, 2), scaled) with the self-contact ``pairs`` constrained and
    ``direction . nodes = value`` held (``direction`` (N+1, 2), scaled; its support rows are ignored: the
    supports do not move); ``lam_g`` the previous minimiser's multipliers (same pairs) as the dual start.
    Conservative scenes without elastic links or free points only."""
    why = _BACKEND.applicable(problem)
    if why:
        raise ValueError(f"a restrained energy minimum needs an energy: {why}")
    if problem.ea is not None or problem.points:
        raise ValueError("restrained_minimum: elastic links and free points are not supported")
    direction = np.asarray(direction, dtype=float)
    if direction.shape != (problem.N + 1, 2) or not np.all(np.isfinite(direction)) \
            or not np.any(direction[1:-1]):
        raise ValueError(f"direction must be a finite, non-zero ({problem.N + 1}, 2) array, got shape "
                         f"{direction.shape}")
    pairs = _normalise_pairs(sorted(pairs) if isinstance(pairs, (set, frozenset)) else pairs)
    comp, solver = extended_instance(problem, pairs, options, "eqopt_restrained", _held, _CACHE)
    nodes = np.asarray(nodes, dtype=float)
    x0 = _BACKEND._x0(problem, nodes)
    p = np.concatenate([_BACKEND._params(problem), direction[1:-1].ravel(), [float(value)]])
    lbg, ubg = constraint_bounds(problem, comp)
    lbg, ubg = np.append(lbg, 0.0), np.append(ubg, 0.0)
    n_g = lbg.size
    args = {"x0": x0, "p": p, "lbg": lbg, "ubg": ubg, "lam_x0": np.zeros_like(x0),
            "lam_g0": lam_g if lam_g is not None and np.size(lam_g) == n_g else np.zeros(n_g)}
    out, native, iters = run_instance(solver, args)
    if out is None:
        return Restrained(nodes, float("nan"), np.zeros(n_g), Status.NUMERICAL_ERROR, native, 0)
    x = np.asarray(out["x"], dtype=float).ravel()[:2 * comp.n_inner]
    X = np.vstack([problem.start, x.reshape(-1, 2), problem.end])
    energy = float(problem.model.energy(X)) * problem.tension_unit * problem.length_unit
    return Restrained(X, energy, np.asarray(out["lam_g"], dtype=float).ravel(), ipopt_status(native), native, iters)
