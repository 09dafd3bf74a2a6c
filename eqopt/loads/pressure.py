"""Hydrostatic pressure h normal to the string: f_n = h, f_t = 0; conservative, energy -h A.

Lumping: link j carries ``h`` times its chord rotated clockwise, ``h (dy_j, -dx_j)``,
half to each end node (:attr:`PressureTerm.link_force`); at interior nodes this is exactly ``h dA/dr_i`` of the potential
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
class PressureTerm(ClassicalTerm, kind="h", name="pressure", factory="Pressure", toml_key="pressure",
                   ranks=(3, 0), dead=False, conservative=True, parameter="h", linear_in_intensity=True,
                   description="pressure / gravity, h/g (pressure against gravity)"):
    """Pressure ``intensity`` (positive pushes like gravity)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return np.full(np.shape(alpha), self.intensity)

    def f_t(self, alpha, sigma=None):
        return np.zeros(np.shape(alpha))

    def cos_poly(self):
        h = self.intensity
        return (h, 0.0, 0.0), (h, 0.0, 0.0)

    @staticmethod
    def link_force(q, dx, dy, l, xp):
        return q * dy, -(q * dx)

    def link_factor(self):
        return complex(0.0, -self.intensity)   # h (dy, -dx) = -i h (dx + i dy)

    def energy(self, nodes, link_length):
        return -(self.intensity * shoelace_area(nodes))

    def casadi_energy(self, xv, yv, link_length, p):
        import casadi as ca
        area = 0.5 * ca.sum1(xv[:-1] * yv[1:] - xv[1:] * yv[:-1])
        return -p[0] * area


def Pressure(h: float) -> Load:
    """Hydrostatic pressure h normal to the string (positive pushes like gravity)."""
    return Load(terms=(PressureTerm(h),))
