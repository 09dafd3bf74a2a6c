r"""Fallback engine: two-sided shooting of the paper's ODEs (eqs. 2-5) with DOP853.

Used by :func:`eqopt.theory.smooth_solution` only when spectral collocation cannot resolve the
solution (a non-analytic load such as the |cos| of bridge and wind loads on a curve past vertical).
Unknowns alpha(0), log|T(0)|, alpha(L), log|T(L)| (the tension signs are fixed by the guess),
equations: continuity of alpha, T, x, y at L/2 between the forward pass from (0, 0) and the
backward pass from (x0, y0); MINPACK's hybrid method.  The load enters only through
``fn(alpha, sigma)``, ``ft(alpha, sigma)`` (scalar calls).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ShootingProblem", "shoot", "SHOOT_RTOL", "BVP_RESIDUAL_TOL"]

#: Integrator relative tolerance: DOP853 at 1e-12 leaves integration errors ~1e-11.
SHOOT_RTOL = 1e-12
#: Absolute integrator tolerance, relative to the length scale L (and T scale).
SHOOT_ATOL_REL = 1e-14
#: Boundary residual |r(L) - (x0, y0)| / L below which the shooting counts as converged.
BVP_RESIDUAL_TOL = 1e-10
#: A shot stops when |T| falls below this fraction of the tension scale (the ODE turns stiff).
SHOOT_T_STOP = 1e-7
#: A shot stops when alpha has turned by more than this (radians): two full turns.
MAX_TURNING = 4.0 * math.pi
#: During one shooting solve log|T| may change by at most this, alpha by at most pi.
MAX_LOG_T_CHANGE = 8.0


class ShootingProblem:
    """The ODE for one load given by scalar callables fn(alpha, sigma), ft(alpha, sigma)."""

    def __init__(self, fn, ft, length: float, t_scale: float):
        self.fn, self.ft, self.length, self.t_scale = fn, ft, length, t_scale

    def rhs(self, s, u):
        a, t = u[0], u[1]
        sig = s / self.length
        return (self.fn(a, sig) / t, self.ft(a, sig), math.cos(a), math.sin(a))

    def integrate(self, alpha0, t0, dense=False, s_span=None, xy0=(0.0, 0.0)):
        """Integrate from s_span[0] (default 0) with alpha, T = alpha0, t0 at the point xy0."""
        scale = max(abs(t0), self.t_scale)
        floor = SHOOT_T_STOP * self.t_scale * (1.0 if t0 > 0 else -1.0)

        def t_zero(s, u):
            return u[1] - floor

        def spiral(s, u):
            return MAX_TURNING - abs(u[0] - alpha0)

        t_zero.terminal = True
        spiral.terminal = True
        atol = np.array([SHOOT_ATOL_REL, SHOOT_ATOL_REL * scale, SHOOT_ATOL_REL * self.length,
                         SHOOT_ATOL_REL * self.length])
        span = (0.0, self.length) if s_span is None else s_span
        from scipy.integrate import solve_ivp  # imported on use: ~0.2 s, off the closed forms' path
        return solve_ivp(self.rhs, span, (alpha0, t0, xy0[0], xy0[1]), method="DOP853",
                         rtol=SHOOT_RTOL, atol=atol, events=(t_zero, spiral), dense_output=dense)


def shoot(problem: ShootingProblem, x0, y0, guess):
    """Two-sided shooting from ``guess`` = (alpha(0), T(0), alpha(L), T(L)).

    Returns (alpha(0), T(0), alpha(L), T(L), residual) or None.
    """
    from scipy.optimize import root  # imported on use (~0.2 s): the closed forms never shoot
    a0, t0, a1, t1 = guess
    sign0 = 1.0 if t0 > 0 else -1.0
    sign1 = 1.0 if t1 > 0 else -1.0
    length = problem.length
    half = 0.5 * length
    tsc = problem.t_scale
    ref = np.array([a0, math.log(abs(t0)), a1, math.log(abs(t1))])

    def resid(v):
        if not (np.all(np.isfinite(v)) and abs(v[1] - ref[1]) < MAX_LOG_T_CHANGE
                and abs(v[3] - ref[3]) < MAX_LOG_T_CHANGE and abs(v[0] - ref[0]) < math.pi
                and abs(v[2] - ref[2]) < math.pi):
            return np.full(4, 10.0)  # far outside the basin: do not integrate
        fw = problem.integrate(v[0], sign0 * math.exp(v[1]), s_span=(0.0, half))
        bw = problem.integrate(v[2], sign1 * math.exp(v[3]), s_span=(length, half), xy0=(x0, y0))
        if fw.status != 0 or bw.status != 0:
            lost = (half - fw.t[-1]) + (bw.t[-1] - half)
            return np.full(4, 1.0 + lost / length)
        d = fw.y[:, -1] - bw.y[:, -1]
        return np.array([d[0], d[1] / tsc, d[2] / length, d[3] / length])

    try:
        out = root(resid, ref, method="hybr", options={"xtol": 1e-14, "maxfev": 200})
    except (ValueError, OverflowError, FloatingPointError):
        return None
    if not np.all(np.isfinite(out.x)):
        return None
    res = float(np.max(np.abs(resid(out.x))))
    if res > BVP_RESIDUAL_TOL:
        return None
    v = out.x
    return float(v[0]), sign0 * math.exp(v[1]), float(v[2]), sign1 * math.exp(v[3]), res
