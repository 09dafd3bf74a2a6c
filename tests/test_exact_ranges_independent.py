"""An independent check of the fold lambda* of the g - h arch family and of the range's upper end.

eqopt.theory.pressure_arch_end(L/x0) finds the fold by continuing the smooth symmetric arch with
its own collocation code, and the exact range's upper end where the arches stop crossing
themselves.  This file recomputes it with nothing from eqopt: the
paper's ODEs (eqs. 2-5) with f_n = g cos(a) - h, f_t = g sin(a) (gravity against pressure,
g = x0 = 1), integrated from the apex (a = 0, T = tau) over half the length with scipy's DOP853.
The half-span misfit F(tau) = x(L/2) - 1/2 has a local minimum in tau near the physical arch; at
the fold of the arch family that minimum touches zero.  So lambda* is the root of
lambda -> min_tau F(tau; lambda), found by brentq around a bracket, and just above it the arch
exists with positive tension and without crossing the symmetry axis.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from eqopt.theory import nonsmooth_range, pressure_arch_end

#: DOP853 at rtol 1e-11 resolves x(L/2) to ~1e-11; the fold is a quadratic minimum, so lambda* from
#: brentq on the minimum is good to ~1e-8.  Measured agreement with eqopt.theory: <= 4.3e-7
#: with the earlier shooting continuation, ~1e-8 with the collocation; 1e-5 leaves a margin and is
#: still a hundred times finer than any difference that would matter (the Corollary says 1).
LAMBDA_STAR_ATOL = 1e-5


def _half_arch(lam, tau, half_length):
    def rhs(_s, z):
        a, T = z[0], z[1]
        return [(np.cos(a) - lam) / T, np.sin(a), np.cos(a), np.sin(a)]

    def slack(_s, z):
        return z[1] - 1e-9
    slack.terminal = True
    sol = solve_ivp(rhs, (0.0, half_length), [0.0, tau, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13,
                    events=slack, dense_output=True)
    s = np.linspace(0.1 * half_length, half_length, 300)
    z = sol.sol(np.minimum(s, sol.t[-1]))
    admissible = sol.status == 0 and z[1].min() > 0 and z[2].min() > 0  # T > 0, never back across the axis
    return sol.y[2, -1] - 0.5, admissible


def _min_misfit(lam, half_length, lo, hi):
    r = minimize_scalar(lambda t: _half_arch(lam, t, half_length)[0], bounds=(lo, hi), method="bounded",
                        options={"xatol": 1e-11})
    return r.fun, r.x


# both in the slow set (an independent ODE reference, ~1.5 s of CPU each): the default run holds the same
# fold lambda* (eqopt.theory.pressure_arch_end, L/x0 = 1.5) against the N-link trace's fold
# (tests/test_trace.py::test_tent_arch_fold_near_the_continuum_fold, to 5e-4)
@pytest.mark.slow
@pytest.mark.parametrize("ratio", [1.5, 2.0])
def test_pressure_arch_fold_matches_theory(ratio):
    theory = pressure_arch_end(ratio).fold
    half_length = ratio / 2
    # locate the physical minimum of the misfit on a coarse grid (smaller tau gives curled, looping arches)
    taus = np.geomspace(0.05, 3.0, 80)
    k = int(np.argmin([_half_arch(theory, t, half_length)[0] for t in taus]))
    lo, hi = taus[max(k - 2, 0)], taus[min(k + 2, taus.size - 1)]
    lam_star = brentq(lambda lam: _min_misfit(lam, half_length, lo, hi)[0], 0.97 * theory, 1.03 * theory,
                      xtol=1e-12)
    assert lam_star == pytest.approx(theory, abs=LAMBDA_STAR_ATOL)
    assert lam_star > 1.0  # beyond the Corollary's upper end
    # just above lambda*: an admissible smooth arch (a root of the misfit with T > 0, no crossing) ...
    f, tau = _min_misfit(lam_star * (1 + 1e-3), half_length, lo, hi)
    assert f < 0 and _half_arch(lam_star * (1 + 1e-3), tau, half_length)[1]
    # ... just below it none near the physical branch
    assert _min_misfit(lam_star * (1 - 1e-3), half_length, lo, hi)[0] > 0


def _crosses(x, y):
    """Brute-force: do two non-adjacent segments of the polyline (x, y) cross or touch?"""
    p = np.column_stack([x, y])
    a, b = p[:-1], p[1:]

    def orient(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])

    n = a.shape[0]
    for i in range(n - 2):
        c, d = a[i + 2:], b[i + 2:]
        if np.any((orient(a[i], b[i], c) * orient(a[i], b[i], d) <= 0) & (orient(c, d, a[i]) * orient(c, d, b[i]) <= 0)):
            return True
    return False


def _arms(lam, half_length, taus):
    """Half arms (x, y on 1500 points) of every root tau of the misfit found between grid neighbours."""
    f = [_half_arch(lam, t, half_length)[0] for t in taus]
    out = []
    for t0, t1, f0, f1 in zip(taus[:-1], taus[1:], f[:-1], f[1:]):
        if np.isfinite(f0) and np.isfinite(f1) and f0 * f1 < 0:
            tau = brentq(lambda t: _half_arch(lam, t, half_length)[0], t0, t1, xtol=1e-13)
            rhs = lambda _s, z: [(np.cos(z[0]) - lam) / z[1], np.sin(z[0]), np.cos(z[0]), np.sin(z[0])]  # noqa: E731
            sol = solve_ivp(rhs, (0, half_length), [0, tau, 0, 0], method="DOP853", rtol=1e-11, atol=1e-13,
                            dense_output=True)
            z = sol.sol(np.linspace(0, half_length, 1500))
            out.append((tau, z[1].min(), z[2], z[3]))
    return out


@pytest.mark.slow  # slow: an independent ODE scan of the arch family (reference case; ~2-3 s of CPU)
def test_upper_end_is_where_self_intersection_ends():
    # issue 10 (L/x0 = 1.5): between the fold and the range's upper end every symmetric arch of
    # the physical branch has an arm crossing itself (checked by brute force on 1500 points); just
    # above the upper end one root gives a simple arm with T > 0 that stays off the axis.
    # 2e-4 above/below: the polyline's own error near the contact is ~1e-6 x0, far smaller.
    ratio, half = 1.5, 0.75
    end = pressure_arch_end(ratio)
    taus = np.linspace(0.2, 0.45, 60)
    between = _arms(0.5 * (end.fold + end.upper), half, taus)
    assert len(between) == 2  # the two arches that merge at the fold
    assert all(_crosses(x, y) for _, _, x, y in between)
    above = _arms(end.upper + 2e-4, half, taus)
    simple = [(t, tmin, x, y) for t, tmin, x, y in above if not _crosses(x, y)]
    assert len(simple) == 1 and simple[0][1] > 0 and simple[0][2][1:].min() > 0
    below = _arms(end.upper - 2e-4, half, taus)
    assert below and all(_crosses(x, y) for _, _, x, y in below)


def _asymmetric_min_misfit(lam, length, taus, points=300):
    """Search asymmetric solutions with scipy alone: min |X| over the roots of Y (see below).

    Every solution is mirror-symmetric about its apex (reversible ODE), so a solution whose apex
    is not at L/2 is the window [-u, L - u] of an apex-symmetric curve: with (x, y)(s) one arm
    from the apex (a = 0, T = tau, integrated over [0, L]) the ends match the supports iff
    X = x(u) + x(L - u) - 1 = 0 and y(L - u) = y(u).  The symmetric root u = L/2 is divided out:
    Y = (y(L - u) - y(u)) / (L - 2u).  Returns min |X| at the roots u of Y (brentq), over taus.
    """
    def rhs(_s, z):
        return [(np.cos(z[0]) - lam) / z[1], np.sin(z[0]), np.cos(z[0]), np.sin(z[0])]

    def slack(_s, z):
        return z[1] - 1e-9
    slack.terminal = True
    best = np.inf
    for tau in taus:
        sol = solve_ivp(rhs, (0.0, length), [0.0, tau, 0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-12,
                        events=slack, dense_output=True)
        reach = sol.t[-1]  # T > 0 on [0, reach]: windows need L - u <= reach
        u_lo = max(length - reach, 0.0) + 1e-9
        u = np.linspace(u_lo, 0.5 * length * (1 - 1e-6), points)
        if u.size < 2 or u_lo >= 0.5 * length:
            continue

        def Y(uu):
            return (sol.sol(length - uu)[3] - sol.sol(uu)[3]) / (length - 2 * uu)

        yv = Y(u)
        for i in np.nonzero(np.sign(yv[:-1]) != np.sign(yv[1:]))[0]:
            ur = brentq(Y, u[i], u[i + 1], xtol=1e-13)
            best = min(best, abs(sol.sol(ur)[2] + sol.sol(length - ur)[2] - 1.0))
    return best


#: Measured with 300 taus in [0.02, 3] at L/x0 = 1.5: min |X| = 0.46 (h/g = 1.02), 0.12 (1.25), 0.070 at
#: the upper end, and 1.5e-4 at h/g = 1.45 where asymmetric windows exist (positive control).  A
#: solution lies on a continuous curve of Y-roots, so a grid this fine would see |X| of the size of
#: the control's near it; 0.02 separates the two cases by more than a factor 3 on both sides.
ASYMMETRIC_MARGIN = 0.02


def test_no_asymmetric_solution_at_the_upper_end():
    ratio = 1.5
    upper = nonsmooth_range("h", ratio, exact=True).upper
    taus = np.geomspace(0.05, 1.0, 80)  # the default run's short version: measured 0.070 here too
    assert _asymmetric_min_misfit(upper, ratio, taus) > ASYMMETRIC_MARGIN


@pytest.mark.slow
def test_no_asymmetric_solution_inside_the_range_and_control():
    ratio = 1.5
    upper = nonsmooth_range("h", ratio, exact=True).upper
    taus = np.geomspace(0.02, 3.0, 300)
    for lam in (1.02, 1.1, 1.2, 1.25):
        assert _asymmetric_min_misfit(lam, ratio, taus) > ASYMMETRIC_MARGIN, lam
    assert upper < 1.3
    assert _asymmetric_min_misfit(1.45, ratio, taus) < 0.1 * ASYMMETRIC_MARGIN  # the search finds them
