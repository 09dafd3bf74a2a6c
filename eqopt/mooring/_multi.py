"""The two profile equations of a multi-segment elastic line, in the solver frame, with their exact Jacobian.

Unknowns (H, VF): the horizontal and vertical tension components at end B.  Walking from B down the line,
the vertical tension component just above any point is ``C(s) = VF - (weight of the line and point loads
between s and B)`` (each segment's own W, a joint's net point load P).  With end A on the seabed (``hA ==
0``) the line lies on the seabed up to the touchdown: the first s from A where C reaches ``H tan(alpha)``
(the suspended part leaves the seabed tangentially), or a joint whose point load makes C jump across it (a
clump weight resting on the seabed with the line above leaving it at an angle).  Every suspended piece is
Irvine's elastic catenary (:func:`._pieces.hang`), every grounded piece MoorPy's friction convention
(:func:`._pieces.ground_stretch`: tension falling towards the anchor by W (sin(alpha) + CB) per metre, never
below zero); a clump on the seabed takes CB times its normal force.  The residual is continuous where the
touchdown moves from one segment to the next or onto a joint, so one damped Newton iteration
(:func:`._solve.newton`) solves every kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ._pieces import ground_stretch, hang, hang_tension_integral
from ._solve import CatenaryError
from .profile import GroundPiece, HangPiece


@dataclass
class MultiFrame:
    XF: float
    ZF: float
    Ls: tuple
    Ws: tuple
    EAs: tuple
    P: tuple          # net downward point load at joints 1..n-1 (P[j-1] between segments j-1 and j, 0-based)
    mu: float         # signed friction coefficient (> 0 mobilised towards A, < 0 away), used when hA == 0
    hA: float         # height of A above the seabed: 0 on it, inf no seabed
    alpha: float      # seabed slope [rad]

    def __post_init__(self):
        self.L = float(sum(self.Ls))
        self.ca, self.sa, self.ta = math.cos(self.alpha), math.sin(self.alpha), math.tan(self.alpha)
        n = len(self.Ls)
        self.s0 = [sum(self.Ls[:i]) for i in range(n)]      # arc length at the start of each segment


@dataclass
class Touchdown:
    """Where the suspended part starts: inside ``segment`` (``ell`` its suspended length, from its top) or,
    when ``ell`` is None, at the joint at the bottom of ``segment`` (``segment == n``: at end B)."""
    segment: int
    ell: float | None


def vertical_components(p: MultiFrame, VF: float):
    """C at the top and bottom of every segment (just inside it)."""
    n = len(p.Ls)
    top = [0.0] * n
    bot = [0.0] * n
    c = VF
    for i in range(n - 1, -1, -1):
        top[i] = c
        c -= p.Ws[i] * p.Ls[i]
        bot[i] = c
        if i > 0:
            c -= p.P[i - 1]
    return top, bot


def touchdown(p: MultiFrame, H: float, top, bot) -> Touchdown | None:
    if p.hA != 0.0:
        return None
    thr = H * p.ta
    if bot[0] >= thr:
        return None
    n = len(p.Ls)
    for i in range(n):
        if top[i] >= thr:
            return Touchdown(i, (top[i] - thr) / p.Ws[i])
        if i + 1 < n and bot[i + 1] >= thr:
            return Touchdown(i + 1, None)
    if p.Ws[-1] > 0.0:     # below the seabed all the way up (a Newton iterate): extend the top segment's catenary
        return Touchdown(n - 1, (top[-1] - thr) / p.Ws[-1])
    return Touchdown(n, None)


def evaluate(p: MultiFrame, H: float, VF: float, record: bool = False):
    """End point (x, z) of the line, the Jacobian (dx/dH, dx/dVF, dz/dH, dz/dVF) and the touchdown; with
    ``record`` also the pieces (for the profile), per-segment stretch and the tension at A."""
    top, bot = vertical_components(p, VF)
    td = touchdown(p, H, top, bot)
    n = len(p.Ls)
    ca, sa, ta, mu = p.ca, p.sa, p.ta, p.mu
    x = z = 0.0
    jxH = jxV = jzH = jzV = 0.0
    hangs = []          # (segment, s0, ell, V0)
    stretch = [0.0] * n
    # ---- suspended part, from the touchdown up to B
    first = 0 if td is None else td.segment
    if td is not None and td.ell is not None:
        i, ell = td.segment, td.ell
        W, EA = p.Ws[i], p.EAs[i]
        xs, zs, dxH, dxV, dxl, dzH, dzV, dzl = hang(H, H * ta, W, EA, ell)
        dlH, dlV = -ta / W, 1.0 / W
        x, z = xs, zs
        jxH, jxV = dxH + ta * dxV + dxl * dlH, dxl * dlV
        jzH, jzV = dzH + ta * dzV + dzl * dlH, dzl * dlV
        if record:
            hangs.append((i, p.s0[i] + p.Ls[i] - ell, ell, H * ta))
        first = i + 1
    for k in range(first, n):
        xs, zs, dxH, dxV, _, dzH, dzV, _ = hang(H, bot[k], p.Ws[k], p.EAs[k], p.Ls[k])
        x += xs
        z += zs
        jxH += dxH
        jxV += dxV
        jzH += dzH
        jzV += dzV
        if record:
            hangs.append((k, p.s0[k], p.Ls[k], bot[k]))
    TA_H, TA_V = H, bot[0]
    grounds = []        # (segment, s0, ell, T at its top, k)
    if td is not None:
        # ---- grounded part, from the touchdown down to A: tension T along the seabed and its (dH, dVF)
        if td.ell is not None:
            i = td.segment
            T, tH, tV = H / ca, 1.0 / ca, 0.0
            ell = p.Ls[i] - td.ell
            pieces = [(i, ell, ta / p.Ws[i], -1.0 / p.Ws[i])]
            below = i - 1
        else:
            i = td.segment
            Ca = bot[i] if i < n else VF
            Pk = p.P[i - 1] if 0 < i < n else 0.0
            N_H, N_V = sa, -ca                    # the clump's normal force N = Pk ca - (Ca ca - H sa)
            N = Pk * ca - (Ca * ca - H * sa)
            T = H * ca + (Ca - Pk) * sa - mu * N
            tH, tV = ca - mu * N_H, sa - mu * N_V
            if T < 0.0:
                T, tH, tV = 0.0, 0.0, 0.0
            pieces = []
            below = i - 1
        for k in range(below, -1, -1):
            pieces.append((k, p.Ls[k], 0.0, 0.0))
        G = 0.0
        gH = gV = 0.0
        for idx, (k, ell, lH, lV) in enumerate(pieces):
            if idx > 0:      # a clump resting on the seabed at the top of segment k: CB times its normal force
                T_new = T - p.P[k] * (sa + mu * ca)
                if T_new < 0.0:
                    T, tH, tV = 0.0, 0.0, 0.0
                else:
                    T = T_new
            kk = p.Ws[k] * (sa + mu)
            g, dg_dl, dg_dT, TA, _ = ground_stretch(T, kk, ell, p.EAs[k])
            G += g
            gH += dg_dl * lH + dg_dT * tH
            gV += dg_dl * lV + dg_dT * tV
            if record:
                grounds.append((k, p.s0[k], ell, T, kk))
                stretch[k] += g - ell
            if kk <= 0.0 or T - kk * ell >= 0.0:
                tH, tV = tH - kk * lH, tV - kk * lV
            else:
                tH, tV = 0.0, 0.0
            T = TA
        x += ca * G
        z += sa * G
        jxH += ca * gH
        jxV += ca * gV
        jzH += sa * gH
        jzV += sa * gV
        TA_H, TA_V = T * ca, T * sa
    J = (jxH, jxV, jzH, jzV)
    if not record:
        return x, z, J, td
    return x, z, J, td, _pieces(p, H, hangs, grounds, stretch), stretch, (TA_H, TA_V)


def _pieces(p: MultiFrame, H, hangs, grounds, stretch):
    """Profile pieces in order from A, placed end to end; adds the suspended pieces' stretch."""
    out = []
    x0 = z0 = 0.0
    for k, s0, ell, T, kk in reversed(grounds):
        # T is the tension at the piece's top (touchdown side); GroundPiece counts from its anchor side
        piece = GroundPiece(s0, s0 + ell, T - kk * ell, kk, p.alpha, p.EAs[k], x0, z0)
        out.append(piece)
        x0, z0 = piece.point(ell)
    for k, s0, ell, V0 in hangs:
        piece = HangPiece(s0, s0 + ell, H, V0, p.Ws[k], p.EAs[k], x0, z0)
        out.append(piece)
        stretch[k] += hang_tension_integral(H, V0, p.Ws[k], ell) / p.EAs[k]
        x0, z0 = piece.point(ell)
    return out


def _hanging_height(p: MultiFrame, s_td: float):
    """Height spanned by the part [s_td, L] hanging straight down (H = 0) from B onto the seabed with zero
    tension at s_td, its tension at B, and whether the tension stays >= 0 (no buoy pushing it up)."""
    n = len(p.Ls)
    h = 0.0
    T = 0.0
    ok = True
    for k in range(n):
        a, b = p.s0[k], p.s0[k] + p.Ls[k]
        if b <= s_td:
            continue
        ell = b - max(a, s_td)
        W = p.Ws[k]
        h += ell + (T * ell + 0.5 * W * ell * ell) / p.EAs[k]
        T += W * ell
        ok = ok and W >= 0.0 and T >= 0.0
        if k < n - 1:
            T += p.P[k]
            ok = ok and T >= 0.0
    return h, T, ok


def slack(p: MultiFrame):
    """A line anchored on the seabed that is longer than its seabed run plus the drop from B (zero horizontal
    tension, MoorPy's ProfileType 4): the part hanging straight down from B spans B's height above the seabed,
    the rest lies on the seabed with zero tension (bunched at the foot of B).  Returns (s_td, VF, dVF/dhB,
    touchdown segment) or None when the line is not slack; raises CatenaryError where a buoy or buoyant
    segment would push the hanging part up, or the seabed slopes down towards B faster than friction holds."""
    hB = p.ZF - p.XF * p.ta
    reach = p.XF / p.ca
    if p.hA != 0.0 or _hanging_height(p, 0.0)[0] <= hB:
        return None
    lo, hi = 0.0, p.L                     # height(lo) > hB >= height(hi) = 0: bisection to round-off
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if _hanging_height(p, mid)[0] > hB:
            lo = mid
        else:
            hi = mid
    s_td = hi
    if s_td < reach:
        return None
    if any(w * (p.sa + p.mu) < 0.0 for w, a in zip(p.Ws, p.s0) if a < s_td):
        raise CatenaryError("the line is slack on a seabed falling towards B faster than friction holds: the "
                            "grounded part would slide down the slope; use catenary() for one segment")
    _, VF, ok = _hanging_height(p, s_td)
    for k in range(len(p.Ls)):
        if p.s0[k] < s_td and p.Ws[k] < 0.0 or k and p.s0[k] <= s_td and p.P[k - 1] < 0.0:
            raise CatenaryError(f"the line is slack and {'segment' if p.Ws[k] < 0.0 else 'the buoy at joint'} "
                                f"{k if p.Ws[k] >= 0.0 else k + 1} would rest on the seabed though buoyant: it "
                                "lifts off in an arch, which this solver does not model")
    if not ok:
        raise CatenaryError("the line is slack (longer than its seabed run plus the drop from B) and a buoy or "
                         "buoyant segment would push its hanging part up: not a hanging state this solver models")
    k = next(i for i in range(len(p.Ls)) if p.s0[i] + p.Ls[i] > s_td or i == len(p.Ls) - 1)
    w = p.Ws[k]
    compliance = sum((p.s0[i] + p.Ls[i] - max(p.s0[i], s_td)) / p.EAs[i] for i in range(len(p.Ls))
                     if p.s0[i] + p.Ls[i] > s_td)
    return s_td, VF, w / (1.0 + w * compliance), k


def slack_pieces(p: MultiFrame, s_td: float):
    """Profile pieces of a slack line: zero-tension ground from A (bunched at the foot of B), then the hanging
    parts of the segments from the touchdown up to B; and the per-segment stretch."""
    from .profile import VerticalPiece
    n = len(p.Ls)
    reach = p.XF / p.ca
    pieces = [GroundPiece(0.0, s_td, 0.0, 0.0, p.alpha, p.EAs[0], reach=reach)]
    x0, z0 = pieces[0].point(s_td)
    stretch = [0.0] * n
    T = 0.0
    for k in range(n):
        a, b = p.s0[k], p.s0[k] + p.Ls[k]
        if b <= s_td:
            continue
        s_a = max(a, s_td)
        ell = b - s_a
        piece = VerticalPiece(s_a, b, T, p.Ws[k], p.EAs[k], up=True, x0=x0, z0=z0)
        pieces.append(piece)
        stretch[k] = (T * ell + 0.5 * p.Ws[k] * ell * ell) / p.EAs[k]
        x0, z0 = piece.point(ell)
        T += p.Ws[k] * ell + (p.P[k] if k < n - 1 else 0.0)
    return pieces, stretch
