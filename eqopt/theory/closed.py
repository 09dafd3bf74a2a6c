r"""Closed-form solutions of the paper's BVP (eqs. 2-8) for the loads that have one.

A load is recognised by its *structure*, read only from ``load.f_n`` / ``load.f_t``: both are
sampled on a grid of slopes and fitted, exactly, by the classical basis

    f_n = g c + (p + w) c|c| + h,     f_t = g sin a + p |c| sin a      (c = cos a).

If the fit is exact (to rounding) the coefficients identify the load, whatever class implements
it (a built-in sum of terms or a user ``SlopeLoad`` with the same formulas).  Closed forms:

* **catenary shape** (p = h = 0, any g, w, including pure wind g = 0): first integrals
  T cos a = K (g + w cos a) and (tan a)' = 1/K, so tan a = (s - s_v)/K and the shape is the
  catenary of length L through (0, 0), (x0, y0) (hanging for K > 0, inverted for K < 0) with
  T = K (g sec a + w).  Paper eq. (wind), ranges.py docstring (g - w).
* **parabola** (bridge load only): H = T cos a is constant, y'' = p/H, y = k x (x - x0) + m x,
  the length integral int sqrt(1 + y'^2) dx in closed form; T = H sec a.
* **circular arc** (pressure only): T constant, a' = h/T, sin(phi)/phi = chord/L, R = L/(2 phi).

``branch`` sigma = +1 is the sagging shape (a increasing along s), sigma = -1 the arching one; the
tension then follows from the formulas above and may come out negative (the caller reports
NONPOSITIVE_TENSION).  Each curve is an object with ``evaluate(s) -> (x, y, a, T)``, vectorised.
"""

from __future__ import annotations

import math
import numpy as np
from ..loads.base import ClassicalTerm, Load
from .bracket import BRENT_RTOL, brent_root
from .record import Value

#: the kinds of the paper's closed form (the basis g cos a, p cos a |cos a|, w cos a |cos a|, h of f_n): a term
#: of any other kind, also a registered one, makes the load non-classical here
_PAPER_KINDS = ("g", "p", "w", "h")

__all__ = ["Classical", "identify", "remembered_per_load", "closed_form", "catenary_curve", "CatenaryCurve", "ParabolaCurve",
           "ArcCurve"]

#: Slopes at which f_n, f_t are sampled to recognise a classical load (past vertical on both
#: sides, so that c|c| and c^2 are told apart).
_PROBE = np.linspace(-3.0, 3.0, 25)
#: A fit residual below this fraction of the load scale counts as exact (rounding of the
#: load's own formulas is ~1e-16 relative).
IDENTIFY_RTOL = 1e-12
#: Newton iterations for inverting the parabola's arc length (converges in < 10).
_PARABOLA_NEWTON = 60


class Classical(Value):
    """Coefficients of a load that is exactly a classical combination (eqopt sign convention); frozen, compared
    by value (a plain class: :mod:`eqopt.theory.record`)."""

    _fields = ("g", "p", "w", "h")

    def __init__(self, g: float, p: float, w: float, h: float):
        self._store({"g": g, "p": p, "w": w, "h": h})

    @property
    def kind(self) -> str | None:
        """'catenary', 'parabola', 'arc' for loads with a closed form, else None."""
        if self.p == 0.0 and self.h == 0.0 and (self.g != 0.0 or self.w != 0.0):
            return "catenary"
        if self.g == 0.0 and self.w == 0.0 and self.h == 0.0 and self.p != 0.0:
            return "parabola"
        if self.g == 0.0 and self.p == 0.0 and self.w == 0.0 and self.h != 0.0:
            return "arc"
        return None


_C, _S = np.cos(_PROBE), np.sin(_PROBE)
_BASIS_N = np.column_stack([_C, _C * np.abs(_C), np.ones_like(_C)])
_BASIS_T = np.column_stack([_S, np.abs(_C) * _S])


#: per-Load answers remembered by :func:`remembered_per_load`: at most this many loads per cache (a sweep over
#: the geometry, or a mooring line's many end positions, reuses one load; a sweep over the load fills and clears it)
LOAD_CACHE_SIZE = 64


def remembered_per_load(cache: dict, load, compute):
    """``compute(load)``, remembered in ``cache`` per eqopt :class:`~eqopt.loads.base.Load` (Loads are frozen and
    compare by their terms, so an equal load has the same f_n, f_t); another type (a user's class, which may
    override them) and a Load with an unhashable term are computed every time."""
    if type(load) is not Load:
        return compute(load)
    try:
        if load in cache:
            return cache[load]
    except TypeError:   # a term that cannot be hashed
        return compute(load)
    if len(cache) >= LOAD_CACHE_SIZE:
        cache.clear()
    cache[load] = answer = compute(load)
    return answer


#: identify's answers per Load (Classical is frozen: sharing one is safe)
_IDENTIFIED: dict = {}


def identify(load) -> Classical | None:
    """The classical coefficients of ``load`` from its f_n, f_t, or None if it is not classical.

    f_n, f_t are sampled on _PROBE and fitted by the basis (module docstring); for a sum of the built-in
    classical terms the fit is guessed from their intensities and only verified (the same exactness test
    as a least-squares fit's, which is taken when the guess fails or there is none).  Remembered per Load
    (:func:`remembered_per_load`): a continuum solve asks twice, once for its scope and once for its curve."""
    return remembered_per_load(_IDENTIFIED, load, _identify)


def _identify(load) -> Classical | None:
    if not load.is_slope_only:
        return None
    try:
        fn = np.asarray(load.f_n(_PROBE), dtype=float)
        ft = np.asarray(load.f_t(_PROBE), dtype=float)
    except Exception:  # noqa: BLE001 - a user load that cannot be probed has no fast path
        return None
    if fn.shape != _PROBE.shape or ft.shape != _PROBE.shape:
        return None
    scale = max(float(np.abs(fn).max()), float(np.abs(ft).max()), 1e-300)
    tol = IDENTIFY_RTOL * scale

    def clean(v):
        return 0.0 if abs(v) <= tol else float(v)

    def fits(kn, kt):
        return (float(np.abs(_BASIS_N @ kn - fn).max()) <= tol and float(np.abs(_BASIS_T @ kt - ft).max()) <= tol
                and abs(kn[0] - kt[0]) <= tol)

    guess = _term_intensities(load)
    if guess is not None:
        g, p, w, h = guess
        if fits(np.array([g, p + w, h]), np.array([g, p])):
            return Classical(clean(g), clean(p), clean(w), clean(h))
    kn = np.linalg.lstsq(_BASIS_N, fn, rcond=None)[0]
    kt = np.linalg.lstsq(_BASIS_T, ft, rcond=None)[0]
    if not fits(kn, kt):
        return None
    g, p = clean(0.5 * (kn[0] + kt[0])), clean(kt[1])
    return Classical(g, p, clean(kn[1] - p), clean(kn[2]))


def _term_intensities(load) -> tuple[float, float, float, float] | None:
    """(g, p, w, h) summed over the load's terms if they are all classical terms (kinds g, p, w, h), else None."""
    totals = dict.fromkeys(_PAPER_KINDS, 0.0)
    for t in getattr(load, "terms", None) or ():
        if not isinstance(t, ClassicalTerm) or t.kind not in totals:
            return None
        totals[t.kind] += float(t.intensity)
    if not getattr(load, "terms", None):
        return None
    return totals["g"], totals["p"], totals["w"], totals["h"]


def _catenary_z(ratio: float) -> float:
    f = lambda z: math.sinh(z) / z - ratio  # noqa: E731
    hi = 1.0
    while f(hi) < 0:
        hi *= 2.0
    return brent_root(f, 1e-12, hi, xtol=1e-15, rtol=BRENT_RTOL)


class CatenaryCurve:
    """tan a = (s - s_v)/c on the sag (mirrored for the arch), T = K (g sec a + w), K = sigma c."""

    def __init__(self, length, x0, y0, sigma, g, w):
        yy = sigma * y0
        z = _catenary_z(math.sqrt(length * length - yy * yy) / x0)
        self.c = x0 / (2.0 * z)
        u = math.atanh(yy / length)
        self.s_v = -self.c * math.sinh(u - z)
        self.r0 = -self.s_v / self.c
        self.sigma, self.g, self.w = sigma, g, w

    def height_above(self, s: float, h: float, m: float) -> float:
        """y - (h + m x) at one arc length s (sag branch, scalars: the ground test reads three points)."""
        r = (s - self.s_v) / self.c
        x = self.c * (math.asinh(r) - math.asinh(self.r0))
        y = self.c * (math.sqrt(1.0 + r * r) - math.sqrt(1.0 + self.r0 * self.r0))
        return y - h - m * x

    def evaluate(self, s):
        r = (np.asarray(s, dtype=float) - self.s_v) / self.c
        sec = np.sqrt(1.0 + r * r)
        a = np.arctan(r)
        x = self.c * (np.arcsinh(r) - math.asinh(self.r0))
        y = self.c * (sec - math.sqrt(1.0 + self.r0 * self.r0))
        t = self.sigma * self.c * (self.g * sec + self.w if self.w else self.g * sec)
        if self.sigma == 1.0:       # the sag: the products by 1 left out (exact: the same numbers)
            return x, y, a, t
        return x, self.sigma * y, self.sigma * a, t


class ParabolaCurve:
    """y = sigma (k x (x - x0) + m' x), k > 0, m' = sigma y0/x0; H = p / (2 sigma k); T = H sec a."""

    def __init__(self, length, x0, y0, sigma, p):
        m = sigma * y0 / x0
        F = self._F

        def excess(k):
            return (F(m + k * x0) - F(m - k * x0)) / (2.0 * k) - length

        hi = 1.0
        while excess(hi) < 0:
            hi *= 2.0
        self.k = brent_root(excess, 1e-14, hi, xtol=1e-15, rtol=BRENT_RTOL)
        self.m, self.x0, self.sigma = m, x0, sigma
        self.u0, self.u1 = m - self.k * x0, m + self.k * x0
        self.H = p / (2.0 * sigma * self.k)

    @staticmethod
    def _F(u):
        return 0.5 * (u * np.sqrt(1.0 + u * u) + np.arcsinh(u))

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        target = self._F(self.u0) + 2.0 * self.k * s
        u = np.clip(self.u0 + 2.0 * self.k * s / math.sqrt(1.0 + self.u0 ** 2), self.u0, self.u1)
        for _ in range(_PARABOLA_NEWTON):  # F' = sqrt(1 + u^2) >= 1: monotone, safeguarded Newton
            step = (self._F(u) - target) / np.sqrt(1.0 + u * u)
            u = np.clip(u - step, self.u0, self.u1)
            if np.max(np.abs(step)) <= 4e-16 * max(1.0, float(np.max(np.abs(u)))):
                break
        x = (u - self.u0) / (2.0 * self.k)
        y = self.k * x * (x - self.x0) + self.m * x
        a = np.arctan(u)
        t = self.H * np.sqrt(1.0 + u * u)
        return x, self.sigma * y, self.sigma * a, t


class ArcCurve:
    """a(s) = a_c - sigma phi + sigma s / R, T = sigma h R, R = L / (2 phi), sin(phi)/phi = chord/L."""

    def __init__(self, length, x0, y0, sigma, h):
        chord = math.hypot(x0, y0)
        self.phi = brent_root(lambda f: math.sin(f) / f - chord / length, 1e-12, math.pi - 1e-15, xtol=1e-15,
                              rtol=BRENT_RTOL)
        self.R = length / (2.0 * self.phi)
        self.a0 = math.atan2(y0, x0) - sigma * self.phi
        self.sigma, self.T = sigma, sigma * h * self.R

    def evaluate(self, s):
        s = np.asarray(s, dtype=float)
        a = self.a0 + self.sigma * s / self.R
        x = self.sigma * self.R * (np.sin(a) - math.sin(self.a0))
        y = -self.sigma * self.R * (np.cos(a) - math.cos(self.a0))
        return x, y, a, np.full(s.shape, self.T)


def catenary_curve(length, x0, y0, sigma, gamma) -> CatenaryCurve:
    """The exact catenary of Gravity(gamma) on branch sigma (+1 sag, -1 arch)."""
    return CatenaryCurve(length, x0, y0, sigma, gamma, 0.0)


def closed_form(load_coeffs: Classical, length, x0, y0, sigma):
    """The closed-form curve for identified coefficients, or None if this load has none."""
    kind = load_coeffs.kind
    if kind == "catenary":
        return CatenaryCurve(length, x0, y0, sigma, load_coeffs.g, load_coeffs.w)
    if kind == "parabola":
        return ParabolaCurve(length, x0, y0, sigma, load_coeffs.p)
    if kind == "arc":
        return ArcCurve(length, x0, y0, sigma, load_coeffs.h)
    return None
