"""Uniform gravity g per unit arc length: f_n = g cos(a), f_t = g sin(a); dead, energy g y."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import ClassicalTerm, Load

__all__ = ["GravityTerm", "Gravity"]


@dataclass(frozen=True, repr=False)
class GravityTerm(ClassicalTerm, kind="g", name="gravity", factory="Gravity", toml_key="gravity", ranks=(0, 0),
                  dead=True, conservative=True,
                  linear_in_intensity=True):
    """Uniform weight ``intensity`` per unit arc length, downward for intensity > 0."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return self.intensity * np.cos(alpha)

    def f_t(self, alpha, sigma=None):
        return self.intensity * np.sin(alpha)

    def cos_poly(self):
        g = self.intensity
        return (0.0, g, 0.0), (0.0, g, 0.0)

    def density(self, sigma):
        return np.full(np.shape(sigma), self.intensity)

    def link_weights(self, link_length, sigma):
        # the link's weight g l (exact for uniform g)
        return np.full(np.size(sigma) - 1, self.intensity * link_length)


def Gravity(g: float = 1.0) -> Load:
    """Uniform weight g per unit arc length (dead load, acting downward for g > 0)."""
    return Load(terms=(GravityTerm(g),))
