"""The per-Load memory of the continuum route (:func:`eqopt.theory.closed.remembered_per_load`): ``identify`` and the
continuum check's dead-load probe are computed once per equal Load and give the same answer as a fresh
computation; other load types are never remembered.

References: the fresh computation itself (``closed._identify``, ``continuum_check._probe_dead_load``), whose
answers are exact structural facts of the load (coefficients to rounding); the counts are exact.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, Weight, Wind
from eqopt.theory import closed
from eqopt.theory.closed import LOAD_CACHE_SIZE, identify, remembered_per_load


def _counting():
    calls = []

    def compute(load):
        calls.append(load)
        return object()     # a fresh answer per computation: a remembered one is the same object
    return compute, calls


def test_an_equal_load_is_computed_once():
    cache, (compute, calls) = {}, _counting()
    first = remembered_per_load(cache, Gravity(800.0), compute)
    again = remembered_per_load(cache, Gravity(800.0), compute)   # another object, equal terms
    assert again is first and len(calls) == 1
    other = remembered_per_load(cache, Gravity(800.5), compute)
    assert other is not first and len(calls) == 2


def test_another_load_type_is_never_remembered():
    """Only the eqopt Load itself is remembered: another class (duck-typed, or a subclass) may compute f_n / f_t
    from state its equality does not see."""

    class UserLoad:        # hashable (by identity), the same object asked twice
        is_slope_only = True

        def f_n(self, a):
            return np.cos(a)

        def f_t(self, a):
            return np.sin(a)

    cache, (compute, calls) = {}, _counting()
    user = UserLoad()
    assert remembered_per_load(cache, user, compute) is not remembered_per_load(cache, user, compute)
    assert len(calls) == 2 and not cache


def test_the_memory_is_bounded():
    cache, (compute, calls) = {}, _counting()
    for k in range(LOAD_CACHE_SIZE + 5):
        remembered_per_load(cache, Gravity(1.0 + k), compute)
    assert len(cache) <= LOAD_CACHE_SIZE and len(calls) == LOAD_CACHE_SIZE + 5


@pytest.mark.parametrize("load", [Gravity(881.05), Gravity(1.0) - Wind(0.4), Gravity(1.0) - Bridge(0.3),
                                  Pressure(2.0), Gravity(1.0) - Pressure(0.5), Weight([1.0, 3.0, 1.0, 2.0])],
                         ids=["gravity", "g-w", "g-p", "pressure", "g-h", "weight profile"])
def test_identify_remembered_equals_fresh(load):
    """The remembered answer (asked twice) is the fresh fit's, field by field (None for a non-classical load)."""
    fresh = closed._identify(load)
    assert identify(load) == fresh and identify(load) == fresh
    if fresh is not None:
        assert all(math.isfinite(v) for v in (fresh.g, fresh.p, fresh.w, fresh.h))
