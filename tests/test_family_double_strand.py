"""The theory's g - h candidate start is the continuum double strand with its strands staggered, a robust start.

The candidate used to be the plain downward V of length L: mirror-symmetric where the lumped double strand is not
(which strand sits higher is a broken symmetry), so round-off chose the way - a knife-edge start.  Measured (tent
g - h, L/x0 = 1.5, discover's FAMILY source: the equations back-end, then the NLP): at h/g = 1.6, N = 30, the V
perturbed by 1e-14 ended at the iteration limit for 2 of 3 seeds, by 1e-10 and 1e-8 for all 3 or 2 of 3; at N = 31,
h/g = 1.2 for 2 of the 5 sizes; at N = 50, h/g = 1.0 unperturbed.  The staggered double strand
(:func:`eqopt.theory.double_strand.staggered_nodes`, as the cold g - h solve lays it) is solved by the equations
back-end from every one of those perturbations, onto one state.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import state_distance
from eqopt.discovery.result import Source, Stable
from eqopt.discovery.search import _Search
from eqopt.families import DOUBLE_STRAND, STRAND_MIN_LINKS, candidate_starts
from eqopt.geometry import crossing_link_pairs
from eqopt.options import SolveOptions
from eqopt.theory.double_strand import double_strand

OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)
#: the robustness check's seed (tests/conftest.py) and two more; perturbation sizes (of the largest coordinate)
SEEDS = (20261224, 1, 2)
SIZES = (1e-14, 1e-12, 1e-10, 1e-8)


def _tent(ratio, N):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", ratio)


def _jitter(nodes, size, seed):
    """tests/conftest.py's perturbation: the interior nodes moved by ``size`` times the largest coordinate."""
    X = np.array(nodes, dtype=float)
    X[1:-1] += size * float(np.max(np.abs(X))) * np.random.default_rng(seed).standard_normal(X[1:-1].shape)
    return X


def _family_solve(sc, nodes, tension, name):
    """discover's FAMILY source on one candidate (the equations back-end, the NLP as its fallback)."""
    S = _Search(sc, OPTIONS, None)
    S.begin(Source.FAMILY)
    return S.solve_from(nodes, tension, name)


def test_the_candidate_is_the_continuum_double_strand_laid_staggered():
    """Tent h/g = 1.6, N = 30: one candidate, the continuum double strand (theory.double_strand: fold depth and
    strand length in closed form) laid on the links: ends at the supports, no crossing, the fold node at the
    continuum fold's depth (to a link: the layout spaces the arc evenly), the two strands (sqrt 3)/2 l apart
    across and a half link apart along (the lumped closest packing, which the layout builds: to 1e-9 l), so the
    shape is not its own mirror image (the V was, to round-off)."""
    sc = _tent(1.6, 30)
    (cand,) = candidate_starts(sc)
    assert cand.name == DOUBLE_STRAND
    X, l = cand.nodes, sc.link_length
    assert np.allclose(X[[0, -1]], [[0.0, 0.0], [1.0, 0.0]], atol=1e-12)
    assert not crossing_link_pairs(X).size and np.all(cand.tension >= 0.0)
    state = double_strand(1.6, 1.0, 1.5)
    fold = int(np.argmin(X[:, 1]))
    assert fold == 15 and X[fold, 1] == pytest.approx(-state.fold, abs=l)
    # the strand: the left one's last nodes (down to the fold) against the right one's first nodes after it
    left, right = X[fold - 1:fold + 1], X[fold + 1:fold + 3]
    assert np.allclose(right[:, 0] - left[:, 0], 0.5 * math.sqrt(3.0) * l, atol=1e-9 * l)
    assert np.allclose(right[::-1, 1] - left[:, 1], 0.5 * l, atol=1e-9 * l)
    mirror = X[::-1] * [-1.0, 1.0] + [1.0, 0.0]
    assert state_distance(sc, X, mirror) > 0.1 * l


def test_the_v_stays_where_the_strand_is_shorter_than_a_link():
    """h/g = 0.8, N = 30: the continuum strand is 0.51 l (theory.double_strand) < STRAND_MIN_LINKS: the V."""
    sc = _tent(0.8, 30)
    assert double_strand(0.8, 1.0, 1.5).strand < STRAND_MIN_LINKS * sc.link_length
    (cand,) = candidate_starts(sc)
    assert cand.name == "downward V of length L"


@pytest.mark.parametrize("ratio, N", [(1.6, 30), (1.2, 31), (1.0, 50)])
def test_the_family_source_solves_the_candidate_under_perturbation(ratio, N):
    """discover's FAMILY source from the candidate, its nodes perturbed as the robustness check does (3 seeds x
    4 sizes, 1e-14 ... 1e-8): every solve succeeds (the independent check) onto the state the unperturbed
    candidate gives (the reference) within 1e-9 x0 (Newton's residual is 1e-9; neighbouring contact states lie
    ~l/2 >= 0.01 x0 apart, eqopt.discovery.distance) - a self-contact state, stable.  N = 31: the layout for odd
    N (the left half takes the extra link).  The V failed here (module docstring)."""
    sc = _tent(ratio, N)
    (cand,) = candidate_starts(sc)
    ref = _family_solve(sc, cand.nodes, cand.tension, cand.name)
    assert ref.success and ref.residuals.ok and len(ref.contacts) >= 3 and Stable.of(ref) is Stable.STABLE
    for seed in SEEDS:
        for size in SIZES:
            res = _family_solve(sc, _jitter(cand.nodes, size, seed), cand.tension, cand.name)
            assert res.success and res.residuals.ok, (seed, size, res.message)
            assert state_distance(sc, res.nodes, ref.nodes) < 1e-9, (seed, size)
