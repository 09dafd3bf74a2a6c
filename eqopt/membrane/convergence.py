"""Convergence in N of every scalar a membrane result reports (Richardson, three levels).

:func:`convergence` solves a scene at N0 < N1 < N2 with a constant ratio and, for each reported quantity,
measures the order ``p = log((q1 - q0) / (q2 - q1)) / log(ratio)``, the extrapolated value
``q2 + (q2 - q1) / (ratio^p - 1)`` and the error estimate ``|q2 - extrapolated|``.  A quantity identical on the
three levels (to 1e-13 relative) is ``exact`` (e.g. the taut dome's volume, a wrinkled fraction of 1);
one whose differences do not shrink is reported with order NaN (e.g. at a kink that hops nodes).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["convergence", "quantities", "energy"]

#: relative spread below which a quantity counts as the same on all levels
EXACT_RTOL = 1e-13


def energy(res) -> float:
    """Potential energy of the state [J]: -p V + weight and landed snow (V of both sheets for a seam)."""
    a = res.band_split
    grav = float(np.sum(res.band_weight * (a * res.z[:-1] + (1 - a) * res.z[1:])))
    return -res.membrane.pressure * res.volume + (2.0 if res.membrane.mirrored else 1.0) * grav


def field_at(s, values, at) -> float:
    """A sampled field at the material point ``at``: linear interpolation between its finite samples, linear
    extrapolation from the two nearest beyond them (O(l^2) for a smooth field; the samples of T1 sit at the link
    centroids, those of T2 at the nodes, so an extreme taken over the samples would be O(l) off at an end).
    For a Richardson estimate the point must sit at the same place relative to the nodes on every level (e.g.
    L/2 with even N): otherwise the O(l^2) error's constant changes between levels (measured: T1 at L/2 of the
    Mylar balloon at N = 25, 50, 100 has no order, at N = 40, 80, 160 order 2.00)."""
    s, v = np.asarray(s, float), np.asarray(values, float)
    ok = np.isfinite(v)
    s, v = s[ok], v[ok]
    if s.size < 2:
        return float(v[0]) if s.size else math.nan
    if at <= s[0] or at >= s[-1]:
        i, j = (0, 1) if at <= s[0] else (-1, -2)
        return float(v[i] + (v[j] - v[i]) * (at - s[i]) / (s[j] - s[i]))
    return float(np.interp(at, s, v))


def quantities(res) -> dict:
    """The scalars a result reports: shape, volume, energy, the meridian force per radian C = r T1 = T / 2 pi at
    the ends and the middle of the meridian (T1 itself is singular at the pole of a wrinkled sheet, C is not),
    T1 at the middle and the second end, T2 at the middle and the ends (:func:`field_at`), the wrinkled fraction
    of the nodes (a count: O(1/N) where a wrinkled region ends inside the meridian), kinks, check residual."""
    a, b = res.r[:-1], res.r[1:]
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(a + b > 0, (a + 2 * b) / (3 * (a + b)), 0.5)
    sc = res.s[:-1] + frac * np.diff(res.s)      # where T1 and C are read (link centroids)
    L = float(res.s[-1])
    C = res.T / (2 * math.pi)
    return {"radius": res.radius, "height": res.height, "volume": res.volume, "energy": energy(res),
            "pole_z": float(res.z[0]), "C_start": field_at(sc, C, 0.0), "C_mid": field_at(sc, C, L / 2),
            "C_end": field_at(sc, C, L), "T1_mid": field_at(sc, res.T1, L / 2), "T1_end": field_at(sc, res.T1, L),
            "T2_start": field_at(res.s, res.T2, 0.0), "T2_mid": field_at(res.s, res.T2, L / 2),
            "T2_end": field_at(res.s, res.T2, L), "wrinkled_fraction": res.wrinkled_fraction,
            "kinks": int(res.kinks.size), "check_residual": res.check.max_residual}


def convergence(membrane, Ns=(50, 100, 200), **solve_kw) -> dict:
    """``{quantity: {"values", "order", "extrapolated", "error", "status"}}`` for the scene at the three ``Ns``."""
    from .solve import solve
    Ns = tuple(int(n) for n in Ns)
    if len(Ns) != 3 or not (Ns[0] < Ns[1] < Ns[2]) or Ns[2] * Ns[0] != Ns[1] ** 2:
        raise ValueError(f"convergence: Ns must be three increasing levels with a constant ratio, got {Ns!r}")
    ratio = Ns[1] / Ns[0]
    results = [solve(membrane, N=n, **solve_kw) for n in Ns]
    vals = [quantities(r) for r in results]
    status = [r.status.value for r in results]
    out = {}
    for q in vals[0]:
        v = [vals[k][q] for k in range(3)]
        d1, d2 = v[1] - v[0], v[2] - v[1]
        scale = max(abs(x) for x in v) or 1.0
        entry = {"values": v, "status": status, "order": math.nan, "extrapolated": math.nan, "error": math.nan}
        if q in ("kinks", "check_residual"):
            pass
        elif max(abs(d1), abs(d2)) <= EXACT_RTOL * scale:
            entry.update(order=math.inf, extrapolated=v[2], error=0.0)
        elif d1 * d2 > 0 and abs(d2) < abs(d1):
            p = math.log(d1 / d2) / math.log(ratio)
            ext = v[2] + d2 / (ratio ** p - 1)
            entry.update(order=p, extrapolated=ext, error=abs(v[2] - ext))
        out[q] = entry
    return out
