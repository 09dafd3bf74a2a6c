"""Limiting geometries at both ends of the ranges without smooth solutions (x0 = 1, y0 = 0).

Paper section 3.3.  All shapes have arc length L = ``length_ratio`` and are returned as
(N+1, 2) node arrays equally spaced in arc length, usable as references for discrete
solvers (lengths in units of x0).

========  =========================================  ============================================
kind      end "lower"                                end "upper"
========  =========================================  ============================================
p         flat "rectangle": vertical legs of depth   upward wedge, half-angle arccos(x0/L), legs L/2
          (L - x0)/2 and a horizontal bottom
w         as p                                       inverted catenary of length L (T -> 0 at the
                                                     supports; eqopt's exact result, see ranges);
                                                     ``variant="wedge"`` gives the paper's wedge
h         downward wedge, half-angle arccos(x0/L)    flat middle with a vertical double strand of
                                                     length (L - x0) hanging at mid-span
========  =========================================  ============================================

The g - h "upper" shape is the paper's qualitative statement (middle horizontal, extra
length stored in self-contact); where the double strand sits is not derived here, it is
placed at mid-span (the symmetric choice).  Note that eqopt's continuation finds that for
L/x0 >= 1.05 the smooth symmetric arch is lost at a fold with T > 0 before the top is flat
(see :mod:`eqopt.theory.ranges`), so this shape is a limit of contact solutions, not of
smooth ones.
"""

from __future__ import annotations

import math

import numpy as np

from .ranges import PAIR_KINDS, catenary_parameter

__all__ = ["limiting_geometry", "polyline_nodes", "LIMIT_VARIANTS"]

#: variants accepted by limiting_geometry ("exact" = eqopt's result, "paper" = the paper's shape)
LIMIT_VARIANTS = ("exact", "paper")


def polyline_nodes(vertices, segments: int) -> np.ndarray:
    """``segments + 1`` nodes equally spaced in arc length along a polyline through ``vertices``."""
    v = np.asarray(vertices, dtype=float)
    seg = np.hypot(*np.diff(v, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.linspace(0.0, cum[-1], int(segments) + 1)
    return np.column_stack([np.interp(s, cum, v[:, 0]), np.interp(s, cum, v[:, 1])])


def _inverted_catenary(length: float, segments: int) -> np.ndarray:
    z = catenary_parameter(length)
    a = 1.0 / (2.0 * z)
    s = np.linspace(0.0, length, int(segments) + 1) - 0.5 * length
    x = 0.5 + a * np.arcsinh(s / a)
    y = a * (math.cosh(z) - np.cosh((x - 0.5) / a))
    return np.column_stack([x, y])


def limiting_geometry(kind: str, length_ratio: float, end: str, segments: int = 100,
                      variant: str = "exact") -> np.ndarray:
    """Nodes (segments+1, 2) of the limiting shape of ``kind`` at ``end`` ("lower"/"upper").

    ``variant="paper"`` returns the paper's shape where it differs from eqopt's exact
    result (only "w", "upper": the upward wedge instead of the inverted catenary).
    """
    if kind not in PAIR_KINDS:
        raise ValueError(f"kind must be one of {PAIR_KINDS}, got {kind!r}")
    if end not in ("lower", "upper"):
        raise ValueError(f"end must be 'lower' or 'upper', got {end!r}")
    if variant not in LIMIT_VARIANTS:
        raise ValueError(f"variant must be one of {LIMIT_VARIANTS}, got {variant!r}")
    length = float(length_ratio)
    if not math.isfinite(length) or length <= 1.0:
        raise ValueError(f"length_ratio L/x0 must be > 1, got {length_ratio!r}")
    if int(segments) < 2:
        raise ValueError(f"segments must be >= 2, got {segments!r}")
    half_height = math.sqrt(max(0.25 * length * length - 0.25, 0.0))
    if kind in ("p", "w") and end == "lower":
        d = 0.5 * (length - 1.0)
        return polyline_nodes([(0, 0), (0, -d), (1, -d), (1, 0)], segments)
    if kind == "h" and end == "lower":
        return polyline_nodes([(0, 0), (0.5, -half_height), (1, 0)], segments)
    if kind == "p" or (kind == "w" and variant == "paper"):
        return polyline_nodes([(0, 0), (0.5, half_height), (1, 0)], segments)
    if kind == "w":
        return _inverted_catenary(length, segments)
    d = 0.5 * (length - 1.0)
    return polyline_nodes([(0, 0), (0.5, 0), (0.5, -d), (0.5, 0), (1, 0)], segments)
