"""The g - h theory statement decided from the bracket of the exact range's upper end (issue 24 goal 5).

:func:`eqopt.families.theory_statement` needs the g - h exact range's upper end only to the relative band
THEORY_END_BAND (1e-3): which side of it a ratio lies on, or that it lies within the band.  It decides from
:func:`eqopt.theory.arch.pressure_arch_bracket` (the continuation to the fold, without the end's bisection) and
asks for the exact end only inside or near the bracket.  The reference here is the decision taken from the exact
end itself (:func:`eqopt.theory.arch.pressure_arch_end`, checked against an independent shooting in
tests/test_exact_ranges_independent.py): the two must agree at every ratio, including ratios just outside the
bracket's padded edges, inside it, and at the band's edges around the exact end.  No tolerance is involved: the
decisions are compared exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt import Load, Scene
from eqopt import families
from eqopt.families import THEORY_END_BAND, theory_statement
from eqopt.result import Regime
from eqopt.theory.arch import pressure_arch_bracket, pressure_arch_end


def _reference(lam: float, upper: float) -> bool | None:
    """The decision as taken from the exact end: below it (True), above (False), within the band (None)."""
    if abs(lam - upper) <= THEORY_END_BAND * max(abs(upper), 1.0):
        return None
    return lam < upper


def _decided(statement) -> bool | None:
    if statement is None:
        return None
    return statement.allowed == (Regime.SELF_CONTACT,)


# L/x0 = 1.5: the self-contact end (bracket of nonzero width); 2.0: the fold ends the range (a point bracket)
@pytest.mark.parametrize("ratio", [1.5, 2.0])
def test_bracket_holds_the_exact_end_and_decides_as_it_does(ratio):
    lo, hi = pressure_arch_bracket(ratio)
    upper = pressure_arch_end(ratio).upper
    assert lo <= upper <= hi
    band = THEORY_END_BAND * max(hi, 1.0)
    probes = [lo - 2 * band, lo - 1.01 * band, lo - 0.99 * band, 0.5 * (lo + hi), hi + 0.99 * band,
              hi + 1.01 * band, hi + 2 * band]
    probes += [upper + f * THEORY_END_BAND * max(upper, 1.0) for f in (-1.01, -0.99, 0.0, 0.99, 1.01)]
    for lam in probes:
        if lam <= 1.0 / ratio * (1.0 + 2 * THEORY_END_BAND):   # below the lower end: another rule decides
            continue
        st = theory_statement(Scene(ratio, (1, 0), Load(g=1, h=-lam), segments=20))
        assert _decided(st) == _reference(lam, upper), (ratio, lam, lo, hi, upper)


def test_the_tent_sweep_needs_no_exact_end():
    """The quick start's values (h/g 0..2 by 0.04 at L/x0 = 1.5) all lie farther than the band from the bracket
    (the nearest, 1.28 and 1.32, are 1 % from the end): the exact end's bisection is never run for them."""
    families._h_upper.cache_clear()
    upper = pressure_arch_end(1.5).upper          # (the reference; _h_upper's own cache stays empty)
    for lam in np.linspace(0, 2, 51):
        st = theory_statement(Scene(1.5, (1, 0), Load(g=1, h=-lam), segments=20))
        if lam > (1 / 1.5) * (1 + THEORY_END_BAND):
            assert _decided(st) == _reference(lam, upper), lam
    assert families._h_upper.cache_info().misses == 0
