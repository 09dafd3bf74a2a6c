"""Self-contact of gravity against pressure (paper section "Hydrostatic pressure combined with gravity").

For L/x0 = 1.5 the smooth solution ends at the downward wedge h/g = x0/L = 2/3
(Corollary 3: no smooth solution for x0/L < h/g < 1).  Above it the paper
predicts a physical kink stabilised by self-contact, then vertical segments in
self-contact joined to smooth segments; what eqopt finds (N = 100, string
thickness = one link, see docs/nlp.md):

* h/g = 0.7 .. 0.85: a fold at midspan held by the (i-1, i+1) contact that
  limits the turning angle of the thick string (a physical kink);
* h/g >= 0.9: a vertical double strand hanging at midspan, nodes i and N - i in
  contact (antiparallel), closed at the bottom by the fold at node N/2, its top
  joined to the two smooth arcs by two more kinks; it lengthens with h/g.

Without self-contact the same scenes give self-crossing loops that the
independent check rejects.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eqopt import Gravity, Pressure, Regime, Scene, Status, solve
from eqopt.geometry import crossing_link_pairs
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.contact import contact_violations, pairs_to_add, solve_with_contact
from eqopt.tolerances import CONTACT_DISTANCE

from kkt import assert_kkt

N = 100
L_OVER_X0 = 1.5


def _scene(ratio, **kw):
    return Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(ratio), segments=N, **kw)


@pytest.fixture(scope="module")
def contact_results():
    return {r: solve(_scene(r), method="nlp") for r in (0.7, 0.8, 0.9, 1.0, 1.1, 1.2)}


@pytest.mark.parametrize("ratio", [0.7, 0.8, 0.9, 1.0, 1.1, 1.2])
def test_no_self_crossing_and_contacts_present(contact_results, ratio):
    res = contact_results[ratio]
    assert res.status is Status.SOLVED, (res.message, res.residuals.failures)
    assert_kkt(res)
    assert res.residuals.self_intersections == 0
    assert res.regime is Regime.SELF_CONTACT
    assert len(res.contacts) >= 1
    l = res.scene.link_length
    for c in res.contacts:
        assert c.force > 0.0 and abs(c.i - c.j) >= 2
        # an active contact sits at the contact distance
        assert abs(math.dist(res.nodes[c.i], res.nodes[c.j]) - CONTACT_DISTANCE * l) < 1e-6 * l
    # the physical kink (the fold) is at midspan
    assert N // 2 in set(map(int, res.kinks))
    assert abs(res.nodes[N // 2, 0] - 0.5) < 2 * l
    assert res.stats.contact_rounds >= 1


@pytest.mark.parametrize("ratio", [0.9, 1.0, 1.1, 1.2])
def test_double_strand(contact_results, ratio):
    """Vertical strands in contact, joined at the bottom by a physical kink (node N/2)."""
    res = contact_results[ratio]
    l = res.scene.link_length
    pairs = np.array([(c.i, c.j) for c in res.contacts])
    assert len(pairs) >= 3
    # antiparallel pairing around the fold: node i touches node ~N - i
    assert np.all(np.abs(pairs.sum(axis=1) - N) <= 1)
    top, bottom = int(pairs.min()), N // 2
    # the strand links are vertical (within 3 degrees; measured < 0.5) and sit at midspan;
    # the two links at the fold (N/2 - 1, N/2) turn the string round
    links = np.r_[top + 1:bottom - 1, bottom + 1:N - top - 1]
    assert links.size >= 2
    assert np.all(np.abs(np.abs(res.slopes[links]) - np.pi / 2) < math.radians(3.0))
    assert np.all(np.abs(res.nodes[top:N - top + 1, 0] - 0.5) < 1.5 * l)
    # the fold is the lowest point; the strand's top joins the smooth arcs at a kink (at both ends when
    # the strand is symmetric; the discrete strand may also sit one node off-centre, with lower energy
    # at h/g = 0.9 (measured -0.177773 vs -0.177712), and then one junction is below the kink threshold)
    assert int(np.argmin(res.nodes[:, 1])) == bottom
    kinks = set(map(int, res.kinks))
    assert any(abs(k - top) <= 2 or abs(k - (N - top)) <= 2 for k in kinks)


def test_double_strand_lengthens_with_pressure(contact_results):
    lengths = [N // 2 - min(min(c.i, c.j) for c in contact_results[r].contacts) for r in (0.9, 1.0, 1.1, 1.2)]
    assert lengths == sorted(lengths) and lengths[-1] > lengths[0]


@pytest.mark.parametrize("ratio", [0.8, 1.0, 1.2])
def test_without_self_contact_the_check_rejects_the_crossing(ratio):
    res = solve(_scene(ratio, self_contact=False), method="nlp")
    assert res.residuals.self_intersections > 0
    assert res.status is Status.CHECK_FAILED and not res.success
    assert "self-intersecting" in " ".join(res.residuals.failures)


def test_warm_start_along_a_sweep_keeps_the_pair_set(contact_results):
    """A warm start from the neighbouring contact state re-solves in one round, no continuation."""
    prev = contact_results[1.1]
    res = solve(_scene(1.15), method="nlp", warm_start=prev)
    assert res.status is Status.SOLVED
    assert res.residuals.self_intersections == 0 and len(res.contacts) >= len(prev.contacts)
    assert res.stats.contact_rounds <= 2
    assert not res.evidence.contact_continuation
    assert res.stats.iterations < 40


def test_pair_bookkeeping_is_local():
    """Pairs come from k-d-tree queries around crossings / near contacts, never all O(N^2)."""
    scene = _scene(1.0, self_contact=False)
    crossed = solve(scene, method="nlp", polish=False)
    problem = DiscreteProblem.from_scene(scene)
    nodes = crossed.nodes / problem.length_unit
    cross, close = contact_violations(problem, nodes, set())
    assert cross.shape[0] >= 1
    new = pairs_to_add(problem, nodes, cross)
    assert 0 < len(new) < 2 * N  # all pairs would be ~N^2/2 = 5000
    assert all(j - i >= 2 for i, j in new)
    j, k = map(int, cross[0])
    assert (min(j, k), max(j, k)) in new or (j, k + 1) in new


def test_loop_reports_rounds_and_the_pair_set_for_warm_starts():
    from eqopt.solvers import get_backend
    from eqopt.solvers.base import SolveOptions
    problem = DiscreteProblem.from_scene(_scene(0.9))
    raw = solve_with_contact(get_backend("nlp"), problem, SolveOptions(), None)
    assert raw.status is Status.SOLVED
    # one round from the continuum double strand (eqopt.solvers.strand_start), several by the direct/ramp route
    assert raw.contact_rounds == len(raw.evidence.contact_history) >= 1
    pairs = raw.warm.pairs()
    assert pairs.ndim == 2 and pairs.shape[1] == 2 and len(pairs) >= len(raw.contacts)
    assert crossing_link_pairs(raw.nodes).shape[0] == 0


@pytest.mark.slow
@pytest.mark.parametrize("n", [400, 1000])
def test_double_strand_fine_discretisation(n):
    """The same double strand at N = 400 and 1000 (measured 2.5 s / 12 s at N = 1000, h/g = 0.8 / 1.0)."""
    res = solve(Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(1.0), segments=n), method="nlp")
    assert res.status is Status.SOLVED and res.residuals.self_intersections == 0
    pairs = np.array([(c.i, c.j) for c in res.contacts])
    assert len(pairs) >= 3 and np.all(np.abs(pairs.sum(axis=1) - n) <= 2)
    assert n // 2 in set(map(int, res.kinks))
    # the strand length in x0 units converges: ~0.07 x0 at N = 100..200 (nodes 45..55 at N = 100)
    depth = float(res.nodes[int(pairs.min()), 1] - res.nodes[n // 2, 1])
    assert 0.04 < depth < 0.12


@pytest.mark.slow
def test_inflated_arch_loses_stability_near_h_equal_L():
    """Down-sweep on the upward arch (L/x0 = 1.5): the reduced Hessian's smallest eigenvalue falls
    linearly and vanishes at h/g ~ L/x0 (observed 1.499; the symmetric family's fold, from theory, is
    1.295).  Below it IPOPT, warm-started from an exactly symmetric arch, may stay on the symmetric
    branch (a KKT point, now a saddle: symmetric iterates stay symmetric) or leave it for the double
    strand; either way the stability check must not call the arch stable."""
    S = lambda r: Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(r), segments=N)  # noqa: E731
    prev = solve(S(2.0), method="nlp")
    assert prev.nodes[:, 1].max() > 0.3  # the arch
    eig = {}
    for r in (1.9, 1.8, 1.7, 1.6, 1.56, 1.52):
        res = solve(S(r), method="nlp", warm_start=prev, stability=True)
        assert res.success and res.nodes[:, 1].max() > 0.3
        eig[r] = float(np.min(np.real(res.stability.eigenvalues)))
        prev = res
    assert eig[1.52] > 0 and eig[1.56] > eig[1.52]
    zero = 1.52 - eig[1.52] * (1.52 - 1.56) / (eig[1.52] - eig[1.56])
    assert abs(zero - L_OVER_X0) < 0.01
    below = solve(S(1.47), method="nlp", warm_start=prev, stability=True)
    assert below.success
    if below.nodes[:, 1].max() > 0.3:
        assert below.stability.verdict == "unstable"
    else:
        assert below.regime is Regime.SELF_CONTACT


def test_restart_false_never_ramps_the_pressure():
    """``restart=False`` (a sweep's bisection probe) follows the start only: no pressure continuation.

    A cold start at h/g = 1.0 (N = 41: at even N the continuum double strand is solved instead, see
    tests/test_strand_start.py) with the default ramps the pressure up from the dead load (its
    history holds ``tau=`` stages); with ``restart=False`` the loop only re-solves the direct problem with
    the pairs it finds (here it still reaches a non-crossing self-contact state, by direct rounds).
    """
    scene = Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(1.0), segments=41)
    ramped = solve(scene)
    direct = solve(scene, restart=False)
    assert any(e["stage"].startswith("tau=") for e in ramped.evidence.contact_history)
    assert not any(e["stage"].startswith("tau=") for e in direct.evidence.contact_history)
    assert direct.status is Status.SOLVED and direct.regime is Regime.SELF_CONTACT and direct.residuals.ok
    with pytest.raises(ValueError, match="restart"):
        solve(scene, restart=1)


# slow: eight N = 100 solves up the contact branch to its end (~1.3 s of CPU); by default restart=False without
# the ramp is test_restart_false_never_ramps_the_pressure, and the same branch end read as the sweep's up jump
# (a failed probe, then the restart's arch) is test_trace_contact.py::test_sweep_up_jump_lies_at_the_traced_fold
# (N = 50) and test_sweep.py::test_hysteresis_loop_L15_contact_branch_persists_past_h_equal_g (N = 40)
@pytest.mark.slow
def test_restart_false_reports_the_end_of_a_branch():
    """The tent's self-contact branch (L/x0 = 1.5, N = 100), followed up from h/g = 1.2, ends between
    h/g = 1.82 and 1.84 (the up snap-through of the quick start's hysteresis loop, README).  From the
    1.82 state, ``restart=False`` (a sweep's probe) reports the end as ITERATION_LIMIT after the direct
    round and its retry with the pairs about to touch (``lookahead``) alone, no dead-load ramp; the default restarts (the pressure ramped from the dead load) and finds the inflated arch."""
    state = solve(_scene(1.2))
    for ratio in (1.4, 1.6, 1.7, 1.76, 1.8, 1.82):
        state = solve(_scene(ratio), warm_start=state)
        assert state.discrete_regime is Regime.SELF_CONTACT, ratio
    follow = solve(_scene(1.84), warm_start=state, restart=False)
    assert follow.status is Status.ITERATION_LIMIT
    assert {e["stage"] for e in follow.evidence.contact_history} <= {"direct", "lookahead"}
    assert not follow.evidence.warm_retry  # no retry from the NLP's cold start either
    jumped = solve(_scene(1.84), warm_start=state)
    assert jumped.status is Status.SOLVED and jumped.regime is Regime.SMOOTH
