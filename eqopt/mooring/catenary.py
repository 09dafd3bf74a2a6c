"""``catenary()``: one elastic line between two points, with MoorPy's arguments, signs and outputs.

Conventions (MoorPy 1.3, ``moorpy.Catenary.catenary``): end A (the anchor) at the origin, end B (the fairlead)
at (XF, ZF), x from A towards B, z up.  Returned forces are those the line exerts on its ends: ``fAH, fAV`` on
A, ``fBH, fBV`` on B, horizontal positive from A towards B, vertical positive up (a hanging line pulls B down
and towards A: fBH < 0, fBV < 0).  ``CB >= 0``: end A lies on the seabed and CB is the Coulomb friction
coefficient of the grounded part, fully mobilised towards the anchor (the tension falls by CB W per metre from
the touchdown point towards A and never below zero).  ``CB < 0``: the seabed lies -CB below end A and
no friction acts.  ``alpha``: seabed slope [deg], rising from A towards B.  ``W < 0``: a buoyant line.
"""

from __future__ import annotations

import math

import numpy as np

from ._pieces import ground_stretch, hang, hanging_length, tangent_piece
from ._sloped_u import (evaluate_piled, piled_result, piled_starts, sloped_u_result, sloped_u_starts,
                        solve_sloped_u)
from ._solve import CatenaryError, FrameLine, initial_guesses, newton
from ..constraints.validation import number
from .profile import GroundPiece, HangPiece, LineProfile, VerticalPiece

__all__ = ["catenary", "CatenaryError"]

_NAN2 = np.full((2, 2), np.nan)


def _check(name, value, *, positive=False, nonneg=False):
    return number(name, value, positive=positive, nonneg=nonneg)


#: where the Coulomb friction of a grounded part is fully mobilised (``friction=``)
FRICTION_CONVENTIONS = ("toward_anchor", "away_from_anchor", "range")


def common_arguments(XF, ZF, CB, alpha, HF0, VF0, Tol, nNodes, MaxIter, friction):
    """Validate the arguments ``catenary`` and ``multisegment`` share (MoorPy's); returns the floats."""
    out = (_check("XF", XF, nonneg=True), _check("ZF", ZF), _check("CB", CB), _check("alpha", alpha),
           _check("HF0", HF0), _check("VF0", VF0), _check("Tol", Tol, positive=True))
    if not -90.0 < out[3] < 90.0:
        raise ValueError(f"alpha must lie strictly between -90 and 90 degrees, got {alpha!r}")
    if int(nNodes) != nNodes or nNodes < 0 or nNodes == 1:
        raise ValueError(f"nNodes must be 0 (no nodal output) or an integer >= 2, got {nNodes!r}")
    if int(MaxIter) != MaxIter or MaxIter < 1:
        raise ValueError(f"MaxIter must be an integer >= 1, got {MaxIter!r}")
    if friction not in FRICTION_CONVENTIONS:
        raise ValueError(f"friction must be 'toward_anchor' (MoorPy's), 'away_from_anchor' or 'range', "
                         f"got {friction!r}")
    return out


def catenary(XF, ZF, L, EA, W, CB=0.0, alpha=0.0, HF0=0.0, VF0=0.0, Tol=1e-6, nNodes=20, MaxIter=100,
             plots=0, friction="toward_anchor"):
    """Statics of one elastic line of unstretched length ``L`` from end A to end B, MoorPy-compatible.

    Parameters (MoorPy's names and meanings): ``XF`` horizontal and ``ZF`` vertical (positive up) distance
    from A to B [m]; ``L`` unstretched length [m]; ``EA`` axial stiffness [N]; ``W`` weight in water per unit
    unstretched length [N/m] (negative: buoyant); ``CB`` friction coefficient (>= 0, end A on the seabed) or
    minus the seabed's depth below end A (< 0, no friction); ``alpha`` seabed slope [deg]; ``HF0, VF0`` an
    optional starting guess of the solved (HF, VF) (used when HF0 > 0; they are ``info["HF"], info["VF"]`` of
    an earlier call); ``Tol`` the largest end-point error accepted [m] (the solver itself iterates to
    round-off, about 1e-12 of the line's size, and always accepts an error below 1e-11 of it); ``nNodes``
    nodes of the returned profile (0: none, and no ``s, X, Z, Te, angle, stretch, L_stretched`` nor the
    extremes in ``info``: the fastest call; ``info["profile"]`` still gives all of them on demand, the
    extremes by ``profile.extreme()``); ``MaxIter`` Newton iterations;
    ``plots`` is accepted for MoorPy compatibility and ignored (the profile is always returned).

    ``friction`` (eqopt's): where the Coulomb friction of the grounded part (CB > 0) is fully mobilised -
    ``"toward_anchor"`` (MoorPy's convention, the least anchor force; default), ``"away_from_anchor"`` (the
    largest), or ``"range"``: MoorPy's solution plus ``info["range"]``, the (min, max) of fAH, fAV, fBH, fBV
    and LBot over the two extremes (statics with friction admits every distribution in between).

    Returns ``(fAH, fAV, fBH, fBV, info)``: forces of the line on A and on B [N], and ``info`` with

    * ``HF, VF``: solved tension components at the solver's end B (> 0; for a line solved reversed or flipped
      these are in that frame, as in MoorPy); ``HA, VA`` likewise at A;
    * ``LBot``: unstretched length on the seabed;
    * ``ProfileType``: MoorPy's numbering - 0 all on the seabed, 1 suspended, 2 grounded with anchor tension,
      3 grounded with zero anchor tension, 4/5 fully slack, 6 vertical, 7 grounded on a slope, 8 all on a
      sloped seabed, 'U' touching the seabed between two raised ends;
    * ``stiffnessB``: 2x2 d(HF, VF)/d(XF, ZF) at end B with A fixed, i.e. minus the derivative of (fBH, fBV)
      with respect to B's position; analytic (the inverse of the profile equations' Jacobian);
      ``stiffnessB_exact`` is False where it holds MoorPy's estimates (W for an end lifting off the seabed:
      a line resting on the seabed at B and solved from there, or one lying all on it; the horizontal term
      of a vertical line);
    * ``stiffnessA`` = -d(fAH, fAV)/d(A's position), ``stiffnessBA`` = -d(fBH, fBV)/d(A's position)
      (MoorPy's): exact for suspended lines and U lines on a flat seabed; for a frictionless line on a flat
      seabed column 0 is exact and column 1 (lifting the anchor) MoorPy's estimate; NaN otherwise; ``K`` the
      4x4 [[stiffnessA, stiffnessBA^T], [stiffnessBA, stiffnessB]] (columns xA, zA, xB, zB, as MoorPy's);
    * nodal ``s`` (unstretched arc length from A), ``X``, ``Z``, ``Te`` (effective tension), ``angle``
      (degrees above horizontal along s), ``stretch`` [m], ``L_stretched`` and the extremes below (not with
      ``nNodes=0``);
    * ``profile``: a :class:`~eqopt.mooring.profile.LineProfile` with ``tension_at(s)``, ``angle_at(s)``,
      ``position_at(s)``, ``components_at(s)``, ``stretch``;
    * ``Sextreme, Xextreme, Zextreme``: arc length and position (relative to A) of the line's lowest point
      (highest for a buoyant line), as MoorPy's, but exact for every kind (MoorPy gives 0 unless the line
      sags below A);
    * ``iterations`` and ``residual`` (end-point error [m]).

    Raises ``ValueError`` (naming the argument) for bad input, before any solve; :class:`CatenaryError` if the
    solve fails.
    """
    L = _check("L", L, positive=True)
    EA = _check("EA", EA, positive=True)
    W = _check("W", W)
    XF, ZF, CB, alpha_deg, HF0, VF0, Tol = common_arguments(XF, ZF, CB, alpha, HF0, VF0, Tol, nNodes, MaxIter,
                                                            friction)
    if CB > 0.0 and W <= 0.0:
        raise ValueError(f"CB={CB!r} > 0 is seabed friction, but W={W!r} <= 0: a line that is not heavier "
                         "than water cannot rest on the seabed (use CB <= 0)")
    al = math.radians(alpha_deg)
    hA = max(0.0, -CB)
    hB = ZF + hA - XF * math.tan(al)
    if abs(hB) < 1e-5 * L:      # MoorPy 1.3's margin for an end B meant to lie on the seabed
        hB = 0.0
    if hB < 0.0:
        raise ValueError(f"end B lies {-hB:.6g} m below the seabed (ZF={ZF!r}, CB={CB!r}, alpha={alpha!r}, "
                         f"XF={XF!r})")
    mu = max(CB, 0.0)

    flip = W < 0.0
    if flip:                    # buoyant: solve upside down, no seabed to touch (the ends are its lowest points)
        Wf, ZFf, hAf, hBf = -W, -ZF, math.inf, math.inf
    else:
        Wf, ZFf, hAf, hBf = W, ZF, hA, hB
    reverse = (not flip) and W > 0.0 and hA > 0.0 and hB == 0.0
    alf = al
    if reverse:                 # end B on the seabed, A above it: solve from B
        ZFf, hAf, hBf, alf = -ZFf, hB, hA, -al
    call = f"catenary({XF}, {ZF}, {L}, {EA}, {W}, CB={CB}, alpha={alpha_deg})"
    args = (XF, ZFf, L, EA, Wf, hAf, hBf, alf, reverse, flip, HF0, VF0, Tol, int(MaxIter), call)
    if friction == "away_from_anchor":
        return _solve_line(*args, -mu, int(nNodes))
    out = _solve_line(*args, mu, int(nNodes))
    if friction == "range":
        other = _solve_line(*args, -mu, 0) if mu > 0.0 else out
        out[4]["range"] = {k: (min(a, b), max(a, b)) for k, a, b in zip(("fAH", "fAV", "fBH", "fBV"), out[:4],
                                                                       other[:4])}
        out[4]["range"]["LBot"] = tuple(sorted((out[4]["LBot"], other[4]["LBot"])))
    return out


def _solve_line(XF, ZFf, L, EA, Wf, hAf, hBf, alf, reverse, flip, HF0, VF0, tolerance, MaxIter, call, mu,
                nNodes):
    """Solve in the solver frame; ``mu`` is the friction coefficient with its sign: > 0 mobilised towards the
    anchor (MoorPy), < 0 away from it (the other end of the admissible range)."""
    p = FrameLine(XF, ZFf, L, EA, Wf, mu, hAf, hBf, alf)
    info = dict(error=False, call=call, iterations=0, residual=0.0)
    W = Wf
    if W == 0.0:
        fr = _weightless(p)
    elif XF == 0.0:
        fr = _vertical(p)
    elif p.hA == 0.0 and p.hB == 0.0:
        fr = _all_grounded(p)
    elif p.hA == 0.0 and _slack_reach(p) >= XF / p.ca:
        fr = _slack_l(p)
    elif (0.0 < p.hA < math.inf and p.alpha == 0.0
          and L >= XF + hanging_length(p.hA, p.W, EA) + hanging_length(p.hB, p.W, EA)):
        fr = _slack_u(p)
    else:
        try:
            if 0.0 < p.hA < math.inf and L >= XF / p.ca + hanging_length(p.hA, p.W, EA) + hanging_length(
                    p.hB, p.W, EA):
                raise _Piled()      # slack on a slope: piles at the low point
            H, V, J, kind, res, it = newton(p, initial_guesses(p, HF0, VF0), MaxIter, tolerance)
            info["iterations"], info["residual"] = it, res
            fr = _from_newton(p, H, V, J, kind)
        except _Piled:
            if p.alpha < 0.0:       # the low point is at the foot of B: solve from B
                p = FrameLine(XF, -p.ZF, L, EA, p.W, 0.0, p.hB, p.hA, -p.alpha)
                reverse = True
            H, V, J, kind, res, it = newton(p, piled_starts(p), MaxIter, tolerance, fun=evaluate_piled)
            info["iterations"], info["residual"] = it, res
            fr = piled_result(p, H, V, J)
            if fr is None:
                raise CatenaryError("a line touching a sloped seabed between two raised ends: the piled "
                                    "solution leaves a negative length for the pile") from None
    return _finish(p, fr, info, reverse, flip, XF, nNodes)


class _Piled(Exception):
    """Internal: the line piles up at the low point of a sloped seabed between two raised ends."""


def _from_newton(p: FrameLine, H, V, J, kind):
    W, EA, L = p.W, p.EA, p.L
    jxH, jxV, jzH, jzV = J
    det = jxH * jzV - jxV * jzH
    K = np.array([[jzV, -jxV], [-jzH, jxH]]) / det
    if kind == "suspended":
        if p.hA != 0.0 and math.isfinite(p.hA) and p.alpha != 0.0 and _cuts_slope(p, H, V):
            best = solve_sloped_u(p, sloped_u_starts(p, H, V))
            if best is None:
                raise _Piled()      # too long for a taut grounded piece: it piles at the low point
            return sloped_u_result(p, best[0], best[1])
        pieces = [HangPiece(0.0, L, H, V - W * L, W, EA)]
        return dict(HF=H, VF=V, HA=H, VA=V - W * L, LBot=0.0, type=1, K=K, pieces=pieces)
    if kind == "U":
        l1 = tangent_piece(H, p.hA, W, EA)
        l2 = V / W
        LB = L - l1 - l2
        left = HangPiece(0.0, l1, H, -W * l1, W, EA)
        x1, z1 = hang(H, -W * l1, W, EA, l1)[:2]
        ground = GroundPiece(l1, l1 + LB, H, 0.0, 0.0, EA, x1, z1)
        right = HangPiece(l1 + LB, L, H, 0.0, W, EA, x1 + LB * (1.0 + H / EA), z1)
        return dict(HF=H, VF=V, HA=H, VA=-W * l1, LBot=LB, type="U", K=K, pieces=[left, ground, right],
                    KA_KBA=_u_end_a_stiffness(p, H, l1, K))
    # grounded from end A
    ca, sa, ta = p.ca, p.sa, p.ta
    V0 = H * ta
    Ls = (V - V0) / W
    LB = L - Ls
    k = W * (sa + p.CB)
    T0 = H / ca - k * LB
    TA = max(T0, 0.0)
    ground = GroundPiece(0.0, LB, T0, k, p.alpha, EA)
    G = ground_stretch(H / ca, k, LB, EA)[0]
    hangp = HangPiece(LB, L, H, V0, W, EA, ca * G, sa * G)
    ptype = 7 if p.alpha != 0.0 else (2 if TA > 0.0 else 3)
    return dict(HF=H, VF=V, HA=TA * ca, VA=TA * sa, LBot=LB, type=ptype, K=K, pieces=[ground, hangp])


def _u_end_a_stiffness(p: FrameLine, H, l1, K):
    """Exact stiffness of end A of a U line and the cross term, MoorPy's sign convention (stiffness = minus
    the derivative of an end force): moving A by (dxA, dzA) changes (XF, ZF) by -(dxA, dzA) and raises A's
    height above the seabed by dzA, which changes the left piece's length l1(H, hA)."""
    W, EA = p.W, p.EA
    _, _, _, _, dxl1, dzH1, _, dzl1 = hang(H, 0.0, W, EA, l1)
    dl1_dH = -dzH1 / dzl1
    c = (dxl1 - (1.0 + H / EA)) / dzl1      # = -W dl1/dH: the x-residual's change per unit of hA
    k0 = K[:, 0]
    KBA = np.column_stack([-k0, -k0 * c])
    K00 = K[0, 0]
    KA = np.array([[K00, K00 * c], [-W * dl1_dH * K00, -W * dl1_dH * K00 * c + W / dzl1]])
    return KA, KBA


def _cuts_slope(p: FrameLine, H, V) -> bool:
    """Whether a suspended line between two raised ends cuts a sloped seabed: test the point where the line
    runs parallel to it (the catenary is convex, the seabed straight)."""
    W, L = p.W, p.L
    sig = (H * p.ta - (V - W * L)) / W
    if 0.0 < sig < L:
        x, z, _, _ = HangPiece(0.0, L, H, V - W * L, W, p.EA).at(np.array([sig]))
        return bool(z[0] < -p.hA + x[0] * p.ta - 1e-12 * L)
    return False


def _weightless(p: FrameLine):
    d = math.hypot(p.XF, p.ZF)
    if d <= p.L:
        raise ValueError(f"W=0 and L={p.L!r} >= the chord {d:.6g} m: a slack weightless line has no "
                         "determinate shape")
    T = p.EA * (d / p.L - 1.0)
    e = np.array([p.XF, p.ZF]) / d
    K = (p.EA / p.L) * np.outer(e, e) + (T / d) * (np.eye(2) - np.outer(e, e))
    return dict(HF=T * e[0], VF=T * e[1], HA=T * e[0], VA=T * e[1], LBot=0.0, type=1, K=K,
                pieces=[_Straight(p.L, T, e, p.EA)], suspended=True)


class _Straight:
    """A weightless taut line: straight, uniform tension."""

    def __init__(self, L, T, e, EA):
        self.s0, self.s1, self.T, self.e, self.EA = 0.0, L, T, e, EA

    def at(self, sig):
        sig = np.asarray(sig, dtype=float)
        g = sig * (1.0 + self.T / self.EA)
        one = np.ones_like(sig)
        return g * self.e[0], g * self.e[1], self.T * self.e[0] * one, self.T * self.e[1] * one

    def tension_integral(self):
        return self.T * self.s1

    def point(self, sig: float):
        g = sig * (1.0 + self.T / self.EA)
        return g * self.e[0], g * self.e[1]


def _vertical(p: FrameLine):
    """XF = 0 (MoorPy's ProfileType 6, and 4/5 when the line reaches the seabed)."""
    W, EA, L, ZF = p.W, p.EA, p.L, p.ZF
    if p.hA == 0.0 and L >= hanging_length(p.hB, W, EA):
        return _slack_l(p)
    if 0.0 < p.hA < math.inf and L >= hanging_length(p.hA, W, EA) + hanging_length(p.hB, W, EA):
        return _slack_u(p)
    c = 1.0 + W * L / (2.0 * EA)
    if abs(ZF) <= L * c:            # folded: both parts hang from their ends down to a common lowest point
        LB = 0.5 * (L + ZF / c)
        LA = L - LB
        a = VerticalPiece(0.0, LA, -W * LA, W, EA, up=False)
        za = a.at(np.array([LA]))[1][0]
        b = VerticalPiece(LA, L, 0.0, W, EA, up=True, z0=za)
        K = np.array([[W * LB / ZF if ZF > 0 else np.nan, 0.0], [0.0, W / (2.0 + W * L / EA)]])
        return dict(HF=0.0, VF=W * LB, HA=0.0, VA=-W * LA, LBot=0.0, type=6, K=K, K_exact=False,
                    pieces=[a, b])
    if ZF < 0.0:
        raise ValueError(f"a vertical line (XF=0) with end B {-ZF:g} m below A and L={L!r} shorter than "
                         "that drop would hang in compression")
    TA = EA * (ZF - L * c) / L      # taut: uniform extra tension on top of the weight
    K = np.array([[(TA + W * L) / ZF, 0.0], [0.0, EA / L]])
    return dict(HF=0.0, VF=TA + W * L, HA=0.0, VA=TA, LBot=0.0, type=6, K=K, K_exact=False,
                pieces=[VerticalPiece(0.0, L, TA, W, EA, up=True)])


def _all_grounded(p: FrameLine):
    """Both ends on the seabed (MoorPy's ProfileType 0, 8 on a slope): the line is straight along the seabed,
    its tension TB at end B falling by k = W (sin(alpha) + CB) per metre towards A, never below zero
    (MoorPy's friction convention; k < 0 on a seabed falling towards B faster than friction holds).  Its
    stretched length equals the distance along the seabed, XF / cos(alpha): closed forms in TB."""
    W, EA, L, mu, ca, sa = p.W, p.EA, p.L, p.CB, p.ca, p.sa
    LAB = p.XF / ca
    k = W * (sa + mu)
    reach = math.inf
    if LAB <= ground_stretch(0.0, k, L, EA)[0]:       # slack: see _slack_pull
        TB, kt, reach = 0.0, 0.0, LAB
    else:
        TB = EA * (LAB - L) / L + 0.5 * k * L       # tension all along
        kt = EA / L
        if TB - k * L < 0.0:                        # zero tension near the anchor (k > 0)
            TB = math.sqrt(2.0 * EA * k * (LAB - L))
            kt = EA * k / TB
    T0 = TB - k * L if TB > 0.0 else _slack_pull(k, LAB, EA)
    TA = max(T0, 0.0)
    # moving B along x: exact through the seabed length; vertically (lift-off) MoorPy's slack estimate W
    K = np.array([[kt, 0.0], [p.ta * kt, W]])
    return dict(HF=TB * ca, VF=TB * sa, HA=TA * ca, VA=TA * sa, LBot=L, type=0 if p.alpha == 0.0 else 8, K=K,
                K_exact=False, pieces=[GroundPiece(0.0, L, T0, k if TB > 0.0 else min(k, 0.0), p.alpha, EA,
                                                   reach=reach)])


def _slack_reach(p: FrameLine) -> float:
    """Stretched length along the seabed of the grounded part when end A is on the seabed and the line hangs
    straight down to B (H = 0).  On a seabed falling towards B faster than friction holds (k = W (sin(alpha)
    + CB) < 0) that part is stretched by its own weight, its tension rising towards the anchor."""
    lb = p.L - hanging_length(p.hB, p.W, p.EA)
    return ground_stretch(0.0, p.W * (p.sa + p.CB), lb, p.EA)[0] if lb > 0.0 else lb


def _slack_pull(k: float, reach: float, EA: float) -> float:
    """Anchor tension of a slack grounded line (H = 0 at its far end).  k >= 0: zero.  k < 0 (the seabed falls
    away from the anchor faster than friction holds): the line runs down the slope from the anchor and the
    excess piles at the bottom, so the part stretched along the slope, of unstretched length ls with
    ls + |k| ls^2 / (2 EA) = reach, hangs from the anchor by its weight component: tension |k| ls."""
    if k >= 0.0:
        return 0.0
    return -k * hanging_length(reach, -k, EA)


def _slack_l(p: FrameLine):
    """End A on the seabed, line longer than the seabed run plus a vertical drop (ProfileType 4): zero
    horizontal tension at B, the part not hanging lies on the seabed, the excess bunched at the far end;
    its tension is zero unless the seabed falls towards B faster than friction holds (:func:`_slack_pull`)."""
    W, EA, L = p.W, p.EA, p.L
    lh = hanging_length(p.hB, W, EA)
    reach = p.XF / p.ca
    k = W * (p.sa + p.CB)
    T0 = _slack_pull(k, reach, EA)
    # slack: friction (k > 0) cannot raise the tension above zero; only a steep seabed pulls (k < 0)
    ground = GroundPiece(0.0, L - lh, T0, min(k, 0.0), p.alpha, EA, reach=reach)
    gx, gz, _, _ = ground.at(np.array([L - lh]))
    hangp = VerticalPiece(L - lh, L, 0.0, W, EA, up=True, x0=gx[0], z0=gz[0])
    kv = W / (1.0 + W * lh / EA)     # moving B changes only its height above the seabed below it
    K = np.array([[0.0, 0.0], [-p.ta * kv, kv]])
    return dict(HF=0.0, VF=W * lh, HA=T0 * p.ca, VA=T0 * p.sa, LBot=L - lh, type=4, K=K,
                pieces=[ground, hangp])


def _slack_u(p: FrameLine):
    """Both ends raised, line long enough to hang straight down from both onto a flat seabed (type 5)."""
    W, EA, L = p.W, p.EA, p.L
    l1 = hanging_length(p.hA, W, EA)
    l2 = hanging_length(p.hB, W, EA)
    a = VerticalPiece(0.0, l1, -W * l1, W, EA, up=False)
    ground = GroundPiece(l1, L - l2, 0.0, 0.0, 0.0, EA, 0.0, -p.hA, reach=p.XF)
    b = VerticalPiece(L - l2, L, 0.0, W, EA, up=True, x0=p.XF, z0=-p.hA)
    K = np.array([[0.0, 0.0], [0.0, W / (1.0 + W * l2 / EA)]])
    return dict(HF=0.0, VF=W * l2, HA=0.0, VA=-W * l1, LBot=L - l1 - l2, type=5, K=K, pieces=[a, ground, b])


def _finish(p: FrameLine, fr, info, reverse, flip, XF, nNodes):
    HF, VF, HA, VA = fr["HF"], fr["VF"], fr["HA"], fr["VA"]
    K = np.array(fr["K"], dtype=float)
    suspended = fr["type"] == 1
    if reverse and "KB_reversed" in fr:
        fAH, fAV, fBH, fBV = HF, -VF, -HA, VA
        KB = np.array(fr["KB_reversed"], dtype=float)
        KB_exact = True
    elif reverse and suspended:
        # lifted off the seabed at B: exact, the solver's end-B stiffness seen from the other end (x mirrored)
        fAH, fAV, fBH, fBV = HF, -VF, -HA, VA
        KB = K * np.array([[1.0, -1.0], [-1.0, 1.0]])
        KB_exact = True
    elif reverse:
        fAH, fAV, fBH, fBV = HF, -VF, -HA, VA
        # end B of the caller is the solver's anchor on the seabed: only the horizontal term is exact
        # (and only without friction on a flat seabed, which is the case here: CB < 0)
        KB = np.array([[K[0, 0], 0.0], [0.0, p.W]]) if p.alpha == 0.0 else _NAN2.copy()
        KB_exact = False
    else:
        fAH, fAV, fBH, fBV = HA, VA, -HF, -VF
        KB = K.copy()
        KB_exact = fr.get("K_exact", True)
    if flip:
        fAV, fBV = -fAV, -fBV
        KB[0, 1], KB[1, 0] = -KB[0, 1], -KB[1, 0]
    if suspended:
        KA, KBA = KB.copy(), -KB.copy()
    elif "KA_KBA" in fr:
        KA, KBA = fr["KA_KBA"]
    elif fr["type"] in (0, 2, 3) and p.CB == 0.0 and not reverse:
        # anchor on a flat, frictionless seabed: moving it horizontally is moving B by the opposite amount
        # (exact column 0); lifting it off the seabed is not smooth, so column 1 is MoorPy's estimate
        KA = np.array([[K[0, 0], 0.0], [0.0, p.W]])
        KBA = np.column_stack([-K[:, 0], [0.0, 0.0]])
    else:
        KA, KBA = _NAN2.copy(), _NAN2.copy()
    prof = LineProfile(p.L, p.EA, fr["pieces"], reverse=reverse, flip=flip, XF=XF, ZF_frame=p.ZF)
    K4 = np.empty((4, 4))                       # MoorPy's 4x4 'K': rows fA, fB; columns xA, zA, xB, zB
    K4[:2, :2], K4[:2, 2:], K4[2:, :2], K4[2:, 2:] = KA, KBA.T, KBA, KB
    info.update(HF=HF, VF=VF, HA=HA, VA=VA, LBot=fr["LBot"], ProfileType=fr["type"], stiffnessB=KB,
                stiffnessA=KA, stiffnessBA=KBA, K=K4, stiffnessB_exact=KB_exact, profile=prof)
    if nNodes:
        info["Sextreme"], info["Xextreme"], info["Zextreme"] = prof.extreme()
        s = np.linspace(0.0, p.L, nNodes)
        X, Z, tx, tz = prof.state_at(s)
        stretch = prof.stretch
        info.update(s=s, X=X, Z=Z, Te=np.hypot(tx, tz), angle=np.degrees(np.arctan2(tz, tx)), stretch=stretch,
                    L_stretched=p.L + stretch)
    return fAH, fAV, fBH, fBV, info
