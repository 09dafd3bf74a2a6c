"""Second-order cone programme for dead loads (gravity, non-uniform weight), Clarabel direct.

For a dead load the potential energy is linear in the node heights and the
inextensibility constraints ``|r_{j+1} - r_j| <= l`` are second-order cones,
so the discrete equilibrium is the solution of the convex SOCP

    minimise    sum_i w_i y_i                (w_i = lumped nodal weight)
    subject to  (l, r_{j+1} - r_j) in SOC(3)  for every link j,
                n_k . (r_i - p_k) >= 0         for every interior node i and half-plane k,

with the supports fixed (they are constants, not variables).

Elastic links (``Scene.ea``, scaled EA): each link gets its extension ``e_j >= 0`` as an unknown, the cone
becomes ``(l + e_j, r_{j+1} - r_j) in SOC(3)`` and the energy gains ``sum_j EA e_j^2 / (2 l)``
(``EA l s^2 / 2`` in the strain ``s = e / l``): a convex quadratic objective on cones, still exact.  The
slack condition is convex: ``e_j >= 0`` lets a link be shorter than l at no energy (never compressed), and at
the optimum a taut link has ``|d_j| = l + e_j`` with tension ``T_j = EA e_j / l`` (the stationarity row of
``e_j``: ``EA e_j / l = z_t``), so ``T = EA max(0, |d|/l - 1)``.  The tension is the cone dual as before.

It is passed to
Clarabel in its native form ``min q^T x  s.t.  b - A x in K``
(``x`` = interior coordinates x_1, y_1, ..., x_{N-1}, y_{N-1}).  The matrices
are built once per structure (N, number of half-planes) and cached with the
Clarabel solver object; a re-solve only updates ``q``, ``b`` and the
obstacle rows of ``A`` (same sparsity) through ``DefaultSolver.update``, so
nothing is re-analysed or recompiled.

Tensions are the cone duals.  Clarabel's KKT conditions are
``q + A^T z = 0`` with ``z`` in the dual cone; for link j the dual block is
``(z_t, z_u)`` and the stationarity row of node i reads
``w_i e_y - sum_j (d d_j / d r_i)^T z_u,j = 0``, which is the nodal force
balance with ``z_u,j = -T_j e_j``.  So ``T_j = |z_u,j|`` (= z_t at the
optimum), in the scaled tension unit q * x0, no sign flip and no factor;
verified against the closed-form catenary tension in ``tests/test_conic.py``.
The half-plane dual ``z >= 0`` is the contact force along the normal.

Warm starts: given a previous equilibrium of a nearby scene (same N), the
back-end first runs Newton on its active set (:mod:`eqopt.solvers.newton`);
a converged, sign-feasible Newton state is a KKT point of this convex
programme and therefore its optimum, so Clarabel is skipped.  If the active
set changed, Newton fails or breaks a sign condition and Clarabel runs.

Accuracy: interior-point positions carry an error ~ sqrt(duality gap); the
gap/feasibility tolerances are set from ``options.tol`` and the Newton polish
(:mod:`eqopt.solvers.newton`, on by default in :func:`eqopt.solve`) removes
the rest, leaving only the O(1/N^2) discretisation error.

:func:`plain_cvxpy_solve` is the same programme written the obvious way in
cvxpy with default settings and no caching: the benchmark baseline
(``studies/bench_solve.py``) and an independent cross-check in the tests.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import ClassVar

import clarabel
import numpy as np
import scipy.sparse as sp

from .. import tolerances as tol
from . import settings as cfg
from ..result import Status
from ..constraints import LinkRows
from ..evidence import Evidence
from ..warm import WarmState
from .base import DiscreteProblem, RawSolution, SolveOptions, beyond_scope, elastic_energy
from .multilevel import applies as multilevel_applies, coarse_to_fine
from .newton import active_set_rounds

__all__ = ["ConicBackend", "STATUS_MAP", "plain_cvxpy_solve"]

#: Clarabel ``SolverStatus`` name -> (eqopt status, what it means here).
STATUS_MAP: dict[str, tuple[Status, str]] = {
    "Solved": (Status.SOLVED, "Clarabel converged to the requested tolerances"),
    "AlmostSolved": (Status.INACCURATE, "Clarabel met only its reduced tolerances"),
    "InsufficientProgress": (Status.INACCURATE, "Clarabel stalled before the requested tolerances; "
                                                "the iterate may still be polished"),
    "PrimalInfeasible": (Status.INFEASIBLE, "no configuration satisfies the links and the half-planes"),
    "AlmostPrimalInfeasible": (Status.INFEASIBLE, "the links and the half-planes are (almost) incompatible"),
    "DualInfeasible": (Status.NUMERICAL_ERROR, "Clarabel claims the energy is unbounded, impossible for "
                                               "a string of finite length: a numerical failure"),
    "AlmostDualInfeasible": (Status.NUMERICAL_ERROR, "Clarabel claims the energy is almost unbounded "
                                                     "(numerical failure)"),
    "MaxIterations": (Status.ITERATION_LIMIT, "Clarabel reached max_iter"),
    "MaxTime": (Status.ITERATION_LIMIT, "Clarabel reached its time limit"),
    "NumericalError": (Status.NUMERICAL_ERROR, "Clarabel hit a numerical error (KKT factorisation)"),
    "CallbackTerminated": (Status.NUMERICAL_ERROR, "Clarabel was stopped by a callback"),
    "Unsolved": (Status.NUMERICAL_ERROR, "Clarabel returned without solving"),
}


def _map_status(native: str) -> tuple[Status, str]:
    return STATUS_MAP.get(native, (Status.NUMERICAL_ERROR, f"unknown Clarabel status {native!r}"))


@dataclass
class _Structure:
    """Cached Clarabel data for one (N, number of half-planes) structure."""

    N: int
    n_planes: int
    elastic: bool
    P: sp.csc_matrix
    A: sp.csc_matrix
    cones: list
    plane_data_idx: np.ndarray   # positions in A.data of the obstacle-row entries (x then y per row)
    solver: object = None
    settings_key: tuple | None = None
    A_data: np.ndarray | None = None

    @staticmethod
    def build(N: int, n_planes: int, normals: np.ndarray, elastic: bool = False) -> "_Structure":
        n_xy = 2 * (N - 1)
        n = n_xy + (N if elastic else 0)   # x = interior coordinates [, link extensions e_j]
        # link j: rows 3j (t), 3j+1 (dx), 3j+2 (dy); s_u = d_j = r_{j+1} - r_j = b - A x
        rows, cols, vals = LinkRows.cone_matrix(N)
        base = 3 * N
        i = np.arange(N - 1)
        for k in range(n_planes):
            for c in range(2):
                rows.append(base + k * (N - 1) + i); cols.append(2 * i + c)
                vals.append(np.full(N - 1, -normals[k, c]))
        m = 3 * N + n_planes * (N - 1)
        if elastic:
            j = np.arange(N)
            rows.append(3 * j); cols.append(n_xy + j); vals.append(-np.ones(N))    # s_t = l + e_j
            rows.append(m + j); cols.append(n_xy + j); vals.append(-np.ones(N))    # e_j >= 0
            m += N
        A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, n))
        A.sort_indices()
        # locate the obstacle entries in CSC data: row >= base
        row_of = A.indices
        plane_idx = np.flatnonzero((row_of >= base) & (row_of < base + n_planes * (N - 1)))
        cones = [clarabel.SecondOrderConeT(3)] * N
        if n_planes:
            cones.append(clarabel.NonnegativeConeT(n_planes * (N - 1)))
        if elastic:
            cones.append(clarabel.NonnegativeConeT(N))
            jj = np.arange(n_xy, n)
            P = sp.csc_matrix((np.ones(N), (jj, jj)), shape=(n, n))   # its data: EA / l (set per solve)
        else:
            P = sp.csc_matrix((n, n))
        return _Structure(N, n_planes, elastic, P, A, cones, plane_idx)

    def obstacle_values(self, normals: np.ndarray) -> np.ndarray:
        """A.data with the obstacle rows set to -normal (same sparsity)."""
        data = self.A.data.copy()
        if self.n_planes:
            A = self.A
            rows = A.indices[self.plane_data_idx]
            # column of each data entry
            col_of = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))[self.plane_data_idx]
            k = (rows - 3 * self.N) // (self.N - 1)
            data[self.plane_data_idx] = -normals[k, col_of % 2]
        return data


def _settings(options: SolveOptions) -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = options.verbose
    s.max_iter = int(options.max_iter)
    s.tol_gap_abs = float(options.tol)
    s.tol_gap_rel = float(options.tol)
    s.tol_feas = float(options.tol)
    s.presolve_enable = False  # required for DefaultSolver.update (data updates)
    # Iterative refinement of the KKT solves costs ~35% of the solve time here and changes the
    # positions by < 1e-9 (measured, N = 100 and 4000); the Newton polish removes the remaining
    # interior-point error anyway.
    s.iterative_refinement_enable = False
    return s


class ConicBackend:
    """The SOCP back-end (method ``"socp"``): exact for dead loads with half-plane obstacles."""

    name: ClassVar[str] = "socp"
    supports_self_contact: ClassVar[bool] = False

    def __init__(self):
        self._cache: dict[tuple[int, int], _Structure] = {}
        # the cached Clarabel solvers are stateful: one solve at a time per back-end instance
        # (eqopt.grid may run threads in one process)
        self._lock = threading.Lock()

    def applicable(self, problem: DiscreteProblem) -> str | None:
        beyond = beyond_scope(problem, "SOCP", elastic=True)   # elastic links: see the module docstring
        if beyond:
            return beyond
        if not problem.model.is_dead:
            from ..loads.registry import kind_names
            names = kind_names(t for t in problem.model.terms if not t.is_dead)
            return (f"the SOCP needs a dead load (gravity / non-uniform weight only); the {names} load terms "
                    "depend on the shape: use method='nlp' (conservative) or 'equations'")
        for ob in problem.obstacles:
            if not ob.is_convex:
                return f"obstacle {ob!r} is not a half-plane (non-convex): use method='nlp'"
        return None

    def exact_for(self, problem: DiscreteProblem) -> str | None:
        if self.applicable(problem) is not None:
            return None
        extra = " with half-plane obstacles" if problem.obstacles else ""
        if problem.ea is not None:
            extra += " and elastic links (a convex quadratic elastic energy, the slack condition a convex bound)"
        return (f"dead load{extra}: the energy is linear and the constraints are cones, so the convex SOCP is "
                "exact (under self-contact only if its answer keeps non-adjacent nodes the contact distance "
                "apart; otherwise auto re-solves with the NLP and self-contact)")

    # ------------------------------------------------------------------
    def _data(self, problem: DiscreteProblem):
        N, l = problem.N, problem.l
        rows = [ob.cone_row() for ob in problem.obstacles if ob.is_convex]  # (n, offset): n . r >= offset
        normals = np.array([n for n, _ in rows], dtype=float).reshape(-1, 2)
        elastic = problem.ea is not None
        q = np.zeros(2 * (N - 1) + (N if elastic else 0))
        q[1:2 * (N - 1):2] = problem.model.nodal_weight()[1:-1]
        b = np.zeros(3 * N + len(rows) * (N - 1) + (N if elastic else 0))
        b[:3 * N] = LinkRows.cone_offset(N, l, problem.start, problem.end)
        for k, (_n, offset) in enumerate(rows):
            b[3 * N + k * (N - 1):3 * N + (k + 1) * (N - 1)] = -offset   # s = n . r - offset = b - A x
        return q, b, normals

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm: WarmState | None = None,
              contact_pairs: np.ndarray | None = None) -> RawSolution:
        """Solve the SOCP; with a warm start, first try Newton on the previous active set.

        A converged Newton state that keeps every sign condition (T >= 0, slack
        links not stretched, obstacle forces >= 0, no penetration) satisfies the
        KKT conditions of this convex programme, so it *is* the optimum; if the
        warm attempt fails (the active set changed), Clarabel solves as usual.
        """
        if warm is not None and warm.nodes is not None and warm.tension is not None:
            out = self._warm_newton(problem, options, warm)
            if out is not None:
                return out
        elif multilevel_applies(problem):
            # large N: a Newton KKT point with every sign condition is this convex programme's optimum
            t0 = time.perf_counter()
            out = coarse_to_fine(lambda coarse: self.solve(coarse, options), problem, options)
            if out is not None:
                return out.with_(solve_time=time.perf_counter() - t0)
        return self._solve_clarabel(problem, options)

    def _warm_newton(self, problem: DiscreteProblem, options: SolveOptions, warm: WarmState) -> RawSolution | None:
        t0 = time.perf_counter()
        N = problem.N
        nodes = np.asarray(warm.nodes, dtype=float)
        T = np.asarray(warm.tension, dtype=float)
        if nodes.shape != (N + 1, 2) or T.shape != (N,) or not (np.all(np.isfinite(nodes))
                                                                 and np.all(np.isfinite(T))):
            return None
        nodes = nodes.copy()
        nodes[0], nodes[-1] = problem.start, problem.end
        # active set of the previous equilibrium: taut links (tension or full length) and nodes lying
        # on an obstacle; Newton and the correction rounds move its edges if the scene changed
        ln = np.hypot(*np.diff(nodes, axis=0).T)
        taut = (T > cfg.POLISH.taut_tension_rtol * max(float(T.max(initial=0.0)), 0.0)) | \
            (ln >= problem.l * (1.0 - tol.SLACK_RTOL))
        rows = []
        for k, ob in enumerate(problem.obstacles):
            on = np.flatnonzero(ob.signed_distance(nodes[1:-1]) <= tol.SLACK_RTOL * problem.l) + 1
            rows += [(i, k, 0.0) for i in on]
        obs = np.array(rows, dtype=float).reshape(-1, 3)
        out = active_set_rounds(problem, nodes, T, taut, np.zeros((0, 3)), obs,
                                max_iter=cfg.CONIC.warm_newton_max_iter)
        if not out.accepted:
            return None
        res = out.result
        return RawSolution(nodes=res.nodes, tension=res.tension, status=Status.SOLVED,
                           native_status="WarmNewton", iterations=out.iterations,
                           solve_time=time.perf_counter() - t0, solver="newton (warm start)",
                           energy=elastic_energy(problem, res.nodes), obstacle_forces=res.obstacle_forces,
                           message="Newton on the warm start's active set reached a KKT point of the convex SOCP",
                           evidence=Evidence(warm_newton=True, newton_state=True,
                                             newton_residual=float(res.residual), rounds=out.rounds),
                           )

    def _solve_clarabel(self, problem: DiscreteProblem, options: SolveOptions) -> RawSolution:
        with self._lock:
            return self._solve_clarabel_locked(problem, options)

    def _solve_clarabel_locked(self, problem: DiscreteProblem, options: SolveOptions) -> RawSolution:
        t0 = time.perf_counter()
        N, l = problem.N, problem.l
        q, b, normals = self._data(problem)
        elastic = problem.ea is not None
        key = (N, normals.shape[0], elastic)
        st = self._cache.get(key)
        if st is None:
            st = self._cache[key] = _Structure.build(N, normals.shape[0], normals, elastic)
        A_data = st.obstacle_values(normals)
        P_data = np.full(N, problem.ea / l) if elastic else None
        skey = (options.tol, options.max_iter, options.verbose)
        reused = st.solver is not None and st.settings_key == skey
        try:
            if reused:
                upd = {"q": q, "b": b}
                if not np.array_equal(A_data, st.A_data):
                    upd["A"] = A_data
                if elastic:
                    upd["P"] = P_data
                st.solver.update(**upd)
            else:
                A = st.A.copy()
                A.data = A_data
                P = st.P.copy()
                if elastic:
                    P.data = P_data
                st.solver = clarabel.DefaultSolver(P, q, A, b, st.cones, _settings(options))
                st.settings_key = skey
            st.A_data = A_data
            setup = time.perf_counter() - t0
            sol = st.solver.solve()
        except BaseException as exc:  # noqa: BLE001 - pyo3 panics are BaseException; report, don't raise
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            st.solver = None
            return RawSolution(nodes=np.full((N + 1, 2), np.nan), tension=np.full(N, np.nan),
                               status=Status.NUMERICAL_ERROR, native_status=type(exc).__name__, iterations=0,
                               solve_time=time.perf_counter() - t0, solver="clarabel",
                               message=f"Clarabel raised {type(exc).__name__}: {exc}")
        elapsed = time.perf_counter() - t0
        native = str(sol.status).split(".")[-1]
        status, meaning = _map_status(native)
        x = np.asarray(sol.x, dtype=float)
        z = np.asarray(sol.z, dtype=float)
        nodes = np.empty((N + 1, 2))
        nodes[0], nodes[-1] = problem.start, problem.end
        nodes[1:-1] = x[:2 * (N - 1)].reshape(N - 1, 2)
        zc = z[:3 * N].reshape(N, 3)
        tension = np.hypot(zc[:, 1], zc[:, 2])
        obstacle_rows = np.zeros((0, 3))
        if normals.shape[0]:
            zo = z[3 * N:3 * N + normals.shape[0] * (N - 1)].reshape(normals.shape[0], N - 1)
            k, i = np.nonzero(zo > tol.ACTIVE_FORCE_NODAL * l)
            obstacle_rows = np.column_stack([i + 1.0, k.astype(float), zo[k, i]])
        finite = np.all(np.isfinite(nodes)) and np.all(np.isfinite(tension))
        if not finite and status in (Status.SOLVED, Status.INACCURATE):
            status, meaning = Status.NUMERICAL_ERROR, "Clarabel returned non-finite values"
        energy = elastic_energy(problem, nodes) if finite else None
        return RawSolution(nodes=nodes, tension=tension, status=status, native_status=native,
                           iterations=int(sol.iterations), solve_time=elapsed, solver="clarabel",
                           setup_time=setup, energy=energy, obstacle_forces=obstacle_rows,
                           message=meaning,
                           evidence=Evidence(duality_gap=float(abs(sol.obj_val - sol.obj_val_dual)),
                                             structure_reused=bool(reused)),
                           )


def plain_cvxpy_solve(problem: DiscreteProblem) -> RawSolution:
    """The same SOCP written plainly in cvxpy, Clarabel with default settings, rebuilt on every call.

    The benchmark baseline and an independent formulation for cross-checks;
    not used by :func:`eqopt.solve`.  Tensions from the dual values of the
    norm constraints (cvxpy reports them >= 0).
    """
    import cvxpy as cp

    t0 = time.perf_counter()
    N, l = problem.N, problem.l
    r = cp.Variable((N + 1, 2))
    d = r[1:] - r[:-1]
    links = cp.norm(d, 2, axis=1) <= l
    cons = [links, r[0] == problem.start, r[-1] == problem.end]
    for ob in problem.obstacles:
        if ob.is_convex:
            n, offset = ob.cone_row()
            cons.append(r @ n >= offset)
    W = problem.model.link_weight
    prob = cp.Problem(cp.Minimize(W @ (0.5 * (r[:-1, 1] + r[1:, 1]))), cons)
    prob.solve(solver=cp.CLARABEL)
    elapsed = time.perf_counter() - t0
    ok = prob.status in ("optimal", "optimal_inaccurate")
    status = {"optimal": Status.SOLVED, "optimal_inaccurate": Status.INACCURATE}.get(prob.status,
                                                                                    Status.NUMERICAL_ERROR)
    nodes = np.asarray(r.value) if ok else np.full((N + 1, 2), np.nan)
    tension = np.asarray(links.dual_value, dtype=float).ravel() if ok else np.full(N, np.nan)
    return RawSolution(nodes=nodes, tension=tension, status=status, native_status=str(prob.status),
                       iterations=int(prob.solver_stats.num_iters or 0), solve_time=elapsed,
                       solver="cvxpy+clarabel", energy=problem.model.energy(nodes) if ok else None)
