"""A line on a frictionless seabed that slopes (issue 19): the surplus runs down the slope as a doubled strand.

``Scene(1.4, (1, 0.6), Gravity(1), ground=Ground(0, 0.2))``: anchored on a ground line rising towards the fairlead.
Two continuum equilibria exist (``eqopt.pipeline.stacked.continuum_states``, derived there from ``T - w y`` = const on
a frictionless string and the catenary's tangency to the slope): the surplus piled at the anchor (a heap of zero
size, T = w y) and the surplus run down the slope past the anchor and back (a doubled strand, T = w (y + c)).  The
doubled strand has the lower energy (by 5.5e-4 here, 5.4e-3 with the fairlead at (1, 0.3)), so the heap is an
equilibrium but not a minimum: the default answer is the doubled strand, in the user's scene (self-contact on).
Before, a cold NLP built a heap of slack links in self-contact (34 s at N = 200, ~300 s at N = 100 with the
fairlead at (1, 0.3), energies above the doubled strand's at N >= 100: docs/heap.md).

References: the continuum closed form (above) and the zero-thickness cone program (convex: its answer is the global
minimum of the N-link string without self-contact).  Tolerances follow from the link length l: the upper arm of the
N-link doubled strand rests on the lower one, up to one contact distance l above it, which raises the energy by at most
w (surplus / 2) l and moves tensions by a few w l.
"""

import numpy as np
import pytest

import eqopt
from eqopt import Disk, Gravity, Ground, Scene
from eqopt.pipeline.stacked import STACKED_START, continuum_states, stacked_start

SLOPE = 0.2


def _on_or_above(r, height, slope):
    P = r.nodes
    return float(np.min(P[:, 1] - height - slope * P[:, 0]))


def test_continuum_doubled_strand_is_lower_than_the_heap():
    # the zero-thickness N-link string (SOCP, convex: its global minimum) converges to the doubled strand: its
    # energy at N = 100 is 1.1e-5 above the continuum one (the O(l^2) lumping), a fifth of the bound used here,
    # and 5.5e-4 below the heap's; its fold lies at the continuum depth c below the anchor (x = -c / m) to a link
    st = continuum_states(1.4, (1.0, 0.6), 0.0, SLOPE)
    heap, dbl = st["heap"], st["doubled"]
    assert dbl.energy < heap.energy - 1e-4
    assert abs(heap.fairlead_tension - 0.6) < 1e-12 and heap.c == 0.0          # T = w y with the heap
    r = eqopt.solve(Scene(1.4, (1.0, 0.6), Gravity(1), ground=Ground(0.0, SLOPE), segments=100, self_contact=False),
                    method="socp", verify=False, stability=False)
    l = r.scene.link_length
    assert abs(r.energy - dbl.energy) < 0.1 * (heap.energy - dbl.energy)
    assert abs(r.nodes[:, 0].min() - (-dbl.c / SLOPE)) < 2 * l
    assert _on_or_above(r, 0.0, SLOPE) > -1e-9


@pytest.mark.parametrize("y0", [0.6, 0.3])
def test_slope_anchor_default_is_the_doubled_strand(y0):
    # the brief's scenes at N = 100 (on main: a slow heap, ~300 s for y0 = 0.3); now about a second
    st = continuum_states(1.4, (1.0, y0), 0.0, SLOPE)["doubled"]
    r = eqopt.solve(Scene(1.4, (1.0, y0), Gravity(1), ground=Ground(0.0, SLOPE), segments=100))
    assert r.status is eqopt.Status.SOLVED, r.message
    assert r.scene.self_contact and r.residuals.ok                  # the user's scene, every constraint honoured
    assert r.evidence.start == STACKED_START
    assert r.stability is not None and r.stability.verdict == "stable"
    # the verdict (N and N/2 agree): the arms rest on each other; the fold's zero-tension nodes beyond the anchor
    # rest on the grounded arm, so they are no "curl outside the span" artefact (that label made it unknown)
    assert r.regime is eqopt.Regime.SELF_CONTACT
    l = r.scene.link_length
    assert r.nodes[:, 0].min() < -0.5 * st.c / SLOPE                # the surplus ran past the anchor
    assert _on_or_above(r, 0.0, SLOPE) > -1e-9
    # energy: above the zero-thickness minimum (its lumping error 1e-5 is far below the thickness term), by at most
    # the upper arm (length surplus / 2) lifted by one contact distance l, with a factor 1.5 for the discretisation
    assert st.energy - 1e-4 < r.energy < st.energy + 1.5 * (st.surplus / 2) * l
    assert abs(r.tension[-1] - st.fairlead_tension) < 2 * l           # T = w (y + c) at the fairlead, O(l) lumping


def test_section6_scene_solves_to_a_doubled_strand():
    # issue 19 section 6: the anchor 0.3 above a slope, much surplus; on main 80-119 s, iteration_limit, a state
    # stretched 670x with tensions of -1.8e21.  Checked here by the independent residual check (link lengths, ground,
    # self-contact, force balance) and by physics: tension >= 0 and at most w times the height between the fairlead
    # and the lowest node (T - w y is constant on a frictionless string, zero at the doubled strand's free fold),
    # plus a few w l for the lumping and the contact forces between the arms
    r = eqopt.solve(Scene(2.0, (1.0, 0.3), Gravity(1), ground=Ground(height=-0.3, slope=0.3), segments=100))
    assert r.status is eqopt.Status.SOLVED, r.message
    assert r.residuals.ok and r.scene.self_contact
    assert r.stability is not None and r.stability.verdict == "stable"
    assert r.regime is eqopt.Regime.SELF_CONTACT
    l = r.scene.link_length
    T, P = np.asarray(r.tension), r.nodes
    assert T.min() >= -1e-9
    assert T.max() < (0.3 - P[:, 1].min()) + 3 * l
    assert _on_or_above(r, -0.3, 0.3) > -1e-9
    assert len(r.contacts) > 0                                       # the arms rest on each other


def test_stacked_start_keeps_the_contact_distance_and_only_on_a_straight_ground():
    # the zero-thickness answer stacks the arms at distance ~0; the start lifts the upper arm to the gap l, so no two
    # non-adjacent nodes are closer than l (to the pattern's tolerance) and it does not cross itself
    from dataclasses import replace
    from eqopt.geometry import close_node_pairs, crossing_link_pairs
    sc = Scene(1.4, (1.0, 0.6), Gravity(1), ground=Ground(0.0, SLOPE), segments=40)
    relaxed = eqopt.solve(sc, method="socp", verify=False, stability=False)
    l = sc.link_length
    assert len(close_node_pairs(relaxed.nodes, 0.5 * l))             # stacked: the pattern is there
    start = stacked_start(relaxed)
    assert start is not None and start.scene is sc
    assert not len(close_node_pairs(start.nodes, l * (1 - 1e-3))) and not crossing_link_pairs(start.nodes).size
    # with another obstacle it is not the pattern: None, and auto keeps its cold re-solve
    other = sc.replace(obstacles=[Disk((0.5, 0.5), 0.05)])
    assert stacked_start(replace(relaxed, scene=other)) is None


@pytest.mark.slow
def test_slope_anchor_n200_doubled_strand():
    # was 34 s (a heap of slack links, the verdict's warm level capped); now ~2 s, the doubled strand
    st = continuum_states(1.4, (1.0, 0.6), 0.0, SLOPE)["doubled"]
    r = eqopt.solve(Scene(1.4, (1.0, 0.6), Gravity(1), ground=Ground(0.0, SLOPE), segments=200))
    assert r.status is eqopt.Status.SOLVED, r.message
    assert r.evidence.start == STACKED_START and r.residuals.ok
    assert st.energy - 1e-4 < r.energy < st.energy + 1.5 * (st.surplus / 2) * r.scene.link_length


@pytest.mark.parametrize("N", [100, 200])
def test_zero_thickness_doubled_strand_passes_the_check(N):
    # with self-contact off the default is the cone program's doubled strand: both arms lie on the slope line, so
    # their links' orientations are round-off (1e-19 here, either sign).  The check counted one such collinear pair
    # as a crossing and said check_failed at N >= 100; a crossing shallower than the check's penetration tolerance
    # (1e-6 of a link) is a touch.  The answer is the continuum doubled strand to the lumping's O(l^2) (see above).
    st = continuum_states(1.4, (1.0, 0.6), 0.0, SLOPE)
    heap, dbl = st["heap"], st["doubled"]
    r = eqopt.solve(Scene(1.4, (1.0, 0.6), Gravity(1), ground=Ground(0.0, SLOPE), segments=N, self_contact=False))
    assert r.status is eqopt.Status.SOLVED, r.message
    assert r.residuals.ok and r.residuals.self_intersections == 0
    assert abs(r.energy - dbl.energy) < 0.1 * (heap.energy - dbl.energy)


def test_crossing_test_tells_a_crossing_from_collinear_arms():
    # exact geometry: an X crossing is found however shallow its depth beyond the tolerance; two collinear
    # overlapping links with end points off the line by round-off (+-1e-17, both signs) are not a crossing;
    # a link whose end dips 1e-4 of a link through the other (far above round-off and the 1e-6 tolerance) is
    # (the check's tolerance; the contact loops use rtol = 0, where round-off signs count)
    from eqopt.geometry import crossing_link_pairs
    from eqopt.tolerances import CHECK_PENETRATION_RTOL as rtol
    x = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.5, 1e-17], [0.5, -1e-17], [-0.5, 1e-17]])
    assert crossing_link_pairs(x, rtol).shape == (0, 2)                 # the arms overlap on one line
    x[3], x[4] = [1.5, 1e-4], [0.7, -1e-4]
    assert crossing_link_pairs(x, rtol).tolist() == [[1, 3]]             # link 3-4 cuts link 1-2 at x = 1.1
    loop = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, -0.5], [0.0, -1.0]])
    assert crossing_link_pairs(loop, rtol).tolist() == [[0, 2]] == crossing_link_pairs(loop).tolist()
