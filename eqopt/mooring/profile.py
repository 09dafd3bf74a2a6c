"""The solved shape of one line: positions, tension and its angle at any unstretched arc length.

A :class:`LineProfile` is a chain of pieces in the solver frame (see :mod:`._solve`) plus the map back to the
caller's frame (MoorPy's: end A at the origin, x from A towards B, z up, arc length s from A).  All its methods
take s in [0, L] (unstretched arc length from end A) as a float or an array.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._pieces import hang, hang_at, hang_tension_integral


@dataclass
class HangPiece:
    """Suspended: H > 0 constant, V(sig) = V0 + W sig."""
    s0: float
    s1: float
    H: float
    V0: float
    W: float
    EA: float
    x0: float = 0.0
    z0: float = 0.0

    def at(self, sig):
        x, z = hang_at(self.H, self.V0, self.W, self.EA, sig)
        return self.x0 + x, self.z0 + z, np.full_like(sig, self.H), self.V0 + self.W * sig

    def tension(self, sig: float) -> float:
        return math.hypot(self.H, self.V0 + self.W * sig)

    def point(self, sig: float):
        if sig == 0.0:
            return self.x0, self.z0
        x, z = hang(self.H, self.V0, self.W, self.EA, sig)[:2]
        return self.x0 + x, self.z0 + z

    def tension_integral(self):
        return hang_tension_integral(self.H, self.V0, self.W, self.s1 - self.s0)


@dataclass
class GroundPiece:
    """On a seabed of slope ``alpha``: tension T(sig) = max(0, T0 + k sig) along the slope; ``reach`` caps the
    distance covered along the slope (a fully slack line bunches up there, as in MoorPy)."""
    s0: float
    s1: float
    T0: float
    k: float
    alpha: float
    EA: float
    x0: float = 0.0
    z0: float = 0.0
    reach: float = math.inf

    def _integral(self, sig):
        T0, k = self.T0, self.k
        a = T0 + k * sig
        if k == 0.0:
            return max(T0, 0.0) * sig
        both = (a >= 0.0) & (T0 >= 0.0)
        return np.where(both, T0 * sig + 0.5 * k * sig * sig,
                        (np.maximum(a, 0.0) ** 2 - max(T0, 0.0) ** 2) / (2.0 * k))

    def at(self, sig):
        sig = np.asarray(sig, dtype=float)
        g = np.minimum(sig + self._integral(sig) / self.EA, self.reach)
        T = np.maximum(self.T0 + self.k * sig, 0.0)
        c, s = math.cos(self.alpha), math.sin(self.alpha)
        return self.x0 + c * g, self.z0 + s * g, c * T, s * T

    def tension_integral(self):
        return float(self._integral(np.float64(self.s1 - self.s0)))

    def tension(self, sig: float) -> float:
        return max(self.T0 + self.k * sig, 0.0)

    def point(self, sig: float):
        g = min(sig + float(self._integral(np.float64(sig))) / self.EA, self.reach) if sig else 0.0
        return self.x0 + math.cos(self.alpha) * g, self.z0 + math.sin(self.alpha) * g


@dataclass
class VerticalPiece:
    """H = 0: V(sig) = V0 + W sig of one sign over the piece; the line runs straight up (V > 0) or down."""
    s0: float
    s1: float
    V0: float
    W: float
    EA: float
    up: bool
    x0: float = 0.0
    z0: float = 0.0

    def at(self, sig):
        sig = np.asarray(sig, dtype=float)
        sg = 1.0 if self.up else -1.0
        z = self.z0 + sg * sig + (self.V0 * sig + 0.5 * self.W * sig * sig) / self.EA
        return np.full_like(sig, self.x0), z, np.zeros_like(sig), self.V0 + self.W * sig

    def tension(self, sig: float) -> float:
        return abs(self.V0 + self.W * sig)

    def tension_integral(self):
        V0, V1 = self.V0, self.V0 + self.W * (self.s1 - self.s0)
        return abs(0.5 * (V0 + V1) * (self.s1 - self.s0))

    def point(self, sig: float):
        sg = 1.0 if self.up else -1.0
        return self.x0, self.z0 + sg * sig + (self.V0 * sig + 0.5 * self.W * sig * sig) / self.EA


@dataclass
class LineProfile:
    """Solved shape of one line.  ``pieces`` are in the solver frame; ``reverse``/``flip`` say how it maps to
    the caller's frame (reverse: the solver ran from end B; flip: a buoyant line solved upside down)."""
    L: float
    EA: float
    pieces: list = field(default_factory=list)
    reverse: bool = False
    flip: bool = False
    XF: float = 0.0
    ZF_frame: float = 0.0

    def _frame(self, sf):
        """Solver-frame x, z, Tx, Tz at solver arc lengths sf (array)."""
        x = np.empty_like(sf)
        z = np.empty_like(sf)
        tx = np.empty_like(sf)
        tz = np.empty_like(sf)
        done = np.zeros(sf.shape, dtype=bool)
        for i, p in enumerate(self.pieces):
            last = i == len(self.pieces) - 1
            m = ~done & ((sf <= p.s1) | last)
            if m.any():
                x[m], z[m], tx[m], tz[m] = p.at(sf[m] - p.s0)
                done |= m
        return x, z, tx, tz

    def state_at(self, s):
        """x, z (end A at the origin, z up), and tension components (Tx, Tz) along increasing s, at
        unstretched arc lengths s from end A (arrays; clipped to [0, L])."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.L)
        sf = self.L - s if self.reverse else s
        x, z, tx, tz = self._frame(sf)
        if self.reverse:
            x = self.XF - x
            z = z - self.ZF_frame
            tz = -tz
        if self.flip:
            z = -z
            tz = -tz
        return x, z, tx, tz

    def position_at(self, s):
        """(x, z) of the point at unstretched arc length s from end A [m]."""
        x, z, _, _ = self.state_at(s)
        return _shape(x, s), _shape(z, s)

    def tension_at(self, s):
        """Effective tension [N] at unstretched arc length s from end A."""
        _, _, tx, tz = self.state_at(s)
        return _shape(np.hypot(tx, tz), s)

    def angle_at(self, s, degrees: bool = True):
        """Angle of the line (and of its tension) above the horizontal, taken along increasing s (from A
        towards B): positive where the line rises towards B."""
        _, _, tx, tz = self.state_at(s)
        a = np.arctan2(tz, tx)
        return _shape(np.degrees(a) if degrees else a, s)

    def components_at(self, s):
        """Tension components (Tx, Tz) [N] along increasing s: the force the part beyond s exerts on the part
        before it."""
        _, _, tx, tz = self.state_at(s)
        return _shape(tx, s), _shape(tz, s)

    def extreme(self):
        """(s, x, z) of the line's lowest point (highest for a buoyant line), exact: it is an end of a piece or
        the vertex (V = 0) of a suspended piece."""
        best = None
        for p in self.pieces:
            sigs = [0.0, p.s1 - p.s0]
            if isinstance(p, HangPiece) and p.V0 < 0.0 < p.V0 + p.W * (p.s1 - p.s0):
                sigs.append(-p.V0 / p.W)
            for sig in sigs:
                x, z = p.point(sig)
                sf = p.s0 + sig
                if self.reverse:
                    sf, x, z = self.L - sf, self.XF - x, z - self.ZF_frame
                if self.flip:
                    z = -z
                key = -z if self.flip else z
                if best is None or key < best[0]:
                    best = (key, min(max(sf, 0.0), self.L), x, z)
        return best[1], float(best[2]), float(best[3])

    @property
    def stretch(self) -> float:
        """Elastic elongation of the whole line [m]: integral of T/EA over the unstretched length (each piece
        its own EA)."""
        return sum(p.tension_integral() / p.EA for p in self.pieces)

    @property
    def stretched_length(self) -> float:
        return self.L + self.stretch


def _shape(a, s):
    return float(a[0]) if np.ndim(s) == 0 else a
