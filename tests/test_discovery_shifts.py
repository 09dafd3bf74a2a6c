"""eqopt.discovery.shifts: a known contact state's contact block shifted by whole links (discover's SHIFT source).

References: the geometry of a shifted start (node count, fixed supports, link lengths, re-indexed pairs) is
checked against its definition; the equilibrium one shift of the tent's double strand reaches (tent g - h,
h/g = 1.2, N = 30) is the stable state the coverage study's bead runs reached by an independent route (beads
to rest, then polished: docs/discover_coverage.md, "states discover missed": E = -0.12533, pairs (13, 18),
(14, 17), (14, 18), (15, 17)) and that discover did not return before this source.
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.discovery.result import Source, Stable
from eqopt.discovery.shifts import contact_blocks, expand_by_shifts, relaid_arc, shifted_start
from eqopt.discovery.starts import pairs_start, probe_newton
from eqopt.geometry import crossing_link_pairs
from eqopt.options import SolveOptions

OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)


def test_contact_blocks_merge_overlapping_pair_ranges():
    # a double strand (12-17 nested pairs) and a curl held by the support (0-4): two blocks, sorted
    pairs = [(13, 16), (12, 17), (0, 3), (4, 0), (14, 16)]
    assert contact_blocks(pairs) == [(0, 4), (12, 17)]
    # ranges that overlap only partly are one block; disjoint ones stay apart
    assert contact_blocks([(2, 6), (5, 9), (11, 13)]) == [(2, 9), (11, 13)]
    assert contact_blocks(np.zeros((0, 2), dtype=int)) == []


@pytest.mark.parametrize("links", [3, 4])   # the source's case: an arc one link longer (or as long)
def test_a_relaid_arc_has_the_new_number_of_links_and_joins_the_same_ends(links):
    l = 0.3
    straight = np.array([[0.0, 0.0], [0.45, 0.0], [0.9, 0.0]])          # chord 0.9 = 3 l: a taut arc
    arc = relaid_arc(straight, links, l)
    assert arc.shape == (links + 1, 2)
    assert np.allclose(arc[0], straight[0], atol=1e-15) and np.allclose(arc[-1], straight[-1], atol=1e-15)
    chords = np.hypot(*np.diff(arc, axis=0).T)
    # evenly spaced along a curve of length links * l (to the bisection's 1e-10): each chord is at most a link,
    # and short of it only by the curve's bending over one link (measured 0.3 % for one link more; an arc
    # lengthened by many links bends tightly, and a chord over its peak is much shorter)
    assert np.all(chords <= l * (1 + 1e-9)) and np.all(chords >= 0.97 * l), chords / l
    if links > 3:   # lengthened: a straight arc gets its bulge below the chord (the gravity side)
        assert np.all(arc[1:-1, 1] < 0.0)


def test_no_arc_joins_ends_farther_apart_than_its_links():
    assert relaid_arc(np.array([[0.0, 0.0], [1.0, 0.0]]), 3, 0.3) is None   # 3 links reach 0.9 < 1.0
    assert relaid_arc(np.array([[0.0, 0.0], [0.2, 0.0]]), 0, 0.3) is None


@pytest.fixture(scope="module")
def tent_double_strand():
    """The tent's double strand at h/g = 1.2, N = 30: eqopt.solve's answer (descent on), 4 contact pairs."""
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.2)
    res = eqopt.solve(sc, options=OPTIONS.replace(descend=True, restart=True))
    assert res.success and len(res.contacts) >= 2
    return sc, res


def _pairs(res):
    return np.array([(c.i, c.j) for c in res.contacts], dtype=int)


def _image(res):
    """(+1 or -1, a map of pairs to the reference image): the solve's double strand is asymmetric and round-off
    picks which of its two mirror images a solve returns; the references below are of the image whose pairs lie
    left of the middle on average, so a shift of the other image is mirrored (direction and pairs)."""
    N = res.scene.segments
    flip = float(np.mean(_pairs(res))) > N / 2
    return (-1 if flip else 1), (lambda ps: sorted((N - j, N - i) if flip else (i, j) for i, j in ps))


def test_a_shifted_start_keeps_the_string_and_re_indexes_the_block(tent_double_strand):
    sc, res = tent_double_strand
    P = _pairs(res)
    (block,) = contact_blocks(P)
    for shift in (1, -1, 2):
        Y, T, Pn = shifted_start(sc, res.nodes, res.tension, P, block, shift)
        assert Y.shape == res.nodes.shape and T.shape == res.tension.shape
        assert np.array_equal(Y[0], res.nodes[0]) and np.array_equal(Y[-1], res.nodes[-1])   # the supports
        assert sorted(map(tuple, Pn.tolist())) == sorted((i + shift, j + shift) for i, j in P.tolist())
        # inextensible: no link longer than l (the re-laid arcs' chords a little shorter, Newton pulls them taut)
        assert np.max(np.hypot(*np.diff(Y, axis=0).T)) <= sc.link_length * (1 + 1e-9)
        assert crossing_link_pairs(Y).size == 0
        # the block moved rigidly: its pairs keep their distances
        d_old = [np.hypot(*(res.nodes[i] - res.nodes[j])) for i, j in P]
        d_new = [np.hypot(*(Y[i] - Y[j])) for i, j in Pn]
        assert np.allclose(d_old, d_new, rtol=0, atol=1e-12)
    # a block cannot be shifted past a support; shifted onto it, its end node is the support's
    assert shifted_start(sc, res.nodes, res.tension, P, block, -block[0] - 1) is None
    onto = shifted_start(sc, res.nodes, res.tension, P, block, -block[0])
    assert onto is not None and np.array_equal(onto[0][0], res.nodes[0]) and int(np.min(onto[2])) == 0


def test_one_shift_of_the_double_strand_reaches_the_state_the_bead_runs_found(tent_double_strand):
    sc, res = tent_double_strand
    P = _pairs(res)
    sign, image = _image(res)
    Y, T, Pn = shifted_start(sc, res.nodes, res.tension, P, contact_blocks(P)[0], sign)
    root = probe_newton(sc, Y, T, pairs=Pn)
    assert root is not None
    d, pairs = root
    out = eqopt.solve(sc, options=OPTIONS.replace(method="equations"),
                      warm_start=pairs_start(sc, d.nodes, d.tension, "shifted", pairs))
    # the independent check and the reduced-Hessian stability (contact forces >= 0)
    assert out.success and out.residuals.ok and Stable.of(out) is Stable.STABLE
    assert min(c.force for c in out.contacts) >= 0.0
    # the bead runs' state: pairs and energy (the study's value to 5 digits; two solves of one root agree to
    # 1e-8, the energy's last printed digit is 1e-5)
    assert image((c.i, c.j) for c in out.contacts) == [(13, 18), (14, 17), (14, 18), (15, 17)]
    assert out.energy == pytest.approx(-0.12533, abs=1e-5)
    assert state_distance(sc, out.nodes, res.nodes, mirror=True) > duplicate_distance(sc)   # another state


class _Recorder:
    """The part of discover's search the source talks to (search._Search: known, offer, solve_from ...)."""

    def __init__(self, sc, found):
        from eqopt.discovery.search import _Search
        self.s = _Search(sc, OPTIONS, None)
        self.s.found = [(r, Source.SOLVE, f"state {k}") for k, r in enumerate(found)]
        self.s.begin(Source.SHIFT)

    def close(self):
        self.s.end()
        return self.s.records[-1]


def test_the_source_keeps_new_checked_states_and_stops_on_a_repeat(tent_double_strand):
    sc, res = tent_double_strand
    rec = _Recorder(sc, [res])
    expand_by_shifts(rec.s, list(rec.s.found), 8)
    r = rec.close()
    found = [f[0] for f in rec.s.found]
    assert r.source is Source.SHIFT and r.new == len(found) - 1 >= 1 and r.starts >= r.solved >= r.new
    for k, a in enumerate(found):   # every kept state passed the check, and they are distinct
        assert a.success and a.residuals.ok and a.stability is not None
        for b in found[:k]:
            assert state_distance(sc, a.nodes, b.nodes, mirror=True) > duplicate_distance(sc)
    sign, image = _image(res)
    plus_one = next(f for f in found if image((c.i, c.j) for c in f.contacts) == [(13, 18), (14, 17), (14, 18),
                                                                                  (15, 17)])
    # with the +1 state already known, the +1 direction from the double strand repeats it at once and stops
    # (one start, solved, nothing new); the -1 direction is unaffected
    rec = _Recorder(sc, [res, plus_one])
    from eqopt.discovery.shifts import _follow
    _follow(rec.s, res, contact_blocks(_pairs(res))[0], sign, 8, "+1")
    r = rec.close()
    assert (r.starts, r.solved, r.new) == (1, 1, 0)


def test_under_a_live_load_a_state_with_positive_stiffness_spectrum_is_followed():
    """The pass shifts stable states; under a live load (wind, pressure) the stability claim comes from the
    undamped linearisation (a flutter pair reads unstable) while the damped beads settle on such a state, so
    there a state whose stiffness spectrum has positive real parts is followed too - and under a dead load
    (gravity, h) the claim alone decides (stubs: the rule reads only the claim, the spectrum, the load kind)."""
    from types import SimpleNamespace as NS
    from eqopt.discovery.shifts import _followed

    def state(verdict, eig, conservative):
        return NS(stability=NS(verdict=verdict, eigenvalues=np.asarray(eig, dtype=complex)),
                  scene=NS(load=NS(is_conservative=conservative)))

    assert _followed(state("stable", [0.1, 0.3], True))
    assert not _followed(state("unstable", [-0.2, 0.3], True))
    assert not _followed(state("unstable", [0.1 + 0.2j, 0.1 - 0.2j], True))   # the claim decides a dead load
    assert _followed(state("unstable", [0.08 + 0.3j, 0.08 - 0.3j, 0.5], False))
    assert not _followed(state("unstable", [-0.01, 0.5], False))
    assert not _followed(NS(stability=None, scene=NS(load=NS(is_conservative=False))))


def test_shift_families_group_successive_positions_of_one_stable_pattern():
    # hand-made states (the grouping is combinatorial, so its reference is its definition): a double strand at
    # three successive whole-link positions (a block's ends moving one node, the pair count within one), a saddle
    # of the same span (not grouped: it is a separate equilibrium, the barrier between positions), a state with a
    # second block, and one moved by two links from the nearest member (not a neighbour)
    from types import SimpleNamespace
    from eqopt.discovery.result import shift_families

    def st(index, pairs, energy, stable=Stable.STABLE):
        return SimpleNamespace(index=index, contacts=tuple(pairs), energy=energy, stable=stable,
                               obstacle_nodes=(), regime=eqopt.Regime.SELF_CONTACT)
    states = [st(0, [(21, 29), (22, 28)], -0.1274),
              st(1, [(22, 30), (23, 29)], -0.1272),
              st(2, [(22, 31), (23, 30), (24, 29)], -0.1266),
              st(3, [(21, 29)], -0.1270, Stable.UNSTABLE),
              st(4, [(21, 29), (2, 6)], -0.1260),
              st(5, [(27, 35), (28, 34)], -0.1200)]
    assert shift_families(states) == ((0, 1, 2),)
    # on a mirror-symmetric scene discover reports either image of a state (round-off picks): state 2 as its mirror
    # image at N = 50 (node i -> 50 - i) is a neighbour only when the images are compared (measured: tent h/g
    # 1.2, N = 30, two double strands one link apart only mirrored, the string's claim of one read "stable")
    image = st(2, [(50 - j, 50 - i) for i, j in [(22, 31), (23, 30), (24, 29)]], -0.1266)
    grouped = [states[0], states[1], image, states[3]]
    assert shift_families(grouped, 50) == ((0, 1),)
    assert shift_families(grouped, 50, mirror=True) == ((0, 1, 2),)
    # under a live load there is no energy: by index
    for s in states:
        s.energy = None
    assert shift_families(states) == ((0, 1, 2),)


def test_interlock_held_states_carry_the_stability_note():
    # issue 20: the coverage study's beads left 29 of 31 stable shift-family members (tent h/g = 1.2, 1.6, N = 30;
    # docs/discover_coverage.md), so each member's claim says it rests on the hard node contact (in the note, the
    # summary and as_dict).  Hand-made states as above (the label is derived from the family grouping, so the
    # reference is that definition): a family of three positions, a saddle and a state with two blocks (no note)
    from types import SimpleNamespace as NS
    from eqopt.discovery.result import INTERLOCK_NOTE, DiscoveryResult

    def st(index, pairs, energy, stable=Stable.STABLE):
        return NS(index=index, contacts=tuple(pairs), energy=energy, stable=stable, obstacle_nodes=(),
                  regime=eqopt.Regime.SELF_CONTACT, as_dict=lambda: {"index": index}, label=lambda: "stub",
                  result=NS(sag=0.0, rise=0.0), smallest_eigenvalue=0.1, source=NS(value="shift"), how="stub")
    states = (st(0, [(21, 29), (22, 28)], -0.1274), st(1, [(22, 30), (23, 29)], -0.1272),
              st(2, [(22, 31), (23, 30), (24, 29)], -0.1266), st(3, [(21, 29)], -0.1270, Stable.UNSTABLE),
              st(4, [(21, 29), (2, 6)], -0.1260))
    scene = NS(name="t", length_ratio=1.5, load=NS(describe=lambda: "g"), segments=30)
    res = DiscoveryResult(scene=scene, states=states, searched=(), seconds=0.0, exhausted=True, reason="",
                          duplicate_distance=0.0)
    assert res.interlock_held == {0, 1, 2}
    for k in (0, 1, 2):
        assert res.stability_note(k).startswith(INTERLOCK_NOTE)
        assert "shift family [0, 1, 2], lowest energy [0]" in res.stability_note(k)
    assert res.stability_note(3) == res.stability_note(4) == ""
    d = res.as_dict()["states"]
    assert [s["interlock_held"] for s in d] == [True, True, True, False, False]
    assert d[1]["stability_note"] == res.stability_note(1) and d[4]["stability_note"] == ""
    lines = res.summary().splitlines()
    assert [INTERLOCK_NOTE in next(ln for ln in lines if ln.startswith(f"  [{k}]")) for k in range(5)] == \
        [True, True, True, False, False]
