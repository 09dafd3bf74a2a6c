"""Suspension-bridge load p per unit horizontal projection: f_n = p c|c|, f_t = p |c| sin(a).

Vertical, not conservative.  Lumping: link j carries the vertical load ``p |dx_j|``,
half to each end node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import ClassicalTerm, Load, abs_cos_poly, cos_abs_cos

__all__ = ["BridgeTerm", "Bridge"]


@dataclass(frozen=True, repr=False)
class BridgeTerm(ClassicalTerm, kind="p", factory="Bridge", toml_key="bridge", ranks=(1, 1),
                 dead=False, conservative=False):
    """Bridge load ``intensity`` per unit horizontal projection (positive downward)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return self.intensity * cos_abs_cos(alpha)

    def f_t(self, alpha, sigma=None):
        return self.intensity * np.abs(np.cos(alpha)) * np.sin(alpha)

    def cos_poly(self):
        return abs_cos_poly(self.intensity)

    def link_forces(self, d, link_length):
        out = np.zeros_like(d)
        out[:, 1] = -(self.intensity * np.abs(d[:, 0]))
        return out

    def link_jacobian(self, d, link_length):
        J = np.zeros((d.shape[0], 2, 2))
        J[:, 1, 0] = -(self.intensity * np.sign(d[:, 0]))
        return J

    def casadi_link_forces(self, dx, dy, link_length):
        import casadi as ca
        return 0 * dx, -self.intensity * ca.fabs(dx)


def Bridge(p: float) -> Load:
    """Suspension-bridge load: vertical, p per unit horizontal projection."""
    return Load(terms=(BridgeTerm(p),))
