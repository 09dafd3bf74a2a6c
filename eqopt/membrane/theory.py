"""Closed forms for axisymmetric inextensible membranes (tension-field theory).

Equilibrium of a membrane of revolution, meridian angle theta (tangent from the horizontal,
walking from the top pole), arc length s, radius r(s): with meridian resultant T1 and hoop
resultant T2 (both per unit length) and a normal load f_n (pressure p),

    d(r T1)/ds = T2 cos(theta)                   (meridional balance, no tangential load)
    T1 kappa1 + T2 kappa2 = f_n                  (normal balance)

with kappa1 = d theta/ds (meridian) and kappa2 = sin(theta)/r (parallel circle).  For T1 = T2 = T
this is kappa1 + kappa2 = f_n / T (the paper's string relation, here for a soap-film-like surface).

Fully wrinkled limit T2 = 0 (every material circle shortened): r T1 = C constant, and
kappa1 = p r / C.  With theta = 0 at the pole, cos(theta) dtheta = (p/C) r dr, so
sin(theta) = r^2 / rho^2 with rho^2 = 2 C / p: the profile reaches a vertical tangent at r = rho.

Mylar balloon (Paulsen 1994, Am. Math. Monthly 101, 953-958): two discs of radius a sewn at the
rim; each sheet is fully wrinkled and meets the seam plane with a vertical tangent, so
a = integral_0^rho ds = rho * A with

    A = int_0^1 du / sqrt(1 - u^4) = Gamma(1/4)^2 / (4 sqrt(2 pi)) = K(1/2) / sqrt(2) = 1.3110287771...
    B = int_0^1 u^2 du / sqrt(1 - u^4) = sqrt(2) (E(1/2) - K(1/2) / 2)                = 0.5990701173...

(K, E complete elliptic integrals of parameter m = k^2).  Radius rho = a / A, thickness
2 B rho, volume 2 pi rho^3 int_0^1 u^4 / sqrt(1 - u^4) du = (2/3) pi a rho^2 (the integral is A / 3).
Meridian resultant T1 = C / r with C = p rho^2 / 2 (the seam carries the half-balloon's lid
force p pi rho^2 over the circle 2 pi rho), hoop resultant 0.

Long cylinder of radius R under pressure p (any caps): T2 = p R, T1 = p R / 2 away from the caps.
Sphere of radius R: T1 = T2 = p R / 2.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["continuum_residuals", "mylar_constants", "mylar_balloon", "mylar_profile", "cylinder_resultants", "sphere_resultants"]


def mylar_constants() -> tuple[float, float]:
    """(A, B) of the Mylar balloon (lemniscate constants), from scipy's complete elliptic integrals."""
    from scipy.special import ellipe, ellipk
    K, E = float(ellipk(0.5)), float(ellipe(0.5))
    return K / math.sqrt(2.0), math.sqrt(2.0) * (E - 0.5 * K)


def mylar_balloon(a: float, pressure: float = 1.0) -> dict:
    """Closed form of the Mylar balloon of disc radius ``a``: radius, thickness, volume, meridian force."""
    A, B = mylar_constants()
    rho = a / A
    C = 0.5 * pressure * rho ** 2
    return {"radius": rho, "thickness": 2 * B * rho, "volume": 2.0 / 3.0 * math.pi * a * rho ** 2,
            "A": A, "B": B, "rT1": C, "meridian_force": 2 * math.pi * C}


def mylar_profile(a: float, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """(r, z) of the upper sheet at n points from the pole to the seam (z = 0 at the seam), by quadrature:
    z(r) = rho * int_{r/rho}^1 u^2 / sqrt(1 - u^4) du."""
    from scipy.integrate import quad
    rho = mylar_balloon(a)["radius"]
    r = np.linspace(0.0, rho, n)
    z = np.array([rho * quad(lambda u: u * u / math.sqrt(1 - u ** 4), x / rho, 1.0, limit=200)[0] for x in r])
    return r, z


def cylinder_resultants(pressure: float, R: float) -> tuple[float, float]:
    """(T1 meridian, T2 hoop) of a long cylinder away from its caps: (p R / 2, p R)."""
    return 0.5 * pressure * R, pressure * R


def sphere_resultants(pressure: float, R: float) -> tuple[float, float]:
    """(T1, T2) of a sphere: both p R / 2."""
    return 0.5 * pressure * R, 0.5 * pressure * R


def continuum_residuals(res) -> dict:
    """The continuum equilibrium equations evaluated on a discrete result (interior nodes; NaN elsewhere).

    With t the node tangent (chord of the neighbours), n = (-t_z, t_r) the outward normal (left of the
    walking direction), kappa1 = -(turning angle) / ds, kappa2 = n_r / r, T1 the mean of the adjacent
    links, and the load per current area f = p n - w (R0 / r) e_z (the weight of the gathered material):

        normal:      T1 kappa1 + T2 kappa2 - p + w (R0/r) n_z        = 0
        meridional:  d(r T1)/ds - T2 dr/ds - r w (R0/r) t_z           = 0   (differences between the
                                                                             centroids of the node's links)

    the normal one divided by the sum of the magnitudes of its terms, the meridional one by
    |T1| + |T2| + r |f| (its terms all vanish where the meridian is vertical).  These are a consistency check of the
    readout against membrane theory (O(l^2) where the solution is smooth, poles of taut gores
    included; O(1) at kinks; the normal one 3.4 % (Mylar) at the node next to the pole of a flat,
    wrinkled pattern at every N), not the solver's balance (that is :func:`eqopt.membrane.check.balance_check`).
    Snow is not included (its landed distribution is not a per-area field of the current shape)."""
    m = res.membrane
    r, z, T2 = res.r, res.z, np.nan_to_num(res.T2)
    x = np.column_stack([r, z])
    d = np.diff(x, axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    N = res.N
    nor = np.full(N + 1, np.nan)
    mer = np.full(N + 1, np.nan)
    i = np.arange(1, N)
    i = i[r[i] > 0]
    t = x[i + 1] - x[i - 1]
    t /= np.hypot(t[:, 0], t[:, 1])[:, None]
    n = np.column_stack([-t[:, 1], t[:, 0]])
    ds = 0.5 * (ln[i - 1] + ln[i])
    k1 = -res.turning[i] / ds
    k2 = n[:, 0] / r[i]
    T1n = 0.5 * (res.T1[i - 1] + res.T1[i])
    p, w = m.pressure, m.weight * res.R0[i] / r[i]
    terms = [T1n * k1, T2[i] * k2, np.full(i.size, -p), w * n[:, 1]]
    nor[i] = np.abs(sum(terms)) / np.maximum(sum(np.abs(a) for a in terms), 1e-300)
    rT = res.T / (2 * math.pi)                     # r T1 at the links (T is the total meridian force)
    from .check import centroid_radius, hoop_lengths
    rc, dsh = centroid_radius(r), hoop_lengths(res.s, r)[i]
    # across node i, between the centroids of its links (where rT and r_c are read)
    terms = [(rT[i] - rT[i - 1]) / dsh, -T2[i] * (rc[i] - rc[i - 1]) / dsh, -r[i] * w * t[:, 1]]
    mer[i] = np.abs(sum(terms)) / np.maximum(np.abs(T1n) + np.abs(T2[i]) + r[i] * np.abs(w), 1e-300)
    return {"normal": nor, "meridional": mer}


def normal_balance(T1, T2, k1, k2, fn):
    """Residual of the normal equilibrium of a membrane with two tensions, ``T1 k1 + T2 k2 - f_n``.  With equal
    tensions ``T1 = T2 = T`` it is ``T (k1 + k2 - f_n / T)``: the paper's membrane equation
    ``kappa_bar = k1 + k2 = f_n / T`` (Csanyi & Domokos, "Open questions ... membranes", eq. mm1), whose 2-D
    counterpart is the string's ``kappa = f_n / T``; with ``T2 = 0`` (fully wrinkled) it is the string's own
    equation ``T1 k1 = f_n`` for the meridian (see :func:`wrinkled_meridian`)."""
    return np.asarray(T1) * np.asarray(k1) + np.asarray(T2) * np.asarray(k2) - np.asarray(fn)


def wrinkled_meridian(pattern, rim: float, pressure: float, weight: float = 0.0, *, C_bracket=None, rtol=1e-12):
    """The fully wrinkled (T2 = 0) membrane from a pole (top, node 0) to a rim clamped at radius ``rim`` and z = 0,
    by an independent ODE solve (scipy solve_ivp, RK45 at ``rtol``) with shooting on the pole force.

    With T2 = 0 the meridian is a 2-D string with tension ``C = r T1`` (the meridian force per radian) under a
    load per unit material length of ``p r`` (pressure, normal) and ``w R0`` (weight per pattern area, down):
    with theta the slope angle (walking outwards and down from the pole),
        r' = cos theta,  z' = sin theta,  C' = w R0 sin theta,  C theta' = -p r + w R0 cos theta,
    r = z = theta = 0 at the pole, and C(0) chosen so that r(L) = rim (the root of largest C in ``C_bracket``,
    default (1e-4, 10) p L^2: the up-bulging dome).  Valid while C > 0 and r <= R0 (always true for a pattern cut
    from its centre, |r'| <= 1).  Returns dict(s, r, z (pole at the top: rim at z = 0), C, theta, pole_height,
    volume, C0)."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq
    L = pattern.length
    p, w = float(pressure), float(weight)

    def rhs(s, y):
        r, z, th, C, V = y
        R0 = float(pattern.radius(np.asarray(s)))   # validated on the pattern's grid at construction
        return [math.cos(th), math.sin(th), (-p * r + w * R0 * math.cos(th)) / C, w * R0 * math.sin(th),
                -math.pi * r * r * math.sin(th)]

    def shoot(C0, dense=False):
        return solve_ivp(rhs, (0.0, L), [0.0, 0.0, 0.0, C0, 0.0], rtol=rtol, atol=rtol * max(L, 1.0),
                         dense_output=dense, method="DOP853")

    def miss(C0):
        sol = shoot(C0)
        return sol.y[0, -1] - rim if sol.success and np.all(sol.y[3] > 0) else math.nan

    scale = max(abs(p), abs(w), 1e-300) * L * L
    lo, hi = C_bracket or (1e-4 * scale, 10 * scale)
    grid = np.geomspace(lo, hi, 40)[::-1]
    vals = [miss(c) for c in grid]
    for k in range(len(grid) - 1):
        a, b = vals[k], vals[k + 1]
        if math.isfinite(a) and math.isfinite(b) and a * b < 0:
            C0 = brentq(miss, grid[k + 1], grid[k], xtol=1e-15 * scale, rtol=1e-15)
            break
    else:
        raise ValueError(f"wrinkled_meridian: no pole force in {lo:g} .. {hi:g} reaches the rim r = {rim:g}")
    sol = shoot(C0, dense=True)
    s = np.linspace(0.0, L, 401)
    r, z, th, C, V = sol.sol(s)
    return {"s": s, "r": r, "z": z - z[-1], "theta": th, "C": C, "C0": C0, "pole_height": float(-z[-1] + z[0]),
            "volume": float(V[-1]), "sol": sol}
