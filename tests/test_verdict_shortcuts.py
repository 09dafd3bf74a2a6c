"""Where the main job's verdicts save their second resolution, and that the saving changes no answer.

* Inside the g - h exact range (x0/L < h/g < lambda*, lambda* = 1.2967 at L/x0 = 1.5: eqopt.theory, checked
  independently in tests/test_exact_ranges_independent.py) the theory allows only the double strand in
  self-contact (eqopt.families.theory_statement); a discrete state pressing two strands together there is decided
  at one resolution (eqopt.verdict_levels.clearly_self_contact).  The reference is the two-resolution verdict of
  the same state (the shortcut switched off): same regime and kinks.
* Above lambda* the theory allows the arch too: the contact branch keeps its two resolutions.
* The sweep's coarse level (eqopt.continuation.stepper.CoarseShadow) is not solved where one resolution decides
  (the kept state then stays the start of the next point that needs one), nor followed across a jump of the fine
  level; a coarse state kept at the same value (the other direction) is tried instead.
"""

from __future__ import annotations

import pytest

import eqopt.verdict as verdict_mod
from eqopt import Gravity, Pressure, Regime, Scene, solve
from eqopt.continuation.stepper import CoarseShadow
from eqopt.options import SolveOptions
from eqopt.verdict import Confidence, one_resolution, verify


def _tent(h: float, N: int = 100) -> Scene:
    return Scene(length=1.5, span=(1.0, 0.0), load=Gravity(1.0) - Pressure(h), segments=N, self_contact=True)


@pytest.fixture(scope="module")
def double_strand():
    # the tent's double strand at h/g = 1.0, in the middle of the exact range (0.667, 1.297)
    return solve(_tent(1.0), verify=False)


def test_self_contact_inside_the_exact_range_needs_one_resolution(double_strand, monkeypatch):
    res = double_strand
    assert res.success and res.discrete_regime is Regime.SELF_CONTACT
    one = verify(res)
    assert one.regime is Regime.SELF_CONTACT and one.confidence is Confidence.THEORY_SELF_CONTACT_ONE_RESOLUTION
    assert [lv.segments for lv in one.levels] == [100] and one.agrees_with_theory
    # the reference: the same state judged at two resolutions (N/2 solved from it)
    monkeypatch.setattr(verdict_mod, "clearly_self_contact", lambda *a: None)
    two = verify(res)
    assert [lv.segments for lv in two.levels] == [100, 50]
    assert two.regime is one.regime and two.confidence is Confidence.THEORY_AND_RESOLUTIONS
    assert list(verdict_mod.physical_kink_nodes(res, one)) == list(verdict_mod.physical_kink_nodes(res, two))


@pytest.fixture(scope="module")
def contact_above(double_strand):
    # h/g = 1.5 > lambda*: the theory allows the arch and the self-contact branch (snap-through); followed
    # from the double strand the state stays in self-contact (the branch persists to h/g ~ 1.84, README)
    return solve(_tent(1.5), warm_start=double_strand, verify=False)


def test_self_contact_above_the_exact_range_keeps_two_resolutions(contact_above):
    res = contact_above
    assert res.success and res.discrete_regime is Regime.SELF_CONTACT and not one_resolution(res)
    v = verify(res)
    assert v.regime is Regime.SELF_CONTACT and len(v.levels) >= 2
    assert v.confidence is not Confidence.THEORY_SELF_CONTACT_ONE_RESOLUTION


def test_coarse_level_is_not_followed_across_a_jump(double_strand, contact_above, monkeypatch):
    opts = SolveOptions()
    shadow = CoarseShadow()
    coarse = solve(_tent(1.5, 50), warm_start=solve(_tent(1.0, 50), verify=False), verify=False)
    assert coarse.discrete_regime is Regime.SELF_CONTACT
    shadow.last = coarse
    calls = []
    real = CoarseShadow._continued
    monkeypatch.setattr(CoarseShadow, "_continued", staticmethod(lambda *a: calls.append(a[1]) or real(*a)))
    # a jump with nothing kept at this value: no coarse solve, the verdict solves its own level
    assert shadow.follow(contact_above, opts, value=1.5, jump=True) is None and not calls
    # a state kept at this value (the other direction's) is the start instead of the last one
    shadow.seen[1.5] = [coarse]
    got = shadow.follow(contact_above, opts, value=1.5, jump=True)
    assert calls == [coarse] and got is not None and got.scene.segments == 50
    # without a jump the last coarse state is followed
    calls.clear()
    assert shadow.follow(contact_above, opts, value=1.5) is not None and calls == [coarse]
    # a point decided at one resolution (inside the exact range) solves no coarse level and keeps the last one
    calls.clear()
    assert one_resolution(double_strand) and shadow.follow(double_strand, opts, value=1.0) is None and not calls
    shadow.keep(verify(double_strand), double_strand, 1.0)
    assert shadow.last is coarse
