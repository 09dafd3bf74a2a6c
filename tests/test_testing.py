"""eqopt.testing: the limiting-geometry assertions, used as a user would.

The limits and rates are the paper's section 3.3 with eqopt's exact results (eqopt.testing's table):
the distances are to eqopt.theory.limiting_geometry at the same arc length (an independent closed
form of each shape), and the expected rates come from the local analysis in eqopt.testing's
docstring (measured at L/x0 = 1.5, N = 200).  rate_tol = 0.25 covers the pre-asymptotic drift of the
g - h slope (0.86 over offsets 0.005 ... 0.08, tending to 1) but not a wrong law (1/2 or 2).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from eqopt import Gravity, Pressure, Regime, Scene, solve
from eqopt.testing import approach_limit, assert_approaches_limit, assert_verdict, limit_distance


def test_pressure_sag_approaches_downward_wedge_linearly():
    """g - h as h/g -> x0/L from below: the smooth sag approaches the downward wedge, distance ~ offset."""
    a = assert_approaches_limit("h", "lower", [0.04, 0.02, 0.01, 0.005])
    assert a.distances[-1] < 4e-3  # 0.0028 x0 measured at offset 0.005


def test_wind_catenary_tension_vanishes_at_the_supports_linearly():
    """g - w as w/g -> cosh z from above: the shape is that inverted catenary for every w/g, and
    T = |K| g (w/g - sec a) at the supports falls exactly linearly; at N = 100 the O(l^2) floor of the
    support readout leaves a measured rate of 0.99, hence rate_tol = 0.05."""
    a = assert_approaches_limit("w", "upper", [0.08, 0.02, 0.005], rate_tol=0.05, segments=100)
    assert a.measure == "support_tension"


def test_wind_hanging_catenary_vertex_tension_vanishes_linearly():
    """g - w as w/g -> 1 from below: T = K g (sec a - w/g), vertex tension K g (1 - w/g) -> 0 linearly;
    the shape (the hanging catenary of length L) does not approach the paper's rectangle.  The vertex
    readout's discretisation floor (measured excess at offset 0.005: 2.1e-3, 5e-4, 1.4e-4 at N = 50,
    100, 200: O(l^2)) bends the measured rate to 0.947 at N = 100 (0.986 at N = 200): rate_tol 0.08."""
    a = assert_approaches_limit("w", "lower", [0.08, 0.02, 0.005], rate_tol=0.08, segments=100)
    assert a.distances[-1] < 0.01


@pytest.mark.slow
def test_bridge_arch_approaches_upward_wedge():
    """g - p as p/g -> L/x0 from above: the smooth arch approaches the upward wedge, distance ~ offset
    (measured 0.024, 0.014, 0.0079 x0 at offsets 0.08, 0.04, 0.02; slower solves, hence slow)."""
    assert_approaches_limit("p", "upper", [0.08, 0.04, 0.02], rate_tol=0.3)


@pytest.mark.slow
def test_bridge_degenerate_family_approaches_rectangle_like_sqrt():
    """g - p as p/g -> 1+ (inside the exact range): the strands + V member's V rises (x0/2) sqrt(p^2/g^2 - 1)
    above the rectangle's bottom, distance ~ offset^(1/2) (0.164, 0.090, 0.048 measured)."""
    assert_approaches_limit("p", "lower", [0.08, 0.02, 0.005], rate_tol=0.15)


def test_assertion_fails_on_a_wrong_rate():
    """The helper can fail: the g - h approach does not fall like offset^2."""
    from eqopt import testing
    saved = testing.LIMITS[("h", "lower")]
    try:
        testing.LIMITS[("h", "lower")] = (saved[0], saved[1], 2.0)
        with pytest.raises(AssertionError, match="rate"):
            assert_approaches_limit("h", "lower", [0.04, 0.01], segments=100)
    finally:
        testing.LIMITS[("h", "lower")] = saved


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="kind, end"):
        approach_limit("h", "upper", [0.1, 0.05])
    with pytest.raises(ValueError, match="offsets"):
        approach_limit("h", "lower", [0.1])
    r = solve(Scene(length=1.5, span=(1, 0), load=Gravity(1) - Pressure(0.6), segments=40))
    assert limit_distance(r, "h", "lower") > 0.01


def test_assert_verdict_carries_the_evidence():
    """A wrong expectation fails with the per-resolution evidence in the message."""
    r = solve(Scene(length=1.5, span=(1, 0), load=Gravity(1) - Pressure(0.6), segments=40), verify=True)
    assert_verdict(r, Regime.SMOOTH)
    with pytest.raises(AssertionError, match="N = 40: solved"):
        assert_verdict(r, "kinked")


def test_importable_without_pytest():
    code = "import sys; sys.modules['pytest'] = None; import eqopt.testing; print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"
