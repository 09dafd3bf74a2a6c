"""Suspension-bridge load p per unit horizontal projection: f_n = p c|c|, f_t = p |c| sin(a).

Vertical, not conservative.  Lumping: link j carries the vertical load ``p |dx_j|``,
half to each end node (:attr:`BridgeTerm.link_force`, the one expression of it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import ClassicalTerm, Load, abs_cos_poly, cos_abs_cos

__all__ = ["BridgeTerm", "Bridge"]


@dataclass(frozen=True, repr=False)
class BridgeTerm(ClassicalTerm, kind="p", name="bridge", factory="Bridge", toml_key="bridge",
                 ranks=(1, 1), dead=False, conservative=False, parameter="p", linear_in_intensity=True,
                 description="bridge load / gravity, p/g (bridge load against gravity)"):
    """Bridge load ``intensity`` per unit horizontal projection (positive downward)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return self.intensity * cos_abs_cos(alpha)

    def f_t(self, alpha, sigma=None):
        return self.intensity * np.abs(np.cos(alpha)) * np.sin(alpha)

    def cos_poly(self):
        return abs_cos_poly(self.intensity)

    @staticmethod
    def link_force(q, dx, dy, l, xp):
        return 0.0, -(q * xp.abs(dx))


def Bridge(p: float) -> Load:
    """Suspension-bridge load: vertical, p per unit horizontal projection."""
    return Load(terms=(BridgeTerm(p),))
