"""Suspension-bridge load p per unit horizontal projection: f_n = p c|c|, f_t = p |c| sin(a).

Vertical, not conservative.  Lumping: link j carries the vertical load ``p |dx_j|``,
half to each end node.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Load, LoadTerm, check_real, register_classical

__all__ = ["BridgeTerm", "Bridge"]


@register_classical
@dataclass(frozen=True)
class BridgeTerm(LoadTerm):
    """Bridge load ``intensity`` per unit horizontal projection (positive downward)."""

    intensity: float
    kind = "p"
    toml_key = "bridge"
    display_rank = 1
    lump_rank = 1
    is_dead = False
    is_conservative = False

    def __post_init__(self):
        object.__setattr__(self, "intensity", check_real("load.p (bridge)", self.intensity))

    def scaled(self, k: float) -> "BridgeTerm":
        return BridgeTerm(k * self.intensity)

    def describe(self) -> str:
        return f"p={abs(self.intensity):g}"

    def __repr__(self) -> str:
        return f"Bridge({self.intensity:g})"

    def f_n(self, alpha, sigma=None):
        c = np.cos(alpha)
        return self.intensity * c * np.abs(c)

    def f_t(self, alpha, sigma=None):
        return self.intensity * np.abs(np.cos(alpha)) * np.sin(alpha)

    def cos_poly(self):
        p = self.intensity
        return (0.0, 0.0, p), (0.0, 0.0, -p)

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
