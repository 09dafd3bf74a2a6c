"""Hydrostatic pressure h normal to the string: f_n = h, f_t = 0; conservative, energy -h A.

Lumping: link j carries ``h`` times its chord rotated clockwise, ``h (dy_j, -dx_j)``,
half to each end node; at interior nodes this is exactly ``h dA/dr_i`` of the potential
``-h A`` with the shoelace area ``A = 1/2 sum_j (x_j y_{j+1} - x_{j+1} y_j)`` (the closing
chord adds nothing because one support is the origin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import ClassicalTerm, Load

__all__ = ["PressureTerm", "Pressure", "shoelace_area"]


def shoelace_area(nodes: np.ndarray) -> float:
    """Signed area between the string and its chord (positive when the string sags below the chord)."""
    r = np.asarray(nodes, dtype=float)
    x, y = r[:, 0], r[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


@dataclass(frozen=True, repr=False)
class PressureTerm(ClassicalTerm, kind="h", factory="Pressure", toml_key="pressure", ranks=(3, 0),
                   dead=False, conservative=True):
    """Pressure ``intensity`` (positive pushes like gravity)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return np.full(np.shape(alpha), self.intensity)

    def f_t(self, alpha, sigma=None):
        return np.zeros(np.shape(alpha))

    def cos_poly(self):
        h = self.intensity
        return (h, 0.0, 0.0), (h, 0.0, 0.0)

    def link_forces(self, d, link_length):
        h = self.intensity
        out = np.zeros_like(d)
        out[:, 0] = h * d[:, 1]
        out[:, 1] = -(h * d[:, 0])
        return out

    def link_jacobian(self, d, link_length):
        J = np.zeros((d.shape[0], 2, 2))
        J[:, 0, 1] = self.intensity
        J[:, 1, 0] = -self.intensity
        return J

    def casadi_link_forces(self, dx, dy, link_length):
        h = self.intensity
        return h * dy, -h * dx

    def energy(self, nodes, link_length):
        return -(self.intensity * shoelace_area(nodes))

    def casadi_energy(self, xv, yv, link_length, p):
        import casadi as ca
        area = 0.5 * ca.sum1(xv[:-1] * yv[1:] - xv[1:] * yv[:-1])
        return -p[0] * area


def Pressure(h: float) -> Load:
    """Hydrostatic pressure h normal to the string (positive pushes like gravity)."""
    return Load(terms=(PressureTerm(h),))
