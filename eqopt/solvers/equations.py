"""Equilibrium equations with tension >= 0 complementarity, for ANY load.

Bridge and Newtonian-wind loads have no potential, so there is no energy to
minimise: this back-end solves the discrete equilibrium conditions directly.
Every unilateral constraint is written as ``g_k(r) >= 0`` with a multiplier
``lambda_k >= 0`` whose force on the nodes is ``lambda_k grad g_k``:

==============  ====================================  ========================
constraint      g_k(r) >= 0                           lambda_k is
==============  ====================================  ========================
link j          (l^2 - |d_j|^2) / (2 l)               the tension T_j
half-plane      n . (r_i - p)                         the contact pressure
disk            (|r_i - c|^2 - R^2) / (2 R)           the contact force
self-contact    (|r_i - r_j|^2 - D^2) / (2 D)         the contact force
==============  ====================================  ========================

and the interior nodes must balance ``F(r) + sum_k lambda_k grad g_k(r) = 0``
with ``g_k lambda_k = 0``.

Algorithm
---------
1. **Active-set Newton** (:func:`active_set_solve`): on the current active set
   (taut links, touching nodes) solve the square system
   ``F + G_A^T lambda_A = 0, g_A = 0`` by damped Newton - the shared core
   :func:`eqopt.solvers.newton.solve_constraints` (banded LU along the string,
   sparse LU with contact pairs, regularised least squares on singular
   systems; exact load Jacobian :meth:`~eqopt.discrete.LoadModel.force_jacobian`),
   then drop constraints whose multiplier is negative (links that would need
   compression) and add violated ones (links that would stretch, nodes below
   the ground); repeat.  Starts: the warm start, the SOCP solution of the
   dead-load part of the scene, and sagging/arching circular arcs
   (:func:`~eqopt.solvers.base.initial_guess`), ordered by the sign of the
   load at the boundary slope.
2. **IPOPT fallback** (:func:`complementarity_nlp`, CasADi): minimise
   ``|F + G^T lambda|^2 / l^2`` subject to ``g >= 0, lambda >= 0`` and the
   relaxed complementarity ``lambda_k g_k / l <= eps``
   (:data:`~eqopt.tolerances.EQUATIONS_COMPLEMENTARITY_RELAX`).  The
   objective vanishes exactly at the equilibria, so a zero optimum is one
   (then polished by step 1 on its active set) and a positive one is the
   *best force residual reachable with T >= 0* - the evidence for
   :attr:`~eqopt.result.Status.NO_EQUILIBRIUM`.

Non-existence and degeneracy
----------------------------
When no start gives an equilibrium and the least-squares optimum stays above
:data:`~eqopt.tolerances.NO_EQUILIBRIUM_FORCE_RTOL`, the answer is
NO_EQUILIBRIUM with ``evidence`` holding the best residual and the links that
would need compression (negative tensions of the sign-free equations, all
links taut).  A compressive state is never returned as SOLVED.  After a
successful solve the null space of the active-set Jacobian is measured: a
non-trivial null space (or zero-tension links that may fold, for gravity
against bridge load) is reported as ``evidence["degenerate"] = True`` with
the family dimension, so the regime is DEGENERATE.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from .. import tolerances as tol
from ..result import Status
from ..scene import HalfPlane
from .base import DiscreteProblem, RawSolution, SolveOptions, initial_guess
from .ipopt import STATUS_MAP, ipopt_status, quiet_options  # noqa: F401 - STATUS_MAP re-exported
from .newton import (DISK, HALFPLANE, LINK, PAIR, ConstraintSet, _grad_matrix,  # noqa: F401 - re-exported
                     _hess_matrix, kkt_system, solve_constraints)

__all__ = ["EquationsBackend", "STATUS_MAP", "ConstraintSet", "active_set_solve", "complementarity_nlp",
           "kkt_system", "null_space_dimension"]

@dataclass
class NewtonOutcome:
    nodes: np.ndarray
    lam: np.ndarray
    active: np.ndarray
    converged: bool
    iterations: int
    rounds: int
    residual: float
    message: str = ""


def least_squares_multipliers(problem, cons, r, active) -> np.ndarray:
    """Multipliers minimising the force imbalance at fixed nodes (for a start)."""
    N = problem.N
    g, nA, vA, nB, vB, hess = cons.values_and_gradients(r)
    rows = np.flatnonzero(active)
    G = _grad_matrix(N, rows, nA, vA, nB, vB)
    F = problem.model.forces(r)[1:-1].ravel()
    lam = np.zeros(cons.size)
    if rows.size:
        sol = spla.lsqr(G.T, -F, atol=1e-14, btol=1e-14, iter_lim=20 * (rows.size + 10))[0]
        lam[rows] = sol
    return lam


def active_set_solve(problem: DiscreteProblem, cons: ConstraintSet, r0: np.ndarray, lam0: np.ndarray | None = None,
                     active0: np.ndarray | None = None, *, sign_free: bool = False,
                     max_rounds: int = tol.EQUATIONS_MAX_ROUNDS,
                     max_iter: int = tol.EQUATIONS_NEWTON_MAX_ITER,
                     tol_newton: float = tol.EQUATIONS_NEWTON_TOL) -> NewtonOutcome:
    """Newton on the active set with active-set updates (see module docstring).

    Each active set is solved by the shared core
    :func:`eqopt.solvers.newton.solve_constraints` (node steps capped at
    :data:`~eqopt.tolerances.EQUATIONS_MAX_STEP_LINKS` link lengths, no
    roundoff floor: ``tol_newton`` is the threshold).

    ``sign_free=True`` keeps every link taut and never drops a constraint
    (multipliers of either sign): the "where would compression be needed"
    solve used as evidence for NO_EQUILIBRIUM.
    """
    r = np.array(r0, dtype=float)
    M = cons.size
    if active0 is None:
        g0 = cons.values_and_gradients(r)[0]
        # obstacle / contact rows touching (to the accuracy of an interior-point start) start active
        active = (cons.kind == LINK) | (g0 <= tol.EQUATIONS_START_CONTACT_MARGIN * problem.l)
    else:
        active = np.array(active0, dtype=bool)
    if sign_free:
        active = active | (cons.kind == LINK)
    lam = least_squares_multipliers(problem, cons, r, active) if lam0 is None else np.array(lam0, dtype=float)
    lam[~active] = 0.0
    total_it = 0
    nodal = float(np.max(problem.model.nodal_weight()[1:-1])) if problem.N > 1 else problem.l
    nodal = max(nodal, problem.l * float(np.max(np.abs([problem.model.load_p, problem.model.load_w,
                                                        problem.model.load_h]))), 1e-300)
    seen = set()
    for rnd in range(1, max_rounds + 1):
        r, lam, run = solve_constraints(problem, cons, r, lam, active, tol=tol_newton, max_iter=max_iter,
                                        max_step=tol.EQUATIONS_MAX_STEP_LINKS)
        total_it += run.iterations
        resid = run.residual
        if not run.converged:
            return NewtonOutcome(r, lam, active, False, total_it, rnd, resid, run.message)
        if sign_free:
            return NewtonOutcome(r, lam, active, True, total_it, rnd, resid, "converged (sign-free)")
        g = cons.values_and_gradients(r)[0]
        neg = active & (lam < -tol.EQUATIONS_MULTIPLIER_RTOL * nodal)
        viol = ~active & (g < -tol.EQUATIONS_VIOLATION_RTOL * problem.l)
        if not np.any(neg) and not np.any(viol):
            lam = np.where(active, np.maximum(lam, 0.0), 0.0)
            return NewtonOutcome(r, lam, active, True, total_it, rnd, resid, "converged")
        key = (np.packbits(active).tobytes())
        if key in seen:
            return NewtonOutcome(r, lam, active, False, total_it, rnd, resid, "active set cycles")
        seen.add(key)
        active = active.copy()
        if np.any(neg):
            # links: drop all clearly negative tensions at once; obstacles/contacts: the most negative only
            # (releasing a node inside a contact run would pin it between two active neighbours)
            drop = np.zeros_like(neg)
            nl = neg & (cons.kind == LINK)
            if np.any(nl):
                worst = float(np.min(lam[nl]))
                drop |= nl & (lam <= 0.5 * worst)
            no = neg & (cons.kind != LINK)
            if np.any(no):
                drop[np.flatnonzero(no)[np.argmin(lam[no])]] = True
            active[drop] = False
            lam[drop] = 0.0
        active[viol] = True
    return NewtonOutcome(r, lam, active, False, total_it, max_rounds, resid, "active-set round limit")


def load_continuation(problem: DiscreteProblem, cons: ConstraintSet, r0: np.ndarray,
                      first_step: float = 0.25, min_step: float = 1.0 / 256) -> NewtonOutcome:
    """Ramp the non-dead load terms (bridge, wind, pressure) from 0 to their value, Newton at each step.

    ``r0`` is an equilibrium of the dead-load part (the SOCP solution); every
    step starts from the previous state, its active set and multipliers, and
    the step is halved when Newton fails.
    """
    from dataclasses import replace
    m = problem.model
    tau, step = 0.0, first_step
    out = active_set_solve(replace(problem, model=replace(m, load_p=0.0, load_w=0.0, load_h=0.0)), cons, r0)
    if not out.converged:
        return out
    total = out.iterations
    while tau < 1.0:
        t_new = min(1.0, tau + step)
        sub = replace(problem, model=replace(m, load_p=t_new * m.load_p, load_w=t_new * m.load_w,
                                             load_h=t_new * m.load_h))
        trial = active_set_solve(sub, cons, out.nodes, out.lam, out.active)
        total += trial.iterations
        if trial.converged:
            out, tau = trial, t_new
            step = min(2 * step, 1.0 - tau) if tau < 1.0 else step
        else:
            step *= 0.5
            if step < min_step:
                trial.iterations = total
                trial.message = f"load continuation stalled at tau = {tau:.4g} ({trial.message})"
                return trial
    out.iterations = total
    return out


def null_space_dimension(problem, cons, r, lam, active, max_dense: int = 2500):
    """Dimension of the null space of the active-set Jacobian, and its singular values near zero.

    The Jacobian is the Newton matrix of the shared core
    (:func:`eqopt.solvers.newton.kkt_system`).  Dense SVD up to ``max_dense``
    unknowns; beyond that returns (None, []).
    """
    _, J, _, _ = kkt_system(problem, cons, r, lam, active)
    if J.shape[0] > max_dense:
        return None, []
    s = sla.svdvals(J.toarray())
    small = s[s < tol.DEGENERACY_SVD_RTOL * s[0]]
    return int(small.size), [float(v) for v in np.sort(s)[:4]]


# ---------------------------------------------------------------------------
# IPOPT complementarity least squares
# ---------------------------------------------------------------------------
def _casadi_forces(problem, X):
    """Nodal forces (N+1, 2) as CasADi expressions; a transcription of LoadModel.forces (tested against it)."""
    import casadi as ca
    m = problem.model
    N = problem.N
    x, y = X[:, 0], X[:, 1]
    dx = x[1:] - x[:-1]
    dy = y[1:] - y[:-1]
    W = ca.DM(m.link_weight)
    fx = ca.DM.zeros(N, 1)
    fy = -W
    if m.load_h:
        fx = fx + m.load_h * dy
        fy = fy - m.load_h * dx
    if m.load_p:
        fy = fy - m.load_p * ca.fabs(dx)
    if m.load_w:
        c = m.load_w / m.link_length ** 2
        fx = fx + c * dx * ca.fabs(dx) * dy
        fy = fy - c * dx * ca.fabs(dx) * dx
    Fx = ca.vertcat(0.5 * fx, 0) + ca.vertcat(0, 0.5 * fx)
    Fy = ca.vertcat(0.5 * fy, 0) + ca.vertcat(0, 0.5 * fy)
    return Fx, Fy


def _lsq_forces(problem, cons, r, lam):
    """g (M,) and the interior force residual ``F + sum_k lam_k grad g_k`` (N+1, 2) of the IPOPT objective."""
    g, nA, vA, nB, vB, _ = cons.values_and_gradients(r)
    F = problem.model.forces(r)
    for node, vec in ((nA, vA), (nB, vB)):
        ok = node >= 0
        np.add.at(F, node[ok], lam[ok, None] * vec[ok])
    F[0] = F[-1] = 0.0
    return g, F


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
    Fx, Fy = _casadi_forces(problem, X)
    Ax = [ca.SX(0)] * (N + 1)
    Ay = [ca.SX(0)] * (N + 1)
    gexpr = []
    D = cons.contact_distance
    for k in range(M):
        kind, a, b = int(cons.kind[k]), int(cons.a[k]), int(cons.b[k])
        if kind == LINK:
            ux, uy = X[a + 1, 0] - X[a, 0], X[a + 1, 1] - X[a, 1]
            gexpr.append((l * l - ux * ux - uy * uy) / (2 * l))
            terms = [(a, ux / l, uy / l), (a + 1, -ux / l, -uy / l)]
        elif kind == PAIR:
            ux, uy = X[a, 0] - X[b, 0], X[a, 1] - X[b, 1]
            gexpr.append((ux * ux + uy * uy - D * D) / (2 * D))
            terms = [(a, ux / D, uy / D), (b, -ux / D, -uy / D)]
        elif kind == HALFPLANE:
            ob = cons.obstacles[b]
            nx, ny = ob.normal
            gexpr.append((X[a, 0] - ob.point[0]) * nx + (X[a, 1] - ob.point[1]) * ny)
            terms = [(a, nx, ny)]
        else:
            ob = cons.obstacles[b]
            ux, uy = X[a, 0] - ob.center[0], X[a, 1] - ob.center[1]
            R = ob.radius
            gexpr.append((ux * ux + uy * uy - R * R) / (2 * R))
            terms = [(a, ux / R, uy / R)]
        for node, vx, vy in terms:
            Ax[node] = Ax[node] + lam[k] * vx
            Ay[node] = Ay[node] + lam[k] * vy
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
            "ipopt.max_wall_time": float(tol.EQUATIONS_IPOPT_WALL_TIME),
            **quiet_options(options.verbose), "ipopt.mu_strategy": "adaptive"}
    t0 = time.perf_counter()
    solver = ca.nlpsol("eq_lsq", "ipopt", nlp, opts)
    x0 = np.concatenate([np.asarray(r0)[1:-1].ravel(), np.maximum(lam0, 0.0)])
    lbx = np.concatenate([np.full(2 * n_int, -np.inf), np.zeros(M)])
    ubg = np.concatenate([np.full(M, np.inf), np.full(M, tol.EQUATIONS_COMPLEMENTARITY_RELAX)])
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


# ---------------------------------------------------------------------------
# the back-end
# ---------------------------------------------------------------------------
def _dead_part_guess(problem: DiscreteProblem):
    """Nodes of the SOCP solution of the scene's dead-load part (weight only), or None."""
    from ..loads import Load
    load = problem.scene.load
    if load.g <= 0 and not load.weights:
        return None
    dead = Load(g=load.g, weights=load.weights)
    if dead.is_zero:
        return None
    try:
        from . import get_backend
        socp = get_backend("socp")
        sc = problem.scene
        keep = tuple(ob for ob in sc.obstacles if isinstance(ob, HalfPlane))
        sub = DiscreteProblem.from_scene(sc.replace(load=dead, obstacles=keep))
        raw = socp.solve(sub, SolveOptions(polish=False))
    except Exception:  # noqa: BLE001 - the conic back-end is optional here: only a starting point
        return None
    if raw.status not in (Status.SOLVED, Status.INACCURATE):
        return None
    # the dead-part problem is scaled by its own load scale; lengths are the same (x0)
    return np.asarray(raw.nodes, dtype=float)


def _starts(problem: DiscreteProblem, warm: dict | None):
    """Candidate starting shapes, best first: (label, nodes, tension or None)."""
    out = []
    if warm and warm.get("nodes") is not None and np.shape(warm["nodes"]) == (problem.N + 1, 2):
        out.append(("warm start", np.asarray(warm["nodes"], dtype=float),
                    None if warm.get("tension") is None else np.asarray(warm["tension"], dtype=float)))
    # the sign of the load at the boundary slope says whether the string sags or arches
    scene = problem.scene
    fn = float(scene.load.f_n(scene.boundary_slope, 0.5 if scene.load.weights else None))
    order = (-1.0, 1.0) if fn >= 0 else (1.0, -1.0)
    dead = _dead_part_guess(problem) if fn >= 0 else None
    if dead is not None:
        out.append(("SOCP of the dead-load part", dead, None))
    for bulge in order:
        out.append(("sagging arc" if bulge < 0 else "arching arc", initial_guess(problem, bulge), None))
    poly = critical_polygon_guess(problem)
    if poly is not None:
        out.append(("vertical strands + wedge at the critical slope", poly, None))
    return out


def critical_root(load, lo: float = 1e-6, hi: float = np.pi / 2 - 1e-6) -> float | None:
    """The smallest root theta in (0, pi/2) of f_n(theta) (e.g. theta_p = arccos(g/p)), or None."""
    if load.weights:
        return None
    a = np.linspace(lo, hi, 2001)
    f = load.f_n(a)
    s = np.flatnonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)
    if s.size == 0:
        return None
    x0, x1 = a[s[0]], a[s[0] + 1]
    for _ in range(60):
        xm = 0.5 * (x0 + x1)
        if np.sign(load.f_n(xm)) == np.sign(load.f_n(x0)):
            x0 = xm
        else:
            x1 = xm
    return 0.5 * (x0 + x1)


def critical_polygon_guess(problem: DiscreteProblem) -> np.ndarray | None:
    """Vertical strands hanging from both supports joined by a V at the critical slopes +-theta.

    This is the non-smooth equilibrium of gravity against bridge load inside
    the critical range (the V carries no tension: its load resultant vanishes
    at slope +-theta_p), used as a start when f_n has a root in (0, pi/2).
    """
    theta = critical_root(problem.scene.load)
    if theta is None or abs(problem.end[1]) > 1e-12:
        return None
    N, l = problem.N, problem.l
    n = int(round(1.0 / (l * np.cos(theta))))
    if (N - n) % 2:
        n += 1 if n < N else -1
    if n < 2 or n > N or n * l <= 1.0:
        return None
    th = float(np.arccos(1.0 / (n * l)))
    m = (N - n) // 2
    steps = [(0.0, -l)] * m + [(l * np.cos(th), -l * np.sin(th))] * (n // 2)
    steps += [(l * np.cos(th), l * np.sin(th))] * (n - n // 2) + [(0.0, l)] * m
    r = np.vstack([[0.0, 0.0], np.cumsum(np.array(steps), axis=0)])
    r[-1] = problem.end
    # a vertical link has dx = 0 where the bridge/wind load is not differentiable: tilt by a hair
    r[1:m + 1, 0] += 1e-6 * l * np.arange(1, m + 1)
    r[N - m:N, 0] -= 1e-6 * l * np.arange(m, 0, -1)
    return r


class EquationsBackend:
    """Force balance + inextensibility with complementarity, for any load (see module docstring)."""

    name: ClassVar[str] = "equations"
    supports_self_contact: ClassVar[bool] = True

    def applicable(self, problem: DiscreteProblem) -> str | None:
        return None

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm: dict | None = None,
              contact_pairs: np.ndarray | None = None) -> RawSolution:
        t0 = time.perf_counter()
        try:
            return self._solve(problem, options, warm, contact_pairs, t0)
        except (np.linalg.LinAlgError, FloatingPointError, RuntimeError) as exc:  # never raise on solver failure
            r = initial_guess(problem)
            return RawSolution(r, np.zeros(problem.N), Status.NUMERICAL_ERROR, type(exc).__name__, 0,
                               time.perf_counter() - t0, "equations", message=f"equations back-end: {exc}")

    # ------------------------------------------------------------------
    def _solve(self, problem, options, warm, contact_pairs, t0):
        cons = ConstraintSet.build(problem, contact_pairs)
        N = problem.N
        tried = []
        iters = 0
        warm_active = None
        if warm and "active" in warm and np.size(warm["active"]) == cons.size:
            warm_active = np.asarray(warm["active"], dtype=bool)
        for label, r0, T0 in _starts(problem, warm):
            lam0 = None
            act0 = warm_active if label == "warm start" else None
            if T0 is not None and act0 is not None:
                lam0 = np.zeros(cons.size)
                lam0[:N] = T0
                if warm.get("multipliers") is not None and np.size(warm["multipliers"]) == cons.size:
                    lam0 = np.asarray(warm["multipliers"], dtype=float)
            out = active_set_solve(problem, cons, r0, lam0, act0)
            iters += out.iterations
            tried.append(f"{label}: {out.message} ({out.iterations} it, {out.rounds} rounds)")
            if out.converged:
                return self._success(problem, cons, out, options, iters, t0, f"Newton from {label}", tried)
            if label.startswith("SOCP"):
                out = load_continuation(problem, cons, r0)
                iters += out.iterations
                tried.append(f"load continuation from the {label}: {out.message} ({out.iterations} it)")
                if out.converged:
                    return self._success(problem, cons, out, options, iters, t0,
                                         f"load continuation from the {label}", tried)
        # fallback: IPOPT least squares with complementarity from the best start
        r0 = initial_guess(problem, -1.0 if float(problem.scene.load.f_n(problem.scene.boundary_slope,
                                                                          0.5 if problem.scene.load.weights
                                                                          else None)) >= 0 else 1.0)
        full = (cons.kind == LINK) | (cons.values_and_gradients(r0)[0] <= 0)
        lam0 = np.maximum(least_squares_multipliers(problem, cons, r0, full), 0.0)
        lsq = complementarity_nlp(problem, cons, r0, lam0, options)
        iters += lsq.iterations
        tried.append(f"IPOPT complementarity least squares: {lsq.native_status}, "
                     f"force residual {lsq.force_residual:.2e}")
        if lsq.force_residual < tol.NO_EQUILIBRIUM_FORCE_RTOL:
            g = cons.values_and_gradients(lsq.nodes)[0]
            act = (g <= 1e-6 * problem.l) | (lsq.lam > 1e-8 * problem.l)
            out = active_set_solve(problem, cons, lsq.nodes, lsq.lam, act)
            iters += out.iterations
            tried.append(f"Newton from the IPOPT point: {out.message}")
            if out.converged:
                return self._success(problem, cons, out, options, iters, t0,
                                     "IPOPT complementarity least squares + Newton", tried)
        return self._no_equilibrium(problem, cons, lsq, options, iters, t0, tried)

    # ------------------------------------------------------------------
    def _success(self, problem, cons, out: NewtonOutcome, options, iters, t0, how, tried):
        N = problem.N
        lam = out.lam
        T = lam[:N].copy()
        contacts, obst = [], []
        for k in np.flatnonzero(out.active & (cons.kind != LINK)):
            if cons.kind[k] == PAIR:
                contacts.append((cons.a[k], cons.b[k], lam[k]))
            else:
                obst.append((cons.a[k], cons.b[k], lam[k]))
        evidence = {"start": how, "attempts": tried, "newton_residual": out.residual,
                    "active_links": int(np.sum(out.active[:N])), "slack_links": [int(j) for j in
                                                                                  np.flatnonzero(~out.active[:N])]}
        evidence.update(self._degeneracy(problem, cons, out))
        warm = {"active": out.active.copy(), "multipliers": lam.copy()}
        model_e = problem.model.energy(out.nodes) if problem.model.is_conservative else None
        return RawSolution(out.nodes, T, Status.SOLVED, "converged", iters, time.perf_counter() - t0, "equations",
                           energy=model_e,
                           contacts=np.array(contacts, dtype=float).reshape(-1, 3),
                           obstacle_forces=np.array(obst, dtype=float).reshape(-1, 3),
                           message=f"equilibrium found by {how}", evidence=evidence, warm=warm)

    def _degeneracy(self, problem, cons, out: NewtonOutcome) -> dict:
        """Zero-tension links and the null-space dimension of the active-set Jacobian."""
        N = problem.N
        nodal = float(np.max(problem.model.nodal_weight())) or problem.l
        T = out.lam[:N]
        zero = np.flatnonzero(out.active[:N] & (np.abs(T) <= tol.ZERO_TENSION_NODAL * nodal))
        slack = np.flatnonzero(~out.active[:N])
        dim, sv = null_space_dimension(problem, cons, out.nodes, out.lam, out.active)
        ev = {"zero_tension_links": [int(j) for j in zero], "null_space_dimension": dim,
              "smallest_singular_values": sv}
        # links at zero tension may also fold (become slack): the family with those links free
        free_dim = None
        if zero.size:
            act2 = out.active.copy()
            act2[zero] = False
            free_dim, _ = null_space_dimension(problem, cons, out.nodes, out.lam, act2)
        ev["null_space_dimension_zero_links_free"] = free_dim
        # the tangent dimension of the family with every active link kept taut; if that is zero but
        # zero-tension links can fold (released: length free, T = 0) without breaking equilibrium,
        # the released system's null space (an upper bound: folding is one-sided) is reported instead
        family = dim or 0
        if family == 0 and free_dim:
            family = free_dim
        ev["family_dimension"] = family
        ev["degenerate"] = bool(family > 0)
        return ev

    def _no_equilibrium(self, problem, cons, lsq: LSQOutcome, options, iters, t0, tried):
        N = problem.N
        # where would compression be needed: all links taut, multipliers of either sign
        sf = None
        for bulge in (-1.0, 1.0):
            sf = active_set_solve(problem, cons, initial_guess(problem, bulge), None, cons.kind == LINK,
                                  sign_free=True)
            if sf.converged:
                break
        compressive = [int(j) for j in np.flatnonzero(sf.lam[:N] < 0)] if sf.converged else None
        evidence = {
            "best_force_residual": lsq.force_residual,
            "best_objective": lsq.objective,
            "best_complementarity": lsq.complementarity,
            "ipopt_status": lsq.native_status,
            "attempts": tried,
            "sign_free_converged": bool(sf.converged),
            "compressive_links": compressive,
            "min_sign_free_tension": float(np.min(sf.lam[:N])) if sf.converged else None,
            "sign_free_nodes": sf.nodes.tolist() if sf.converged else None,
            "sign_free_tension": sf.lam[:N].tolist() if sf.converged else None,
            "certificate": ("local: IPOPT least squares from one start and Newton from several; "
                            "evidence of non-existence, not a proof"),
        }
        if lsq.status in (Status.SOLVED, Status.INACCURATE) and lsq.force_residual >= tol.NO_EQUILIBRIUM_FORCE_RTOL:
            status = Status.NO_EQUILIBRIUM
            msg = (f"no equilibrium with T >= 0 found: the smallest force residual reachable with T >= 0 is "
                   f"{lsq.force_residual:.3g} nodal loads (IPOPT {lsq.native_status})")
            if compressive:
                msg += f"; the sign-free equations need compression in {len(compressive)} of {N} links"
        else:
            status = lsq.status if lsq.status is not Status.SOLVED else Status.INACCURATE
            msg = f"equations back-end did not converge: {'; '.join(tried)}"
        return RawSolution(lsq.nodes, lsq.lam[:N].copy(), status, lsq.native_status, iters,
                           time.perf_counter() - t0, "equations", message=msg, evidence=evidence)
