"""The independent check of a continuum answer (``method="continuum"``): the paper's equations, afresh.

Every link is integrated from the state (x, y, alpha, T) reported at its first node and must land on
the next node's reported state and, half-way, on the reported link tension (``force`` of the
residuals: the largest miss, positions and tensions relative to x0 and the largest tension, slopes in
rad).  Nothing the engine computed besides that reported state is used.  Two routes:

* **dead loads** (gravity, non-uniform weight: every term flagged dead by the load model, and the
  load vector F = f_t t + f_n n (t = (cos a, sin a), n = (-sin a, cos a); eqopt's sign, positive like
  gravity) verified angle-independent at DEAD_PROBE_ANGLES).  The force balance (T t)' = F then
  integrates exactly: T(s) t(s) = T_i t_i + int_{s_i}^s F, so the slope and tension at the next node
  and at the midpoint follow without a step.  For a uniform load (gravity alone) the position is exact
  too: the tangent p / |p|, p = T_i t_i + F (s - s_i), integrates in closed form (``_uniform_ends``,
  written without cancellation).  Otherwise (and with ``route="gauss"``) the position is the Gauss-Legendre
  quadrature of the tangent over the link (all at once; a non-uniform weight's inner integral of F by Gauss): two orders (GAUSS_ORDERS) compared, every link split into 2, 4, ... equal parts until
  they agree to CHECK_REFINE_RTOL times the accepted mismatch, so that a slack or nearly vertical link (the
  integrand's complex singularity close to it) cannot pass under-resolved; links cut at the sample points
  of an array weight profile (g has kinks there).  On a grounded run (a string on a frictionless line) the
  pieces are exact: straight, T' = F . t.
* **everything else** (pressure, bridge, wind, slope loads) and whatever the first route does not
  cover (a tension <= 0 reported, a quadrature that does not settle by GAUSS_MAX_SPLIT): classical
  RK4 of alpha' = f_n / T, T' = f_t, x' = cos alpha, y' = sin alpha, all links at once, step doubling
  until two resolutions agree.

On a grounded run the equations are those of a string lying on the line (alpha' = 0, T' = f_t); both
routes integrate a link holding a touchdown (or an array profile's sample) in pieces split there.  Besides
``force``: ``stretch`` the miss of the end nodes at the supports (relative to x0), ``compression`` the most
negative tension relative to the largest, ``penetration`` the deepest node below an obstacle and the
largest distance of a grounded node from its line or of its slope from the line's (relative to x0 / rad);
a grounded run must be pressed onto the line (f_n <= 0 along it would lift it).
"""

from __future__ import annotations

import math

import numpy as np

from .. import tolerances as tol
from ..result import Residuals
from ..scene import Scene
from ..geometry import arc_grid, crossing_link_pairs
from ..theory.closed import remembered_per_load
from ..theory.smooth_status import TURNING_MARGIN
from .continuum_links import Links as _Links

__all__ = ["check_continuum", "CHECK_ROUTES"]

#: the accepted deviation of the nodes from the freshly integrated curve (see eqopt.tolerances)
CONTINUUM_ODE_RTOL = tol.CONTINUUM_CHECK_RTOL
#: both routes refine until the finer of two resolutions is (estimated) within this fraction of the
#: accepted mismatch: the check's own error is then negligible next to what it accepts
CHECK_REFINE_RTOL = 1e-2
#: the RK4 route starts with sub-steps of at most this fraction of the string's length and doubles them
#: (all links together), at most CHECK_MAX_SUBSTEPS per link (measured: smooth cases settle at 4-16; the
#: near-wedge g - 0.66h with its apex between two of 11 nodes needs ~500 - a step fixed by the curvature at
#: the nodes missed it by 2e-4)
CHECK_STEP = 2e-3
CHECK_MAX_SUBSTEPS = 4096
#: RK4's error falls 16-fold when the step halves, so the finer of two resolutions is off by about
#: their difference / 15 (Richardson): that estimate, not the difference itself, must meet the target
RK4_DOUBLING_GAIN = 15.0
#: the dead-load route's two Gauss-Legendre orders: the tangent v / |v| is analytic along a link with
#: T > 0, its complex singularities about T / |F| away, so both converge geometrically; their difference
#: bounds the lower order's error, the higher one (reported) is far more accurate still (measured: 1e-16
#: apart on the N = 100 catenary, unsplit)
GAUSS_ORDERS = (6, 10)
#: ... links are split into 2, 4, ... and at most this many equal parts before the route gives up and the
#: RK4 route checks the answer: 256 parts of 16 nodes are the RK4 route's budget of CHECK_MAX_SUBSTEPS
#: steps per link (measured: N = 100 catenaries settle unsplit; L/x0 = 20 at N = 4 needs 64 parts, the
#: seabed line of tests/test_continuum_ground.py at N = 5 32; a weight profile with kinks inside a piece would
#: converge only algebraically, hence the cuts at an array profile's samples)
GAUSS_MAX_SPLIT = 256
#: slopes and arc-length fractions at which the load vector F = f_t t + f_n n must not depend on the slope
#: (to DEAD_LOAD_RTOL of the load scale: the formulas' rounding) for the dead-load route to be taken
DEAD_PROBE_ANGLES = np.linspace(-math.pi, math.pi, 17)
DEAD_PROBE_SIGMA = np.linspace(0.0, 1.0, 9)
DEAD_LOAD_RTOL = 1e-12
#: the routes ``check_continuum(..., route=...)`` accepts: "auto" takes the dead-load route where it applies
#: (in closed form for a uniform load) and RK4 otherwise, "gauss" the dead-load route by quadrature even for a
#: uniform load, "rk4" always RK4 (tests compare them)
CHECK_ROUTES = ("auto", "gauss", "rk4")

#: the rules of GAUSS_ORDERS, built on first use (:func:`_gauss`): the closed-form check of gravity alone needs
#: none, and two eigen-solves at import were ~0.5 ms of the continuum route's first call (issue 24 goal 4)
_GAUSS: list = []


def _gauss(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights on [0, 1] of the Gauss-Legendre rule GAUSS_ORDERS[order]."""
    if not _GAUSS:
        from .gauss import gauss_legendre
        _GAUSS.extend([gauss_legendre(n) for n in GAUSS_ORDERS])
    return _GAUSS[order]


def check_continuum(scene: Scene, nodes: np.ndarray, tension: np.ndarray, state: tuple | None, *,
                    route: str = "auto") -> Residuals:
    """Independent check of a continuum answer (physical units; see the module docstring).

    ``state`` = (slopes, tensions) reported at the nodes, and for a string resting on an obstacle its
    grounded runs (:class:`eqopt.readout.GroundedRun`).  ``route`` (one of CHECK_ROUTES) is for tests.
    """
    if route not in CHECK_ROUTES:
        raise ValueError(f"route must be one of {CHECK_ROUTES}, got {route!r}")
    r = np.asarray(nodes, dtype=float)
    T = np.asarray(tension, dtype=float)
    N = scene.segments
    if state is None:
        return _BAD
    runs = tuple(state[2]) if len(state) > 2 else ()
    a_n, T_n = (np.asarray(v, dtype=float) for v in state[:2])
    if r.shape != (N + 1, 2) or T.shape != (N,) or a_n.shape != (N + 1,) or T_n.shape != (N + 1,):
        return _BAD
    tensions = np.concatenate((T, T_n))
    low, high = float(tensions.min()), float(tensions.max())    # NaN and inf reach these: one test for both arrays
    if not (math.isfinite(low) and math.isfinite(high) and np.isfinite(r).all() and np.isfinite(a_n).all()):
        return _BAD
    x0 = scene.x0
    t_ref = max(-low, high, 1e-300)
    links = _Links(scene, r, a_n, T_n, runs)
    end = _uniform_ends(links) if route == "auto" else None
    if end is None:
        dead = _dead_load_ends(scene, links, x0, t_ref) if route != "rk4" else None
        end = dead[0] if dead is not None else _rk4_ends(scene, links, x0, t_ref)
    ux, uy, ua, uT, mid = end
    # the four misses (positions / x0, slopes, tensions / t_ref) in one array, one reduction
    mismatch = float(np.concatenate((np.hypot(ux - r[1:, 0], uy - r[1:, 1]) * (1.0 / x0), np.abs(ua - a_n[1:]),
                                     np.abs(np.concatenate((uT - T_n[1:], mid - T))) * (1.0 / t_ref))).max())
    (ax, ay), (bx, by) = r[0].tolist(), r[-1].tolist()
    miss = max(math.hypot(ax, ay), math.hypot(bx - scene.x0, by - scene.y0)) / x0
    compression = max(-low, 0.0) / t_ref
    crossings = _crossings(r)
    failures = []
    penetration = _contact_defects(scene, r, a_n, runs, failures)
    if not mismatch <= CONTINUUM_ODE_RTOL:
        failures.append(f"the paper's equations integrated over a link miss the next node by {mismatch:.2e} "
                        f"> {CONTINUUM_ODE_RTOL:g}")
    if not miss <= CONTINUUM_ODE_RTOL:
        failures.append(f"the end nodes miss the supports by {miss:.2e} x0 > {CONTINUUM_ODE_RTOL:g}")
    if not compression <= tol.CHECK_TENSION_RTOL:
        failures.append(f"compression {compression:.2e}")
    if crossings:
        failures.append(f"{crossings} self-intersecting link pair(s)")
    return Residuals(mismatch, miss, compression, 0.0, penetration, crossings, not failures, tuple(failures))


#: the answer to a state of the wrong shape or with non-finite values (Residuals is frozen: one object serves)
_BAD = Residuals(math.inf, math.inf, math.inf, math.inf, 0.0, 0, False, ("shape or non-finite values",))


def _crossings(r: np.ndarray) -> int:
    """Crossing pairs of non-adjacent links.  When every link direction lies within an arc narrower than pi
    (less TURNING_MARGIN), the nodes' projections on the arc's bisector strictly increase along the string,
    so non-adjacent links project on disjoint intervals and cannot meet: no pairwise test is needed."""
    angle = np.arctan2(r[1:, 1] - r[:-1, 1], r[1:, 0] - r[:-1, 0])
    if float(np.ptp(angle)) < math.pi - TURNING_MARGIN:
        return 0
    return int(crossing_link_pairs(r, tol.CHECK_PENETRATION_RTOL).shape[0])   # as the discrete check


# ---- the dead-load route ---------------------------------------------------------------------------
_PROBE_COS, _PROBE_SIN = np.cos(DEAD_PROBE_ANGLES), np.sin(DEAD_PROBE_ANGLES)


#: _dead_load_vector's verdicts per (frozen, hashable) eqopt Load (sweeps reuse loads)
_DEAD_VECTORS: dict = {}


def _dead_load_vector(load):
    """F(sigma) -> (Fx, Fy) per unit length if ``load`` is dead and F does not depend on the slope, else None
    (remembered per eqopt Load: :func:`eqopt.theory.closed.remembered_per_load`)."""
    return remembered_per_load(_DEAD_VECTORS, load, _probe_dead_load)


def _probe_dead_load(load):
    if not load.is_dead:
        return None
    if load.is_slope_only:
        A, c, s = DEAD_PROBE_ANGLES, _PROBE_COS, _PROBE_SIN
        fn, ft = np.asarray(load.f_n(A), dtype=float), np.asarray(load.f_t(A), dtype=float)
    else:
        A, S = np.meshgrid(DEAD_PROBE_ANGLES, DEAD_PROBE_SIGMA, indexing="ij")
        c, s = _PROBE_COS[:, None], _PROBE_SIN[:, None]
        fn, ft = np.asarray(load.f_n(A, S), dtype=float), np.asarray(load.f_t(A, S), dtype=float)
    Fx, Fy = ft * c - fn * s, ft * s + fn * c
    scale = max(float(load.scale), float(np.abs(Fx).max()), float(np.abs(Fy).max()), 1e-300)
    spread = max(float((Fx.max(axis=0) - Fx.min(axis=0)).max()), float((Fy.max(axis=0) - Fy.min(axis=0)).max()))
    if not spread <= DEAD_LOAD_RTOL * scale:    # the vector turns with the slope: not a dead load after all
        return None
    if load.is_slope_only:
        zero = int(np.argmin(np.abs(DEAD_PROBE_ANGLES)))
        fx, fy = float(ft[zero]), float(fn[zero])     # F at slope 0: t = (1, 0), n = (0, 1)
        return lambda sigma: (fx, fy)

    def vector(sigma):
        alpha = np.zeros(np.shape(sigma))
        return np.asarray(load.f_t(alpha, sigma), dtype=float), np.asarray(load.f_n(alpha, sigma), dtype=float)
    return vector


_RULES: dict = {}


def _rule(k, orders):
    """Nodes (P,) on [0, 1] of the Gauss rules ``orders`` (indices into GAUSS_ORDERS) composed over k equal
    parts, and their weights (P, len(orders)), one column per rule (zero on the other rules' nodes)."""
    key = (k, orders)
    if key not in _RULES:
        nodes, cols = [], []
        for o in orders:
            x, w = _gauss(o)
            nodes.append(((np.arange(k)[:, None] + x[None, :]).ravel()) / k)
            cols.append(np.tile(w, k) / k)
        W = np.zeros((sum(v.size for v in nodes), len(orders)))
        at = 0
        for i, w in enumerate(cols):
            W[at:at + w.size, i] = w
            at += w.size
        _RULES[key] = (np.concatenate(nodes), W)
    return _RULES[key]


def _load_integral(F, uniform, L, s_a, tau, k, order):
    """int_{s_a}^{s_a + tau} F ds for one tau (m,) per link (components): exact for a uniform F, else composite
    Gauss (GAUSS_ORDERS[order], ``k`` equal parts of [0, tau])."""
    if uniform:
        fx, fy = F(None)
        return fx * tau, fy * tau
    u, W = _rule(k, (order,))
    sigma = (s_a[:, None] + tau[:, None] * u[None, :]) / L
    fx, fy = (np.broadcast_to(np.asarray(v, dtype=float), sigma.shape) for v in F(sigma))
    return tau * (fx @ W[:, 0]), tau * (fy @ W[:, 0])


def _node_integrals(F, uniform, L, s_a, d, k, order, u):
    """int_{s_a}^{s_a + tau} F ds at the quadrature nodes tau = d u of a piece of length d split into k parts
    (components (m, P)): exact for a uniform F; else the part integrals by Gauss, summed up to each node's
    part, plus Gauss from the part's start to the node (k n^2 evaluations per link, not (k n)^2)."""
    tau = d[:, None] * u[None, :]
    if uniform:
        fx, fy = F(None)
        return fx * tau, fy * tau
    x, w = _gauss(order)
    h = d / k
    start = s_a[:, None] + h[:, None] * np.arange(k)[None, :]                       # (m, k) part starts
    sig = (start[:, :, None] + h[:, None, None] * x[None, None, :]) / L               # (m, k, n)
    parts = [h[:, None] * (np.broadcast_to(np.asarray(v, dtype=float), sig.shape) @ w) for v in F(sig)]
    sig = (start[:, :, None, None] + h[:, None, None, None] * x[None, None, :, None] * x[None, None, None, :]) / L
    inside = [(h[:, None, None] * x[None, None, :]) * (np.broadcast_to(np.asarray(v, dtype=float), sig.shape) @ w)
              for v in F(sig)]                                                         # (m, k, n)
    return tuple(((np.cumsum(p, axis=1) - p)[:, :, None] + i).reshape(d.size, -1) for p, i in zip(parts, inside))


def _carry(links, gx, gy):
    """The slope and tension carried from piece to piece (T t = T_a t_a + int F, with the integrals ``gx``,
    ``gy`` of F over every piece; on a run T = T_a + int F . t along the line): the end states (a, T) of every
    link and every piece's start (cos a, sin a, T)."""
    lk, on, m = links.link, links.on, gx.size
    a, T = (v.copy() for v in links.start[2:])
    ca, sa, Ta = np.empty(m), np.empty(m), np.empty(m)
    for sl in links.levels:
        li = lk[sl] if sl.start else slice(None)       # the first level: every link, in order
        a0, T0 = a[li], T[li]
        c, s = np.cos(a0), np.sin(a0)
        ca[sl], sa[sl], Ta[sl] = c, s, T0
        vx, vy = T0 * c, T0 * s
        ex, ey = vx + gx[sl], vy + gy[sl]
        a1, T1 = a0 + np.arctan2(vx * ey - vy * ex, vx * ex + vy * ey), np.hypot(ex, ey)
        if links.any_on:
            g = on[sl]
            a1, T1 = np.where(g, a0, a1), np.where(g, T0 + gx[sl] * c + gy[sl] * s, T1)
        a[li], T[li] = a1, T1
    return a, T, ca, sa, Ta


def _dead_pass(links, F, uniform, k, orders):
    """Every link's end state and mid tension with every piece split into k parts: positions (N, R) for
    the R Gauss rules ``orders`` at once (a uniform load: slopes and tensions are then exact), or one rule
    for the inner integrals of a non-uniform weight as well.  The integrals of F over the pieces do not
    depend on the state, so they are taken for all pieces at once; the slope and tension are carried from
    piece to piece (T t = T_a t_a + int F; on a run T = T_a + int F . t along the line); then every
    piece's tangent is integrated at once."""
    L, o = links.L, orders[0]
    lk, s_a, d, on = links.link, links.s_a, links.d, links.on
    u, W = _rule(k, orders)
    a, T, ca, sa, Ta = _carry(links, *_load_integral(F, uniform, L, s_a, d, k, o))
    vx, vy = Ta * ca, Ta * sa
    qx, qy = _node_integrals(F, uniform, L, s_a, d, k, o, u)
    px, py = vx[:, None] + qx, vy[:, None] + qy
    norm = np.hypot(px, py)
    dx, dy = d[:, None] * ((px / norm) @ W), d[:, None] * ((py / norm) @ W)
    gmx, gmy = _load_integral(F, uniform, L, s_a, links.s_mid[lk] - s_a, k, o)
    t_mid = np.hypot(vx + gmx, vy + gmy)
    if links.any_on:    # on a run: straight along the line
        dx, dy = np.where(on[:, None], (d * ca)[:, None], dx), np.where(on[:, None], (d * sa)[:, None], dy)
        t_mid = np.where(on, Ta + gmx * ca + gmy * sa, t_mid)
    return _ends_of(links, dx, dy, t_mid, a, T)


def _uniform_ends(links):
    """The dead-load route in closed form for a uniform load F (gravity alone), as :func:`_dead_pass` returns it,
    the positions the exact integral of p / |p|, p = T_a t_a + F tau, over each piece; None where it does not apply
    (not a verified uniform dead load, a reported T <= 0, no load, a piece along F through T = 0).  With e = F / |F|,
    p = q e + h e_perp: along e d (q_a + q_b) / (|p_a| + |p_b|), across (h / |F|) int dq / sqrt(q^2 + h^2), written
    without cancellation (log1p where q keeps its sign).  With one free piece per link (``links.single``) the end
    slope and tension follow in the same pass: T_b = |p_b| = sqrt(q_b^2 + h^2), a_b = a_a + the angle from p_a to
    p_b, atan2(-|F| d h, T_a^2 + |F| d q_a)."""
    F = _dead_load_vector(links.load) if links.load.is_slope_only else None
    if F is None or not float(links.start[3].min()) > 0.0:
        return None
    fx, fy = F(None)
    if (f := math.hypot(fx, fy)) == 0.0:
        return None
    ex, ey = fx / f, fy / f
    if links.single:    # every piece a whole link: d and the midpoint's tau are scalars
        d, tau, a_a, Ta = links.l, 0.5 * links.l, links.start[2], links.start[3]
        ca, sa = np.cos(a_a), np.sin(a_a)
    else:
        d, tau = links.d, links.s_mid[links.link] - links.s_a
        a, T, ca, sa, Ta = _carry(links, fx * d, fy * d)
    q0, h = Ta * (ca * ex + sa * ey), Ta * (sa * ex - ca * ey)
    fd = f * d
    q1 = q0 + fd
    s1 = np.hypot(q1, h)
    if links.single:
        a, T = a_a + np.arctan2(-fd * h, Ta * Ta + fd * q0), s1
    t_mid = np.hypot(q0 + f * tau, h)
    ratio = (q0 + q1) / (Ta + s1)
    along = d * ratio
    straddle = (q0 < 0.0) & (q1 > 0.0)       # q passes through 0 inside the piece
    with np.errstate(divide="ignore", invalid="ignore"):
        G = np.log1p(np.where(q0 >= 0.0, fd * (1.0 + ratio) / (q0 + Ta), fd * (1.0 - ratio) / (s1 - q1)))
        if straddle.any():
            if bool((straddle & (h == 0.0)).any()):
                return None         # a piece along F through T = 0
            G = np.where(straddle, np.log((q1 + s1) / np.abs(h)) + np.log((Ta - q0) / np.abs(h)), G)
        across = np.where(h == 0.0, 0.0, (h / f) * G)
    if not np.isfinite(across).all():       # (along is finite: Ta + s1 > 0)
        return None
    dx, dy = along * ex - across * ey, along * ey + across * ex
    if links.single:
        return links.start[0] + dx, links.start[1] + dy, a, T, t_mid
    if links.any_on:    # on a run: straight along the line
        on = links.on
        dx, dy = np.where(on, d * ca, dx), np.where(on, d * sa, dy)
        t_mid = np.where(on, Ta + (fx * ca + fy * sa) * tau, t_mid)
    return _ends_of(links, dx, dy, t_mid, a, T)


def _ends_of(links, dx, dy, t_mid, a, T):
    """(x, y, a, T, mid): the pieces' displacements (m,) or (m, R) summed per link, with its mid-piece's tension."""
    N, lk, col = links.N, links.link, (slice(None),) + (None,) * (dx.ndim - 1)
    x, y = links.start[0][col] + dx[:N], links.start[1][col] + dy[:N]
    for sl in links.levels[1:]:     # a link has at most one piece per level: no repeated index within one
        x[lk[sl]] += dx[sl]
        y[lk[sl]] += dy[sl]
    mid = np.empty(N)
    mid[lk[links.here]] = t_mid[links.here]
    return x, y, a, T, mid


def _gap(u, v, x0, t_ref):
    return max(float(np.hypot(u[0] - v[0], u[1] - v[1]).max()) / x0, float(np.abs(u[2] - v[2]).max()),
               float(np.abs(u[3] - v[3]).max()) / t_ref, float(np.abs(u[4] - v[4]).max()) / t_ref)


def _dead_load_ends(scene, links, x0, t_ref):
    """The dead-load route's end states (x, y, alpha, T at the next nodes, mid tensions) and the number of
    parts every link was split into, or None where it does not apply (not a dead load, a reported tension
    <= 0, a quadrature that does not settle by GAUSS_MAX_SPLIT)."""
    F = _dead_load_vector(links.load)
    if F is None or not float(links.start[3].min()) > 0.0:
        return None
    uniform = links.load.is_slope_only
    k = 1
    while k <= GAUSS_MAX_SPLIT:
        if uniform:     # both rules in one pass
            x, y, a, T, mid = _dead_pass(links, F, True, k, (0, 1))
            low, high = (x[:, 0], y[:, 0], a, T, mid), (x[:, 1], y[:, 1], a, T, mid)
        else:
            low, high = ((x[:, 0], y[:, 0], a, T, mid) for x, y, a, T, mid in
                         (_dead_pass(links, F, False, k, (o,)) for o in (0, 1)))
        if _gap(low, high, x0, t_ref) <= CHECK_REFINE_RTOL * CONTINUUM_ODE_RTOL:
            return high, k
        k *= 2
    return None


# ---- the RK4 route ---------------------------------------------------------------------------------
def _rk4_ends(scene, links, x0, t_ref):
    """RK4 over every link at once with step doubling: (x, y, alpha, T at the next nodes, mid tensions)."""
    load, L, l = links.load, links.L, links.l
    pieces, mid_after = _rk4_pieces(links)

    def rhs(s, u, grounded):
        sigma = None if load.is_slope_only else s / L
        a, t = u[2], u[3]
        bend = load.f_n(a, sigma) / t
        if grounded is not None:
            bend = np.where(grounded, 0.0, bend)
        return np.array([np.cos(a), np.sin(a), bend, load.f_t(a, sigma)])

    def integrate(m):
        """m sub-steps per piece: the end states and the mid-link tensions."""
        u = np.array(links.start)
        s, mids = links.s0.copy(), []
        for length, grounded in pieces:
            share = float(np.max(length)) / l        # sub-steps in proportion to the longest piece
            if share == 0.0:
                mids.append(u[3].copy())
                continue
            n = max(1, int(math.ceil(m * share - 1e-9)))
            h = float(length[0]) / n if np.ptp(length) == 0.0 else length / n   # a scalar is cheaper
            for _ in range(n):
                k1 = rhs(s, u, grounded)
                k2 = rhs(s + 0.5 * h, u + 0.5 * h * k1, grounded)
                k3 = rhs(s + 0.5 * h, u + 0.5 * h * k2, grounded)
                k4 = rhs(s + h, u + h * k3, grounded)
                u = u + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                s = s + h
            mids.append(u[3].copy())
        return (*u, np.choose(mid_after, mids))

    m = max(2, 2 * int(math.ceil(l / (CHECK_STEP * L) / 2)))
    u = integrate(m)
    while True:
        u2 = integrate(2 * m)
        settled = _gap(u, u2, x0, t_ref) / RK4_DOUBLING_GAIN <= CHECK_REFINE_RTOL * CONTINUUM_ODE_RTOL
        u, m = u2, 2 * m
        if settled or m >= CHECK_MAX_SUBSTEPS:
            return u


def _rk4_pieces(links) -> tuple[list, np.ndarray]:
    """The link pieces further split at the midpoints (lengths, grounded? or None) and which piece ends at the
    midpoint."""
    mid = links.s0 + 0.5 * links.l
    b = np.sort(np.vstack([links.bounds, mid[None, :]]), axis=0)
    centre = 0.5 * (b[:-1] + b[1:])
    grounded = np.zeros(centre.shape, dtype=bool)
    for run in links.runs:
        grounded |= (centre > run.s_start) & (centre < run.s_end)
    pieces = [(b[j + 1] - b[j], grounded[j] if grounded[j].any() else None) for j in range(b.shape[0] - 1)]
    return pieces, np.argmax(b[1:] == mid[None, :], axis=0)


def _contact_defects(scene: Scene, r: np.ndarray, a_n: np.ndarray, runs, failures: list) -> float:
    """Nodes below an obstacle, grounded nodes off their line or not along it, a run not pressed onto it."""
    x0, obstacles = scene.x0, scene.all_obstacles
    s = arc_grid(scene.length, r.shape[0]) if runs else None
    distance = [ob.signed_distance(r) for ob in obstacles]      # every node's, once per obstacle
    worst = max([0.0] + [-float(d.min()) / x0 for d in distance])
    for run in runs:
        on = (s >= run.s_start) & (s <= run.s_end)
        if not on.any():            # a short run inside one link: no grounded node to test
            continue
        n = obstacles[run.obstacle].normal_at(r[on])
        theta = np.arctan2(-n[:, 0], n[:, 1])      # the boundary's slope at the grounded nodes
        worst = max(worst, float(np.concatenate((np.abs(distance[run.obstacle][on]) * (1.0 / x0),
                                                 np.abs(a_n[on] - theta))).max()))
        if not bool(np.all(np.asarray(scene.load.f_n(theta), dtype=float) > 0.0)):
            failures.append(f"the load does not press the run s = {run.s_start:.6g}..{run.s_end:.6g} onto the "
                            "obstacle (f_n <= 0 along it)")
    if not worst <= CONTINUUM_ODE_RTOL:
        failures.append(f"obstacle contact off by {worst:.2e} (a node below an obstacle, or a grounded node off "
                        f"its line or its slope) > {CONTINUUM_ODE_RTOL:g}")
    return worst
