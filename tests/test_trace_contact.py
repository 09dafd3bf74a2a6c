"""Self-contact along a trace (eqopt.continuation.trace on a scene with ``self_contact=True``).

The tent (built-in, L/x0 = 1.5, N = 50) sags under its weight against the pressure h; from h/g ~ 0.69 the
bottom of the sag folds onto itself and the self-contact pairs close one after another as h grows.  What
the tests hold the trace to, and where the numbers come from:

* **The independent check** (eqopt.check, not the tracer's equations): every traced state with contacts
  balances its forces with the contact forces it reports, pushes (no pulling contact), and does not cross
  itself.
* **The event's definition**: a contact event is located where the pair's gap
  ``g = (|r_i - r_j|^2 - D^2) / (2 D)`` is zero, D = l (CONTACT_DISTANCE): the distance there is l;
  1e-9 l: the location's accuracy (bracket 1e-10 relative, corrector residual ~1e-12) with margin, below
  the detection margin (GAP_EVENT_RTOL l = 5e-7 l) that an event located at the margin would be off by.
* **An independent solver**: the sweep up from h/g = 0 (``eqopt.solve``: the NLP with the lazy
  self-contact scheme, step 0.02) follows the stable self-contact branch and jumps to the arch at the
  first value past the traced fold of that branch: the up-jump of the tent's sweep is this fold.  The
  sweep's step is the tolerance (it only knows the jump to its step).
* **Stability** at the branch point: the symmetric contact branch is stable before its branch point and
  unstable after it (the smallest eigenvalue of the reduced Hessian changes sign there, eqopt.stability).
"""

import numpy as np
import pytest

import eqopt
from eqopt import tolerances as tol
from eqopt.check import check_equilibrium
from eqopt.continuation import sweep, trace
from eqopt.continuation.events import GAP_EVENT_RTOL

N = 50


def tent():
    return eqopt.builtin_scene("tent").replace(segments=N, length=1.5)


@pytest.fixture(scope="module")
def symmetric():
    """The sagging branch traced up from h/g = 0 into self-contact, to its fold."""
    return trace(tent(), "h", 0.0, 2.5, ds=0.05, ds_max=0.15, max_points=80, max_folds=1)


@pytest.fixture(scope="module")
def offset(symmetric):
    """The branch switched onto at the symmetric contact branch's branch point, to its fold."""
    bp = symmetric.branch_points[0]
    return trace(tent(), "h", 0.0, 2.5, ds=0.02, ds_max=0.1, max_points=200, branch_from=bp, sense=1,
                 max_folds=1)


def _contact_points(tr):
    return [p for p in tr.points if p.equilibrium.contacts]


def test_contact_states_pass_the_independent_check(symmetric, offset):
    for tr in (symmetric, offset):
        pts = _contact_points(tr)
        assert len(pts) >= 10
        for p in pts:
            eq = p.equilibrium
            res = check_equilibrium(eq.scene, p.nodes, p.tension, eq.contacts, eq.obstacle_contacts)
            assert res.ok, res.failures
            assert not res.self_intersections
            # pushing, to the check's compression limit (a state AT a release event has force 0 to round-off)
            assert all(c.force >= -tol.CHECK_TENSION_RTOL * np.max(p.tension) for c in eq.contacts)


def test_contact_events_are_located_at_the_contact_distance(symmetric):
    closes = [e for e in symmetric.events if e.detail.endswith("closes")]
    assert len(closes) >= 5
    l = tent().link_length
    for e in closes:
        i, j = (int(x) for x in e.detail.split("(")[1].split(")")[0].split(","))
        d = np.hypot(*(e.nodes[i] - e.nodes[j])) / l
        assert abs(d - 1.0) < 1e-9 < GAP_EVENT_RTOL
    # the pairs close in order from the fold's tip outwards: (24, 26), (23, 27), ...
    first = closes[0].detail
    assert first.startswith(f"self-contact ({N // 2 - 1}, {N // 2 + 1})")


def test_contact_released_where_its_force_vanishes(symmetric):
    rel = [e for e in symmetric.events if e.detail.endswith("released")]
    assert rel, [e.detail for e in symmetric.events]
    e = rel[0]
    before = [p for p in symmetric.points if p.row.arclength < e.arclength - 1e-9]
    after = [p for p in symmetric.points if p.row.arclength > e.arclength + 1e-9]
    assert before and after
    assert after[0].row.contacts == before[-1].row.contacts - 1
    i, j = (int(x) for x in e.detail.split("(")[1].split(")")[0].split(","))
    # the released pair carried a shrinking force up to the event and none after it
    f = [next((c.force for c in p.equilibrium.contacts if {c.i, c.j} == {i, j}), 0.0) for p in before[-3:]]
    assert f[-1] < f[0] and all(x > 0 for x in f)
    assert not any({c.i, c.j} == {i, j} for c in after[0].equilibrium.contacts)


def test_symmetric_contact_branch_loses_stability_at_its_branch_point(symmetric):
    bp = symmetric.branch_points[0]
    first_contact = symmetric.events[0].value
    assert first_contact < bp.value
    st = {p.value: p.row.stability for p in symmetric.points if first_contact + 1e-6 < p.value}
    below = [s for v, s in st.items() if v < bp.value - 1e-3]
    above = [s for v, s in st.items() if bp.value + 1e-3 < v < symmetric.folds[0].value - 1e-3]
    assert below and above
    assert set(below) == {"stable"} and set(above) == {"unstable"}


def test_sweep_up_jump_lies_at_the_traced_fold(offset):
    assert offset.folds, offset.message
    fold = offset.folds[0]
    assert fold.check_ok
    # the stable contact branch ends at this fold: stable just before it, unstable after it
    st = [(p.value, p.row.stability) for p in offset.points if p.row.contacts]
    assert st[-1][1] == "unstable" and any(s_ == "stable" and v > fold.value - 0.05 for v, s_ in st)
    step = 0.02
    # the jump is the N-link branch's (verify=False: the verdict labels points, never changes the branch followed)
    sw = sweep(tent(), "h", np.round(np.arange(0.0, 2.0 + 1e-9, step), 10), directions="up", progress=False,
               verify=False)
    jumps = [p for p in sw.points if p.record.branch_jump]
    assert len(jumps) == 1, [(p.value, p.record.events) for p in jumps]
    j = jumps[0]
    assert "contact_off" in j.record.events      # from the self-contact branch ...
    assert j.record.regime == "smooth"            # ... to the (contact-free) arch
    assert j.value - step < fold.value <= j.value


def test_family_with_pairs_keeps_the_state_unknowns(offset):
    # growing the pair rows must not change what a state's unknowns mean: the residual of the same u on the
    # old and the widened family is identical (inactive rows do not enter the equations)
    from eqopt.continuation.bordered import Family
    bp_state = [sp for sp in offset.special if sp.pairs is not None and len(sp.pairs)][-1]
    u, _t, active = bp_state.state
    fam = Family(tent(), "h", bp_state.pairs)
    extra = np.array([[1, 3], [N - 3, N - 1], [5, N - 5]])
    wide, act2 = fam.with_pairs(extra, active)
    assert act2.size == active.size + 3 and act2.sum() == active.sum()
    cons_old, cons_new = fam.at(u[-1])[1], wide.at(u[-1])[1]
    def on(cons, act):
        return {(cons.a[k], cons.b[k]) for k in cons.pair_start + np.flatnonzero(act[cons.pair_start:])}
    on_old, on_new = on(cons_old, active), on(cons_new, act2)
    assert on_old == on_new and on_old
    r_old = fam.system(u[-1], active).residual(u[:-1])
    r_new = wide.system(u[-1], act2).residual(u[:-1])
    assert np.array_equal(r_old, r_new)


def test_trace_started_on_a_contact_state_finds_the_same_fold(offset):
    # initial= an Equilibrium with self-contacts: its pairs start as active rows; the trace from a point of the
    # offset branch reaches the same fold (two locations of one fold agree to the location accuracy, ~1e-10)
    fold = offset.folds[0].value
    p = [q for q in offset.points if q.row.contacts >= 5 and fold - 0.3 < q.value < fold - 0.1][0]
    tr = trace(tent(), "h", p.value, 2.5, initial=p.equilibrium, ds=0.02, ds_max=0.1, max_points=200, max_folds=1,
               stability=False)
    assert tr.points[0].row.contacts == p.row.contacts
    assert tr.folds and abs(tr.folds[0].value - fold) < 1e-8


# ds = 0.2 in the slow set (one more trace of the arch, ~1.5 s of CPU); 0.4, the longer step, by default
@pytest.mark.parametrize("ds", [pytest.param(0.2, marks=pytest.mark.slow), 0.4])
def test_the_arch_branch_point_is_located_at_any_step(ds):
    """The inflated arch traced down from h/g = 2 loses stability at its branch point h/g = L/x0 = 1.5 (the
    symmetric arch's asymmetric mode; found at ds = 0.05 by the test function).  With ds = 0.2 or 0.4 the
    determinant's sign and the stability flipped between two points and nothing was reported: the test
    function's bordering, fixed at one end of a long step, did not bracket it.  Now the sign itself is
    bisected where the test function fails.  The location's tolerance, 1e-6, is far above the bisection's
    (1e-9 of the step) and far below the step."""
    tr = trace(eqopt.builtin_scene("tent"), "h", 2.0, 1.2, ds=ds, stability=False)
    bps = [s for s in tr.special if s.kind == "branch point"]
    assert len(bps) == 1 and abs(bps[0].value - 1.5) < 1e-6, [(s.kind, s.value) for s in tr.special]
