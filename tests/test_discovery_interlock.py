"""Interlock-held states (issue 20): the string's claim, the restrained minimum, the barrier, the hard-contact flow.

The coverage study's beads agree with 2 of the 33 interlock-held states' stability claims (shift-family members,
docs/discover_coverage.md).  studies/interlock_claims.py answers why: with hard node contact the gradient flow
returns to every one of them (31 of 31 at N = 30), and as N grows the energy barrier between neighbouring members
falls like the energy step between them while the family's energy curve converges: a continuous string slides.
discover's claim for the string (``DiscoveryResult.string_stable``) says so; these tests pin the pieces down.
"""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.discovery.flow import gradient_flow
from eqopt.discovery.interlock import interlock_barrier, neighbours
from eqopt.discovery.result import (STRING_LEAST, STRING_SLIDING, DiscoveryResult, Stable, contact_blocks,
                                    run_agrees)
from eqopt.discovery.shifts import _shift_root, shifted_start
from eqopt.discovery.starts import PROBE_DISTANCE, root_start
from eqopt.options import SolveOptions
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.restrained import restrained_minimum


def _stub(index, pairs, energy, stable=Stable.STABLE):
    return NS(index=index, contacts=tuple(pairs), energy=energy, stable=stable, obstacle_nodes=(),
              regime=eqopt.Regime.SELF_CONTACT, as_dict=lambda: {"index": index}, label=lambda: "stub",
              result=NS(sag=0.0, rise=0.0), smallest_eigenvalue=0.1, source=NS(value="shift"), how="stub")


def _result(states):
    scene = NS(name="t", length_ratio=1.5, load=NS(describe=lambda: "g"), segments=30)
    return DiscoveryResult(scene=scene, states=tuple(states), searched=(), seconds=0.0, exhausted=True, reason="",
                           duplicate_distance=0.0)


def test_the_strings_claim_of_a_shift_family_is_sliding_but_for_its_least_energy():
    # hand-made states (the claim is derived from the family grouping, so its reference is that definition): a
    # double strand at three successive positions (least energy: state 1), a saddle of the same span and a state
    # with a second block (not members: their own claims)
    res = _result([_stub(0, [(22, 30), (23, 29)], -0.1272), _stub(1, [(21, 29), (22, 28)], -0.1274),
                   _stub(2, [(22, 31), (23, 30), (24, 29)], -0.1266), _stub(3, [(21, 29)], -0.1270, Stable.UNSTABLE),
                   _stub(4, [(21, 29), (2, 6)], -0.1260)])
    assert res.shift_families == ((1, 0, 2),)
    assert [res.string_stable(k) for k in range(5)] == [Stable.SLIDING, Stable.STABLE, Stable.SLIDING,
                                                        Stable.UNSTABLE, Stable.STABLE]
    # the N-link claim keeps its meaning: every member stays "stable"
    assert [s.stable for s in res.states[:3]] == [Stable.STABLE] * 3
    assert STRING_SLIDING in res.stability_note(0) and STRING_LEAST in res.stability_note(1)
    assert res.stability_note(3) == ""
    assert [d["string_stable"] for d in res.as_dict()["states"]] == ["sliding", "stable", "sliding", "unstable",
                                                                     "stable"]
    # the string's count (what a reader sees first): states 1, 3, 4 are its candidates, 2 of them stable
    assert res.string_candidates == (1, 3, 4) and res.as_dict()["string_candidates"] == [1, 3, 4]
    assert ("for the string (N -> infinity): 3 candidate state(s) (2 stable); the other 2 are members of shift "
            "families") in res.summary()
    with pytest.raises(ValueError, match="no state with index 7"):
        res.string_stable(7)
    # under a live load (no energy) no member is singled out: every one slides
    for s in res.states:
        s.energy = None
    assert [res.string_stable(k) for k in range(3)] == [Stable.SLIDING] * 3


def test_a_run_agrees_with_a_sliding_claim_when_it_leaves_the_state():
    # the coverage study's rule (its definition): stable keeps the run, unstable and sliding do not
    assert run_agrees(Stable.STABLE, True) and not run_agrees(Stable.STABLE, False)
    assert run_agrees(Stable.UNSTABLE, False) and not run_agrees(Stable.UNSTABLE, True)
    assert run_agrees(Stable.SLIDING, False) and not run_agrees(Stable.SLIDING, True)
    assert run_agrees(Stable.NEUTRAL, True) and run_agrees(Stable.UNKNOWN, False)


def test_the_restrained_minimum_is_the_minimum_and_rises_quadratically_off_it():
    # a hanging chain without contact (one strict minimum, eqopt.solve's): held at the minimum's own coordinate
    # the restrained minimum is that minimum (to IPOPT's tolerance, 1e-8 relative), and held at c* + d it rises by
    # d^2 / (2 a^T K^-1 a) + O(d^3) (Taylor at a strict minimum): the rise at 2d is 4 times that at d, to O(d)
    # (d = 1e-3 of the coordinate's range: the cubic term is ~1e-3 relative; 2 % allowed for it and the solves)
    sc = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=20)
    eq = eqopt.solve(sc, options=SolveOptions(verify=False))
    problem = DiscreteProblem.from_scene(sc)
    x = eq.nodes / problem.length_unit
    a = np.random.default_rng(7).normal(size=x.shape)
    c0 = float(np.sum(a[1:-1] * x[1:-1]))
    opts = SolveOptions()
    at = restrained_minimum(problem, x, (), a, c0, opts)
    assert at.status is eqopt.Status.SOLVED
    assert np.max(np.abs(at.nodes - x)) < 1e-7 and abs(at.energy - eq.energy) < 1e-8 * abs(eq.energy)
    d = 1e-3 * float(np.sqrt(np.sum(a[1:-1] ** 2)) * sc.length / problem.length_unit)
    rise = [restrained_minimum(problem, x, (), a, c0 + k * d, opts).energy - eq.energy for k in (1, 2)]
    assert rise[0] > 0 and rise[1] / rise[0] == pytest.approx(4.0, rel=0.02)
    with pytest.raises(ValueError, match="direction"):
        restrained_minimum(problem, x, (), a[:-1], c0, opts)


@pytest.fixture(scope="module")
def neighbours_n30():
    """The tent's double strand at h/g = 1.2, N = 30 (eqopt.solve's answer, discover's state 0) and its shift
    by one link (the shift pass's start, Newton, the equations back-end: discover's state 2)."""
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.2)
    a = eqopt.solve(sc, options=SolveOptions(verify=False))
    pairs = np.array([(c.i, c.j) for c in a.contacts])
    got = shifted_start(sc, a.nodes, a.tension, pairs, contact_blocks(pairs)[0], 1)
    root = _shift_root(sc, *got)
    b = eqopt.solve(sc, options=SolveOptions(method="equations", verify=False),
                    warm_start=root_start(sc, root[0], "shift +1"))
    assert a.stability.verdict == b.stability.verdict == "stable"
    return sc, a, b


def test_neighbouring_family_members_are_separated_by_a_barrier(neighbours_n30):
    # two strict local minima (both claimed stable by the reduced Hessian) joined by a continuous path: the path
    # starts and ends on them (the restrained minimum at either end is the state, to IPOPT's 1e-9 tolerance, the
    # energy to 1e-8) and rises above both in between - by more than that tolerance: the interlock's barrier
    sc, a, b = neighbours_n30
    br = interlock_barrier(a, b)
    assert br.ok, br.message
    assert abs(br.energy[0] - a.energy) < 1e-8 and abs(br.energy[-1] - b.energy) < 1e-8
    assert br.largest_jump < 0.5
    assert br.hold > 1e-6 and br.from_a > br.hold and br.escape_a > 1e-6 and br.escape_b > 1e-6
    assert br.tooth > br.hold   # the climb from the lower member (the samples' largest; the peak is refined)
    states = [NS(index=k, contacts=tuple((c.i, c.j) for c in r.contacts), stable=Stable.STABLE, regime=r.regime,
                 obstacle_nodes=(), energy=r.energy) for k, r in enumerate((a, b))]
    assert neighbours(states) == [(0, 1)]


def test_the_hard_contact_flow_returns_to_an_interlock_held_state(neighbours_n30):
    # the model the claim is made for (rigid links, hard node contact): from the shifted member perturbed by
    # 1e-3 x0 node by node (the coverage study's state check; the beads left this state) the gradient flow
    # settles back on it - its end within PROBE_DISTANCE, the polished state within the duplicate distance
    sc, _a, b = neighbours_n30
    rng = np.random.default_rng(102)
    start = b.nodes + 1e-3 * sc.x0 * rng.normal(size=b.nodes.shape) * np.r_[0, np.ones(29), 0][:, None]
    fl = gradient_flow(sc, start)
    assert fl.state is not None, fl.stopped
    assert state_distance(sc, fl.nodes, b.nodes) < PROBE_DISTANCE
    assert state_distance(sc, fl.state.nodes, b.nodes) <= duplicate_distance(sc)
