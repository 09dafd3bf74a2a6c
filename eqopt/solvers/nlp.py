"""Energy minimisation for conservative scenes: CasADi ``nlpsol`` + IPOPT.

Formulation (scaled units of :class:`~eqopt.solvers.base.DiscreteProblem`)::

    minimise    E(r) / l,      E = sum_j W_j (y_j + y_{j+1}) / 2  -  h * A(r)
    over        interior nodes r_1 .. r_{N-1}
    subject to  |d_j|^2 / l^2 - 1 <= 0                 (links, j = 0..N-1)
                |r_i - r_k|^2 / (c l)^2 - 1 >= 0       (given self-contact pairs, c = CONTACT_DISTANCE)
                n . (r_i - p) / l >= 0                 (half-planes, every interior node)
                |r_i - m|^2 / R^2 - 1 >= 0             (disks, every interior node)
                phi(r_i) / l >= 0                      (any other obstacle kind: its ``phi``)
                g(r) / l >= 0                          (user row kinds, Scene.constraints: their ``g``)

Free points (``Scene.points``, :mod:`eqopt.constraints.points`): their coordinates follow the interior
nodes in ``x``, their energies ``E_m(z_m)`` join the objective, and user rows refer to them as nodes
``N + 1 + m``; the points' forces are read from the same multipliers as the rows'.
with ``A`` the shoelace area between string and chord.  Elastic links (``Scene.ea``): the link
extensions ``e_j >= 0`` are unknowns too, the link rows become ``|d_j|^2 / l^2 - (1 + e_j / l)^2 <= 0``
and the energy gains ``sum_j EA e_j^2 / (2 l)`` (the SOCP's convex form, see :mod:`.conic`); the tension
is ``2 lam_j |d_j| / l`` as below (= EA e_j / l on a taut link, 0 on a slack one).  The objective is
divided by ``l`` so that its gradient (the nodal loads, O(l)) is O(1) and
IPOPT's tolerance means the same thing for every N.

Multipliers -> forces.  CasADi's Lagrangian is ``f + lam_g . g``; with
``f = E / l`` the force a constraint puts on the nodes is ``-l lam_k grad g_k``:

* link j: ``grad_{r_{j+1}} g_j = 2 d_j / l^2``, so the tension is
  ``T_j = 2 lam_j |d_j| / l`` (= 2 lam_j on a taut link).  In terms of the
  multiplier of the unscaled energy (``lam_E = l lam``) this is the DESIGN
  note's ``T = 2 lam_E |d| / l^2 ~ 2 lam_E / l``; tests verify it against the
  independent force balance.
* contact pair (i, k): ``F = 2 |lam| |r_i - r_k| / (c^2 l)`` (lam <= 0);
* obstacle: ``F = l |lam| |grad row|`` (the kind's ``nlp_force``): half-plane ``|lam|``, disk
  ``2 l |lam| |r - m| / R^2``, another kind ``|lam| |grad phi|``.

The compiled NLP is cached per *structure* (N, pressure on/off, the set of
contact pairs, the obstacle kinds), its IPOPT instances per start kind, tolerance, iteration limit and
verbosity (a new instance reuses the structure's derivative functions, see :meth:`_Compiled.solver`);
loads, link length, end point and obstacle data are CasADi parameters, so a
re-solve along a sweep never rebuilds.  Two kinds of IPOPT instance exist per
structure: a cold one (default barrier start) and a warm one
(``warm_start_init_point yes``, small bound pushes, small ``mu_init``) used
when primal and dual estimates are supplied.  A failed warm solve is retried
cold once (an acceptable warm answer is kept unless the retry solves) and the result says so in
``evidence.warm_retry``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from .. import tolerances as tol
from ..cache import BoundedCache
from . import settings as cfg
from ..discrete import link_vectors
from ..result import Status
from ..constraints import OBSTACLE_KINDS, LinkRows, PairRows
from ..constraints.points import casadi_energy, point_loads, start_positions
from ..constraints.rows import UserBlock
from ..evidence import Evidence
from ..warm import WarmState
from .base import DiscreteProblem, RawSolution, SolveOptions, beyond_scope, elastic_energy, initial_guess
from .contact import CONTINUATION_CACHE_SIZE
from .cold_start import (COLD_OBSTACLE_PROBE_ITER, COLD_START_CLEARANCE, COLD_START_PROJECTIONS,  # noqa: F401
                         cold_bulge, cold_guess)
from .ipopt import RESTORATION_STOP, STATUS_MAP, ipopt_status, quiet_options  # noqa: F401 - STATUS_MAP re-exported
from .multilevel import applies as multilevel_applies, coarse_to_fine

__all__ = ["NLPBackend", "STATUS_MAP", "ipopt_status", "cold_guess", "cold_bulge"]

#: IPOPT options of the warm instance (see the IPOPT options reference, "Warm Start"):
#: keep the supplied primal/dual point almost where it is and start the barrier small.
#: Measured at N = 100 (gravity - pressure, step 0.005 in h/g): mu_init 1e-6 -> 4 iterations
#: (2.1 ms), 1e-8 -> 3 iterations (1.7 ms); a 2-variable problem costs IPOPT 0.3 ms + ~0.14 ms
#: per iteration (MUMPS), N = 100 ~0.33 ms per iteration.
WARM_OPTIONS = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-8,
}

#: Most compiled structures kept (each holds two IPOPT instances).
CACHE_SIZE = 48


@dataclass(frozen=True)
class _Compiled:
    """One compiled structure: the symbolic sizes and its solver instances (built lazily, one per start kind and
    IPOPT settings; the first instance's derivative functions are shared by the others)."""

    nlp: dict
    n_links: int
    n_pairs: int
    obstacle_kinds: tuple
    n_inner: int
    solvers: dict  # ("cold" / "warm", tol, max_iter, verbose) -> casadi Function
    n_rows: int = 0  # rows of user row kinds (after the obstacle rows)
    n_points: int = 0  # free points: their 2 n_points coordinates follow the interior nodes in x
    elastic: bool = False  # link extensions e_j >= 0 follow the coordinates in x
    #: nlpsol's ``cache`` for the first instance (contact pairs: composed from the contact-free base,
    #: :mod:`eqopt.solvers.nlp_derivatives`); None: nlpsol differentiates the NLP
    derivatives: dict | None = None
    #: the contact-free structure's own derivative parts, made when a structure with pairs first needs them
    parts: dict = field(default_factory=dict)

    def solver(self, which: str, options: SolveOptions, resto_stop: bool = False):
        """The IPOPT instance for a ``which`` start with the tolerance, iteration limit and verbosity of
        ``options`` (``resto_stop``: it ends on entering the feasibility restoration, max_resto_iter 0).  IPOPT's
        options are fixed when CasADi builds an instance, so each setting has its own; a new one takes the
        gradient, Jacobian and Hessian-of-the-Lagrangian functions of an existing instance of the same structure
        (CasADi's ``cache`` option) instead of differentiating the NLP again: measured 2 ms against 33 ms for the
        tent's N = 100 with 43 contact pairs, and the same functions, so the same iterates."""
        key = (which, float(options.tol), int(options.max_iter), bool(options.verbose)) + ("resto_stop",) * resto_stop
        if key not in self.solvers:
            import casadi as ca
            opts = _ipopt_options(options) | ({"ipopt.max_resto_iter": 0} if resto_stop else {})
            if which == "warm":
                opts.update({f"ipopt.{k}": v for k, v in WARM_OPTIONS.items()})
            if self.solvers:
                opts["cache"] = next(iter(self.solvers.values())).cache()
            elif self.derivatives is not None:
                opts["cache"] = self.derivatives
            self.solvers[key] = ca.nlpsol(f"eqopt_nlp_{which}", "ipopt", self.nlp, opts)
        return self.solvers[key]


def _ipopt_options(options: SolveOptions) -> dict:
    """The IPOPT settings of one instance (the rest of an instance is the structure's NLP)."""
    return {
        **quiet_options(options.verbose),
        "calc_lam_p": False,  # parameter sensitivities are not used
        "ipopt.tol": float(options.tol),
        "ipopt.max_iter": int(options.max_iter),
        # IPOPT relaxes every inequality by bound_relax_factor (default 1e-8), which left links
        # stretched by ~5e-9 l; a tighter relaxation keeps the answer at Newton accuracy
        "ipopt.bound_relax_factor": cfg.NLP.bound_relax,
    }


def _build(model, pairs: tuple, kinds: tuple, rows: tuple = (), elastic: bool = False,
           points: tuple = ()) -> _Compiled:
    """Build the symbolic NLP for one structure: the load model's structure (its energy comes from
    :meth:`~eqopt.discrete.LoadModel.casadi_energy`), the contact pairs and the obstacle kinds.
    Parameters: the load model's values, the right support, 1/l, the obstacle data and the user rows' data
    (``rows``: (row kind class, nodes a, nodes b) per user block) and the free points' data (``points``: their
    kind classes)."""
    import casadi as ca

    N = model.segments
    n_in = N - 1
    X = ca.SX.sym("x", 2 * n_in)
    load_p = ca.SX.sym("load", model.parameters().size)
    end = ca.SX.sym("end", 2)
    il = ca.SX.sym("il")  # 1 / l
    obs_syms = []
    for k, kind in enumerate(kinds):
        obs_syms.append(ca.SX.sym(f"ob{k}", OBSTACLE_KINDS[kind].nlp_parameter_count))
    row_syms = [ca.SX.sym(f"row{k}", cls.nlp_parameter_count) for k, (cls, _a, _b) in enumerate(rows)]
    pt_syms = [ca.SX.sym(f"pt{m}", cls.nlp_parameter_count) for m, cls in enumerate(points)]
    ea = ca.SX.sym("ea", 1 if elastic else 0)
    P = ca.vertcat(load_p, end, il, *obs_syms, *row_syms, *pt_syms, ea)
    ext = ca.SX.sym("e", N if elastic else 0)   # elastic link extensions
    Z = ca.SX.sym("z", 2 * len(points))         # free points

    zero = ca.SX(1, 1)  # the left support is the origin
    xv = ca.vertcat(zero, X[0::2], end[0])
    yv = ca.vertcat(zero, X[1::2], end[1])
    dx, dy = xv[1:] - xv[:-1], yv[1:] - yv[:-1]
    f = model.casadi_energy(ca.horzcat(xv, yv), load_p) * il
    if points:
        f = f + casadi_energy(points, Z[0::2], Z[1::2], pt_syms) * il

    # the constraint model's NLP rows (eqopt.constraints): positive multiples of g_k
    if elastic:
        f = f + 0.5 * ea * ca.sumsqr(ext) * (il * il)
        g = [LinkRows.nlp_row(dx, dy, il) - (2 * ext * il + (ext * il) ** 2)]   # |d|^2/l^2 - (1 + e/l)^2
    else:
        g = [LinkRows.nlp_row(dx, dy, il)]
    if pairs:
        ii = [int(a) for a, _ in pairs]
        kk = [int(b) for _, b in pairs]
        g.append(PairRows.nlp_row(xv[ii] - xv[kk], yv[ii] - yv[kk], il))
    xin, yin = xv[1:-1], yv[1:-1]
    for kind, s in zip(kinds, obs_syms):
        g.append(OBSTACLE_KINDS[kind].nlp_row(xin, yin, s, il))
    xw, yw = ca.vertcat(xv, Z[0::2]), ca.vertcat(yv, Z[1::2])   # rows see point m as node N + 1 + m
    for (cls, a, b), s in zip(rows, row_syms):
        g.append(cls.nlp_row(xw, yw, list(a), list(b), s, il))
    nlp = {"x": ca.vertcat(X, Z, ext), "p": P, "f": f, "g": ca.vertcat(*g)}
    return _Compiled(nlp, N, len(pairs), kinds, n_in, {}, n_rows=sum(len(a) for _c, a, _b in rows),
                     n_points=len(points), elastic=elastic)


def constraint_bounds(problem: DiscreteProblem, comp: _Compiled) -> tuple[np.ndarray, np.ndarray]:
    """(lbg, ubg) of a compiled structure's rows: links <= 0, the rest >= 0, bilateral user rows = 0."""
    n_g = comp.n_links + comp.n_pairs + comp.n_inner * len(comp.obstacle_kinds) + comp.n_rows
    lbg = np.concatenate([np.full(comp.n_links, -np.inf), np.zeros(n_g - comp.n_links)])
    ubg = np.concatenate([np.zeros(comp.n_links), np.full(n_g - comp.n_links, np.inf)])
    if comp.n_rows:   # bilateral user rows (g = 0) have an upper bound too
        ubg[n_g - comp.n_rows:] = np.concatenate([np.where(r.bilateral, 0.0, np.inf) * np.ones(len(UserBlock(
            r, problem.N, len(problem.points)).a)) for r in problem.rows])
    return lbg, ubg


def _normalise_pairs(contact_pairs) -> tuple:
    if contact_pairs is None:
        return ()
    arr = np.asarray(contact_pairs, dtype=int).reshape(-1, 2)
    arr = np.sort(arr, axis=1)
    return tuple(sorted({(int(a), int(b)) for a, b in arr if b - a >= 2}))


def structure_key(problem: DiscreteProblem, pairs: tuple) -> tuple[tuple, tuple]:
    """(the cache key of ``problem``'s compiled structure with ``pairs``, (obstacle kinds, user rows, point
    types): what :func:`_build` takes).  The contact distance is in the key: it is baked into the pair rows
    (rows.nlp_row), and a study that changes it must not get a problem compiled for another."""
    kinds = tuple(ob.kind for ob in problem.obstacles)
    blocks = [UserBlock(r, problem.N, len(problem.points)) for r in problem.rows]
    rows = tuple((type(b.rows), tuple(b.a.tolist()), tuple(b.b.tolist())) for b in blocks)
    points = tuple(type(p) for p in problem.points)
    key = (problem.model.structure_key(), pairs, kinds, rows, problem.ea is not None, points, tol.CONTACT_DISTANCE)
    return key, (kinds, rows, points)


class NLPBackend:
    """Energy minimisation with IPOPT for conservative scenes (see the module docstring)."""

    name: ClassVar[str] = "nlp"
    supports_self_contact: ClassVar[bool] = True
    supports_restoration_stop: ClassVar[bool] = True   # solve(..., stop_at_restoration=True)

    def __init__(self):
        self._cache = BoundedCache(CACHE_SIZE, "nlp: compiled structures")
        #: number of structures compiled so far (tests use it to verify caching)
        self.builds = 0
        #: the self-contact loop's remembered pressure continuations (see eqopt.solvers.contact)
        self.continuation_cache = BoundedCache(CONTINUATION_CACHE_SIZE, "nlp: pressure continuations")

    def problem_key(self, problem: DiscreteProblem) -> tuple:
        """Everything a solve of ``problem`` reads, as a hashable key: the structure and the parameter values."""
        return (problem.model.structure_key(), tuple(ob.kind for ob in problem.obstacles),
                self._params(problem).tobytes())

    def applicable(self, problem: DiscreteProblem) -> str | None:
        beyond = beyond_scope(problem, "NLP", rows=True, elastic=True, points=True)
        if beyond:
            return beyond
        if not problem.model.is_conservative:
            from ..loads.registry import kind_names
            names = kind_names(t for t in problem.model.terms if not t.is_conservative)
            return (f"the {names} load terms are not conservative (they have no potential), so there is no "
                    "energy to minimise; use method='equations'")
        return None

    def exact_for(self, problem: DiscreteProblem) -> str | None:
        if self.applicable(problem) is not None:
            return None
        why = ("the shape-dependent load terms make the energy non-convex (pressure: an indefinite quadratic, "
               "the shoelace area)" if problem.model.has_live_terms else "an obstacle other than a half-plane is a non-convex constraint")
        return f"conservative but non-convex: {why}; energy minimisation with IPOPT"

    def _compiled(self, problem: DiscreteProblem, pairs: tuple, options: SolveOptions) -> _Compiled:
        key, (kinds, rows, points) = structure_key(problem, pairs)
        return self._cache.get_or_build(key, lambda: self._compile(problem, pairs, options, kinds, rows, points))

    def _compile(self, problem: DiscreteProblem, pairs: tuple, options: SolveOptions, kinds, rows, points) -> _Compiled:
        comp = _build(problem.model, pairs, kinds, rows, problem.ea is not None, points)
        if pairs:   # only the pair rows are new: their derivatives are added to the contact-free structure's
            from .nlp_derivatives import base_parts, composed
            base = self._compiled(problem, (), options)
            if "base" not in base.parts:
                base.parts["base"] = base_parts(base.nlp)
            comp = replace(comp, derivatives=composed(base.parts["base"], comp.nlp, comp.n_links, comp.n_pairs))
        self.builds += 1
        return comp

    @staticmethod
    def _params(problem: DiscreteProblem) -> np.ndarray:
        m = problem.model
        vals = [m.parameters(), np.asarray(problem.end, dtype=float), [1.0 / problem.l]]
        for ob in problem.obstacles:
            vals.append(ob.nlp_parameters())
        for r in problem.rows:
            vals.append(r.nlp_parameters())
        for pt in problem.points:
            vals.append(pt.parameters())
        if problem.ea is not None:
            vals.append([problem.ea])
        return np.concatenate([np.asarray(v, dtype=float).ravel() for v in vals])

    @staticmethod
    def _x0(problem, nodes: np.ndarray, points: np.ndarray | None = None) -> np.ndarray:
        """The NLP's start from node positions (N+1, 2): the interior coordinates, the free points (``points``, or
        :func:`~eqopt.constraints.points.start_positions`), then with elastic links the extensions
        ``max(|d_j| - l, 0)``."""
        nodes = np.asarray(nodes, dtype=float)
        x = nodes[1:-1].ravel()
        if problem.points:
            P = len(problem.points)
            if points is None or np.shape(points) != (P, 2):
                points = start_positions(problem.rows, problem.N, P, nodes)
            x = np.concatenate([x, np.asarray(points, dtype=float).ravel()])
        if problem.ea is None:
            return x
        return np.concatenate([x, np.maximum(np.hypot(*np.diff(nodes, axis=0).T) - problem.l, 0.0)])

    def _warm_point(self, problem, comp: _Compiled, pairs: tuple, warm: WarmState | None):
        """(x0, lam_g0 or None) from the warm state; lam_g0 None means a cold solve."""
        x0, lam0 = self._warm_coordinates(problem, comp, pairs, warm)
        return self._x0(problem, np.vstack([problem.start, x0.reshape(-1, 2), problem.end]),
                        None if warm is None else warm.points), lam0

    def _warm_coordinates(self, problem, comp: _Compiled, pairs: tuple, warm: WarmState | None):
        N = problem.N
        if warm is None or (warm.x is None and warm.nodes is None):
            return cold_guess(problem)[1:-1].ravel(), None
        x0 = warm.sized("x", 2 * (N - 1))
        if x0 is None:
            if np.shape(warm.nodes) != (N + 1, 2):
                return cold_guess(problem)[1:-1].ravel(), None
            x0 = np.asarray(warm.nodes, dtype=float)[1:-1].ravel()
        lam_links = warm.sized("lam_links", N)
        if lam_links is None and warm.sized("tension", N) is not None:
            # invert T = 2 lam |d| / l
            nodes = np.vstack([problem.start, x0.reshape(-1, 2), problem.end])
            ln = np.hypot(*link_vectors(nodes).T)
            lam_links = warm.sized("tension", N) * problem.l / (2.0 * np.maximum(ln, 1e-300))
        if lam_links is None:
            return x0, None
        lam_pairs = np.zeros(len(pairs))
        old_lam = np.asarray(warm.lam_pairs if warm.lam_pairs is not None else [], dtype=float).ravel()
        if warm.lam_pairs is None and warm.contact_forces is not None:   # another back-end's contact forces:
            nodes = np.vstack([problem.start, x0.reshape(-1, 2), problem.end])   # invert F = 2 |lam| d / (c^2 l)
            dist = np.array([np.hypot(*(nodes[i] - nodes[k])) for i, k in warm.pairs()]).reshape(-1)
            old_lam = -np.asarray(warm.contact_forces, float).ravel() * tol.CONTACT_DISTANCE ** 2 * problem.l \
                / (2.0 * np.maximum(dist, 1e-300))
        old = {tuple(map(int, pr)): float(v) for pr, v in zip(warm.pairs(), old_lam)}
        for k, pr in enumerate(pairs):
            lam_pairs[k] = old.get(pr, 0.0)
        n_obs = comp.n_inner * len(comp.obstacle_kinds)
        lam_obs = np.zeros(n_obs)
        if warm.obstacle_kinds == tuple(comp.obstacle_kinds) and warm.sized("lam_obs", n_obs) is not None:
            lam_obs = warm.sized("lam_obs", n_obs)
        return x0, np.concatenate([lam_links, lam_pairs, lam_obs, np.zeros(comp.n_rows)])

    def solve(self, problem: DiscreteProblem, options: SolveOptions, warm: WarmState | None = None,
              contact_pairs: np.ndarray | None = None, stop_at_restoration: bool = False) -> RawSolution:
        """``stop_at_restoration``: a warm run ends on entering IPOPT's restoration (CONTACT.stop_at_restoration)."""
        why = self.applicable(problem)
        if why:
            return RawSolution(nodes=initial_guess(problem), tension=np.zeros(problem.N),
                               status=Status.NUMERICAL_ERROR, native_status="not_applicable", iterations=0,
                               solve_time=0.0, solver="ipopt", message=why)
        pairs = _normalise_pairs(contact_pairs)
        t0 = time.perf_counter()
        if multilevel_applies(problem) and not pairs and not problem.points and (warm is None or warm.barrier != "cold"):
            # large N: IPOPT's build and factorisations grow faster than N; Newton is banded (multilevel)
            fine = coarse_to_fine(lambda coarse, start=None: self.solve(coarse, options, start), problem, options, warm)
            if fine is not None:
                return fine.with_(solve_time=time.perf_counter() - t0)
        comp = self._compiled(problem, pairs, options)
        x0, lam0 = self._warm_point(problem, comp, pairs, warm)
        if warm is not None and warm.barrier == "cold":
            lam0 = None  # primal start only, default barrier (the start is far from the solution)
        resto = stop_at_restoration and lam0 is not None
        comp.solver("warm" if lam0 is not None else "cold", options, resto)  # build the instance outside the timing
        setup = time.perf_counter() - t0
        p = self._params(problem)
        lbg, ubg = constraint_bounds(problem, comp)
        evidence = Evidence()
        t1 = time.perf_counter()
        out, total_iters = None, 0
        if warm is None and options.max_iter > COLD_OBSTACLE_PROBE_ITER and not all(o.is_convex for o in problem.obstacles):
            out, native, total_iters = self._probe_sides(problem, comp, options, p, lbg, ubg)
        if out is None:   # no probe, or neither side converged within it: the full-length runs, as before
            out, native, iters = self._run(comp, options, "warm" if lam0 is not None else "cold", x0, lam0, p, lbg,
                                           ubg, resto)
            total_iters += iters
        if lam0 is not None and ipopt_status(native) is not Status.SOLVED and options.restart:  # else: follow only
            retry = f"warm-started solve ended with {native}; retried from the cold start"
            kept = (out, native) if ipopt_status(native) is Status.INACCURATE and cfg.NLP.keep_acceptable else None
            out, native, iters = self._run(comp, options, "cold", self._x0(problem, cold_guess(problem)), None, p, lbg,
                                           ubg)
            total_iters += iters
            if kept is not None and ipopt_status(native) is not Status.SOLVED:   # an answer is not traded for a
                retry += f", which ended with {native}: the warm answer is kept"   # failure (docs/jobcost.md, round 6)
                out, native = kept
            evidence = evidence.replace(warm_retry=retry)
        if problem.obstacles and ipopt_status(native) in (Status.INFEASIBLE, Status.NUMERICAL_ERROR) \
                and (lam0 is None or evidence.warm_retry):
            # local infeasibility is often the start's side of an obstacle: try the arc on the other side
            other = -cold_bulge(problem)
            out2, native2, iters2 = self._run(comp, options, "cold", self._x0(problem, cold_guess(problem, other)),
                                              None, p, lbg, ubg)
            total_iters += iters2
            evidence = evidence.replace(bulge_retry=f"{native} from the {'arch' if other < 0 else 'sag'}; "
                                                    f"retried the other side: {native2}")
            if ipopt_status(native2) is Status.SOLVED or ipopt_status(native) is not Status.INFEASIBLE:
                out, native = out2, native2
        solve_time = time.perf_counter() - t1
        return self._unpack(problem, comp, pairs, out, native, total_iters, solve_time, setup, evidence)

    def _probe_sides(self, problem, comp, options, p, lbg, ubg):
        """Cold among non-convex obstacles: each side's arc (the load's side first) for at most
        COLD_OBSTACLE_PROBE_ITER iterations; (out, native, iterations) of the first that converges, else
        (None, native, iterations spent) and the caller runs its full-length solves."""
        probe, spent, native = options.replace(max_iter=COLD_OBSTACLE_PROBE_ITER), 0, ""
        for bulge in (cold_bulge(problem), -cold_bulge(problem)):
            out, native, iters = self._run(comp, probe, "cold", self._x0(problem, cold_guess(problem, bulge)), None,
                                           p, lbg, ubg)
            spent += iters
            if ipopt_status(native) is Status.SOLVED:
                return out, native, spent
        return None, native, spent

    @staticmethod
    def _run(comp: _Compiled, options: SolveOptions, which: str, x0, lam0, p, lbg, ubg, resto_stop: bool = False):
        solver = comp.solver(which, options, resto_stop)
        args = {"x0": x0, "p": p, "lbg": lbg, "ubg": ubg}
        if comp.elastic:   # x = coordinates (free), then the extensions >= 0
            args["lbx"] = np.concatenate([np.full(2 * (comp.n_inner + comp.n_points), -np.inf), np.zeros(comp.n_links)])
        if lam0 is not None:
            args["lam_g0"] = lam0
            args["lam_x0"] = np.zeros_like(x0)
        try:
            out = solver(**args)
            st = solver.stats()
            native, iters = str(st.get("return_status", "unknown")), int(st.get("iter_count", 0))
            if resto_stop and native == "Maximum_Iterations_Exceeded" and iters < options.max_iter:
                native = RESTORATION_STOP   # IPOPT's report of max_resto_iter, before the iteration limit
            return out, native, iters
        except RuntimeError as exc:  # CasADi raises on evaluation errors (NaN in a function)
            return {"x": np.asarray(x0), "lam_g": np.zeros(lbg.size), "f": np.nan,
                    "error": str(exc)}, "NonIpopt_Exception_Thrown", 0

    def _unpack(self, problem, comp, pairs, out, native, iters, solve_time, setup, evidence) -> RawSolution:
        N, l = problem.N, problem.l
        xz = np.asarray(out["x"], dtype=float).ravel()
        x = xz[:2 * (N - 1)]   # (the free points, then with elastic links the extensions follow)
        points = xz[2 * (N - 1):2 * (N - 1 + comp.n_points)].reshape(-1, 2)
        lam = np.asarray(out["lam_g"], dtype=float).ravel()
        nodes = np.vstack([problem.start, x.reshape(-1, 2), problem.end])
        d = link_vectors(nodes)
        ln = np.hypot(d[:, 0], d[:, 1])
        lam_links = lam[:N]
        tension = 2.0 * lam_links * ln / l
        k0 = N
        lam_pairs = lam[k0:k0 + len(pairs)]
        k0 += len(pairs)
        lam_obs = lam[k0:k0 + comp.n_inner * len(comp.obstacle_kinds)]
        lam_rows = lam[k0 + lam_obs.size:]
        active = tol.ACTIVE_FORCE_NODAL * l  # scaled nodal load unit is q l = l

        contacts = []
        if pairs:   # every pair at once (the same arithmetic, element by element, as one pair at a time)
            ik = np.array(pairs, dtype=int)
            gap = nodes[ik[:, 0]] - nodes[ik[:, 1]]
            F = 2.0 * np.maximum(-lam_pairs, 0.0) * np.hypot(gap[:, 0], gap[:, 1]) / (tol.CONTACT_DISTANCE ** 2 * l)
            contacts = [(int(ik[q, 0]), int(ik[q, 1]), float(F[q])) for q in np.flatnonzero(F > active)]
        obstacle_forces = []
        n_in = comp.n_inner
        for o, ob in enumerate(problem.obstacles):
            lm = np.maximum(-lam_obs[o * n_in:(o + 1) * n_in], 0.0)
            F = ob.nlp_force(lm, nodes[1:-1], l)
            for node in np.flatnonzero(F > active):
                obstacle_forces.append((node + 1, o, float(F[node])))
        row_forces, k0 = [], 0
        for q, r in enumerate(problem.rows):   # a user row g / l >= 0: its multiplier is -lam
            m = len(UserBlock(r, N, comp.n_points).a)
            for i in np.flatnonzero((-lam_rows[k0:k0 + m] > active) | r.bilateral):
                row_forces.append((q, i, float(-lam_rows[k0 + i])))
            k0 += m

        status = ipopt_status(native)
        msg = ""
        if "error" in out:
            msg = f"CasADi/IPOPT raised: {out['error']}"
        if tension.size and np.min(tension) < -tol.CHECK_TENSION_RTOL * max(float(np.max(tension)), l):
            evidence = evidence.replace(negative_multiplier=float(np.min(tension)))
        energy = elastic_energy(problem, nodes) + (point_loads(problem.points, points)[1] if comp.n_points else 0.0)
        warm = WarmState(x=x, lam_g=lam, lam_links=lam_links, contact_pairs=np.array(pairs, dtype=int).reshape(-1, 2),
                         lam_pairs=lam_pairs, lam_obs=lam_obs, obstacle_kinds=tuple(comp.obstacle_kinds),
                         points=points.copy() if comp.n_points else None)
        return RawSolution(nodes=nodes, tension=tension, status=status, native_status=native, iterations=iters,
                           solve_time=solve_time, solver="ipopt", setup_time=setup, energy=energy,
                           contacts=np.array(contacts, dtype=float).reshape(-1, 3),
                           obstacle_forces=np.array(obstacle_forces, dtype=float).reshape(-1, 3),
                           row_forces=np.array(row_forces, dtype=float).reshape(-1, 3), points=points,
                           message=msg, evidence=evidence, warm=warm)
