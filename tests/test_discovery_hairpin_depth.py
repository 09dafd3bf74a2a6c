"""The string's claim for a support hairpin's depth family (eqopt/discovery/folds.py, result.py; issue 20).

A support hairpin of depth k (pairs hairpin_pairs(N, k), block [0, 2k]) is held at each depth by the lumped
string's node-to-link interlock; its depth neighbours (the fold node a link along, two pairs more) are not a
shift (result._one_link_apart), so discover used to call each one "stable" for the string too.  Measured
(studies/hairpin_depths.py, studies/output/hairpin_depths.json; docs/discovery.md, "The depth family"): at the
tent h/g 1.45, N = 40, 60, 100 and h/g 1.6, N = 50 the energy along depth has no interior minimum, so no member
is a state of the string: DiscoveryResult.string_stable says SLIDING for all of them.
"""

from __future__ import annotations

from types import SimpleNamespace as NS

import numpy as np

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import duplicate_distance
from eqopt.discovery.folds import depth_step, fold_node, hairpin_blocks
from eqopt.discovery.hairpins import hairpin_pairs, offer_support_hairpins
from eqopt.discovery.report import report_states
from eqopt.discovery.result import DiscoveryResult, Source, Stable
from eqopt.discovery.search import _Search

OPTIONS = eqopt.SolveOptions(stability=True, descend=False, verify=False, restart=False)


def _stub(index, pairs, energy, stable=Stable.STABLE):
    return NS(index=index, contacts=tuple(map(tuple, np.asarray(pairs).tolist())), energy=energy, stable=stable,
              obstacle_nodes=(), regime=eqopt.Regime.SELF_CONTACT, label=lambda: "stub", how="stub",
              result=NS(sag=0.0, rise=0.0), smallest_eigenvalue=0.1, source=NS(value="contact_seed"),
              as_dict=lambda: {"index": index})


def _result(states, N):
    scene = NS(name="t", length_ratio=1.5, load=NS(describe=lambda: "g"), segments=N)
    return DiscoveryResult(scene=scene, states=tuple(states), searched=(), seconds=0.0, exhausted=True, reason="",
                           duplicate_distance=0.0)


#: the released fold past the deepest hairpin at N = 40 (measured, studies/output/hairpin_depths.json): node 0
#: off the second strand, the fold at node 6
RELEASED_40 = [(1, 10), (2, 9), (2, 10), (3, 8), (3, 9), (4, 7), (4, 8), (5, 7)]


def test_a_depth_step_is_the_fold_node_one_link_along_at_one_support():
    # by definition (folds.depth_step): the hairpin's own pairs at successive depths, at either support
    N = 40
    for k in (3, 4, 5):
        assert depth_step(hairpin_pairs(N, k), hairpin_pairs(N, k + 1), N) == 1
        assert depth_step(hairpin_pairs(N, k + 1), hairpin_pairs(N, k), N) == -1
        assert depth_step(hairpin_pairs(N, k, "right"), hairpin_pairs(N, k + 1, "right"), N) == 1
        assert fold_node(hairpin_pairs(N, k), (0, 2 * k)) == k
    assert depth_step(hairpin_pairs(N, 3), hairpin_pairs(N, 5), N) == 0             # two links: not a step
    assert depth_step(hairpin_pairs(N, 4), hairpin_pairs(N, 4, "right"), N) == 0    # the other support
    # the support releasing the fold (block [1, 10], fold node 6) is a step from depth 5, though it looks
    # like a shift of block [0, 9] by a link
    assert hairpin_blocks(RELEASED_40, N) == [("left", 6)]
    assert depth_step(hairpin_pairs(N, 5), RELEASED_40, N) == 1
    # a double strand mid-span moved by a link, and a loop curl at the support, are no depth steps
    assert depth_step([(20, 26), (21, 25), (22, 24)], [(20, 28), (21, 27), (22, 26), (23, 25)], N) == 0
    assert depth_step([(29, 40), (30, 40)], [(28, 40), (29, 40)], N) == 0
    assert hairpin_blocks([(29, 40), (30, 40)], N) == [None]


def test_the_strings_claim_of_a_depth_family_is_sliding_unless_an_interior_minimum():
    # hand-made states at the hairpin's pairs (the claim derives from the family, so its reference is the rule):
    # the measured N = 40 energies (falling with depth, no interior minimum): every member sliding, the N-link
    # claim kept, a state elsewhere (a mid-span double strand) and an unstable depth untouched
    N = 40
    states = [_stub(0, hairpin_pairs(N, 5), -0.087337), _stub(1, hairpin_pairs(N, 4), -0.085467),
              _stub(2, hairpin_pairs(N, 3), -0.084287), _stub(3, [(20, 26), (21, 25), (22, 24)], -0.09),
              _stub(4, hairpin_pairs(N, 6), -0.08, Stable.UNSTABLE)]
    res = _result(states, N)
    assert res.shift_families == ((0, 1, 2),) and res.depth_families == ((0, 1, 2),)
    assert [res.string_stable(k) for k in range(5)] == [Stable.SLIDING] * 3 + [Stable.STABLE, Stable.UNSTABLE]
    assert [s.stable for s in res.states[:3]] == [Stable.STABLE] * 3
    assert res.interlock_held == frozenset({0, 1, 2})
    assert "depth family" in res.stability_note(0) and res.stability_note(3) == ""
    assert "support hairpin at successive depths" in res.summary()
    # an interior minimum (depth 4 below both neighbours) is the string's candidate, its neighbours slide
    res = _result([_stub(0, hairpin_pairs(N, 4), -0.0870), _stub(1, hairpin_pairs(N, 3), -0.0860),
                   _stub(2, hairpin_pairs(N, 5), -0.0865)], N)
    assert [res.string_stable(k) for k in range(3)] == [Stable.STABLE, Stable.SLIDING, Stable.SLIDING]
    # a minimum at the family's end (the N = 50, h/g 1.6 pattern: the energy rises with depth) slides too
    res = _result([_stub(0, hairpin_pairs(N, 4), -0.1177), _stub(1, hairpin_pairs(N, 5), -0.1148)], N)
    assert [res.string_stable(k) for k in range(2)] == [Stable.SLIDING] * 2
    # the released fold's shifts lead away from the support to a double strand of lower energy (discover at
    # N = 60, h/g 1.45: the hairpins the family's highest energies): that least member keeps the shift family's
    # claim, the hairpins and the other positions slide
    shifted = [[(i + d, j + d) for i, j in RELEASED_40] for d in (1, 2)]
    res = _result([_stub(0, hairpin_pairs(N, 4), -0.0855), _stub(1, hairpin_pairs(N, 5), -0.0873),
                   _stub(2, RELEASED_40, -0.0891), _stub(3, shifted[0], -0.0900), _stub(4, shifted[1], -0.0910)], N)
    assert res.depth_families == ((4, 3, 2, 1, 0),)
    assert [res.string_stable(k) for k in range(5)] == [Stable.SLIDING] * 4 + [Stable.STABLE]
    # without the segment count (shift_families(states)) no depth step is made: the old grouping
    from eqopt.discovery.result import shift_families
    assert shift_families([_stub(0, hairpin_pairs(N, 3), -0.1), _stub(1, hairpin_pairs(N, 4), -0.2)]) == ()


def test_the_hairpin_source_returns_the_depth_family_and_it_slides():
    """Fails before the depth family: the source solves depths 3, 4, 5 at N = 40, h/g 1.45 (DEPTH_STEPS), each in
    both STAGGERS, and the result groups all six in one family, each stable as 40 links (smallest
    reduced-Hessian eigenvalue > 0) and sliding for the string.  The energies fall with depth, the other stagger
    half a step deeper (measured, studies/output/hairpin_depths.json for stagger 0: -0.084287, -0.085467,
    -0.087337; stagger 1 between them: -0.084686, -0.086454, -0.088307); asserted only in sign, with a margin
    of 1e-4 far above Newton's ~1e-9 and below the smallest step, 4.0e-4."""
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=40), "h", 1.45)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.CONTACT_SEED)
    offer_support_hairpins(S)
    S.end()
    states = report_states(sc, S.found, OPTIONS, duplicate_distance(sc), False, False)
    res = DiscoveryResult(scene=sc, states=states, searched=tuple(S.records), seconds=0.0, exhausted=True,
                          reason="", duplicate_distance=duplicate_distance(sc))
    assert len(states) == 6 and res.depth_families == (tuple(range(6)),)
    depth = {s.index: hairpin_blocks(s.contacts, 40)[0][1] for s in states}
    stagger = {s.index: int("the other stagger" in s.how) for s in states}   # the start's name (hairpins.py)
    assert sorted((depth[k], stagger[k]) for k in depth) == [(3, 0), (3, 1), (4, 0), (4, 1), (5, 0), (5, 1)]
    by_depth = sorted(states, key=lambda s: (depth[s.index], stagger[s.index]))
    assert all(a.energy - b.energy > 1e-4 for a, b in zip(by_depth, by_depth[1:]))
    assert all(s.stable is Stable.STABLE and s.smallest_eigenvalue > 1e-6 for s in states)
    assert [res.string_stable(s.index) for s in states] == [Stable.SLIDING] * 6
    assert all(d["string_stable"] == "sliding" and d["interlock_held"] for d in res.as_dict()["states"])


def test_depth_candidates_need_an_energy():
    # under a live load (no energy) every member slides, as in a shift family
    N = 40
    res = _result([_stub(0, hairpin_pairs(N, 4), None), _stub(1, hairpin_pairs(N, 3), None),
                   _stub(2, hairpin_pairs(N, 5), None)], N)
    assert [res.string_stable(k) for k in range(3)] == [Stable.SLIDING] * 3
