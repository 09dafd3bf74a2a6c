"""Where a sweep's jump lands, and a landed contact state followed (issue 20 section 3).

The landed state of :func:`eqopt.discovery.landing.land` is made by the equations back-end (Newton on the
active set from the beads' shape); the sweep's next steps are NLP solves warm-started from it.  Those must keep
its self-contact pairs and forces (``pipeline.core._foreign_contacts``) and let the contact roll onto the next
node pair (``solvers.contact.lookahead_pairs``), or the NLP starts without the curl's constraints, crosses
itself and is ramped from the dead load onto the double strand: the sweep then "lands" again at every step.
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at, sweep
from eqopt.discovery.distance import state_distance


def _ends(contacts, N: int) -> set:
    """Which halves of the string (True: the left) the self-contacts' nodes lie in."""
    return {int(k) < N // 2 for i, j, *_ in contacts for k in (i, j)}


def test_an_nlp_step_from_an_equations_contact_state_keeps_its_contact_pairs():
    """The tent's double strand (N = 30, h/g = 1.2; the NLP's own cold answer) re-solved by the equations
    back-end from it (the same state: its contact pairs carried over, else Newton starts without them), then stepped to h/g = 1.19 by the NLP from that state: the step starts with the state's pairs
    and pair multipliers (from its contact forces), converges in one direct round without the dead-load
    continuation and moves the shape by O(step) - the reference is the NLP's own continuation from its own
    state (same branch, same load), to 1e-6 x0 (both are Newton-polished to ~1e-12)."""
    tent = eqopt.builtin_scene("tent").replace(segments=30)
    kw = dict(verify=False, stability=False, descend=False)
    a = eqopt.solve(scene_at(tent, "h", 1.2), **kw)
    assert a.success and len(a.contacts) > 0 and a.warm.method == "nlp"
    b = eqopt.solve(scene_at(tent, "h", 1.2), method="equations", warm_start=a, **kw)
    assert b.success and b.warm.method == "equations" and len(b.contacts) == len(a.contacts)
    target = scene_at(tent, "h", 1.19)
    own = eqopt.solve(target, warm_start=a, restart=False, **kw)
    got = eqopt.solve(target, warm_start=b, restart=False, **kw)
    assert own.success and got.success and got.method == "nlp"
    history = got.evidence.contact_history
    assert history[0]["pairs"] >= len(b.contacts) and not got.evidence.contact_continuation
    assert state_distance(target, got.nodes, own.nodes) < 1e-6


@pytest.mark.slow
def test_the_tents_down_jump_lands_on_the_stable_curled_arch_and_stays_on_it():
    """Tent (L/x0 = 1.5), N = 40, h/g from 2 down to 1.35 in steps of 0.05, ``land=True``: the arch loses its
    branch near h/g = 1.45 (its branch point; eqopt.discover at 1.2, N = 50, finds the one-end-curled arch
    stable with smallest reduced-Hessian eigenvalue +0.09) and the landing's bead run curls one end into a
    loop at a support: the landed state is stable (smallest reduced-Hessian eigenvalue > 0, well above the
    eigen-solver's round-off) with contacts at one end only.  The down branch then follows it to 1.35 with no
    further landing (before the warm start kept contact pairs across back-ends, every step re-landed).  It stops
    at 1.35: near 1.3 the curl's contact rolls over the support node and whether the NLP follows it is a
    round-off edge (docs/discovery.md)."""
    N = 40
    tent = eqopt.builtin_scene("tent").replace(segments=N)
    res = sweep(tent, "h", np.linspace(1.35, 2.0, 14), directions="down", progress=False, land=True, verify=False)
    assert all(p.ok for p in res.points)
    changed = [la for la in res.landings if la.changed]
    assert len(changed) == 1 and not changed[0].continued, [la.as_dict() for la in res.landings]
    la = changed[0]
    assert 1.35 <= la.value <= 1.5
    st = la.state
    assert st.stability.verdict == "stable" and st.stability.eigenvalues[0] > 1e-4
    assert len(st.contacts) > 0 and len(_ends([(c.i, c.j) for c in st.contacts], N)) == 1
    assert "end curled" in la.description and "stable" in la.description
    after = [p for p in res.points if p.value < la.value - 1e-9]
    assert after and all(p.contacts.size and len(_ends(p.contacts, N)) == 1 for p in after)
    assert not any("landed" in p.record.events for p in after)
    # the followed state is the landed one continued: it moves by about one step's worth per step, not a jump
    assert max(p.record.shape_change for p in after) < 0.08


def test_the_landing_probe_stops_on_a_stable_root_and_not_on_a_saddle():
    """The landing run's probe (``landing._stable_root``: Newton from the creeping beads' shape) returns a state
    only when Newton's root is stable and near the shape.  Tent, N = 30: the arch at h/g = 1.9 (stable; the
    reference is the solve itself, Newton-polished to ~1e-12) moved by 5e-3 x0 (inside PROBE_DISTANCE = 2e-2)
    is returned as that state to 1e-8 x0 (both are Newton roots of the same equations); the symmetric arch continued to
    h/g = 1.4 (past its branch point: unstable, negative smallest reduced-Hessian eigenvalue) moved the same way
    gives None, so the beads go on; the arch at 1.9 moved by 0.1 x0 (beyond PROBE_DISTANCE) gives None too."""
    from eqopt.discovery.landing import _stable_root
    from eqopt.options import SolveOptions
    from eqopt.stability import assess_stability
    tent = eqopt.builtin_scene("tent").replace(segments=30)
    opts = SolveOptions(method="equations", stability=False, descend=False, verify=False, restart=False)
    kw = dict(verify=False, stability=False, descend=False)
    stable = eqopt.solve(scene_at(tent, "h", 1.9), **kw)
    assert stable.success and not stable.contacts and assess_stability(stable).verdict == "stable"
    saddle = stable
    for h in (1.8, 1.7, 1.6, 1.5, 1.45, 1.4):   # Newton continuation along the symmetric arch
        saddle = eqopt.solve(scene_at(tent, "h", h), method="equations", warm_start=saddle, **kw)
    assert saddle.success and not saddle.contacts and assess_stability(saddle).verdict == "unstable"
    N = tent.segments
    bump = np.zeros((N + 1, 2))
    bump[1:-1, 1] = np.sin(np.linspace(0.0, np.pi, N + 1))[1:-1]
    for state, size, expect in ((stable, 5e-3, True), (saddle, 5e-3, False), (stable, 0.1, False)):
        got = _stable_root(state.scene, state.nodes + size * tent.x0 * bump, state.tension, opts)
        assert (got is not None) is expect, (size, state.scene.load)
        if expect:
            assert got.stability.verdict == "stable" and state_distance(tent, got.nodes, state.nodes) < 1e-8
