"""Shooting along the exact discrete recursion: candidates and a global scan for direction-only loads.

When every lumped link load depends only on the link's direction (gravity and weight, bridge,
wind, pressure, a slope load: :class:`~eqopt.discrete.LoadModel`; no obstacle and no self-contact
row), the nodal balances of the taut discrete string are an exact recursion from the left support.
With ``t_j = T_j e(a_j)`` the tension vector of link j and ``f_j(a)`` the load on link j at angle a
(half to each end node), node j balances iff

    ``t_j + f_j(a_j) / 2 = t_{j-1} - f_{j-1}(a_{j-1}) / 2 =: v_j``,

so ``(T_0, a_0)`` determine every link: given ``v_j``, the angle ``a_j`` solves
``cross(e(a), v_j - f_j(a)/2) = 0`` (scalar Newton from the predictor ``angle(v_j - f_j(a_{j-1})/2)``,
the root continuing the previous direction), ``T_j = e(a_j) . (v_j - f_j(a_j)/2)`` and
``v_{j+1} = v_j - f_j(a_j)``.  An equilibrium with every link taut and T > 0 is a root of the
2-parameter map ``(T_0, a_0) -> (r_N - end) / l`` (the right-end miss in link lengths).

:func:`shooting_search` evaluates the map on a grid over the tension-positive domain (log T_0 x a_0,
vectorised: N x M numpy), refines the cells over which the miss can vanish (0 inside the convex hull of
the corner misses, or next to the domain's edge) by a damped 2-D Newton (finite differences, all
cells at once; a shot is *dead* when some link would need T < 0 or its angle equation has no
continuing root, so the refinement stays in the domain), glues single-kink states from shots of both
supports that reach a low tension at the same node (:func:`glued_kinks`), and returns

* the roots and glued kinks as nodes and tensions: **starts** for the active-set Newton and the
  independent check (the shooting alone never makes an answer), and
* the smallest miss reached: evidence that no equilibrium with every link taut and T > 0 exists, at
  the scan's resolution, on the continuing branch of each angle equation.

Where the tension stays near a nodal load over many links the map is exponentially sensitive (a
deviation grows by ~(1 + nodal load / T) per link): its roots' basins are far narrower than a grid
cell and the scan cannot exclude them (measured: the kinked g - p arch at p/g = 1.536, N = 100,
tension 1.1-1.6 nodal loads on every link).  For level, mirror-symmetric scenes
:mod:`eqopt.solvers.symmetric_shooting` reaches those by a 1-D sign-change search.  States with
zero-tension or slack links lie outside the shooting domain; the back-end says so in its evidence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import settings as cfg

__all__ = ["ShootingReport", "shooting_applicable", "shooting_search", "shoot", "glued_kinks"]


def shooting_applicable(problem, contact_pairs=None) -> str | None:
    """None when the exact recursion holds for ``problem``, else why not."""
    if problem.obstacles:
        return "obstacles: contact forces enter the nodal balances"
    if contact_pairs is not None and np.size(contact_pairs):
        return "self-contact pairs enter the nodal balances"
    if problem.N < 2:
        return "fewer than two links"
    if problem.model.is_positional:
        return "a load term depends on where the links are (snow shadowing or drift), not on one link alone"
    if problem.N > cfg.SHOOTING.max_segments:
        return f"N = {problem.N} > SHOOTING.max_segments = {cfg.SHOOTING.max_segments}"
    return None


def _closed_form(term):
    """(fx, fy, gx, gy) of a live term per link length, as a function of (c, s, |c|), or None.

    The term's one link-force expression (:attr:`~eqopt.loads.base.LoadTerm.link_force`) at ``d = (c, s)``
    on a link of unit length (a direction-only link load is homogeneous of degree 1 in (d, l)), and its
    a-derivative by forward-mode AD along ``dd/da = (-s, c)`` (:func:`eqopt.loads.expression.rate`;
    checked against ``link_forces`` / ``link_jacobian`` in tests/test_certificate.py).  None for terms
    without an expression (a SlopeLoad: its callables go through link_forces / link_jacobian)."""
    from ..loads.expression import rate
    force = getattr(term, "link_force", None)
    if force is None:
        return None
    q = term.intensity
    return lambda c, s, ac: rate(force, q, c, s, -s, c, 1.0)


class _LinkLoad:
    """The load on one link at angle a (vectorised over a): f_j(a) and df_j/da, scaled units."""

    def __init__(self, problem):
        self.l = problem.l
        live = tuple(t for t in problem.model.terms if not t.is_dead)
        forms = [_closed_form(t) for t in live]
        self.fast = tuple(f for f in forms if f is not None)
        self.generic = tuple(t for t, f in zip(live, forms) if f is None)
        self.W = np.asarray(problem.model.link_weight, dtype=float)
        self.uniform = bool(np.all(self.W == self.W[0]))

    def signed(self, c, s, j: int, sign: float, derivative: bool = True):
        fx, fy, gx, gy = self(c, s, j, derivative)
        if sign < 0:
            return -fx, -fy, (None if gx is None else -gx), (None if gy is None else -gy)
        return fx, fy, gx, gy

    def __call__(self, c: np.ndarray, s: np.ndarray, j: int, derivative: bool = True):
        l = self.l
        fx = np.zeros(c.size)
        fy = np.full(c.size, -self.W[j])
        gx, gy = np.zeros(c.size), np.zeros(c.size)
        ac = np.abs(c)
        for form in self.fast:
            ax, ay, bx, by = form(c, s, ac)
            fx += l * ax
            fy += l * ay
            gx += l * bx
            gy += l * by
        if self.generic:
            d = np.empty((c.size, 2))
            d[:, 0] = l * c
            d[:, 1] = l * s
            for t in self.generic:
                f = t.link_forces(d, l)
                fx += f[:, 0]
                fy += f[:, 1]
                if derivative:
                    J = t.link_jacobian(d, l)
                    # df/da = J (dd/da), dd/da = l (-s, c) = (-d_y, d_x)
                    gx += J[:, 0, 1] * d[:, 0] - J[:, 0, 0] * d[:, 1]
                    gy += J[:, 1, 1] * d[:, 0] - J[:, 1, 0] * d[:, 1]
        return fx, fy, gx, gy


@dataclass
class _Shots:
    angles: np.ndarray    # (M, N)
    tension: np.ndarray   # (M, N)
    alive: np.ndarray     # (M,) every link tensioned and every angle equation solved
    miss: np.ndarray      # (M, 2) (r_N - end) / l, nan where dead


def shoot(problem, T0: np.ndarray, a0: np.ndarray, load: _LinkLoad | None = None, *,
          backward: bool = False, first: int = 0) -> _Shots:
    """Shoot from the left support with first-link tensions ``T0`` and angles ``a0`` (arrays (M,)), or
    with ``backward`` from the right support with the last link's (the balance ``t_j - f_j/2 =
    t_{j+1} + f_{j+1}/2``: the forward recursion with the load negated, links in reverse order).

    ``first`` > 0 (forward only) starts at link ``first`` instead, with ``T0`` the tension vector's
    length there and the balance of node ``first`` not imposed (the symmetric shooting imposes it).
    Only the shots still alive are advanced (dead ones keep nan angles from the link where they died).
    """
    load = load or _LinkLoad(problem)
    N, l = problem.N, problem.l
    S = cfg.SHOOTING
    sg = -1.0 if backward else 1.0
    order = np.arange(N)[::-1] if backward else np.arange(first, N)
    T0 = np.asarray(T0, dtype=float).ravel()
    a0 = np.asarray(a0, dtype=float).ravel()
    M = a0.size
    A = np.full((M, N), np.nan)
    T = np.full((M, N), np.nan)
    A[:, order[0]], T[:, order[0]] = a0, T0
    idx = np.flatnonzero(np.isfinite(T0) & (T0 > 0.0) & np.isfinite(a0))
    a = a0[idx]
    c, s = np.cos(a), np.sin(a)
    fx, fy, _, _ = load.signed(c, s, order[0], sg, derivative=False)
    vx = T0[idx] * c - 0.5 * fx
    vy = T0[idx] * s - 0.5 * fy
    for j in order[1:]:
        if not idx.size:
            break
        if not load.uniform:
            fx, fy, _, _ = load.signed(c, s, j, sg, derivative=False)
        a = np.arctan2(vy - 0.5 * fy, vx - 0.5 * fx)      # predictor: this link's load at the previous angle
        ok = np.zeros(idx.size, dtype=bool)
        step = np.zeros(idx.size)
        for _ in range(S.angle_newton_iter):
            c, s = np.cos(a), np.sin(a)
            fx, fy, gx, gy = load.signed(c, s, j, sg)
            ux, uy = vx - 0.5 * fx, vy - 0.5 * fy
            phi = c * uy - s * ux
            dphi = -(c * ux + s * uy) - 0.5 * (c * gy - s * gx)
            with np.errstate(divide="ignore", invalid="ignore"):
                step = np.clip(-phi / dphi, -S.angle_max_step, S.angle_max_step)
            step = np.where(np.isfinite(step), step, S.angle_max_step)
            a = a + step
            # Newton converges quadratically: after a step below angle_tol the error is ~ step^2
            ok = np.abs(step) <= S.angle_tol
            if ok.all():
                break
        # the last evaluation was at a - step: first-order update (error ~ |f''| step^2 <= round-off)
        fx, fy = fx + gx * step, fy + gy * step
        c, s = np.cos(a), np.sin(a)
        ux, uy = vx - 0.5 * fx, vy - 0.5 * fy
        Tj = c * ux + s * uy
        ok &= (np.abs(c * uy - s * ux) <= S.angle_residual_rtol * (1.0 + np.abs(Tj))) & (Tj >= 0.0)
        A[idx, j], T[idx, j] = a, Tj
        vx, vy = vx - fx, vy - fy
        if not ok.all():
            A[idx[~ok], j] = np.nan
            idx, a, c, s, vx, vy, fx, fy = (x[ok] for x in (idx, a, c, s, vx, vy, fx, fy))
    alive = np.zeros(M, dtype=bool)
    alive[idx] = True
    miss = np.full((M, 2), np.nan)
    Aa = A[idx, first:]
    chord = problem.end - problem.start
    miss[idx, 0] = sg * (l * np.cos(Aa).sum(axis=1) - chord[0]) / l
    miss[idx, 1] = sg * (l * np.sin(Aa).sum(axis=1) - chord[1]) / l
    return _Shots(A, T, alive, miss)


@dataclass(frozen=True)
class ShootingReport:
    """What a shooting search found: starts (nodes (N+1, 2), tensions (N,)) and its evidence.

    ``kind``: "2-D scan" (:func:`shooting_search`) or "symmetric"
    (:func:`eqopt.solvers.symmetric_shooting.symmetric_search`);
    ``best_miss``: the smallest miss reached (link lengths: the right-end miss of the 2-D scan, the
    half-span miss of the symmetric search) over the tension-positive domain; ``resolution``: grid
    steps ((log T_0 ratio, a_0 in rad), or (the one parameter's step,)); ``domain``: the range scanned
    (the first link's tension, scaled units, or the middle slope); ``refined``: cells refined or
    brackets bisected."""

    kind: str
    roots: tuple
    kinks: tuple
    samples: int
    alive: int
    best_miss: float
    resolution: tuple
    domain: tuple[float, float]
    refined: int
    time: float

    def describe(self) -> str:
        if self.kind == "symmetric":
            return (f"symmetric shooting (exact recursion from the middle, T > 0, every link taut, mirror-symmetric "
                    f"states only): {self.samples} samples ({self.alive} tension-positive) of the middle "
                    f"{'slope' if self.domain[0] < 0 else 'link tension'} over [{self.domain[0]:.3g}, "
                    f"{self.domain[1]:.3g}] (step {self.resolution[0]:.3g}), {self.refined} sign change(s) "
                    f"bisected; best half-span miss {self.best_miss:.3g} link lengths; {len(self.roots)} start(s)")
        return (f"shooting scan (exact recursion, T > 0, every link taut): {self.samples} samples "
                f"({self.alive} tension-positive), grid steps x{self.resolution[0]:.3g} in T_0 and "
                f"{self.resolution[1]:.3g} rad in a_0 over T_0 in [{self.domain[0]:.3g}, {self.domain[1]:.3g}], "
                f"{self.refined} cells over which the miss can vanish refined by 2-D Levenberg-Marquardt; best "
                f"right-end miss {self.best_miss:.3g} link lengths; {len(self.roots)} root(s); {len(self.kinks)} "
                "single-kink state(s) glued from both ends")


def _nodes(problem, angles: np.ndarray) -> np.ndarray:
    r = np.zeros((problem.N + 1, 2))
    r[1:] = problem.l * np.cumsum(np.stack([np.cos(angles), np.sin(angles)], axis=1), axis=0)
    r[0] = problem.start
    return r


def _norm(miss: np.ndarray) -> np.ndarray:
    out = np.hypot(miss[:, 0], miss[:, 1])
    return np.where(np.isfinite(out), out, np.inf)


def _refine(problem, load, p: np.ndarray):
    """Levenberg-Marquardt on p = (log T_0, a_0) (K, 2) towards miss = 0, every candidate at once.

    One vectorised shot per step: the trial points and their forward-difference neighbours, so an
    accepted trial brings its Jacobian along."""
    S = cfg.SHOOTING
    K = p.shape[0]
    h = S.fd_step
    E = np.array([[0.0, 0.0], [h, 0.0], [0.0, h]])

    def evaluate(q):
        sh = shoot(problem, np.exp(np.concatenate([q[:, 0] + e[0] for e in E])),
                   np.concatenate([q[:, 1] + e[1] for e in E]), load)
        F = sh.miss[:K]
        J = np.stack([(sh.miss[K:2 * K] - F) / h, (sh.miss[2 * K:] - F) / h], axis=2)   # (K, 2, 2)
        return F, J

    F, J = evaluate(p)
    nF = _norm(F)
    mu = np.full(K, 1e-3)
    for _ in range(S.refine_iter):
        live = (nF > S.root_miss) & np.isfinite(nF) & (mu < 1e8)
        if not live.any():
            break
        JT = np.transpose(J, (0, 2, 1))
        JTJ = JT @ J
        scale = np.trace(JTJ, axis1=1, axis2=2)[:, None, None]
        with np.errstate(all="ignore"):
            dp = np.linalg.solve(np.nan_to_num(JTJ + mu[:, None, None] * scale * np.eye(2)[None]) + 1e-300 * np.eye(2),
                                 np.nan_to_num(-(JT @ F[:, :, None])))[:, :, 0]
        dp = np.where(live[:, None] & np.all(np.isfinite(dp), axis=1)[:, None], dp, 0.0)
        dp = np.clip(dp, -S.refine_max_step, S.refine_max_step)
        F2, J2 = evaluate(p + dp)
        n2 = _norm(F2)
        better = live & (n2 < nF) & np.all(np.isfinite(J2), axis=(1, 2))
        p = np.where(better[:, None], p + dp, p)
        F = np.where(better[:, None], F2, F)
        J = np.where(better[:, None, None], J2, J)
        nF = np.where(better, n2, nF)
        mu = np.where(better, np.maximum(mu / 10.0, 1e-9), mu * 10.0)
    return p, nF


def _candidate_cells(miss: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Grid cells (i, j) (lower-left corner; angles wrap) over which the miss field can vanish.

    A cell whose four corners are alive can hold a zero of the (bilinearly interpolated) miss only
    if 0 lies in the convex hull of the corner misses, i.e. no angular gap between them exceeds pi.
    A cell with two or three alive corners (next to the domain's edge, where some link's tension
    reaches 0) is a candidate when its smallest corner miss is below the spread (rms distance from their mean) of its corner misses.
    Returns the candidate cells (flat indices of their lower-left corner) and their smallest miss.
    """
    nT, nA, _ = miss.shape
    corners = np.stack([miss[:-1, :], miss[1:, :], np.roll(miss, -1, axis=1)[:-1, :],
                        np.roll(miss, -1, axis=1)[1:, :]], axis=2)          # (nT-1, nA, 4, 2)
    alive = np.all(np.isfinite(corners), axis=3)
    n_alive = alive.sum(axis=2)
    norm = np.where(alive, np.hypot(corners[..., 0], corners[..., 1]), np.inf)
    theta = np.where(alive, np.arctan2(corners[..., 1], corners[..., 0]), np.nan)
    th = np.sort(np.where(alive, theta, 0.0), axis=2)
    gaps = np.diff(th, axis=2)
    wrap = th[..., 0] + 2.0 * np.pi - th[..., 3]
    inside = (n_alive == 4) & (np.maximum(gaps.max(axis=2), wrap) <= np.pi)
    with np.errstate(invalid="ignore"):
        mean = np.nansum(np.where(alive[..., None], corners, 0.0), axis=2) / np.maximum(n_alive, 1)[..., None]
        spread = np.sqrt(np.nansum(np.where(alive, np.sum((corners - mean[:, :, None, :]) ** 2, axis=3), 0.0),
                                   axis=2) / np.maximum(n_alive, 1))
    low = norm.min(axis=2)
    edge = (n_alive >= 2) & (n_alive < 4) & (low <= spread)
    flat = np.flatnonzero((inside | edge).ravel())
    return flat, low.ravel()[flat]


def shooting_search(problem, load: _LinkLoad | None = None) -> ShootingReport:
    """Scan the shooting map over the tension-positive domain, refine the cells over which the miss
    can vanish, return the roots and the evidence (see the module docstring)."""
    import time
    t0 = time.perf_counter()
    S = cfg.SHOOTING
    load = load or _LinkLoad(problem)
    l, L = problem.l, problem.length
    T_lo, T_hi = S.tension_min_nodal * l, S.tension_max_length * L
    logT = np.linspace(np.log(T_lo), np.log(T_hi), S.tension_samples)
    ang = -np.pi + (2.0 * np.pi / S.angle_samples) * np.arange(S.angle_samples)
    LT, AA = np.meshgrid(logT, ang, indexing="ij")
    grid = shoot(problem, np.exp(LT.ravel()), AA.ravel(), load)
    back = shoot(problem, np.exp(LT.ravel()), AA.ravel(), load, backward=True)
    kinks = glued_kinks(problem, grid, back, float(problem.model.nodal_scale))
    n = _norm(grid.miss)
    cells, low = _candidate_cells(grid.miss.reshape(LT.shape + (2,)))
    cells = cells[np.argsort(low)][:S.refine_cells]
    roots, best_miss = [], float(np.min(n)) if n.size else np.inf
    if cells.size:
        i, j = np.unravel_index(cells, (LT.shape[0] - 1, LT.shape[1]))
        # start each cell's refinement at its centre
        p0 = np.column_stack([0.5 * (logT[i] + logT[i + 1]), ang[j] + np.pi / S.angle_samples])
        p, nF = _refine(problem, load, p0)
        fin = shoot(problem, np.exp(p[:, 0]), p[:, 1], load)
        nF = _norm(fin.miss)
        best_miss = min(best_miss, float(np.min(nF)))
        seen = []
        for k in np.argsort(nF):
            if nF[k] > S.root_miss:
                break
            key = (round(float(p[k, 0]), 6), round(float(np.angle(np.exp(1j * p[k, 1]))), 6))
            if key in seen:
                continue
            seen.append(key)
            r = _nodes(problem, fin.angles[k])
            r[-1] = problem.end   # the miss is below root_miss link lengths: Newton closes it
            roots.append((r, fin.tension[k].copy()))
    res = (float(np.exp(logT[1] - logT[0])) if logT.size > 1 else 1.0, float(2.0 * np.pi / S.angle_samples))
    return ShootingReport("2-D scan", tuple(roots), tuple(kinks), int(grid.alive.size), int(np.sum(grid.alive)),
                          best_miss, res, (float(T_lo), float(T_hi)), int(cells.size), time.perf_counter() - t0)


def glued_kinks(problem, left: _Shots, right: _Shots, nodal: float) -> list:
    """Single-kink candidates: a left shot and a right shot that both reach a low tension at the same
    node k (at most SHOOTING.kink_tension_nodal nodal loads on the links either side) at nearby
    positions, glued there (left links before k, right links from k) and closed onto the support.

    A discrete kink is where the continuing branch of the angle equation is the wrong one (T -> 0
    at the kink node, two roots); gluing the two arcs reaches it without following the switch.
    Returns up to SHOOTING.kink_candidates (nodes, tensions), closest first."""
    S = cfg.SHOOTING
    N, l = problem.N, problem.l
    tau = S.kink_tension_nodal * nodal
    with np.errstate(invalid="ignore"):
        PL = l * np.cumsum(np.stack([np.cos(left.angles), np.sin(left.angles)], axis=2), axis=1)   # node k+1
        rev = np.cumsum(np.stack([np.cos(right.angles), np.sin(right.angles)], axis=2)[:, ::-1], axis=1)[:, ::-1]
        PR = problem.end[None, None, :] - l * rev                                                    # node k
        lowL = left.tension <= tau
        lowR = right.tension <= tau
    found = []
    for k in range(1, N):
        iL = np.flatnonzero(lowL[:, k - 1] & np.isfinite(PL[:, k - 1, 0]))
        iR = np.flatnonzero(lowR[:, k] & np.isfinite(PR[:, k, 0]))
        if not (iL.size and iR.size):
            continue
        d = np.hypot(PL[iL, k - 1, 0][:, None] - PR[iR, k, 0][None, :], PL[iL, k - 1, 1][:, None] - PR[iR, k, 1][None, :])
        m = np.unravel_index(int(np.argmin(d)), d.shape)
        if d[m] <= S.kink_match_links * l:
            found.append((float(d[m]), k, int(iL[m[0]]), int(iR[m[1]])))
    out, used = [], []
    for dist, k, mL, mR in sorted(found):
        if len(out) >= S.kink_candidates:
            break
        if any(abs(k - u) < 3 for u in used):
            continue
        used.append(k)
        angles = np.concatenate([left.angles[mL, :k], right.angles[mR, k:]])
        T = np.concatenate([left.tension[mL, :k], right.tension[mR, k:]])
        out.append((_close_angles(problem, angles), np.maximum(T, 0.0)))
    return out


def _close_angles(problem, a: np.ndarray) -> np.ndarray:
    """Nodes of the chain with link angles ``a`` corrected (minimum norm, Gauss-Newton) to end on the support."""
    l = problem.l
    for _ in range(cfg.SHOOTING.close_iter):
        miss = l * np.array([np.cos(a).sum(), np.sin(a).sum()]) - (problem.end - problem.start)
        if np.max(np.abs(miss)) <= 1e-14:
            break
        J = l * np.vstack([-np.sin(a), np.cos(a)])      # d(end)/d(a), (2, N)
        a = a - J.T @ np.linalg.lstsq(J @ J.T, miss, rcond=None)[0]
    r = _nodes(problem, a)
    r[-1] = problem.end
    return r
