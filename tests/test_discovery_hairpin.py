"""Support hairpins: the double strand's fold hanging from a support (eqopt/discovery/hairpins.py; issue 20).

The tent (L/x0 = 1.5, g - h) at N = 40, h/g = 1.45 holds a tight curl at the left support: the first four links
hang from it, fold back and climb beside them past the support, pairs (0, 7), (0, 8), (1, 6), (1, 7), (2, 5),
(2, 6), (3, 5), energy -0.085467, stable.  main's discover reached it only from a random bead run of a bead run
(chance) and lost it when the loop curls of discovery/curls.py changed the round-robin; docs/support_curls.md.
The references here do not come from the Newton source under test: main's (ee6fc59) discover found the state
from a random bead run (its probe: Newton from the creeping beads' shape), energy -0.085467 (six digits as
printed), smallest reduced-Hessian eigenvalue 0.0811; and discover's bead relaxation from the built hairpin ends
on it (measured: from the built depths 3, 4, 5 it ends on the hairpin of that depth, each a stable state).  The
hairpins are N-link states held by the node-to-node interlock (their energy falls with the depth, -0.084287,
-0.085467, -0.087337 for k = 3, 4, 5: a continuous string slides deeper): the default bead model (EA = 1000)
perturbed from it by 1e-3 - 1e-2 x0 slid off it in 12 of 12 runs, so no test asks the beads to stay.
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import Stable, discover
from eqopt.discovery.distance import duplicate_distance, mirror_nodes, state_distance
from eqopt.discovery.hairpins import hairpin_pairs, hairpin_shape, offer_support_hairpins, support_hairpins
from eqopt.discovery.result import Source
from eqopt.discovery.search import _Search
from eqopt.geometry import crossing_link_pairs

#: the hairpin's contact pairs at N = 40 (the state main's bead run found; docs/support_curls.md)
PAIRS_40 = [(0, 7), (0, 8), (1, 6), (1, 7), (2, 5), (2, 6), (3, 5)]
#: the smallest reduced-Hessian eigenvalue of a stable state must exceed this (the hairpin's is 0.081; the
#: eigenvalues of a converged state carry Newton's ~1e-9 residual)
STABLE_MARGIN = 1e-6
#: the hairpin's energy and smallest eigenvalue as main's bead-run route found them (printed to 6 and 4 digits:
#: compared to half a unit of the last digit, far above Newton's ~1e-9)
ENERGY_40, EIGENVALUE_40 = -0.085467, 0.0811
OPTIONS = eqopt.SolveOptions(stability=True, descend=False, verify=False, restart=False)


def _tent(N=40, h=1.45):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)


def _pairs(res):
    return sorted((c.i, c.j) for c in res.contacts)


def test_hairpin_shape_hangs_two_strands_from_the_support():
    """Geometry by construction: the ends on the supports, the strands' links one link long (to 1e-9: straight
    lines and an equilateral tip), the arc's within 1e-3 (chords of a circular arc of N - 2k links turning ~0.06
    rad a link: 1 - 0.06^2 / 24 = 1.5e-4), nodes 2k - 1 and 2k one link or less from the support
    (the second strand passes it), no crossing, the right hairpin the mirror image of the left one on the
    symmetric tent (to round-off), the pairs the strands' staggered node-to-link pattern; bad input named."""
    sc = _tent()
    N, l, k = sc.segments, sc.link_length, 4
    X = hairpin_shape(sc, k, "left")
    assert X.shape == (N + 1, 2)
    assert np.allclose(X[0], 0.0, atol=1e-12) and np.allclose(X[-1], sc.span, atol=1e-12)
    links = np.hypot(*np.diff(X, axis=0).T) / l
    assert np.allclose(links[:2 * k], 1.0, atol=1e-9) and np.allclose(links, 1.0, atol=1e-3)
    assert crossing_link_pairs(X).size == 0
    assert X[k, 1] < -(k - 1) * l                       # the fold hangs k links below the support
    for i, j in hairpin_pairs(N, k, "left"):            # every pair of the pattern within one link
        assert np.hypot(*(X[i] - X[j])) <= 1.0 + 1e-9 * l
    assert sorted(map(tuple, hairpin_pairs(N, k, "left").tolist())) == PAIRS_40
    right = hairpin_shape(sc, k, "right")
    assert state_distance(sc, right, mirror_nodes(sc, X)) < 1e-12
    assert sorted(map(tuple, hairpin_pairs(N, k, "right").tolist())) == sorted((N - j, N - i) for i, j in PAIRS_40)
    # a string 1.2 x0 long: the rest after a 10-link hairpin (0.6 x0) cannot reach across the chord
    assert hairpin_shape(scene_at(eqopt.builtin_scene("tent").replace(length=1.2, segments=40), "h", 1.45),
                         10) is None
    with pytest.raises(ValueError, match="k"):
        hairpin_shape(sc, 20)
    with pytest.raises(ValueError, match="end"):
        hairpin_shape(sc, k, end="middle")


def test_the_hairpin_source_reaches_the_tight_left_support_curl():
    """Fails without discovery/hairpins.py.  The source's Newton root, solved by the equations back-end as
    discover's round 0 does, is the tight curl: its pairs, stable by the reduced Hessian, the energy and
    eigenvalue main's bead-run route found; discover's bead relaxation from the built hairpin ends on the same
    state (within the duplicate distance: it adds nothing)."""
    sc = _tent()
    roots = support_hairpins(sc, both_ends=False)     # depths 3, 4, 5 (DEPTH_STEPS about 0.1 N), both STAGGERS
    assert len(roots) == 6 and all(r is not None for _, r in roots)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.CONTACT_SEED)
    offer_support_hairpins(S)
    S.relax_and_solve(hairpin_shape(sc, 4, "left"), "beads from the built hairpin", deflate=False)
    S.end()
    assert len(S.found) == len(roots), "the beads from the built hairpin reach one of the source's states"
    hit = [f[0] for f in S.found if _pairs(f[0]) == PAIRS_40]
    assert len(hit) == 1
    res = hit[0]
    assert res.status is eqopt.Status.SOLVED and _pairs(res) == PAIRS_40
    assert Stable.of(res) is Stable.STABLE and float(np.min(res.stability.eigenvalues)) > STABLE_MARGIN
    assert abs(res.energy - ENERGY_40) < 5e-7
    assert abs(float(np.min(res.stability.eigenvalues)) - EIGENVALUE_40) < 5e-5


def test_no_hairpin_state_where_the_support_holds_none():
    """At h/g = 1.3 (N = 40) the tent's support holds no hairpin of depth 3 - 5: Newton from the built fold reaches
    a root the equations back-end does not converge from (ITERATION_LIMIT), and the bead model from the built
    hairpins of depth 2 - 5 settles on the loop curl or on a double strand nine links off the support (measured):
    the source offers its start and adds no state.  A string too short for a hairpin (L = 1.05 x0: the rest after a 4-link hairpin, 0.84 x0, does not reach across) gets no start."""
    sc = _tent(40, 1.3)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.CONTACT_SEED)
    offer_support_hairpins(S)
    S.end()
    assert S.records[0].starts == 6 and S.found == []     # depths 3, 4, 5, both staggers
    assert support_hairpins(scene_at(eqopt.builtin_scene("tent").replace(length=1.05, segments=40), "h", 1.45)) == []


#: the stable state the coverage study's bead run 15 rested on at N = 40, h/g = 1.6 and no discover source reached
#: (studies/output/discover_coverage_N40.json: the rest polished by the equations back-end - an independent route,
#: a bead run from a perturbed discovered state): a right-support hairpin of the other stagger, energy printed to
#: 16 digits there (compared to Newton's ~1e-9)
MISSED_PAIRS_40 = [(33, 40), (34, 39), (34, 40), (35, 38), (35, 39), (36, 38)]
MISSED_ENERGY_40 = -0.1185713627393597


def test_the_other_stagger_reaches_the_hairpin_the_coverage_runs_found():
    """Fails with the stagger-0 pairs alone.  At N = 40, h/g = 1.6 (mirror-symmetric: the left end's hairpins stand
    for both) Newton from the built depth-3 fold with the stagger-1 pairs, solved by the equations back-end as the
    source does, is the coverage study's missed state (mirrored to the left end): its pairs, its energy to 1e-8,
    stable by the reduced Hessian; the stagger-0 pairs from the same shapes reach no state at all."""
    sc = _tent(40, 1.6)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.CONTACT_SEED)
    offer_support_hairpins(S)
    S.end()
    left = sorted((40 - j, 40 - i) for i, j in MISSED_PAIRS_40)
    hit = [f[0] for f in S.found if _pairs(f[0]) == left]
    assert len(hit) == 1, [_pairs(f[0]) for f in S.found]
    res = hit[0]
    assert res.status is eqopt.Status.SOLVED and abs(res.energy - MISSED_ENERGY_40) < 1e-8
    assert Stable.of(res) is Stable.STABLE and float(np.min(res.stability.eigenvalues)) > STABLE_MARGIN
    names = dict(support_hairpins(sc, both_ends=False))
    assert all(root is None for name, root in names.items() if "other stagger" not in name)


@pytest.mark.slow
def test_discover_returns_the_tight_left_support_curl():
    """discover at N = 40, h/g = 1.45 (seed 0) returns the hairpin (or its mirror image) from the hairpin source,
    stable, next to the loop curl the landing reaches (its lowest state, tests/test_discovery_support_curl.py)."""
    sc = _tent()
    r = discover(sc, verify=False)
    tol = duplicate_distance(sc)
    ref = hairpin_shape(sc, 4, "left")
    near = [s for s in r.states if state_distance(sc, s.result.nodes, ref, mirror=True) < 0.1 * sc.x0
            and (_pairs(s.result) == PAIRS_40 or _pairs(s.result) == sorted((40 - j, 40 - i) for i, j in PAIRS_40))]
    assert len(near) == 1, [(s.index, s.contacts) for s in r.states]
    s = near[0]
    assert s.stable is Stable.STABLE and s.source is Source.CONTACT_SEED and "hairpin" in s.how
    assert s.smallest_eigenvalue > STABLE_MARGIN
    # no second copy of it within the duplicate distance
    assert sum(state_distance(sc, t.result.nodes, s.result.nodes, mirror=True) <= tol for t in r.states) == 1
