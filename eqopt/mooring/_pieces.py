"""Closed forms of the pieces an elastic catenary line is made of, with their exact partial derivatives.

Everything here is in the *solver frame*: the line runs from end A at the origin to end B, its weight per
unstretched length ``W`` is positive (pulls in -z), ``H > 0`` is the horizontal tension component (constant on a
suspended piece) and ``V`` the vertical tension component, taken along increasing arc length ``s``, so that on
a suspended piece ``V(s) = V0 + W s``.  ``EA`` is the axial stiffness (Hooke: stretched ds' = (1 + T/EA) ds).

The piece formulas are Irvine's elastic catenary (H. M. Irvine, *Cable Structures*, 1981, ch. 2): for a piece of
unstretched length ``ell`` starting at tension (H, V0)

    x(ell) = H/W [asinh(V1/H) - asinh(V0/H)] + H ell / EA
    z(ell) = H/W [sqrt(1+(V1/H)^2) - sqrt(1+(V0/H)^2)] + (V0 ell + W ell^2/2) / EA,     V1 = V0 + W ell.

They are evaluated in forms free of cancellation (see :func:`hang`) because the near-taut lines MoorPy tests
(V1/H - V0/H ~ 1e-2) would otherwise lose half the digits.
"""

from __future__ import annotations

import math


def hang(H: float, V0: float, W: float, EA: float, ell: float):
    """End point (x, z) of a suspended piece and its partials.

    Returns ``x, z, dxH, dxV, dxl, dzH, dzV, dzl`` where ``dxH = dx/dH`` at fixed ``V0, ell``, ``dxV =
    dx/dV0`` at fixed ``H, ell`` and ``dxl = dx/d ell`` at fixed ``H, V0`` (likewise for z).  The 2x2 block
    in (H, V0) is symmetric (dz/dH = dx/dV0): the end point is the gradient of a complementary energy.
    """
    if W == 0.0:
        return _straight(H, V0, EA, ell)
    V1 = V0 + W * ell
    a = V1 / H
    b = V0 / H
    A = math.sqrt(1.0 + a * a)
    B = math.sqrt(1.0 + b * b)
    r = ell / H                      # = (a - b) / W, kept W-free
    # u = a B - b A, so that asinh(a) - asinh(b) = asinh(u) and a/A - b/B = u/(A B)
    if a * b > 0.0:                      # a - b = W ell / H exactly, never by subtraction
        u_W = r * (a + b) / (a * B + b * A)    # u / W without dividing by W
        u = W * u_W
    else:
        u = a * B - b * A
        u_W = u / W
    ash = math.asinh(u)
    x = (H / W) * ash + H * ell / EA
    sAB = A + B
    z = ell * (a + b) / sAB + (V0 * ell + 0.5 * W * ell * ell) / EA
    dxV = -r * (a + b) / (A * B * sAB)          # (1/A - 1/B)/W
    dzH = dxV
    dzV = u_W / (A * B) + ell / EA               # (a/A - b/B)/W + ell/EA
    dxH = (ash - u / (A * B)) / W + ell / EA     # (asinh a - asinh b - a/A + b/B)/W + ell/EA
    dxl = 1.0 / A + H / EA
    dzl = a / A + V1 / EA
    return x, z, dxH, dxV, dxl, dzH, dzV, dzl


def _straight(H: float, V: float, EA: float, ell: float):
    """A weightless (W = 0) piece: straight, uniform tension T = hypot(H, V); same outputs as :func:`hang`
    (x = H ell (1/T + 1/EA), z = V ell (1/T + 1/EA))."""
    T = math.hypot(H, V)
    g = 1.0 / T + 1.0 / EA
    c = ell / T ** 3
    dxH = V * V * c + ell / EA
    dxV = -H * V * c
    dzV = H * H * c + ell / EA
    return H * ell * g, V * ell * g, dxH, dxV, H * g, dxV, dzV, V * g


def hang_at(H: float, V0: float, W: float, EA: float, s):
    """Vectorised x(s), z(s) of a suspended piece (numpy arrays ``s``), same cancellation-free forms."""
    import numpy as np
    s = np.asarray(s, dtype=float)
    if W == 0.0:
        g = s * (1.0 / math.hypot(H, V0) + 1.0 / EA)
        return H * g, V0 * g
    V1 = V0 + W * s
    a = V1 / H
    b = V0 / H
    A = np.sqrt(1.0 + a * a)
    B = math.sqrt(1.0 + b * b)
    same = a * b > 0.0              # there a B + b A cannot vanish; elsewhere it is replaced before dividing
    u = np.where(same, (W * s / H) * (a + b) / np.where(same, a * B + b * A, 1.0), a * B - b * A)
    x = (H / W) * np.arcsinh(u) + H * s / EA
    z = s * (a + b) / (A + B) + (V0 * s + 0.5 * W * s * s) / EA
    return x, z


def hang_tension_integral(H: float, V0: float, W: float, ell: float) -> float:
    """Integral of the tension sqrt(H^2 + V^2) over the unstretched length of a suspended piece
    (so its stretch is this over EA): (1/W) [ (V T + H^2 asinh(V/H)) / 2 ] from V0 to V1."""
    if W == 0.0:
        return math.hypot(H, V0) * ell
    V1 = V0 + W * ell

    def F(V):
        return 0.5 * (V * math.hypot(H, V) + H * H * math.asinh(V / H))

    return (F(V1) - F(V0)) / W


def hanging_length(h: float, W: float, EA: float) -> float:
    """Unstretched length of line hanging straight down (H = 0) that spans the height h >= 0:
    h = ell + W ell^2 / (2 EA)."""
    return 2.0 * h / (1.0 + math.sqrt(1.0 + 2.0 * h * W / EA))


def tangent_piece(H: float, h: float, W: float, EA: float) -> float:
    """Unstretched length of a suspended piece that starts horizontal (V0 = 0) at tension H and rises by
    h >= 0.  With T the tension at its top and d = T - H, the height is d/W + (T^2 - H^2)/(2 W EA), a
    quadratic in d solved without cancellation; the piece's vertical tension at the top is W ell."""
    if h <= 0.0:
        return 0.0
    p = 1.0 + H / EA
    d = 2.0 * h * W / (p + math.sqrt(p * p + 2.0 * h * W / EA))
    return math.sqrt(d * (d + 2.0 * H)) / W


def ground_stretch(TTD: float, k: float, LB: float, EA: float):
    """A grounded piece of unstretched length LB whose tension is TTD at the touchdown end and falls by k per
    unit length towards the anchor (k = W (sin(alpha) + CB), MoorPy's convention; k may be <= 0), never below
    zero.  Returns ``G, dG_dLB, dG_dT, TA, xB`` with G the stretched length, TA the anchor-end tension and xB
    the unstretched distance from the anchor over which the tension is zero (0 if none)."""
    TA = TTD - k * LB
    if k <= 0.0 or TA >= 0.0:
        integral = 0.5 * (TTD + TA) * LB
        return LB + integral / EA, 1.0 + TA / EA, LB / EA, TA, 0.0
    integral = TTD * TTD / (2.0 * k)
    return LB + integral / EA, 1.0, TTD / (k * EA), 0.0, LB - TTD / k
