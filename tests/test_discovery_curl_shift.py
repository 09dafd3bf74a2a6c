"""The shift pass at a fold and at a support: slack links carried, the pairs within reach, a block onto a support.

The states the coverage study (studies/discover_coverage.py, N = 30) found that discover missed, tent g - h at
h/g = 1.6, each a bead run from a perturbed state to rest, polished by the equations back-end (an independent
route; docs/discover_coverage.md):

* a curl next to the right support, pairs (22, 29), (23, 27), (23, 28), (24, 26), (24, 27), (25, 27),
  E = -0.10602, stable, smallest reduced-Hessian eigenvalue 0.0630 (the study on main): the 7-pair curl
  discover returns shifted by two links, one pair fewer.  The shift pass reached neither it nor the state
  between because the lumped string's folds hold their tip link slack at zero length, and Newton with that link
  taut has a zero row (singular); and the fold shifted from the double strand onto the curl closes on a tip
  pair the double strand does not hold (Newton on the shifted pairs alone passes a node through the fold);
* (found once that one was) a curl held by the left support, pairs (0, 6), (1, 5), (1, 6), (2, 4), (2, 5),
  E = -0.11253, stable, smallest eigenvalue 0.0883: a discovered curl shifted by one link onto the support, which
  the pass did not shift (a block's free arc to a support had to keep a link).

With every start perturbed by 1e-10 (tests/robustness.sh) the chain stopped short of the first: a collapsed tip
link's two nodes on one point (or ~1e-15 l apart, as Newton leaves them) made the crossing tests of the links on
either side read the perturbation or round-off - a warm start dropped as crossing, a converged state read as
crossing by the contact loop, a shifted start rejected.  The last four tests pin each of those down.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.deflation import deflated_newton
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.discovery.result import Source, Stable, contact_blocks
from eqopt.discovery.search import MAX_SHIFT, _Search
from eqopt.discovery.shifts import expand_by_shifts
from eqopt.discovery.starts import (COLLAPSED_LINK, NEWTON_PROBE_HALVINGS, NEWTON_PROBE_ITER, TIP_LINK, probe_newton,
                                   relaid_collapsed, root_start)
from eqopt.families import candidate_starts
from eqopt.geometry import crossing_link_pairs
from eqopt.options import SolveOptions

OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)
#: the missed state's pairs (the study's polished rest; docs/discover_coverage.md), right end curled
CURL_PAIRS = [(22, 29), (23, 27), (23, 28), (24, 26), (24, 27), (25, 27)]
#: the curl held by the left support (the study's second miss, found once the first was)
SUPPORT_PAIRS = [(0, 6), (1, 5), (1, 6), (2, 4), (2, 5)]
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
    active set: its Newton converges at once (0 iterations on the root, 1 from a 1e-10 perturbed start) and the
    independent check passes."""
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
    # 0 iterations on the root itself; one (quadratic) step when the robustness check perturbs the start by
    # 1e-10 (tests/conftest.py); a start on another active set takes further contact rounds
    assert out.success and out.residuals.ok and out.stats.iterations <= 1 and out.stats.contact_rounds <= 1
    assert state_distance(sc, out.nodes, res.nodes) < 1e-9 and Stable.of(out) is Stable.STABLE


@pytest.fixture(scope="module")
def curl_chain():
    """The shift pass with discover's default cap (``search.MAX_SHIFT`` = None: a chain runs to its end; the cap
    of 8 before stopped it short of both curls below) from the tent's double strand at h/g = 1.6,
    N = 30 - the theory's candidate (the continuum double strand, strands staggered: eqopt.families.candidate_starts)
    solved as discover's FAMILY source does: Newton only, no bead run, so the chain is the same on every machine,
    and under the robustness check's perturbation of every start (tests/test_family_double_strand.py: the
    candidate solves from perturbations of 1e-14 ... 1e-8; the chain's collapsed tip links are laid apart,
    eqopt.discovery.starts.relaid_collapsed, and the contact loop does not read them as crossings,
    eqopt.solvers.contact.crossings).  The independent check is asserted before the chain starts.  Returns the
    scene and the states found."""
    sc = _tent(1.6)
    (cand,) = candidate_starts(sc)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.FAMILY)
    strand = S.solve_from(cand.nodes, cand.tension, cand.name)
    assert strand.success and strand.residuals.ok and len(strand.contacts) == 6
    S.offer(strand, cand.name)
    S.end()
    assert S.found, "the double strand did not solve"
    S.begin(Source.SHIFT)
    expand_by_shifts(S, list(S.found), MAX_SHIFT)
    S.end()
    return sc, [r for r, _s, _h in S.found]


def _find(sc, states, pairs):
    """The state of ``states`` with ``pairs`` or whose mirror image has them (round-off picks the image)."""
    return next((r for r in states if pairs in (_pairs(r), _mirrored(r, sc.segments))), None)


def test_the_shift_chain_from_the_double_strand_reaches_the_curls_at_the_supports(curl_chain):
    """From the double strand the fold walks right a link a step: the 8th step closes the fold's tip pair
    (23, 25) (the 7-pair curl; held because the shifted shape holds it within reach), the 10th reaches the
    missed curl at the right support (its tip link collapsed, carried slack); walking left, the 12th step puts
    the block onto the left support (the second miss).  Before: the chain stopped at the 8th step right and the
    11th left.  Each state: the study's pairs and energy (5 printed digits: 1e-5), the independent check, stable
    with the study's smallest eigenvalue (printed to 3 digits: 1e-4)."""
    sc, states = curl_chain
    assert _find(sc, states, SEVEN_PAIRS) is not None, "the chain did not close the fold's tip pair"
    for pairs, energy, eigenvalue in ((CURL_PAIRS, -0.10602, 0.0630), (SUPPORT_PAIRS, -0.11253, 0.0883)):
        curl = _find(sc, states, pairs)
        assert curl is not None, f"the chain did not reach the curl {pairs}"
        assert curl.success and curl.residuals.ok and min(c.force for c in curl.contacts) >= 0.0
        assert curl.energy == pytest.approx(energy, abs=1e-5)
        assert Stable.of(curl) is Stable.STABLE
        assert float(np.min(np.real(curl.stability.eigenvalues))) == pytest.approx(eigenvalue, abs=1e-4)
    for k, a in enumerate(states):   # every kept state passed the check, and they are distinct
        assert a.success and a.residuals.ok
        for b in states[:k]:
            assert state_distance(sc, a.nodes, b.nodes, mirror=True) > duplicate_distance(sc)


@pytest.mark.slow   # ~10 s under load: a search at N = 30
def test_discover_returns_the_curls_at_the_supports():
    """The coverage study's scene and search (tent h/g = 1.6, N = 30, seed 1, verify off): both curls the study's
    bead runs reached are among discover's states - with the study's energy (1e-5) and stability claim (stable,
    smallest eigenvalue to 1e-4), the independent check passed.  (Their neighbours come from bead runs here, whose
    paths round-off may change; the chain test above is the machine-independent one.  The claim is not checked by
    a bead run from the state: the beads' soft, round contact does not hold the lumped string's node-to-node
    interlock - they leave 22 of this scene's 24 stable states, the study's state check.)"""
    from eqopt.discovery import discover
    sc = _tent(1.6)
    found = discover(sc, verify=False, seed=1)
    for pairs, energy, eigenvalue in ((CURL_PAIRS, -0.10602, 0.0630), (SUPPORT_PAIRS, -0.11253, 0.0883)):
        curl = _find(sc, [s.result for s in found.states], pairs)
        assert curl is not None, f"discover did not return the curl {pairs}"
        s = next(s for s in found.states if s.result is curl)
        assert s.stable is Stable.STABLE and curl.residuals.ok
        assert s.energy == pytest.approx(energy, abs=1e-5)
        assert s.smallest_eigenvalue == pytest.approx(eigenvalue, abs=1e-4)


def test_a_root_newton_reached_before_is_not_solved_again(monkeypatch):
    """The search's Newton (probes, soft-mode starts) solves a root once: reached again (a saddle probed again as
    the creeping beads pass it) it returns the first solve's state (eqopt.discovery.starts.SAME_ROOT).  eqopt.solve's
    double strand (h/g = 1.2, N = 30) from its own shape twice, nothing known: one full solve, the same result."""
    sc = _tent(1.2)
    res = eqopt.solve(sc, options=OPTIONS.replace(descend=True, restart=True))
    S = _Search(sc, OPTIONS, None)
    calls = []
    solve_root = S.solve_root   # the full solve of a root (on its own active set; the shape's pairs as its fallback)
    monkeypatch.setattr(S, "solve_root", lambda *a, **k: calls.append(a) or solve_root(*a, **k))
    first = S.newton(res.nodes, res.tension, "first")
    moved = res.nodes.copy()
    moved[1:-1] += 1e-6 * sc.link_length   # the supports stay
    again = S.newton(moved, res.tension, "again")   # Newton back onto the same root
    assert first is not None and first.success and again is first and len(calls) == 1
    assert state_distance(sc, first.nodes, res.nodes) < 1e-9


def _tip(res):
    """The collapsed slack link of a state (its fold's tip: tension 0, shorter than COLLAPSED_LINK)."""
    length = np.hypot(*np.diff(res.nodes, axis=0).T)
    (j,) = np.flatnonzero((res.tension <= 0.0) & (length < COLLAPSED_LINK * res.scene.link_length))
    return int(j)


def _tip_crossing(X, j, size):
    """``X`` with the tip link j's nodes ``size`` apart the way that makes links j - 1 and j + 1 cross (node j
    towards the far end of link j + 1, node j + 1 towards that of link j - 1): round-off's way half the time."""
    Y = np.array(X, dtype=float)
    point, side = 0.5 * (Y[j] + Y[j + 1]), Y[j - 1] - Y[j + 2]
    half = 0.5 * size * side / np.hypot(*side)
    Y[j], Y[j + 1] = point - half, point + half
    return Y


def test_a_collapsed_tip_is_no_crossing_for_the_contact_loop(curl_chain):
    """The curl at the right support holds its tip link slack at zero length.  Its two nodes 1e-12 l apart the
    crossing way (Newton leaves them ~3e-15 l apart, a few ulps, either way): crossing_link_pairs (any sign
    change) reads the links on either side as crossing, the contact loop's test (eqopt.solvers.contact.crossings)
    does not - it did, and the re-solve from a perturbed root added 30 pairs and failed (6 of 20 runs).  A real
    loop (the tip 1e-6 l long, above COLLAPSED_LINK_RTOL) still counts."""
    from eqopt.solvers.base import DiscreteProblem
    from eqopt.solvers.contact import crossings
    sc, states = curl_chain
    curl = _find(sc, states, CURL_PAIRS)
    j = _tip(curl)
    problem = DiscreteProblem.from_scene(sc)
    l = sc.link_length
    for size, counted in ((1e-12 * l, False), (1e-6 * l, True)):
        X = _tip_crossing(curl.nodes, j, size)
        assert crossing_link_pairs(X).tolist() == [[j - 1, j + 1]]
        assert bool(crossings(problem, X / problem.length_unit).size) is counted


def test_a_collapsed_tip_link_is_laid_apart_in_a_start(curl_chain):
    """The curl's tip link on one point (as root_start laid it): of 200 perturbations of 1e-10 x0 (the
    robustness check's size) about 40 % make links j - 1 and j + 1 cross (measured: 79), and the back-end drops a
    crossing warm start and starts cold (it landed on the arch).  Laid TIP_LINK long, folded to the sides of its
    links (relaid_collapsed, used by root_start and the shifts), none does: the links lie ~1e-6 l apart, far
    above the perturbation; the contact pairs at the tip are kept to TIP_LINK (they open by at most that)."""
    sc, states = curl_chain
    curl = _find(sc, states, CURL_PAIRS)
    j = _tip(curl)
    l = sc.link_length
    point = np.array(curl.nodes, dtype=float)
    point[j] = point[j + 1] = 0.5 * (point[j] + point[j + 1])
    laid = relaid_collapsed(sc, point, curl.tension <= 0.0)
    assert np.hypot(*(laid[j + 1] - laid[j])) == pytest.approx(TIP_LINK * l, rel=1e-6)
    assert np.max(np.abs(laid - point)) <= TIP_LINK * l
    rng = np.random.default_rng(0)
    moves = [1e-10 * rng.standard_normal(point[1:-1].shape) for _ in range(200)]

    def crossed(X):
        return sum(bool(crossing_link_pairs(np.vstack([X[:1], X[1:-1] + m, X[-1:]])).size) for m in moves)
    assert crossed(point) > 20           # the knife edge the start sat on
    assert crossed(laid) == 0


def test_the_back_end_re_solves_the_curl_from_its_perturbed_root(curl_chain):
    """The curl's Newton root (slack tip link carried) handed to the equations back-end by root_start, its nodes
    perturbed by 1e-10 x0 (20 draws): each solve returns the curl (reference: the state itself, to Newton's 1e-9
    residual) in one contact round.  Before, 8 of 20 warm starts crossed at the tip (dropped: a cold solve
    landed on the arch) and 6 of 20 of the rest read the converged tip as crossing (30 pairs added: failed)."""
    sc, states = curl_chain
    curl = _find(sc, states, CURL_PAIRS)
    got = probe_newton(sc, curl.nodes, curl.tension, pairs=np.array(_pairs(curl)), taut=curl.tension > 0.0)
    assert got is not None
    start = root_start(sc, got[0], "the curl's root")
    rng = np.random.default_rng(1)
    for _ in range(20):
        X = np.array(start.nodes, dtype=float)
        X[1:-1] += 1e-10 * rng.standard_normal(X[1:-1].shape)
        out = eqopt.solve(sc, options=OPTIONS.replace(method="equations"), warm_start=replace(start, nodes=X))
        assert out.success and out.residuals.ok and out.stats.contact_rounds <= 1, out.message
        assert state_distance(sc, out.nodes, curl.nodes) < 1e-9


def test_a_shift_starts_from_a_state_whose_tip_reads_as_crossing(curl_chain):
    """The 7-pair curl (tip link collapsed and slack) with its tip's nodes 1e-12 l apart the crossing way (how a
    perturbed solve may leave it): its shift by +1 is a start (no crossing; the tip laid TIP_LINK long first) and
    Newton reaches the next state of the chain from it.  Before, shifted_start's crossing test rejected it: the
    chain stopped at the 8th step under the robustness check."""
    from eqopt.discovery.shifts import _shift_root, shifted_start
    sc, states = curl_chain
    seven = _find(sc, states, SEVEN_PAIRS)
    j = _tip(seven)
    X = _tip_crossing(seven.nodes, j, 1e-12 * sc.link_length)
    assert crossing_link_pairs(X).size
    P = np.array(_pairs(seven))
    (block,) = contact_blocks(P)
    toward_curl = 1 if _pairs(seven) == SEVEN_PAIRS else -1   # (or its mirror image's chain: the other way)
    got = shifted_start(sc, X, seven.tension, P, block, toward_curl)
    assert got is not None and not crossing_link_pairs(got[0]).size
    assert _shift_root(sc, *got) is not None


def test_a_shift_chain_stops_when_the_time_budget_is_spent():
    """An uncapped chain is O(N) solves: the pass checks the search's budget before every step after the first.
    The N = 30 double strand of curl_chain's setup, its pass with a clock that runs out after the first check:
    each direction takes its first step and no more (the full pass walks 10 and 12 steps, curl_chain)."""
    sc = _tent(1.6)
    (cand,) = candidate_starts(sc)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.FAMILY)
    S.offer(S.solve_from(cand.nodes, cand.tension, cand.name), cand.name)
    S.end()
    calls = []
    S.out_of_time = lambda: bool(calls.append(1) or len(calls) > 1)
    S.begin(Source.SHIFT)
    expand_by_shifts(S, list(S.found), MAX_SHIFT)
    S.end()
    assert S.records[-1].starts <= 2     # one step in each direction (a mirror-image direction is skipped)
