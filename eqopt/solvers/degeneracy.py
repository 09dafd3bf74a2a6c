"""Degeneracy of an equilibrium of the equations back-end: zero-tension links and the null space of its
active-set Jacobian (a continuum of equilibria, e.g. gravity against bridge load)."""

from __future__ import annotations

import numpy as np

from .. import tolerances as tol
from ..evidence import Degeneracy
from .newton import kkt_system
from .newton.linalg import smallest_singular_values

__all__ = ["degeneracy", "null_space_dimension"]


def null_space_dimension(problem, cons, r, lam, active, k: int = 4):
    """Dimension of the null space of the active-set Jacobian, and its smallest singular values.

    The Jacobian is the Newton matrix of the shared core
    (:func:`eqopt.solvers.newton.kkt_system`).  No dense SVD: the ``k`` smallest singular
    values come from block inverse iteration with one sparse LU
    (:func:`~eqopt.solvers.newton.linalg.smallest_singular_values`, O(N) for the banded
    matrix); those below :data:`~eqopt.tolerances.DEGENERACY_SVD_RTOL` of the largest count.
    A family of dimension >= ``k`` is reported as ``k`` (a lower bound).
    """
    _, J, _, _ = kkt_system(problem, cons, r, lam, active)
    s, smax = smallest_singular_values(J, k)
    if smax == 0.0:
        return int(s.size), [float(v) for v in s]
    small = s[s < tol.DEGENERACY_SVD_RTOL * smax]
    return int(small.size), [float(v) for v in s]


def degeneracy(problem, cons, out) -> Degeneracy:
    """Zero-tension links and the null-space dimension of the active-set Jacobian."""
    N = problem.N
    nodal = float(np.max(problem.model.nodal_weight())) or problem.l
    T = out.lam[:N]
    zero = np.flatnonzero(out.active[:N] & (np.abs(T) <= tol.ZERO_TENSION_NODAL * nodal))
    dim, sv = null_space_dimension(problem, cons, out.nodes, out.lam, out.active)
    # links at zero tension may also fold (become slack): the family with those links free
    free_dim = None
    if zero.size:
        act2 = out.active.copy()
        act2[zero] = False
        free_dim, _ = null_space_dimension(problem, cons, out.nodes, out.lam, act2)
    # the tangent dimension of the family with every active link kept taut; if that is zero but
    # zero-tension links can fold (released: length free, T = 0) without breaking equilibrium,
    # the released system's null space (an upper bound: folding is one-sided) is reported instead
    # A family needs links that carry no tension: with every link tensioned the small singular values
    # of a near-taut string (sigma ~ 2e-8 at L/chord = 1 + 1e-6, 6e-10 at 1 + 1e-7, N = 100, against a
    # largest of ~10) measure its stiff ill-conditioning (the slack shared by N links), not a null
    # space; the dimension is still reported in ``null_space_dimension`` as evidence.
    family = (dim or 0) if zero.size else 0
    if family == 0 and free_dim:
        family = free_dim
    return Degeneracy(tuple(int(j) for j in zero), dim, tuple(sv), free_dim, int(family))
