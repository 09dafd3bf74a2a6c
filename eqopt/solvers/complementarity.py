"""The IPOPT complementarity least-squares fallback of the equations back-end (CasADi).

minimise ``|F + G^T lambda|^2 / l^2`` subject to ``g >= 0, lambda >= 0`` and the
relaxed complementarity ``lambda_k g_k / l <= eps``
(:data:`~eqopt.tolerances.EQUATIONS_COMPLEMENTARITY_RELAX`), with the rows
``g_k`` and their forces ``lambda_k grad g_k`` from the constraint model
(:meth:`eqopt.constraints.ConstraintSet.casadi_rows`).  The objective vanishes
exactly at the equilibria, so a zero optimum is one and a positive one is the
*best force residual reachable with T >= 0* - the evidence for
:attr:`~eqopt.result.Status.NO_EQUILIBRIUM`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from . import settings as cfg
from ..constraints import ConstraintSet
from ..result import Status
from .base import DiscreteProblem, SolveOptions
from .ipopt import ipopt_status, quiet_options

__all__ = ["complementarity_nlp", "LSQOutcome"]


def _lsq_forces(problem, cons, r, lam):
    """g (M,) and the interior force residual ``F + sum_k lam_k grad g_k`` (N+1, 2) of the IPOPT objective."""
    F = problem.model.forces(r) + cons.multiplier_forces(r, lam)
    F[0] = F[-1] = 0.0
    return cons.values(r), F


@dataclass
class LSQOutcome:
    nodes: np.ndarray
    lam: np.ndarray
    objective: float
    force_residual: float        # max nodal imbalance / nodal load scale
    complementarity: float
    native_status: str
    status: Status
    iterations: int
    solve_time: float


def complementarity_nlp(problem: DiscreteProblem, cons: ConstraintSet, r0: np.ndarray, lam0: np.ndarray,
                        options: SolveOptions) -> LSQOutcome:
    """min |F + G^T lam|^2 / l^2  s.t.  g >= 0, lam >= 0, lam_k g_k / l <= eps  (IPOPT via CasADi).

    Zero optimum <=> equilibrium; otherwise the optimum is the best force residual
    reachable with T >= 0 (a local minimum: evidence, not a proof).
    """
    import casadi as ca
    N, l = problem.N, problem.l
    n_int = N - 1
    M = cons.size
    z = ca.SX.sym("z", 2 * n_int)
    lam = ca.SX.sym("lam", M)
    X = ca.vertcat(ca.DM(problem.start).T, ca.reshape(z, 2, n_int).T, ca.DM(problem.end).T)
    Fx, Fy = problem.model.casadi_forces(X)
    gexpr, Ax, Ay = cons.casadi_rows(X, lam)
    Fx = Fx + ca.vertcat(*Ax)
    Fy = Fy + ca.vertcat(*Ay)
    gvec = ca.vertcat(*gexpr)
    Rx = Fx[1:N]
    Ry = Fy[1:N]
    obj = (ca.sumsqr(Rx) + ca.sumsqr(Ry)) / (l * l)
    # relaxed complementarity lam_k g_k / l <= eps (both factors are >= 0 by the bounds)
    comp = lam * gvec / l
    nlp = {"x": ca.vertcat(z, lam), "f": obj, "g": ca.vertcat(gvec, comp)}
    opts = {"ipopt.tol": float(options.tol) * 1e-3, "ipopt.max_iter": int(min(options.max_iter, 1000)),
            "ipopt.max_wall_time": float(cfg.EQUATIONS.ipopt_wall_time),
            **quiet_options(options.verbose), "ipopt.mu_strategy": "adaptive"}
    t0 = time.perf_counter()
    solver = ca.nlpsol("eq_lsq", "ipopt", nlp, opts)
    x0 = np.concatenate([np.asarray(r0)[1:-1].ravel(), np.maximum(lam0, 0.0)])
    lbx = np.concatenate([np.full(2 * n_int, -np.inf), np.zeros(M)])
    ubg = np.concatenate([np.full(M, np.inf), np.full(M, cfg.EQUATIONS.complementarity_relax)])
    lbg = np.concatenate([np.zeros(M), np.full(M, -np.inf)])
    sol = solver(x0=x0, lbx=lbx, ubx=np.inf, lbg=lbg, ubg=ubg)
    elapsed = time.perf_counter() - t0
    st = solver.stats()
    native = str(st.get("return_status", "unknown"))
    xs = np.asarray(sol["x"]).ravel()
    r = np.array(r0, dtype=float)
    r[1:-1] = xs[:2 * n_int].reshape(-1, 2)
    lam_s = np.maximum(xs[2 * n_int:], 0.0)
    g, Rf = _lsq_forces(problem, cons, r, lam_s)
    fres = float(np.max(np.hypot(Rf[:, 0], Rf[:, 1]))) / l
    compl = float(np.max(lam_s * np.maximum(g, 0.0))) / l if M else 0.0
    return LSQOutcome(r, lam_s, float(sol["f"]), fres, compl, native, ipopt_status(native),
                      int(st.get("iter_count", 0)), elapsed)
