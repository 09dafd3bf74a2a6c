"""Newtonian parallel vertical wind: f_n = w c|c| (c = cos a), f_t = 0; not conservative.

Lumping: with the taut link ``cos a = dx/l`` the link force is
``-(w / l^2) dx |dx| (-dy, dx)``, half to each end node (:attr:`WindTerm.link_force`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import ClassicalTerm, Load, abs_cos_poly, cos_abs_cos

__all__ = ["WindTerm", "Wind"]


@dataclass(frozen=True, repr=False)
class WindTerm(ClassicalTerm, kind="w", name="wind", factory="Wind", toml_key="wind", ranks=(2, 2),
               dead=False, conservative=False, parameter="w", linear_in_intensity=True,
               description="wind / gravity, w/g (wind against gravity)"):
    """Wind ``intensity`` (positive pushes like gravity)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return self.intensity * cos_abs_cos(alpha)

    def f_t(self, alpha, sigma=None):
        return np.zeros(np.shape(alpha))

    def cos_poly(self):
        return abs_cos_poly(self.intensity)

    @staticmethod
    def link_force(q, dx, dy, l, xp):
        k = q / l ** 2 * dx * xp.abs(dx)   # (w / l^2) dx |dx|
        return k * dy, -(k * dx)


def Wind(w: float) -> Load:
    """Newtonian parallel vertical wind: normal load w cos(a)|cos(a)| per unit arc length."""
    return Load(terms=(WindTerm(w),))
