"""The shift pass's Newton at a fold: slack links carried, the shifted shape's pairs within reach held (issue 20).

The one state the coverage study (studies/discover_coverage.py, N = 30) found that discover missed: tent g - h at
h/g = 1.6, a curl next to the right support, pairs (22, 29), (23, 27), (23, 28), (24, 26), (24, 27), (25, 27),
E = -0.10602, stable, smallest reduced-Hessian eigenvalue 0.0630 (a bead run from a perturbed double strand to
rest, polished by the equations back-end: an independent route; docs/discover_coverage.md).  It is the
7-pair curl discover returns shifted by two links, one pair fewer: the shift pass reached neither the curl's
neighbour nor it because the lumped string's folds hold their tip link slack at zero length, and Newton with
that link taut has a zero row (singular); and the fold shifted from the double strand onto the curl closes on a
tip pair the double strand does not hold (Newton on the shifted pairs alone passes a node through the fold).
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.deflation import deflated_newton
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.discovery.result import Source, Stable
from eqopt.discovery.search import _Search
from eqopt.discovery.shifts import expand_by_shifts
from eqopt.discovery.starts import NEWTON_PROBE_HALVINGS, NEWTON_PROBE_ITER, probe_newton, root_start
from eqopt.families import candidate_starts
from eqopt.options import SolveOptions

OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)
#: the missed state's pairs (the study's polished rest; docs/discover_coverage.md), right end curled
CURL_PAIRS = [(22, 29), (23, 27), (23, 28), (24, 26), (24, 27), (25, 27)]
#: the 7-pair curl discover's bead runs return (two links left of it), the chain's step onto the support's curl
SEVEN_PAIRS = [(20, 26), (20, 27), (21, 25), (21, 26), (22, 24), (22, 25), (23, 25)]


def _pairs(res):
    return sorted((c.i, c.j) for c in res.contacts)


def _mirrored(res, N):
    return sorted((N - j, N - i) for i, j in _pairs(res))


def _tent(ratio):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", ratio)


def test_newton_carries_a_collapsed_slack_link_and_the_back_end_starts_on_the_root():
    """eqopt.solve's double strand (h/g = 1.2, N = 30) holds its tip link slack (tension 0, 0.4 l); with that
    link collapsed to a point (its far node on its near one) Newton with every link taut meets a zero row (the
    link's gradient vanishes: a singular matrix), while Newton with the slack link carried returns to the state
    (reference: the state itself, to Newton's 1e-9 residual: ~1e-12 x0).  root_start hands the back-end the root's
    active set: its Newton converges at once (0 iterations) on the root and the independent check passes."""
    sc = _tent(1.2)
    res = eqopt.solve(sc, options=OPTIONS.replace(descend=True, restart=True))
    slack = np.flatnonzero(res.tension <= 0.0)
    assert res.success and len(res.contacts) >= 2 and slack.size == 1
    j = int(slack[0])
    X = res.nodes.copy()
    X[j + 1] = X[j]
    P = np.array(_pairs(res))
    taut = deflated_newton(sc, X, res.tension, P, [], max_iter=NEWTON_PROBE_ITER, max_halvings=NEWTON_PROBE_HALVINGS)
    assert not taut.converged and "singular" in taut.message
    assert probe_newton(sc, X, res.tension, pairs=P) is None
    got = probe_newton(sc, X, res.tension, pairs=P, taut=res.tension > 0.0)
    assert got is not None and not got[0].taut[j]
    assert state_distance(sc, got[0].nodes, res.nodes) < 1e-9
    out = eqopt.solve(sc, options=OPTIONS.replace(method="equations"), warm_start=root_start(sc, got[0], "root"))
    assert out.success and out.residuals.ok and out.stats.iterations == 0
    assert state_distance(sc, out.nodes, res.nodes) < 1e-9 and Stable.of(out) is Stable.STABLE


@pytest.fixture(scope="module")
def curl_chain():
    """The shift pass (12 steps a direction) from the tent's downward-V double strand at h/g = 1.6, N = 30 (the
    theory's candidate solved by the equations back-end, as discover's FAMILY source): Newton only, no bead run,
    so the chain is the same on every machine.  Returns the scene and the states found."""
    sc = _tent(1.6)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.FAMILY)
    for c in candidate_starts(sc):
        S.offer(S.solve_from(c.nodes, c.tension, c.name), c.name)
    S.end()
    assert S.found, "the downward V did not solve"
    S.begin(Source.SHIFT)
    expand_by_shifts(S, list(S.found), 12)
    S.end()
    return sc, [r for r, _s, _h in S.found]


def _find(sc, states, pairs):
    """The state of ``states`` with ``pairs`` or whose mirror image has them (round-off picks the image)."""
    return next((r for r in states if pairs in (_pairs(r), _mirrored(r, sc.segments))), None)


def test_the_shift_chain_from_the_double_strand_reaches_the_curl_at_the_support(curl_chain):
    """From the double strand the fold walks right a link a step: the 8th step closes the fold's tip pair
    (23, 25) (the 7-pair curl; held because the shifted shape holds it within reach), the 10th reaches the
    missed curl at the support (its tip link collapsed, carried slack).  Before: the chain stopped at the 8th step
    and discover returned the curl at the support from no source.  The state: the study's pairs and energy
    (5 printed digits: 1e-5), the independent check, stable with the study's smallest eigenvalue (printed to 3
    digits: 1e-4)."""
    sc, states = curl_chain
    seven = _find(sc, states, SEVEN_PAIRS)
    assert seven is not None, "the chain did not close the fold's tip pair (the 7-pair curl)"
    curl = _find(sc, states, CURL_PAIRS)
    assert curl is not None, "the chain did not reach the curl at the support"
    assert curl.success and curl.residuals.ok and min(c.force for c in curl.contacts) >= 0.0
    assert curl.energy == pytest.approx(-0.10602, abs=1e-5)
    assert Stable.of(curl) is Stable.STABLE
    assert float(np.min(np.real(curl.stability.eigenvalues))) == pytest.approx(0.0630, abs=1e-4)
    for k, a in enumerate(states):   # every kept state passed the check, and they are distinct
        assert a.success and a.residuals.ok
        for b in states[:k]:
            assert state_distance(sc, a.nodes, b.nodes, mirror=True) > duplicate_distance(sc)


@pytest.mark.slow   # ~10 s under load: a search at N = 30
def test_discover_returns_the_curl_at_the_support():
    """The coverage study's scene and search (tent h/g = 1.6, N = 30, seed 1, verify off): the curl the study's
    bead run reached (run 20, polished) is among discover's states - the acceptance's one miss - with the study's
    energy (1e-5) and stability claim (stable, smallest eigenvalue to 1e-4), the independent check passed.  (Its
    7-pair neighbour comes from a bead run here, whose path round-off may change; the chain test above is the
    machine-independent one.  The claim is not checked by a bead run from the state: the bead springs cannot hold
    the fold's collapsed tip link and push the two beads apart, and the beads leave 19 of the 21 stable contact
    states of this scene that way - the study's state check, studies/output/discover_coverage.json.)"""
    from eqopt.discovery import discover
    sc = _tent(1.6)
    found = discover(sc, verify=False, seed=1)
    curl = _find(sc, [s.result for s in found.states], CURL_PAIRS)
    assert curl is not None, "discover did not return the curl at the support"
    s = next(s for s in found.states if s.result is curl)
    assert s.stable is Stable.STABLE and curl.residuals.ok
    assert s.energy == pytest.approx(-0.10602, abs=1e-5) and s.smallest_eigenvalue == pytest.approx(0.0630, abs=1e-4)
