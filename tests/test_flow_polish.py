"""The gradient flow's polish (eqopt.discovery.flow._polish) ends on the state the flow settled on, also where that
state is a fold whose tip link is slack and collapsed to a point (issue 20: docs/landing.md, "The polish at a
collapsed tip link").

Reference: the flow's own settled shape (the argument of its polish, recorded), and the state the flow started
from, perturbed by 1e-3 x0: both must be the polished state within the duplicate distance (0.1 link lengths; the
flow settles 1e-6 - 7e-5 x0 from such states, docs/discover_coverage.md), with the same contact pairs."""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
import eqopt.discovery.flow as flow_module
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.discovery.flow import gradient_flow, taut_links
from eqopt.discovery.result import Source
from eqopt.discovery.search import _Search
from eqopt.discovery.shifts import expand_by_shifts
from eqopt.discovery.starts import COLLAPSED_LINK, PROBE_DISTANCE
from eqopt.families import candidate_starts
from eqopt.options import SolveOptions
from eqopt.solvers.base import DiscreteProblem

OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)


def _pairs(res):
    return sorted((c.i, c.j) for c in res.contacts)


def _collapsed_tip(res) -> np.ndarray:
    """The slack links of ``res`` shorter than COLLAPSED_LINK (a fold's tip on one point)."""
    length = np.hypot(*np.diff(res.nodes, axis=0).T)
    return np.flatnonzero((res.tension <= 0.0) & (length < COLLAPSED_LINK * res.scene.link_length))


@pytest.fixture(scope="module")
def tip_states():
    """The tent at h/g = 1.6, N = 30: the theory's double strand (eqopt.families.candidate_starts, Newton only, as
    discover's FAMILY source) and the shift pass 10 links to the right (tests/test_discovery_curl_shift.py's chain,
    no bead run: the same states on every machine).  The 8th - 10th steps are the curls at the right support,
    their fold's tip link slack and of zero length (the states 3, 5 and 7 of discover at seed 1 among them,
    studies/interlock_claims.py).  Returns the scene and those states."""
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.6)
    (cand,) = candidate_starts(sc)
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.FAMILY)
    strand = S.solve_from(cand.nodes, cand.tension, cand.name)
    assert strand.success and strand.residuals.ok
    S.offer(strand, cand.name)
    S.end()
    S.begin(Source.SHIFT)
    expand_by_shifts(S, list(S.found), 10)
    S.end()
    tips = [r for r, _s, _h in S.found if _collapsed_tip(r).size]
    return sc, tips


def test_the_links_a_shape_holds_taut():
    """taut_links: a link at length l (to SLACK_RTOL) or with tension is taut; a short link without tension is
    slack (a fold's tip), and so is a zero-length one (constructed: a straight string at L/x0 = 1.5 with link 5
    folded to half its length and link 9 to a point, its tensions 0; the rest at length l, tension 1)."""
    sc = eqopt.builtin_scene("tent").replace(segments=12)
    prob = DiscreteProblem.from_scene(sc)
    l = np.full(12, prob.l)
    l[5], l[9] = 0.5 * prob.l, 0.0
    x = np.column_stack([np.concatenate([[0.0], np.cumsum(l)]), np.zeros(13)])
    T = np.ones(12)
    T[[5, 9]] = 0.0
    assert list(np.flatnonzero(~taut_links(prob, x, T))) == [5, 9]
    T[5] = 0.5   # a short link with tension is taut (its length is the solver's residual, not a fold)
    assert list(np.flatnonzero(~taut_links(prob, x, T))) == [9]


def test_the_flow_polishes_a_collapsed_tip_state_to_where_it_settled(tip_states, monkeypatch):
    """From each collapsed-tip curl perturbed by 1e-3 x0 node by node (seed 0), the flow settles next to it and
    its polish must end there: within the duplicate distance of the settled shape and of the state, the same
    contact pairs, stable.  Before the fix the probe started with every link taut (a zero-length link's row has a
    zero gradient: singular), and the fallbacks went to the kinked state 0.53 x0 away or failed."""
    sc, tips = tip_states
    assert len(tips) >= 2, "the shift chain did not reach the curls at the right support"
    settled = []
    orig = flow_module._polish

    def recording(scene, problem, x, tension, pairs, options):
        settled.append(np.asarray(x) * problem.length_unit)
        return orig(scene, problem, x, tension, pairs, options)

    monkeypatch.setattr(flow_module, "_polish", recording)
    tol = duplicate_distance(sc)
    rng = np.random.default_rng(0)
    for state in tips:
        settled.clear()
        move = rng.normal(size=state.nodes.shape) * np.r_[0, np.ones(sc.segments - 1), 0][:, None]
        fl = gradient_flow(sc, state.nodes + 1e-3 * sc.x0 * move)
        assert settled, fl.stopped
        first = settled[0]
        # the flow itself returns (hard contact: docs/discover_coverage.md), within the probe's reach
        assert state_distance(sc, first, state.nodes) <= PROBE_DISTANCE
        assert fl.state is not None, fl.stopped
        assert fl.stopped == "settled on a stable state" and fl.pushes == 0
        assert state_distance(sc, fl.state.nodes, first) <= tol
        assert state_distance(sc, fl.state.nodes, state.nodes) <= tol
        assert _pairs(fl.state) == _pairs(state)
