"""Newtonian parallel vertical wind: f_n = w c|c| (c = cos a), f_t = 0; not conservative.

Lumping: with the taut link ``cos a = dx/l`` the link force is
``-(w / l^2) dx |dx| (-dy, dx)``, half to each end node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import ClassicalTerm, Load, abs_cos_poly, cos_abs_cos

__all__ = ["WindTerm", "Wind"]


@dataclass(frozen=True, repr=False)
class WindTerm(ClassicalTerm, kind="w", factory="Wind", toml_key="wind", ranks=(2, 2),
               dead=False, conservative=False):
    """Wind ``intensity`` (positive pushes like gravity)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return self.intensity * cos_abs_cos(alpha)

    def f_t(self, alpha, sigma=None):
        return np.zeros(np.shape(alpha))

    def cos_poly(self):
        return abs_cos_poly(self.intensity)

    def link_forces(self, d, link_length):
        c = self.intensity / link_length ** 2
        dx, dy = d[:, 0], d[:, 1]
        out = np.empty_like(d)
        out[:, 0] = c * dx * np.abs(dx) * dy
        out[:, 1] = -(c * dx * np.abs(dx) * dx)
        return out

    def link_jacobian(self, d, link_length):
        c = self.intensity / link_length ** 2
        a, b = d[:, 0], d[:, 1]
        J = np.zeros((d.shape[0], 2, 2))
        J[:, 0, 0] = c * 2.0 * np.abs(a) * b
        J[:, 0, 1] = c * a * np.abs(a)
        J[:, 1, 0] = -(c * 3.0 * a * np.abs(a))
        return J

    def casadi_link_forces(self, dx, dy, link_length):
        import casadi as ca
        c = self.intensity / link_length ** 2
        return c * dx * ca.fabs(dx) * dy, -c * dx * ca.fabs(dx) * dx


def Wind(w: float) -> Load:
    """Newtonian parallel vertical wind: normal load w cos(a)|cos(a)| per unit arc length."""
    return Load(terms=(WindTerm(w),))
