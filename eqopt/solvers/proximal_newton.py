"""The proximal energy step by Newton on its active set, without a compiled IPOPT structure per pair set.

The step of :mod:`.proximal` (scaled units, ``x_k`` the last shape, ``tau`` the step)::

    minimise  E(r) / l + |x - x_k|^2 / (2 tau)   subject to the links, the given self-contact pairs, obstacles

has the stationarity conditions of an equilibrium under the load plus the pull ``-(l / tau) (r - r_k)`` on every
interior node.  :func:`newton_proximal_step` solves them with the equations back-end's Newton core
(:func:`~.newton_solves.active_set_solve`: the links and the touching rows active, negative forces released,
penetrated rows added, the banded or sparse LU of :class:`~.newton.system.ActiveSystem`) on the problem whose
load model is wrapped by :class:`ProximalModel`.  No code is generated and nothing is compiled, so a new pair
set costs nothing.

Newton finds a stationary point, IPOPT a minimiser.  The step is accepted only when Newton and its active-set
loop converged, the proximal objective did not rise from ``x_k``, and the Hessian of the Lagrangian has an even
number of negative eigenvalues on the tangent space of the active rows (the sign of the KKT matrix's
determinant, :func:`_reduced_hessian_positive`).  Otherwise (past ``tau ~ 1 / |negative eigenvalue|`` the
problem is not convex and the stationary point near ``x_k`` can be a saddle) it returns no step and the
reason (:class:`Refusal`), and the caller takes IPOPT's step (:func:`.proximal.proximal_step`).  Inextensible
strings without free points or user rows only (the rest: IPOPT).
"""

from __future__ import annotations

import time
from dataclasses import replace
from enum import Enum

import numpy as np

from ..constraints import ConstraintSet
from ..result import Status
from . import settings as cfg
from .base import DiscreteProblem
from .newton import EQUATIONS, active_set_loop
from .newton.active_set import rows_state
from .newton.linalg import lu_determinant_sign
from .newton.system import ActiveSystem
from .newton_solves import least_squares_multipliers
from .proximal import ProximalStep

__all__ = ["ProximalModel", "newton_proximal_step", "applicable", "Refusal"]


class Refusal(Enum):
    """Why Newton's answer is not the proximal step (the caller takes IPOPT's)."""

    #: the problem is not one Newton's step covers (elastic links, free points, user rows)
    NOT_APPLICABLE = "not applicable"
    #: Newton or its active-set loop did not converge (the costly refusal: a whole failed solve)
    NOT_CONVERGED = "not converged"
    #: the proximal objective rose (x_k infeasible - a shape pushed along a mode - or a stationary point uphill)
    NOT_A_DESCENT = "not a descent"
    #: the reduced Hessian's parity says the stationary point is not a minimiser
    NOT_A_MINIMISER = "not a minimiser"


#: active-set rounds of one Newton step (a step from the last one's active set needs 1, a contact made or
#: released 2 - 3; a step whose active set keeps changing is IPOPT's)
NEWTON_ROUNDS = 6
#: Newton iterations per round, and the stagnation window (a step from the last one converges in 3 - 16; a
#: degenerate start - a folded link of zero length, a curl pressed on a support - stagnates, and each failed
#: iteration costs what a converged step does)
NEWTON_MAX_ITER = 20
NEWTON_STAGNATION = 8
#: node steps capped at this many link lengths (the equations back-end's 1 link would take 2 - 6 capped
#: iterations for a step the flow makes 2 - 6 links long; the proximal term keeps the problem convex along
#: the flow's steps, and the line search guards the rest)
NEWTON_MAX_STEP = 4.0
#: the equations back-end's Newton settings (sign tests, drop rule, tolerance) with the above
_OPTIONS = replace(EQUATIONS, max_rounds=NEWTON_ROUNDS, max_iter=NEWTON_MAX_ITER, stagnation=NEWTON_STAGNATION,
                   max_step=NEWTON_MAX_STEP)
#: the proximal objective may rise by this much (relative to |E| / l) and the step still count as a descent
#: (the objective is a sum of N terms of O(1): round-off ~1e-15 N; Newton's residual 1e-11 moves it by less)
DESCENT_RTOL = 1e-10


class ProximalModel:
    """The load model ``base`` plus the proximal pull ``-k (r - r_k)`` on every node, ``k = l / tau`` (scaled
    nodal loads per scaled length: the gradient of ``l |x - x_k|^2 / (2 tau)``).  The supports' rows are
    dropped by the Newton system; everything else is ``base``'s."""

    def __init__(self, base, xk: np.ndarray, k: float):
        self.base, self.xk, self.k = base, np.asarray(xk, dtype=float), float(k)
        n = 2 * self.xk.shape[0]
        self._diag = np.arange(n)

    def __getattr__(self, name):   # nodal_weight, nodal_scale, segments, ...: the load's own
        return getattr(self.base, name)

    @property
    def has_live_terms(self) -> bool:
        return True

    def forces(self, nodes: np.ndarray) -> np.ndarray:
        return self.base.forces(nodes) - self.k * (np.asarray(nodes, dtype=float) - self.xk)

    def force_jacobian_entries(self, nodes: np.ndarray):
        r, c, v = self.base.force_jacobian_entries(nodes)
        d = self._diag
        return np.concatenate([r, d]), np.concatenate([c, d]), np.concatenate([v, np.full(d.size, -self.k)])

    def energy(self, nodes: np.ndarray) -> float:
        dx = np.asarray(nodes, dtype=float) - self.xk
        return float(self.base.energy(nodes)) + 0.5 * self.k * float(np.sum(dx * dx))


def _nodal(problem: DiscreteProblem) -> float:
    """The nodal load scale of the sign tests (the equations back-end's: the largest interior nodal weight or
    the load's own scale)."""
    w = problem.model.nodal_weight()[1:-1]
    return max(float(np.max(w, initial=0.0)), problem.model.nodal_scale, 1e-300)


def applicable(problem: DiscreteProblem) -> bool:
    """Newton's step covers ``problem``: inextensible links, no free points, no user rows."""
    return problem.ea is None and not problem.points and not problem.rows


def newton_proximal_step(problem: DiscreteProblem, nodes: np.ndarray, tau: float, pairs,
                         start: ProximalStep | None = None) -> tuple[ProximalStep | None, Refusal | None]:
    """(the proximal step from ``nodes`` ((N+1, 2), scaled) by Newton (module docstring), None) or, when
    Newton's answer is not the step's minimiser, (None, why) (the caller then takes IPOPT's).  ``start``: the
    previous step (its tensions and contact forces start the multipliers)."""
    if not applicable(problem):
        return None, Refusal.NOT_APPLICABLE
    t0 = time.perf_counter()
    xk = np.asarray(nodes, dtype=float)
    arr = np.array(sorted(pairs), dtype=int).reshape(-1, 2)
    cons = ConstraintSet.build(problem, arr)
    prox = replace(problem, model=ProximalModel(problem.model, xk, problem.l / tau))
    # the rows touching at x_k start active (links too: a folded link of zero length, the top of a double
    # strand, is slack), with the previous step's multipliers where there is one (only touching rows: IPOPT's
    # multipliers of a row at a distance are small but not zero, and Newton would pull that pair shut)
    active0, lam0 = cons.values(xk) <= cfg.EQUATIONS.start_contact_margin * problem.l, None
    if start is not None and start.tension.shape == (problem.N,):
        c = np.asarray(start.contacts, dtype=float).reshape(-1, 3)
        lam0 = np.where(active0, rows_state(cons, start.tension, None, c[:, :2].astype(int), c[:, 2])[1], 0.0)
    if lam0 is None:
        lam0 = least_squares_multipliers(prox, cons, xk, active0)
    out = active_set_loop(prox, cons, xk, lam0, active0, _OPTIONS, multiplier_scale=_nodal(problem))
    if not out.converged:
        return None, Refusal.NOT_CONVERGED
    x = out.nodes[:problem.N + 1]
    phi0, phi = problem.model.energy(xk), prox.model.energy(x)
    if phi > phi0 + DESCENT_RTOL * max(abs(phi0), 1.0):
        return None, Refusal.NOT_A_DESCENT
    if not _reduced_hessian_positive(prox, cons, out):
        return None, Refusal.NOT_A_MINIMISER
    N = problem.N
    act, lam = out.active, out.lam
    tension = np.where(act[:N], lam[:N], 0.0)
    rows = cons.pair_start + np.flatnonzero(act[cons.pair_start:cons.pair_stop])
    contacts = np.column_stack([cons.a[rows], cons.b[rows], lam[rows]]).astype(float).reshape(-1, 3)
    return ProximalStep(x, np.zeros(0), tension, contacts, Status.SOLVED,
                        f"newton: {out.message} ({out.rounds} active-set round(s))", out.iterations,
                        time.perf_counter() - t0), None


def _reduced_hessian_positive(prox: DiscreteProblem, cons: ConstraintSet, out) -> bool:
    """Whether the Hessian ``H`` of the proximal Lagrangian has an even number of negative eigenvalues on the
    tangent space of the active rows (none, for a minimiser).

    At a converged state the Newton matrix is ``J = [[-H, B S], [B^T, 0]]`` (``B`` the m active rows'
    gradients, full rank; ``S`` a sign per row: a link's multiplier pulls against its row's gradient, a
    contact's pushes along it, and the scalings agree where the row holds).  With the multipliers of the
    first kind negated, ``J' = [[-H, B], [B^T, 0]]`` is symmetric and ``inertia(J') = inertia(-Z^T H Z) +
    (m, m, 0)``: ``Z^T H Z`` positive definite gives ``nx`` negative eigenvalues, ``sign det J' = (-1)^nx``.
    ``det J`` comes from one sparse LU (SuperLU: no dense LAPACK, whose threads cost 100x their work on a
    loaded machine).  A parity test: a stationary point with one descent direction - the saddle next to a
    saddle's escape, the typical wrong answer - fails it; one with two would not, and the flow's move control
    (a step moving more than MAX_MOVE is redone) is the guard there."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    sysm = ActiveSystem(prox, cons, out.active)
    z = sysm.pack(out.nodes, out.lam[sysm.rows])
    r, c, v = sysm.jacobian(z)
    nx, n = sysm.nx, sysm.size
    J = sp.csc_matrix((v, (r, c)), shape=(n, n))
    # per multiplier column: does its force column point along its row's gradient (S = +1) or against it
    lower = J[nx:, :nx]
    upper_t = J[:nx, nx:].T
    flips = int(np.count_nonzero(np.asarray(lower.multiply(upper_t).sum(axis=1)).ravel() < 0.0))
    try:
        lu = spla.splu(J)
    except RuntimeError:   # exactly singular: not a strict minimiser
        return False
    d = lu.U.diagonal()
    if not np.all(np.isfinite(d)) or np.any(d == 0.0):
        return False
    # sign det J' = sign det J (-1)^flips must be (-1)^nx
    return lu_determinant_sign(lu) * (-1) ** flips == (-1) ** nx
