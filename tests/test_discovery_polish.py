"""eqopt.discovery.polish: the static state nearest a bead rest, and the coverage verdict on a bead run.

References: the hanging catenary under gravity alone is the unique equilibrium (a dead load: linear energy,
convex constraints), so a shape near it must polish onto it, whatever its small error; the tent's double
strand (eqopt.solve's answer) is the reference for a contact state.
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Scene
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import duplicate_distance, mirror_nodes, state_distance
from eqopt.discovery.polish import Coverage, Polished, PolishRoute, classify_rest, polish
from eqopt.discovery.result import Stable


def test_a_bead_rest_near_the_catenary_polishes_onto_it_by_newton():
    from eqopt.discovery.starts import perturbed
    from eqopt.dynamics import simulate
    sc = Scene(1.5, (1.0, 0.0), Gravity(1), segments=12)
    ref = eqopt.solve(sc, verify=False)
    run = simulate(sc, initial=perturbed(sc, ref.nodes, np.random.default_rng(3), 0.05), max_time=60,
                   record=False)
    assert run.settled
    p = polish(sc, run.nodes, [ref])
    # Newton from the rest (tensions from the beads' strain) lands on the reference root: both pass the
    # independent check at 1e-8, so their distance is round-off
    assert p.route is PolishRoute.NEWTON and p.stable is Stable.STABLE
    assert p.known == 0 and p.known_distance < 1e-8 and p.residual_force < 1e-8
    # the rest lies off the static state by the beads' stretch bias only (strain T / EA ~ 1e-3 over a length
    # ~x0, bounded by twice the largest strain times L), far below a link (l = 0.125 x0)
    assert 0.0 < p.rest_to_static < 2 * run.max_strain * sc.length / sc.x0, (p.rest_to_static, run.max_strain)
    assert classify_rest(True, p) is Coverage.ON_DISCOVERED


def test_a_contact_state_is_recognised_by_its_mirror_image():
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=20), "h", 1.2)
    ref = eqopt.solve(sc, descend=False, verify=False)
    assert ref.success and ref.contacts
    image = mirror_nodes(sc, ref.nodes)
    p = polish(sc, ref.nodes, [image])
    # the tent is mirror-symmetric: a state and its image are one state for discover (distance 0 to round-off)
    assert p.equilibrium is not None and p.known == 0 and p.known_distance < 1e-8
    assert p.rest_to_static < 1e-8


def test_a_far_shape_polishes_onto_the_unique_state_and_says_how_far():
    sc = Scene(1.5, (1.0, 0.0), Gravity(1), segments=8)
    ref = eqopt.solve(sc, verify=False)
    wild = ref.nodes.copy()
    wild[1:-1, 1] += 0.3 * sc.x0 * (-1.0) ** np.arange(1, sc.segments)   # a zig-zag: links ~3x too long
    p = polish(sc, wild, [ref])
    # the catenary is the only equilibrium (convex problem): Newton from the zig-zag may fail, a back-end
    # further down the cascade gets there
    assert p.equilibrium is not None and p.known == 0 and p.known_distance < 1e-8
    assert p.route is not PolishRoute.NONE
    assert p.rest_to_static == pytest.approx(state_distance(sc, ref.nodes, wild), rel=1e-6)
    assert p.rest_to_static > 0.25


def test_classification_of_a_run():
    none = Polished(None, PolishRoute.NONE, float("nan"), None, float("nan"), Stable.UNKNOWN)
    assert classify_rest(False, None) is Coverage.NOT_SETTLED
    assert classify_rest(True, None) is Coverage.NO_STATIC
    assert classify_rest(True, none) is Coverage.NO_STATIC
    sc = Scene(1.5, (1.0, 0.0), Gravity(1), segments=8)
    ref = eqopt.solve(sc, verify=False)
    far = Polished(ref, PolishRoute.NEWTON, 0.0, None, 0.05, Stable.STABLE)
    assert classify_rest(True, far) is Coverage.MISSED
    # Newton that went farther than POLISH_REACH links from the rest did not find the state nearest it
    went_far = Polished(ref, PolishRoute.NEWTON, 2.0 * sc.link_length / sc.x0, 0, 0.0, Stable.STABLE)
    assert classify_rest(True, went_far) is Coverage.NO_STATIC
    near = Polished(ref, PolishRoute.NEWTON, 0.5 * sc.link_length / sc.x0, 0, 0.0, Stable.STABLE)
    assert classify_rest(True, near) is Coverage.ON_DISCOVERED
    assert duplicate_distance(sc) < 2e-2   # at N = 8 the duplicate distance (0.1 l) is below the acceptance


def test_static_balance_of_an_equilibrium_is_round_off_and_of_a_wrong_shape_is_not():
    from eqopt.discovery.polish import static_imbalance
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=20), "h", 1.2)
    ref = eqopt.solve(sc, descend=False, verify=False)
    b = static_imbalance(sc, ref.nodes)
    # an equilibrium that passed the independent check at 1e-8: the fit finds its tensions and contact forces
    assert b.string < 1e-8 and b.springs < 1e-8 and b.min_tension > -1e-8
    # the catenary (gravity alone) under gravity and pressure: no tensions balance it; signs free help, but
    # not to zero (the pressure's normal load on a catenary is not a tension field's curvature)
    cat = eqopt.solve(Scene(1.5, (1.0, 0.0), Gravity(1), segments=20), verify=False)
    w = static_imbalance(sc, cat.nodes)
    assert w.string > 1e-2 and w.springs > 1e-2
