"""The shift pass moves a contact-free state's kink node by node (issue 20 coverage, g - w at w/g = 1.5, N = 40).

The coverage study (studies/discover_coverage.py --segments 40, docs/discover_coverage.md) found 4 bead runs at
g - w, w/g = 1.5, N = 40 ending on two kinked states without contact that discover did not return: the single
kink at node 26 (fold x = 0.82 x0; its mirror image at node 14) and at node 24 (x = 0.72 x0; mirror node 16).
The lumped string's single-kink states there form a family, one per kink node (nodes 10 - 30 measured), and
the rounds found only some of them (nodes 12, 13, 17 - 23, 29).  The shift pass now moves the kink of each
followed single-kink state by one node at a time (eqopt.discovery.shifts._kink_shifted_start).

Reference states, independent of the shift code and of the study's bead rests: the straight two-leg V with its
kink at node k (an exact triangle of k and N - k links), solved by the equations back-end (its Newton and the
independent check); measured, this lands on the single-kink state at k for every k = 10 - 30.
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import state_distance
from eqopt.discovery.result import Source, Stable
from eqopt.discovery.search import MAX_SHIFT, _Search
from eqopt.discovery.shifts import _kink_shifted_start, _straight_v, expand_by_shifts
from eqopt.discovery.starts import pairs_start, warm_start
from eqopt.options import SolveOptions
from eqopt.result import Status
from eqopt.tolerances import CHECK_FORCE_RTOL

OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)
N = 40
#: the kink nodes of the two missed states (docs/discover_coverage.md, N = 40) and their mirror images
MISSED = {26: 14, 24: 16}
#: two Newton roots of the same well-conditioned system (smallest real part of the stiffness spectrum 0.12),
#: each converged to a force residual ~1e-14: they agree to ~1e-12 x0 (measured 1e-16 - 8e-14); 1e-8 leaves room
#: for any BLAS, while the neighbouring kinked state lies 0.05 x0 away
SAME_STATE = 1e-8


def _scene():
    base = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=N, self_contact=True, name="g-w")
    return scene_at(base, "w", 1.5)


def _reference(sc, k):
    """The single-kink state at node k: the straight V solved by the equations back-end."""
    side = np.zeros((N + 1, 2))
    side[N, 0], side[k, 1] = sc.x0, -1.0    # the supports, and node k below the chord: the V's side
    V = _straight_v(side, k, sc.link_length)
    w = warm_start(sc, V, f"V at node {k}")
    start = pairs_start(sc, w.nodes, w.tension, f"V at node {k}", np.zeros((0, 2), dtype=int))
    res = eqopt.solve(sc, options=OPTIONS.replace(method="equations"), warm_start=start)
    assert res.status is Status.SOLVED, res.message
    assert list(res.kinks) == [k]
    return res


def _shift_pass_from_solve(sc):
    """A search holding eqopt.solve's answer only (the stable symmetric V, kink at node 20), then the shift pass."""
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.SOLVE)
    S.offer(eqopt.solve(sc, options=OPTIONS.replace(descend=True, restart=True)), "eqopt.solve")
    S.end()
    assert len(S.found) == 1 and list(S.found[0][0].kinks) == [20]
    S.begin(Source.SHIFT)
    expand_by_shifts(S, list(S.found), MAX_SHIFT)
    S.end()
    return [r for r, _s, _h in S.found]


def test_the_kink_shift_walks_from_the_stable_v_onto_the_missed_kinked_states():
    """From the stable V alone the pass walks the kink node by node (20 -> 21 -> ... -> 28, MAX_SHIFT steps; the
    other direction is the mirror image) and reaches both missed states: each equal to the reference (the V solved
    at that node) to SAME_STATE, with the independent check passed (status SOLVED: force residual below
    CHECK_FORCE_RTOL, every link taut, no crossing).  Stability: the wind is not conservative, the claim comes from the
    undamped linearisation (reduced linearised force Jacobian): its spectrum has positive real parts (0.12, 0.14)
    with a complex pair - flutter, claimed unstable; the damped bead runs settle on these states (the study's 4
    runs).  Without the kink shift the pass does nothing here (no contact block): the test fails."""
    sc = _scene()
    found = _shift_pass_from_solve(sc)
    kinks = [list(map(int, r.kinks)) for r in found]
    for k in MISSED:
        assert [k] in kinks, f"no single-kink state at node {k}: {kinks}"
        got = found[kinks.index([k])]
        ref = _reference(sc, k)
        assert state_distance(sc, got.nodes, ref.nodes) < SAME_STATE
        assert got.status is Status.SOLVED and got.residuals.force < CHECK_FORCE_RTOL
        st = got.stability
        ev = np.asarray(st.eigenvalues)
        assert st.method == "reduced linearised force Jacobian"
        assert float(np.min(ev.real)) > 0.0 and float(np.max(np.abs(ev.imag))) > 0.0   # flutter, undamped
        assert Stable.of(got) is Stable.UNSTABLE


def test_a_kink_shift_start_keeps_the_state_bends_and_ends_at_the_supports():
    """_kink_shifted_start from the reference at node 24 toward 25: the supports stay where they are (the two
    straight V's share them exactly), the kink node is the start's lowest node moved one index on, the start lies
    closer to the reference at 25 than the plain straight V does (it carries the legs' bends: measured 0.017 x0
    against 0.070); None where the V has no triangle (a kink at a support)."""
    sc = _scene()
    a, b = _reference(sc, 24), _reference(sc, 25)
    Y, T, P = _kink_shifted_start(a.nodes, a.tension, 24, 1, sc.link_length)
    assert np.allclose(Y[[0, -1]], a.nodes[[0, -1]], atol=1e-15)
    assert int(np.argmin(Y[:, 1])) == 25 and P.shape == (0, 2) and T.shape == (N,)
    V = _straight_v(a.nodes, 25, sc.link_length)
    assert state_distance(sc, Y, b.nodes) < state_distance(sc, V, b.nodes)
    assert _kink_shifted_start(a.nodes, a.tension, N - 1, 1, sc.link_length) is None


@pytest.mark.slow
def test_discover_returns_the_missed_kinked_states():
    """discover (the coverage study's call: seed 1, verify off) at g - w 1.5, N = 40 returns both missed states
    (the reference or its mirror image within SAME_STATE); main returned 14 states without them."""
    sc = _scene()
    r = eqopt.discover(sc, verify=False, seed=1)
    for k, km in MISSED.items():
        ref = _reference(sc, k)
        d = min(state_distance(sc, s.nodes, ref.nodes, mirror=True) for s in r.states)
        assert d < SAME_STATE, (k, km, d)
