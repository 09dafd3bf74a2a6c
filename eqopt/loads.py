"""Loads on a flexible string, as a linear space.

Sign convention (used everywhere in eqopt, stated once here and in the README):
every load intensity is **positive when it acts like gravity** (downward for a
string hanging below its chord).  The paper's combined loads therefore read

    Gravity(1) - Pressure(0.8)      # inflated tent: pressure pushes up, h/g = 0.8
    Gravity(1) - Bridge(1.2)        # bridge load acting upward, p/g = 1.2
    Gravity(1) - Wind(1.1)          # Newtonian wind blowing upward, w/g = 1.1

A load is described per unit arc length by its normal and tangential
components in the paper's convention (eqs. 2-3 of Csanyi & Domokos):

    dalpha/ds = f_n(alpha) / T,     dT/ds = f_t(alpha).

With c = cos(alpha) the four classical loads are

    ===========  =======================  ======================  ==============
    load         f_n                      f_t                     conservative
    ===========  =======================  ======================  ==============
    gravity g    g c                      g sin(alpha)            yes (g y)
    bridge  p    p c |c|                  p |c| sin(alpha)        no
    wind    w    w c |c|                  0                       no
    pressure h   h                        0                       yes (-h area)
    ===========  =======================  ======================  ==============

Bridge and wind loads are loads per unit *horizontal projection*; the paper
writes them as ``p cos^2`` which is only right for |alpha| <= pi/2.  The forms
with ``|cos|`` above stay physical for curled strings (past vertical), where
``cos^2`` would create spurious critical roots.

Non-uniform weight (the generalisation named in the paper's outlook) is a
gravity term whose intensity depends on the normalised arc length
``sigma = s / L`` in [0, 1]: ``Weight(profile)`` with ``profile`` a callable of
sigma or an array of samples at equally spaced sigma (linearly interpolated).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

__all__ = [
    "Load",
    "WeightProfile",
    "Gravity",
    "Bridge",
    "Wind",
    "Pressure",
    "Weight",
    "LOAD_KINDS",
]

#: The four classical load kinds, by their symbol in the paper.
LOAD_KINDS = ("g", "p", "w", "h")
_KIND_NAMES = {"g": "gravity", "p": "bridge", "w": "wind", "h": "pressure"}


def _check_real(name: str, value) -> float:
    """Return ``value`` as a finite float or raise ValueError naming the field."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


@dataclass(frozen=True, eq=False)
class WeightProfile:
    """A weight intensity varying along the string, g(sigma) with sigma = s/L.

    ``source`` is either a callable ``f(sigma) -> intensity`` (vectorised over
    numpy arrays, or at least accepting a float) or a 1-D array of samples at
    ``linspace(0, 1, len(samples))``, linearly interpolated.
    """

    source: Callable[[np.ndarray], np.ndarray] | tuple[float, ...]
    name: str = "weight profile"

    @staticmethod
    def make(source, name: str = "weight profile") -> "WeightProfile":
        if callable(source):
            probe = np.linspace(0.0, 1.0, 11)
            try:
                vals = np.asarray(_call_vectorised(source, probe), dtype=float)
            except Exception as exc:  # noqa: BLE001 - report what the user gave
                raise ValueError(f"{name}: calling the weight profile at sigma in [0, 1] failed: {exc}") from exc
            if vals.shape != probe.shape or not np.all(np.isfinite(vals)):
                raise ValueError(f"{name}: weight profile must return finite values for sigma in [0, 1], got {vals!r}")
            return WeightProfile(source, name)
        try:
            arr = np.asarray(source, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be a callable of sigma = s/L or an array of numbers, got {source!r}") from exc
        if arr.ndim != 1 or arr.size < 2:
            raise ValueError(f"{name} as an array must be 1-D with at least 2 samples, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must contain only finite values, got {arr!r}")
        return WeightProfile(tuple(float(v) for v in arr), name)

    def __call__(self, sigma) -> np.ndarray:
        sigma = np.asarray(sigma, dtype=float)
        if callable(self.source):
            return np.asarray(_call_vectorised(self.source, sigma), dtype=float)
        samples = np.asarray(self.source)
        grid = np.linspace(0.0, 1.0, samples.size)
        return np.interp(sigma, grid, samples)

    def is_array(self) -> bool:
        return not callable(self.source)

    def __eq__(self, other) -> bool:
        return isinstance(other, WeightProfile) and (
            self.source is other.source or (not callable(self.source) and self.source == other.source)
        )

    def __hash__(self) -> int:
        return hash(self.source) if not callable(self.source) else id(self.source)


def _call_vectorised(fn, sigma: np.ndarray) -> np.ndarray:
    out = fn(sigma)
    out = np.asarray(out, dtype=float)
    if out.shape == sigma.shape:
        return out
    if out.ndim == 0:  # a constant, or a scalar-only callable: evaluate point-wise
        return np.array([float(fn(float(s))) for s in np.ravel(sigma)]).reshape(sigma.shape)
    raise ValueError(f"weight profile returned shape {out.shape} for input shape {sigma.shape}")


@dataclass(frozen=True)
class Load:
    """A linear combination of the classical loads plus non-uniform weight terms.

    Build loads with :func:`Gravity`, :func:`Bridge`, :func:`Wind`,
    :func:`Pressure` and :func:`Weight`, and combine them with ``+``, ``-`` and
    scalar ``*``.  Intensities are per unit arc length (gravity, pressure) or per
    unit horizontal projection (bridge, wind), positive when acting like gravity.
    """

    g: float = 0.0
    p: float = 0.0
    w: float = 0.0
    h: float = 0.0
    weights: tuple[tuple[float, WeightProfile], ...] = field(default=())

    def __post_init__(self):
        for kind in LOAD_KINDS:
            object.__setattr__(self, kind, _check_real(f"load.{kind} ({_KIND_NAMES[kind]})", getattr(self, kind)))
        terms = []
        for coef, prof in self.weights:
            coef = _check_real("load weight coefficient", coef)
            if not isinstance(prof, WeightProfile):
                raise ValueError(f"load weight terms need WeightProfile objects, got {prof!r}")
            if coef != 0.0:
                terms.append((coef, prof))
        object.__setattr__(self, "weights", tuple(terms))

    # ---- algebra -------------------------------------------------------
    def __add__(self, other: "Load") -> "Load":
        if not isinstance(other, Load):
            return NotImplemented
        return Load(self.g + other.g, self.p + other.p, self.w + other.w, self.h + other.h,
                    self.weights + other.weights)

    def __neg__(self) -> "Load":
        return -1.0 * self

    def __sub__(self, other: "Load") -> "Load":
        if not isinstance(other, Load):
            return NotImplemented
        return self + (-other)

    def __mul__(self, k) -> "Load":
        if isinstance(k, bool) or not isinstance(k, numbers.Real):
            return NotImplemented
        k = _check_real("load scale factor", k)
        return Load(k * self.g, k * self.p, k * self.w, k * self.h,
                    tuple((k * c, prof) for c, prof in self.weights))

    __rmul__ = __mul__

    def __truediv__(self, k) -> "Load":
        k = _check_real("load divisor", k)
        if k == 0.0:
            raise ZeroDivisionError("load divided by zero")
        return self * (1.0 / k)

    # ---- properties ----------------------------------------------------
    @property
    def coefficients(self) -> dict[str, float]:
        """The classical intensities ``{"g":..., "p":..., "w":..., "h":...}``."""
        return {k: getattr(self, k) for k in LOAD_KINDS}

    @property
    def is_conservative(self) -> bool:
        """True when the load derives from a potential (gravity, weight, pressure only)."""
        return self.p == 0.0 and self.w == 0.0

    @property
    def is_slope_only(self) -> bool:
        """True when f_n and f_t depend on the slope alone (no arc-length weight terms)."""
        return not self.weights

    @property
    def is_dead(self) -> bool:
        """True for position-independent vertical loads (gravity and weight only)."""
        return self.p == 0.0 and self.w == 0.0 and self.h == 0.0

    @property
    def is_zero(self) -> bool:
        """True when every intensity vanishes (array weight profiles identically zero count as zero)."""
        if any(getattr(self, k) != 0.0 for k in LOAD_KINDS):
            return False
        for coef, prof in self.weights:
            probe = np.linspace(0.0, 1.0, 257)
            if np.any(coef * prof(probe) != 0.0):
                return False
        return True

    @property
    def scale(self) -> float:
        """A characteristic intensity: the largest of |g|, |p|, |w|, |h| and max |weight|."""
        vals = [abs(getattr(self, k)) for k in LOAD_KINDS]
        probe = np.linspace(0.0, 1.0, 257)
        vals += [float(np.max(np.abs(c * prof(probe)))) for c, prof in self.weights]
        return max(vals)

    def weight_density(self, sigma) -> np.ndarray:
        """Total weight per unit arc length g(sigma) = g + sum of weight terms, sigma = s/L."""
        sigma = np.asarray(sigma, dtype=float)
        out = np.full(sigma.shape, self.g, dtype=float)
        for coef, prof in self.weights:
            out = out + coef * prof(sigma)
        return out

    # ---- the paper's load components ----------------------------------
    def f_n(self, alpha, sigma=None) -> np.ndarray:
        """Normal load component per unit arc length (positive like gravity), vectorised.

        ``sigma`` (s/L) is needed only when the load has non-uniform weight terms.
        """
        alpha = np.asarray(alpha, dtype=float)
        c = np.cos(alpha)
        g = self._g_at(sigma, alpha.shape)
        return g * c + (self.p + self.w) * c * np.abs(c) + self.h

    def f_t(self, alpha, sigma=None) -> np.ndarray:
        """Tangential load component per unit arc length, dT/ds = f_t, vectorised."""
        alpha = np.asarray(alpha, dtype=float)
        c = np.cos(alpha)
        g = self._g_at(sigma, alpha.shape)
        return g * np.sin(alpha) + self.p * np.abs(c) * np.sin(alpha)

    def _g_at(self, sigma, shape):
        if not self.weights:
            return self.g
        if sigma is None:
            raise ValueError("this load has a non-uniform weight g(s): pass sigma = s/L to f_n/f_t")
        return np.broadcast_to(self.weight_density(sigma), shape)

    def describe(self) -> str:
        """A short human-readable form such as ``g=1 - h=0.8``."""
        signed = [(getattr(self, k), f"{k}={abs(getattr(self, k)):g}") for k in LOAD_KINDS if getattr(self, k) != 0.0]
        signed += [(c, f"{abs(c):g}*{prof.name}") for c, prof in self.weights]
        if not signed:
            return "zero load"
        out = ("-" if signed[0][0] < 0 else "") + signed[0][1]
        for v, text in signed[1:]:
            out += f" {'-' if v < 0 else '+'} {text}"
        return out

    def __repr__(self) -> str:
        terms = []
        names = {"g": "Gravity", "p": "Bridge", "w": "Wind", "h": "Pressure"}
        for k in LOAD_KINDS:
            v = getattr(self, k)
            if v != 0.0:
                terms.append(f"{names[k]}({v:g})")
        for c, prof in self.weights:
            terms.append(f"{c:g}*Weight({prof.name!r})")
        return " + ".join(terms) if terms else "Load()"


def Gravity(g: float = 1.0) -> Load:
    """Uniform weight g per unit arc length (dead load, acting downward for g > 0)."""
    return Load(g=g)


def Bridge(p: float) -> Load:
    """Suspension-bridge load: vertical, p per unit horizontal projection."""
    return Load(p=p)


def Wind(w: float) -> Load:
    """Newtonian parallel vertical wind: normal load w cos(a)|cos(a)| per unit arc length."""
    return Load(w=w)


def Pressure(h: float) -> Load:
    """Hydrostatic pressure h normal to the string (positive pushes like gravity)."""
    return Load(h=h)


def Weight(profile: Callable | Sequence[float], name: str = "weight profile") -> Load:
    """Non-uniform weight per unit arc length g(sigma), sigma = s/L in [0, 1].

    ``profile`` is a callable of sigma or an array of samples at equally
    spaced sigma.  Combine with the other loads, e.g.
    ``Weight(lambda s: 1 + s) - Pressure(0.5)``.
    """
    return Load(weights=((1.0, WeightProfile.make(profile, name)),))
