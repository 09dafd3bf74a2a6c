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


def quantities(res) -> dict:
    """The scalars a result reports: shape, volume, energy, meridian force per radian C = r T1 = T / 2 pi
    (max, min; T1 itself is singular at a pole of a wrinkled sheet, C is not), hoop resultant max, wrinkled
    fraction, kinks, check residual."""
    C = res.T / (2 * math.pi)
    T2 = res.T2[np.isfinite(res.T2)]
    return {"radius": res.radius, "height": res.height, "volume": res.volume, "energy": energy(res),
            "C_max": float(np.max(C)), "C_min": float(np.min(C)), "T2_max": float(np.max(T2)) if T2.size else 0.0,
            "pole_z": float(res.z[0]), "wrinkled_fraction": res.wrinkled_fraction, "kinks": int(res.kinks.size),
            "check_residual": res.check.max_residual}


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
