"""Closed-form reference solutions of the string BVP, independent of eqopt's own code.

Level supports (0, 0), (x0, 0), string length L > x0, load intensity q > 0 acting
downward (like gravity).  Each helper returns sag (depth of the lowest point below the
chord), end slope (radians, magnitude) and end tension.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq


@dataclass(frozen=True)
class Reference:
    sag: float
    end_slope: float
    end_tension: float


def catenary_z(ratio: float) -> float:
    """z solving sinh(z)/z = L/x0."""
    return brentq(lambda z: math.sinh(z) / z - ratio, 1e-9, 50.0, xtol=1e-15, rtol=1e-15)


def catenary(length: float, x0: float = 1.0, g: float = 1.0) -> Reference:
    """Uniform weight g per arc length: y = a cosh(x/a), a = x0/(2z) = H/g."""
    z = catenary_z(length / x0)
    a = x0 / (2.0 * z)
    return Reference(a * (math.cosh(z) - 1.0), math.atan(math.sinh(z)), g * a * math.cosh(z))


def parabola(length: float, x0: float = 1.0, p: float = 1.0) -> Reference:
    """Bridge load p per horizontal length: y'' = p/H; k = end slope tan, H = p x0/(2k).

    L = (H/p) (k sqrt(1+k^2) + asinh k)  =>  L/x0 = (k sqrt(1+k^2) + asinh k)/(2k).
    """
    ratio = length / x0
    k = brentq(lambda k: (k * math.sqrt(1 + k * k) + math.asinh(k)) / (2 * k) - ratio, 1e-9, 1e6,
               xtol=1e-15, rtol=1e-15)
    H = p * x0 / (2.0 * k)
    return Reference(k * x0 / 4.0, math.atan(k), H * math.sqrt(1.0 + k * k))


def circular_arc(length: float, x0: float = 1.0, h: float = 1.0) -> Reference:
    """Normal pressure h: a circular arc of radius R = T/h; sin(phi)/phi = x0/L, L = 2 R phi."""
    phi = brentq(lambda f: math.sin(f) / f - x0 / length, 1e-12, math.pi - 1e-15, xtol=1e-15, rtol=1e-15)
    R = length / (2.0 * phi)
    return Reference(R * (1.0 - math.cos(phi)), phi, h * R)
