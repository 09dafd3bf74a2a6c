"""Solve an axisymmetric membrane: energy minimisation with complementarity (CasADi ``nlpsol`` + IPOPT).

Discretisation: nodes i = 0..N at material arc lengths s_i (uniform, spacing l = L / N), positions
(r_i, z_i); link j has the material length l_j = the chord of the pattern's own surface of revolution
(:meth:`~eqopt.membrane.scene.Pattern.chords`; = l for a disc or a cylinder).  Scaled coordinates
x^ = x / Lref (Lref = the largest pattern radius, at least L/100), load intensities divided by
P = max(|p|, |w|, |q|)::

    minimise   f = ( -p^ V^(r, z) + sum_j W^_j (a_j z^_j + (1 - a_j) z^_j+1) ) / (2 pi l^)
    subject to g_j = |d^_j|^2 / l^_j^2 - 1 <= 0            (meridian links, j = 0..N-1)
               0 <= r^_i <= R0_i / Lref                       (hoops: a circle can wrinkle, not stretch;
                                                              left out where the links imply it, see implied_hoops)
               support coordinates fixed by equal bounds

``V`` is the exact volume of the polygonal meridian revolved (see :mod:`eqopt.membrane.check`),
``W_j`` the weight of band j (self-weight on the pattern area pi (R0_j + R0_j+1) ds_j plus snow), shared
between its nodes as ``a_j : 1 - a_j`` by linear interpolation over the band (:func:`~eqopt.membrane.check.band_split`),
the same way the discrete volume shares the pressure (a pole gets 1/3 of its cone's load, not 1/2:
with 1/2 a weighted dome's pole link would go slack at w = 2p/3 instead of the continuum's w = p).
The division by ``2 pi l^`` makes the nodal loads of the scaled problem O(1) for every N, as in
:mod:`eqopt.solvers.nlp`.  With the force unit ``F0 = 2 pi P Lref l`` [N] (the physical force per
unit of scaled gradient), CasADi's Lagrangian ``f + lam_g g + lam_x x`` gives

* meridian link j: total force ``T_j = F0 * 2 lam_j |d^_j| / l^_j^2`` (= 2 lam_j F0 / l^ taut),
  the eqopt string's ``T = 2 lam |d| / l`` in these units; meridian resultant
  ``T1_j = T_j / (2 pi r_c,j)`` [N/m] per unit length of the parallel circle through the centroid of
  the link's frustum (:func:`~eqopt.membrane.check.centroid_radius`);
* hoop at node i: inward ring force ``H_i = F0 * lam_x(r_i)`` (> 0 only at the bound r = R0),
  hoop resultant ``T2_i = H_i / (2 pi ds_i)`` [N/m] per unit length of meridian, ds_i the
  pattern meridian length of the node between the centroids of its links
  (:func:`~eqopt.membrane.check.hoop_lengths`; a ring of tension T2 ds pulls inwards by 2 pi T2 ds in total).

Every result carries :func:`eqopt.membrane.check.balance_check`; its status is ``SOLVED`` only if
IPOPT converged and that check passed (``CHECK_FAILED`` otherwise).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..cache import BoundedCache
from ..result import Status
from ..solvers.ipopt import ipopt_status, quiet_options
from .check import band_split, balance_check, centroid_radius, hoop_lengths, revolved_volume
from .result import MembraneResult
from ..constraints.validation import number
from .scene import Clamped, Free, Membrane, Pole, Seam

__all__ = ["solve", "IPOPT_OPTIONS", "WARM_OPTIONS"]

#: IPOPT options (CasADi nlpsol "ipopt.*"): tol on the O(1)-scaled problem; bound_relax_factor as in
#: eqopt's string NLP (the default 1e-8 lets links and circles stretch by 1e-8 relative).
IPOPT_OPTIONS = {"tol": 1e-11, "acceptable_tol": 1e-8, "max_iter": 3000, "bound_relax_factor": 1e-12}

#: IPOPT options added when a ``guess`` is given (see the IPOPT options reference, "Warm Start" and
#: "Barrier Parameter"): start the barrier small and keep the guess where it is, so that continuation
#: along a load path follows its branch (with the default mu_init 0.1 the first iterations pull a taut
#: dome off its branch onto the inverted one, measured at w/p = 0.70 for a 60-degree cap).
WARM_OPTIONS = {"mu_init": 1e-8, "bound_push": 1e-10, "bound_frac": 1e-10}

#: a hoop resultant below this fraction of P * Lref counts as zero (wrinkled)
WRINKLE_RTOL = 1e-6
#: a node is a kink when it turns the meridian by more than KINK_RATIO times the mean turning of its
#: two neighbours (and by more than KINK_MIN_ANGLE rad).  A smooth meridian turns by ~kappa l at every
#: node (ratio ~1, also at a jump of curvature, where it is ~1/2..2); a concentrated ring force turns
#: it by O(1) at one node while the neighbours turn by O(l).
KINK_RATIO = 4.0
KINK_MIN_ANGLE = 1e-3


def _fixed_mask(m: Membrane, N: int) -> tuple[np.ndarray, np.ndarray]:
    """(N+1, 2) mask of support-held coordinates and their values."""
    fixed = np.zeros((N + 1, 2), bool)
    value = np.zeros((N + 1, 2))
    for k, sup in ((0, m.start), (N, m.end)):
        if isinstance(sup, Pole):
            fixed[k, 0] = True
            if sup.z is not None:
                fixed[k, 1], value[k, 1] = True, sup.z
        elif isinstance(sup, Clamped):
            fixed[k] = True
            value[k] = (sup.r, sup.z)
        elif isinstance(sup, Seam):
            fixed[k, 1], value[k, 1] = True, sup.z
    return fixed, value


def implied_hoops(m: Membrane, s: np.ndarray, R0: np.ndarray) -> np.ndarray:
    """Nodes whose hoop constraint r_i <= R0_i is implied by the links: an end held at radius r_e
    (a pole, r_e = 0, or a clamped rim) bounds r_i <= r_e + (sum of link lengths between) through the inextensible
    meridian, so the circle can never be stretched if R0_i >= that (e.g. every circle of a flat disc
    cut from its centre).  Such constraints are left out of the NLP (they would only make the
    constraint gradients degenerate near the pole) and their hoop resultant is reported as 0."""
    c = np.concatenate([[0.0], np.cumsum(m.pattern.chords(s))])   # reach along the links from node 0
    implied = np.zeros(s.size, bool)
    for sup, reach in ((m.start, c), (m.end, c[-1] - c)):
        re_ = 0.0 if isinstance(sup, Pole) else sup.r if isinstance(sup, Clamped) else None
        if re_ is not None:
            implied |= R0 >= (re_ + reach) * (1 - 1e-12)
    return implied


def _guess(m: Membrane, s, R0, fixed, value) -> tuple[np.ndarray, np.ndarray]:
    """The pattern's taut design shape, moved onto the supports, bulged towards the pressure."""
    L = m.pattern.length
    r, z = m.pattern.design_shape(s)
    w = s / L
    for c, arr in ((0, r), (1, z)):
        d0 = value[0, c] - arr[0] if fixed[0, c] else None
        d1 = value[-1, c] - arr[-1] if fixed[-1, c] else None
        if d0 is not None and d1 is not None:
            arr += (1 - w) * d0 + w * d1
        elif d0 is not None or d1 is not None:
            arr += d0 if d0 is not None else d1
    r = np.clip(r, 0.0, R0)
    # bulge along the outward normal (left of the walking direction), towards the net load
    t = np.gradient(np.column_stack([r, z]), axis=0)
    t /= np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-300)[:, None]
    sign = 1.0 if m.pressure > 0 else -1.0
    amp = 0.05 * L * np.sin(math.pi * w) * sign
    r = np.clip(r - amp * t[:, 1], 0.0, R0)
    z = z + amp * t[:, 0]
    r = np.where(fixed[:, 0], value[:, 0], r)
    z = np.where(fixed[:, 1], value[:, 1], z)
    return r, z


#: compiled NLPs by (N, volume control, verbose, IPOPT options); a few entries (a study uses 2-3 values of N)
SOLVER_CACHE_SIZE = 16
_SOLVERS = BoundedCache(SOLVER_CACHE_SIZE, "membrane: compiled NLPs")


def _solver(N: int, volume_control: bool, verbose: bool, ipopt: dict):
    """The membrane NLP with N links, its data as parameters p = [p/P, Lref/(2 pi l), V0^, W^ (N), split (N),
    1/l^2 (N)]: energy (-(p/P) V^ + sum W^ (a z_j + (1 - a) z_j+1)) Lref/(2 pi l), links |d|^2/l^2 - 1 <= 0, and
    under volume control V^ - V0^ = 0."""
    key = (N, volume_control, verbose, tuple(sorted((k, repr(v)) for k, v in ipopt.items())))
    return _SOLVERS.get_or_build(key, lambda: _compiled(N, volume_control, verbose, ipopt))


def _compiled(N: int, volume_control: bool, verbose: bool, ipopt: dict):
    """The NLP :func:`_solver` describes, compiled."""
    import casadi as ca
    X = ca.SX.sym("x", 2 * (N + 1))
    Pm = ca.SX.sym("p", 3 + 3 * N)
    phat, cf, V0 = Pm[0], Pm[1], Pm[2]
    What, a, il2 = Pm[3:3 + N], Pm[3 + N:3 + 2 * N], Pm[3 + 2 * N:]
    rr, zz = X[:N + 1], X[N + 1:]
    dz = zz[:-1] - zz[1:]
    V = math.pi / 3 * ca.sum1(dz * (rr[:-1] ** 2 + rr[:-1] * rr[1:] + rr[1:] ** 2))
    Ew = ca.dot(What, a * zz[:-1] + (1 - a) * zz[1:])
    f = (-phat * V + Ew) * cf
    dr = rr[1:] - rr[:-1]
    g = (dr ** 2 + dz ** 2) * il2 - 1
    if volume_control:
        g = ca.vertcat(g, V - V0)
    opts = {**quiet_options(verbose), **{f"ipopt.{k}": v for k, v in ipopt.items()}}
    return ca.nlpsol("eqopt_membrane", "ipopt", {"x": X, "p": Pm, "f": f, "g": g}, opts)


def _solve_once(m: Membrane, N: int, band_weight: np.ndarray, split: np.ndarray, r0, z0, verbose: bool, ipopt: dict,
                drop_implied: bool = True, volume: float | None = None):
    L = m.pattern.length
    s = np.linspace(0.0, L, N + 1)
    R0 = m.pattern.radii(s)
    l = m.pattern.chords(s)   # link material lengths (see Pattern.chords)
    lm = L / N
    Lref = max(float(R0.max()), L / 100)
    P = max(abs(m.pressure), abs(m.weight), abs(m.snow)) or 1.0
    F0 = 2 * math.pi * P * Lref * lm

    lbg, ubg = np.full(N, -np.inf), np.zeros(N)
    if volume is not None:   # volume control: V = volume (one sheet), the pressure is its multiplier
        lbg, ubg = np.append(lbg, 0.0), np.append(ubg, 0.0)
    # the scene's numbers enter as parameters, so one compiled NLP per (N, volume control, options) serves every
    # scene, load and snow landing (as eqopt's string NLP is cached)
    par = np.concatenate([[m.pressure / P, Lref / (2 * math.pi * lm), 0.0 if volume is None else volume / Lref ** 3],
                          band_weight / (P * Lref ** 2), split, (Lref / l) ** 2])
    fixed, value = _fixed_mask(m, N)
    zlow = -np.inf if m.ground is None else m.ground / Lref
    lbx = np.concatenate([np.zeros(N + 1), np.full(N + 1, zlow)])
    implied = implied_hoops(m, s, R0) if drop_implied else np.zeros(N + 1, bool)
    ubx = np.concatenate([np.where(implied, np.inf, R0 / Lref), np.full(N + 1, np.inf)])
    fx = np.concatenate([fixed[:, 0], fixed[:, 1]])
    vx = np.concatenate([value[:, 0], value[:, 1]]) / Lref
    lbx[fx] = vx[fx]
    ubx[fx] = vx[fx]
    x0 = np.clip(np.concatenate([r0, z0]) / Lref, lbx, ubx)

    t0 = time.perf_counter()
    solver = _solver(N, volume is not None, verbose, ipopt)
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        out = solver(x0=x0, p=par, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        stats = solver.stats()
        native, iters = str(stats.get("return_status", "unknown")), int(stats.get("iter_count", 0))
        err = ""
    except RuntimeError as exc:  # CasADi raises on evaluation errors
        out = {"x": x0, "lam_g": np.zeros(lbg.size), "lam_x": np.zeros_like(x0), "f": np.nan}
        native, iters, err = "NonIpopt_Exception_Thrown", 0, str(exc)
    solve_time = time.perf_counter() - t0

    x = np.asarray(out["x"], float).ravel() * Lref
    r, z = x[:N + 1], x[N + 1:]
    r = np.where(fixed[:, 0], value[:, 0], r)
    z = np.where(fixed[:, 1], value[:, 1], z)
    lam = np.asarray(out["lam_g"], float).ravel()
    # Lagrangian f + mu (V^ - V0^): the pressure term of f is -(p / P) V^ / (2 pi l / Lref), so p_eff = p - mu P 2 pi l / Lref
    pressure = m.pressure if volume is None else m.pressure - float(lam[N]) * P * 2 * math.pi * lm / Lref
    lam = lam[:N]
    lamx_all = np.asarray(out["lam_x"], float).ravel()
    lamx = lamx_all[:N + 1]
    # the floor pushes up where a node sits on it: lam_x < 0 at a lower bound
    G = np.zeros(N + 1) if m.ground is None else np.where(fixed[:, 1], 0.0, np.maximum(-F0 * lamx_all[N + 1:], 0.0))
    d = np.hypot(np.diff(r), np.diff(z))
    T = F0 * 2 * lam * (d / Lref) / (l / Lref) ** 2
    H = np.where(fixed[:, 0], np.nan, np.where(implied, 0.0, F0 * lamx))
    ds = hoop_lengths(s, r)   # pattern meridian length of each node's hoop band
    return dict(s=s, R0=R0, l=l, r=r, z=z, T=T, H=H, G=G, ds=ds, fixed=fixed, native=native, iters=iters,
                err=err, solve_time=solve_time, setup_time=setup, Lref=Lref, P=P, F0=F0, pressure=pressure, energy=float(out["f"]) * F0 * Lref)


def solve(membrane: Membrane, N: int = 100, *, verbose: bool = False, ipopt: dict | None = None,
          landing: tuple | None = None, guess=None, kink_ratio: float = KINK_RATIO,
          drop_implied_hoops: bool = True, volume: float | None = None) -> MembraneResult:
    """Equilibrium of ``membrane`` with ``N`` meridian links (a :class:`MembraneResult`).

    Snow (``membrane.snow != 0``) lands on ``landing`` = (r, z) at the N+1 nodes if given, else on
    the equilibrium under the other loads, solved first; then it stays where it landed (dead load
    ``q * pi |r_j+1^2 - r_j^2|`` on band j of the landing shape).

    ``guess``: a starting shape, (r, z) at the N+1 nodes or a :class:`MembraneResult` with N links
    (continuation along a load path); default: the pattern's taut design shape on the supports,
    bulged towards the pressure.  IPOPT finds a local minimum of the energy near it.

    ``volume``: volume control - the enclosed volume (of both sheets for a seam) is held at this value and the
    pressure is what it takes (the result's ``membrane.pressure``; ``membrane.pressure`` is only the start).
    Under volume control a load path can pass a fold of the pressure-controlled one (the collapse load is the
    largest load ratio along it; :func:`eqopt.membrane.stability` with ``Control.PRESSURE`` tells which side is
    stable under a gas supply).

    ``drop_implied_hoops=False`` keeps the hoop constraints the links already imply (:func:`implied_hoops`):
    the same solution, but next to a pole IPOPT's barrier then shows up as spurious hoop tension (mu / slack
    on circles whose slack is ~1e-9); for diagnosis only.
    """
    if not isinstance(membrane, Membrane):
        raise ValueError(f"solve: expected an eqopt.membrane.Membrane, got {membrane!r}")
    if int(N) != N or N < 2:
        raise ValueError(f"solve: N must be an integer >= 2, got {N!r}")
    N = int(N)
    vsheet = None
    if volume is not None:
        vol = number("solve.volume", volume)
        vsheet = 0.5 * vol if membrane.mirrored else vol
        if any(isinstance(e, Free) for e in (membrane.start, membrane.end)):
            raise ValueError(f"solve.volume = {vol:g}: a free rim encloses no volume")
    opts = dict(IPOPT_OPTIONS, **(WARM_OPTIONS if guess is not None else {}), **(ipopt or {}))
    m = membrane
    L = m.pattern.length
    s = np.linspace(0.0, L, N + 1)
    R0 = m.pattern.radii(s)  # validates the pattern at the nodes
    l = np.diff(s)
    band = m.weight * math.pi * (R0[:-1] + R0[1:]) * l
    split = band_split(R0)
    fixed, value = _fixed_mask(m, N)
    r0, z0 = _guess(m, s, R0, fixed, value)
    if guess is not None:
        gr, gz = (guess.r, guess.z) if isinstance(guess, MembraneResult) else guess
        gr, gz = np.asarray(gr, float), np.asarray(gz, float)
        if gr.shape != (N + 1,) or gz.shape != (N + 1,) or not (np.isfinite(gr).all() and np.isfinite(gz).all()):
            raise ValueError(f"solve: guess must be two finite arrays of N+1 = {N + 1} node values")
        r0 = np.where(fixed[:, 0], value[:, 0], np.clip(gr, 0.0, R0))
        z0 = np.where(fixed[:, 1], value[:, 1], gz)
    landed = None
    if m.snow != 0.0:
        if landing is None:
            pre = _solve_once(m.replace(snow=0.0), N, band, split, r0, z0, verbose, opts, drop_implied_hoops, vsheet)
            landing = (pre["r"], pre["z"])
        lr, lz = (np.asarray(a, float) for a in landing)
        if lr.shape != (N + 1,) or lz.shape != (N + 1,) or not (np.isfinite(lr).all() and np.isfinite(lz).all()):
            raise ValueError(f"solve: landing must be two finite arrays of N+1 = {N + 1} node values")
        landed = m.snow * math.pi * np.abs(lr[1:] ** 2 - lr[:-1] ** 2)
        tot = band + landed
        split = np.where(tot != 0, (band * split + landed * band_split(lr)) / np.where(tot != 0, tot, 1.0), split)
        band = tot
        r0, z0 = lr, lz
    raw = _solve_once(m, N, band, split, r0, z0, verbose, opts, drop_implied_hoops, vsheet)
    if vsheet is not None and math.isfinite(raw["pressure"]):
        m = m.replace(pressure=raw["pressure"])
    return _result(m, N, raw, band, split, kink_ratio)


def _result(m: Membrane, N: int, raw: dict, band: np.ndarray, split: np.ndarray, kink_ratio: float) -> MembraneResult:
    r, z, T, H, ds = raw["r"], raw["z"], raw["T"], raw["H"], raw["ds"]
    rc = centroid_radius(r)
    with np.errstate(divide="ignore", invalid="ignore"):
        T1 = np.where(rc > 0, T / (2 * math.pi * rc), np.nan)
    T2 = H / (2 * math.pi * ds)
    unit = raw["P"] * raw["Lref"]
    wrinkled = ~raw["fixed"][:, 0] & (np.nan_to_num(T2, nan=np.inf) <= WRINKLE_RTOL * unit)
    d = np.diff(np.column_stack([r, z]), axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    slack = (T <= WRINKLE_RTOL * 2 * math.pi * unit * raw["Lref"]) & (ln < raw["l"] * (1 - 1e-9))
    u = d / np.maximum(ln, 1e-300)[:, None]
    turn = np.zeros(N + 1)
    cross = u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]
    turn[1:-1] = np.arctan2(cross, np.sum(u[:-1] * u[1:], axis=1))
    a = np.abs(turn)
    nb = np.full(N + 1, np.inf)
    if N >= 4:
        nb[2:-2] = 0.5 * (a[1:-3] + a[3:-1])
        nb[1], nb[-2] = a[2], a[-3]  # next to an end: the one interior neighbour
    kinks = np.flatnonzero((a > kink_ratio * nb) & (a > KINK_MIN_ANGLE))

    check = balance_check(r, z, T1, np.where(raw["fixed"][:, 0], np.nan, T2), ds=ds, band_weight=band, band_split=split,
                          pressure=m.pressure, fixed=raw["fixed"], material_length=raw["l"], R0=raw["R0"],
                          force_unit=raw["F0"], ground_force=raw["G"], ground=m.ground)
    status = ipopt_status(raw["native"])
    if status in (Status.SOLVED, Status.INACCURATE) and not check.passed:
        status = Status.CHECK_FAILED
    V = revolved_volume(r, z)
    factor = 2.0 if m.mirrored else 1.0
    msg = raw["err"] or f"IPOPT: {raw['native']} in {raw['iters']} iterations; check: {check.message}"
    return MembraneResult(
        membrane=m, N=N, s=raw["s"], r=r, z=z, R0=raw["R0"], T=T, T1=T1, T2=T2, wrinkled=wrinkled, slack=slack,
        turning=turn, kinks=kinks, volume=factor * V, band_weight=band, band_split=split,
        link_length=raw["l"], fixed=raw["fixed"], force_unit=raw["F0"], ground_force=raw["G"], status=status, native_status=raw["native"],
        iterations=raw["iters"], solve_time=raw["solve_time"], setup_time=raw["setup_time"], check=check,
        message=msg)
