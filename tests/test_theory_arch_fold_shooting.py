"""The arch family's answers at L/x0 = 1.05 (nearly slack ends) against an independent shooting solve.

Reference: the half-arm ODE  a' = (cos a - lambda)/T,  T' = sin a,  x' = cos a  from the apex (a = 0,
T = tau) integrated by scipy's DOP853 (rtol = atol = 1e-13), and lambda(tau) the root (brentq) of
x(L/2) = 1/2 near the reported ratio.  This shares no code with eqopt.theory.arch (its Chebyshev
collocation, its continuation, its fold search).  Checked: lambda at the reported fold apex tension is the
reported fold ratio; the fold is a stationary minimum of lambda(tau) (d lambda/d tau = 0); lambda at the
reported self-contact end's apex tension is the reported end ratio.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from eqopt.theory.arch import pressure_arch_end

ELL = 1.05


def _misfit(lam, tau):
    def rhs(_s, z):
        a, t, _x = z
        return [(math.cos(a) - lam) / t, math.sin(a), math.cos(a)]

    sol = solve_ivp(rhs, (0.0, 0.5 * ELL), [0.0, tau, 0.0], method="DOP853", rtol=1e-13, atol=1e-13)
    assert sol.status == 0
    return sol.y[2, -1] - 0.5


def _ratio(tau, near):
    # the arch's lambda(tau): a root of the misfit in a small bracket around the collocation's ratio
    return brentq(lambda lam: _misfit(lam, tau), near - 2e-3, near + 2e-3, xtol=1e-14, rtol=1e-14)


@pytest.mark.slow  # slow: the continuation to the fold at L/x0 = 1.05 (~10 s of CPU) and ~60 ODE solves
def test_fold_and_end_at_1_05_match_shooting():
    end = pressure_arch_end(ELL)
    # DOP853 at 1e-13 with min T ~ 2e-3 (a' ~ 1/T): lambda good to ~1e-10; the collocation's to ~1e-10
    # (ARCH_TAIL_TOL); 1e-8 leaves room for both and is ~1e5 below the fold-to-end gap (6.7e-3).
    lam_fold = _ratio(end.fold_apex_tension, end.fold)
    assert abs(lam_fold - end.fold) < 1e-8
    # stationary at the fold: lambda rises on both sides by ~ lambda''/2 (tau delta)^2; a fold tau off by
    # eps tilts the two rises by ~ 2 eps / delta, the cubic term by O(delta): 0.1 bounds eps at ~5e-4 tau
    delta = 1e-2
    rise = [_ratio(end.fold_apex_tension * (1 + sgn * delta), end.fold) - lam_fold for sgn in (-1, 1)]
    assert min(rise) > 0
    assert abs(rise[0] - rise[1]) < 0.1 * sum(rise)
    # the self-contact end lies on the family: the shooting lambda at its apex tension is the end's ratio
    assert end.self_intersection_end is not None and end.upper == end.self_intersection_end
    assert abs(_ratio(end.apex_tension, end.upper) - end.upper) < 1e-8
    assert end.fold < end.upper
