"""eqopt.theory.bracket.brent_root against scipy.optimize.brentq on hard brackets.

The reference is scipy's brentq itself (the algorithm brent_root transcribes, scipy/optimize/Zeros/brentq.c):
with the same f, bracket and tolerances both must return a point within the tolerance of the true root; where
the root is known in closed form (the cubic's, 1e-300, the bracket ends) it is checked against that too, with
the stopping rule's own bound xtol + rtol |x| (plus one ulp of x, the last step's rounding).  The iterates are
the same as scipy's, so the answers are compared to that bound as well, not bit for bit: a libm that
rounds sinh or exp differently may move the last step within it.
"""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from eqopt.theory.bracket import BRENT_RTOL, RootBracketError, RootNotConverged, brent_root

#: (name, f, a, b, xtol, the true root or None when only scipy's answer is the reference)
CASES = [
    ("sinh z / z = 40 (the catenary's equation, steep)", lambda z: math.sinh(z) / z - 40.0, 1e-12, 8.0, 1e-15, None),
    ("sinh z / z = 1 + 1e-12 (near-taut catenary, root near 0)", lambda z: math.sinh(z) / z - (1.0 + 1e-12), 1e-12,
     1.0, 1e-15, None),
    ("exp(x) - 1e6 (convex, root far from the middle)", lambda x: math.exp(x) - 1e6, -50.0, 50.0, 1e-14,
     math.log(1e6)),
    ("root at the lower bracket end", lambda x: x * (x + 2.0), 0.0, 3.0, 1e-15, 0.0),
    ("root at the upper bracket end", lambda x: x - 3.0, 0.0, 3.0, 1e-15, 3.0),
    ("root at 1e-300 (xtol 1e-300, like the grounded span equation)", lambda x: x - 1e-300, 0.0, 1.0, 1e-300,
     1e-300),
    ("sign step at 0.7 (discontinuous: only bisection converges)", lambda x: -1.0 if x < 0.7 else 1.0, 0.0, 1.0,
     1e-15, 0.7),
    ("sin(f)/f = 0.01 (the circular arc near the closed circle)", lambda p: math.sin(p) / p - 0.01, 1e-12,
     math.pi - 1e-15, 1e-15, None),
    ("reversed bracket b < a", lambda x: x * x - 2.0, 3.0, 0.0, 1e-15, math.sqrt(2.0)),
]


@pytest.mark.parametrize("name, f, a, b, xtol, exact", CASES, ids=[c[0] for c in CASES])
def test_brent_root_matches_scipy(name, f, a, b, xtol, exact):
    got = brent_root(f, a, b, xtol=xtol)
    ref = brentq(f, a, b, xtol=xtol, rtol=BRENT_RTOL)
    bound = xtol + BRENT_RTOL * abs(ref) + math.ulp(ref)    # the stopping rule's guarantee (plus one rounding)
    assert abs(got - ref) <= 2.0 * bound, (got, ref)        # both within `bound` of the same root
    if exact is not None:
        assert abs(got - exact) <= bound + abs(exact) * 1e-15, (got, exact)


def test_brent_root_takes_few_evaluations_on_a_smooth_root():
    """Superlinear near a simple root: the catenary's equation from a bracket of width 8 to 1e-15 takes about
    as many evaluations as scipy's (which counts them); bisection alone would take ~53."""
    calls = []

    def f(z):
        calls.append(z)
        return math.sinh(z) / z - 40.0
    brent_root(f, 1e-12, 8.0, xtol=1e-15)
    _, info = brentq(lambda z: math.sinh(z) / z - 40.0, 1e-12, 8.0, xtol=1e-15, rtol=BRENT_RTOL, full_output=True)
    assert len(calls) <= info.function_calls + 1 and len(calls) < 30


def test_brent_root_refuses_a_bracket_without_sign_change():
    with pytest.raises(RootBracketError, match="different signs"):
        brent_root(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(RootBracketError):
        brent_root(lambda x: float("nan"), 0.0, 1.0)


def test_brent_root_on_a_triple_root_like_scipy():
    """(x - 1/3)^3 is flat to 1e-48 near its root: the interpolation steps crawl and the default 100 steps do
    not reach 1e-15.  scipy's brentq (disp=False) stops at the same last point as brent_root, and with 400
    steps both converge to the root (to the stopping bound)."""
    f = lambda x: (x - 1.0 / 3.0) ** 3  # noqa: E731
    with pytest.raises(RootNotConverged, match="did not converge in 100"):
        brent_root(f, 0.0, 1.0, xtol=1e-15)
    last, info = brentq(f, 0.0, 1.0, xtol=1e-15, rtol=BRENT_RTOL, full_output=True, disp=False)
    assert not info.converged
    got = brent_root(f, 0.0, 1.0, xtol=1e-15, maxiter=400)
    ref = brentq(f, 0.0, 1.0, xtol=1e-15, rtol=BRENT_RTOL, maxiter=400)
    bound = 1e-15 + BRENT_RTOL / 3.0
    assert abs(got - ref) <= 2.0 * bound and abs(got - 1.0 / 3.0) <= bound


def test_brent_root_reports_the_iteration_limit():
    """A sign step converges only by bisection: 3 steps leave a bracket of 1/8 (scipy: not converged too)."""
    step = lambda x: -1.0 if x < 0.7 else 1.0  # noqa: E731
    with pytest.raises(RootNotConverged, match="did not converge in 3"):
        brent_root(step, 0.0, 1.0, xtol=1e-15, maxiter=3)
    assert not brentq(step, 0.0, 1.0, xtol=1e-15, rtol=BRENT_RTOL, maxiter=3, full_output=True, disp=False)[1].converged


@pytest.mark.parametrize("kw", [dict(xtol=0.0), dict(rtol=1e-17)])
def test_brent_root_refuses_meaningless_tolerances(kw):
    with pytest.raises(ValueError, match="tol"):
        brent_root(lambda x: x, -1.0, 1.0, **kw)
