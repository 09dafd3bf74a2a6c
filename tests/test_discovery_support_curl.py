"""Support curls: an end wound into a loop the support holds (eqopt/discovery/curls.py; issue 20).

The tent (L/x0 = 1.5, g - h) at N = 40, h/g = 1.45: the down sweep with landing (``sweep(..., directions="down",
land=True)``: the constrained gradient flow from the lost arch along its unstable mode) lands on a stable curl at
the right support, contacts (29, 40), (30, 40), energy -0.102412, the lowest-energy stable state known there.
``discover`` on main (ee6fc59) returned 21 states without it (lowest -0.09967, a double strand): no seed
reached it.  The references here are that landing (an independent route: a gradient flow, not a seed) and the
bead model run from the found state (an independent integrator of the same physics: it must stay there).
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import Stable, discover
from eqopt.discovery.curls import curl_shape, curl_shapes
from eqopt.discovery.distance import duplicate_distance, mirror_nodes, state_distance
from eqopt.discovery.result import Source
from eqopt.discovery.search import _Search
from eqopt.discovery.starts import contact_seeds, perturbed, relax
from eqopt.dynamics import DynamicsOptions
from eqopt.geometry import crossing_link_pairs

#: a bead run ending this close (x0) to a state ends on it: the coverage acceptance's distance (the beads' stretch
#: bias T / EA ~ 4e-4 x0 at EA = 1000 and their contact distance ~ a few 1e-3 x0 lie well inside it)
BEAD_DISTANCE = 2e-2
#: the smallest reduced-Hessian eigenvalue of a stable state must exceed this (the curl's is 0.131; the
#: eigenvalues of a converged state carry Newton's ~1e-9 residual)
STABLE_MARGIN = 1e-6


def _tent(N=40, h=1.45):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)


def test_curl_shape_is_a_loop_held_by_the_support():
    """Geometry by construction: the ends on the supports, node N - m one link from the support (the
    string passing over it), links within 3 % of a link (chords of the arc and the resampled spiral: a 10-link
    loop's ~0.6 rad per link shortens its chord by 1 - 0.6^2 / 24 = 1.5 %), no crossing, the left curl the
    mirror image of the right one on the symmetric tent (to round-off)."""
    sc = _tent()
    N, l, m = sc.segments, sc.link_length, 10
    X = curl_shape(sc, m, 1.0, "right")
    assert X.shape == (N + 1, 2)
    assert np.allclose(X[0], 0.0, atol=1e-12) and np.allclose(X[-1], sc.span, atol=1e-12)
    links = np.hypot(*np.diff(X, axis=0).T) / l
    assert 0.97 < links.min() and links.max() < 1.0 + 1e-9
    assert abs(np.hypot(*(X[N - m] - X[N])) - l) < 1e-9 * l
    assert crossing_link_pairs(X).size == 0
    assert np.max(np.abs(X[N - m:, 0] - sc.x0)) > 0.5 * m * l / np.pi   # a loop, not a hook
    left = curl_shape(sc, m, 1.0, "left")
    assert state_distance(sc, left, mirror_nodes(sc, X)) < 1e-12
    # a string 1.2 x0 long less a quarter of it cannot reach across the chord: no curl seed
    assert curl_shapes(scene_at(eqopt.builtin_scene("tent").replace(length=1.2, segments=40), "h", 1.45)) == []
    assert len(curl_shapes(sc)) == 2 and len(curl_shapes(sc, both_ends=False)) == 1
    with pytest.raises(ValueError, match="links"):
        curl_shape(sc, 2)
    with pytest.raises(ValueError, match="end"):
        curl_shape(sc, m, end="middle")


def test_a_contact_seed_relaxes_onto_the_support_curl():
    """Fails on main (no seed reached it).  The constructed curl seeds of the symmetric tent (the right end's),
    relaxed and solved as discover's round-0 seed source does (:func:`contact_seeds` ends with them); one lands on a stable state that holds the right support against the string passing over it
    (pairs (k, N) and (k + 1, N)), passes the independent check, is stable by the reduced Hessian, lies below
    the double strand eqopt.solve reaches (-0.09967 on main: the lowest state main's discover returned), and the
    bead model run from it perturbed by 1e-2 x0 comes back to it."""
    sc = _tent()
    N = sc.segments
    S = _Search(sc, eqopt.SolveOptions(stability=True, descend=False, verify=False, restart=False), None)
    S.begin(Source.CONTACT_SEED)
    seeds = [(n, name) for name, n in contact_seeds(sc, symmetric=S.symmetric) if "held by the support" in name]
    assert seeds and S.symmetric
    S.relax_and_solve_many(seeds, deflate=False)
    S.end()
    curls = [r for r, _s, _h in S.found if Stable.of(r) is Stable.STABLE
             and any(c.j == N and N // 2 < c.i < N - 3 for c in r.contacts)]
    assert curls, [(h, [(c.i, c.j) for c in r.contacts]) for r, _s, h in S.found]
    curl = min(curls, key=lambda r: r.energy)
    assert curl.status is eqopt.Status.SOLVED
    assert float(np.min(curl.stability.eigenvalues)) > STABLE_MARGIN
    strand = eqopt.solve(sc, options=eqopt.SolveOptions(stability=True, verify=False))
    assert strand.success and curl.energy < strand.energy - 1e-3
    back = relax(sc, perturbed(sc, curl.nodes, np.random.default_rng(7), 1e-2), max_time=60.0,
                 options=DynamicsOptions())
    assert state_distance(sc, back.nodes, curl.nodes) < BEAD_DISTANCE


@pytest.mark.slow
def test_discover_returns_the_curl_the_landing_reaches():
    """The reference: the down sweep's landing at h/g = 1.45 (the brief of issue 20).  discover must return a
    state within the duplicate distance (l / 10) of it, at its energy (one active set solved twice by Newton to
    its 1e-9 residual: 1e-8), and it must be the lowest-energy stable state discover returns."""
    tent = eqopt.builtin_scene("tent").replace(segments=40)
    sw = eqopt.sweep(tent, "h", np.linspace(1.3, 2.0, 15), directions="down", land=True, verify=False,
                     progress=False)
    landed = next(p for p in sw.points if abs(p.value - 1.45) < 1e-9)
    sc = scene_at(tent, "h", 1.45)
    assert {(int(i), int(j)) for i, j, _f in landed.contacts} == {(29, 40), (30, 40)}
    ref_energy = next(r.energy for r in sw.records if abs(r.value - 1.45) < 1e-9 and r.direction == "down")
    found = discover(tent, parameter="h", value=1.45, verify=False)
    near = [s for s in found.states if state_distance(sc, s.result.nodes, landed.nodes, mirror=True)
            <= duplicate_distance(sc)]
    assert near, found.summary()
    assert near[0].stable is Stable.STABLE and abs(near[0].energy - ref_energy) < 1e-8
    stable = [s.energy for s in found.states if s.stable is Stable.STABLE]
    assert near[0].energy <= min(stable) + 1e-12
