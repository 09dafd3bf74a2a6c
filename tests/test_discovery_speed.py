"""The discovery's cheap paths (issue 20 benchmark): the verdict's coarse level taken from a found state, and the
mirror-image soft-mode starts the search drops.  References: the coarse level against an independent cold solve
at the coarse N (two converged solves of one discrete problem agree to the solver tolerance, 1e-8), and the
mirror map's exact algebra (the image of state + move is state - move for a symmetric state and an
antisymmetric move)."""

import numpy as np

import eqopt
from eqopt.discovery.distance import mirror_nodes, state_distance
from eqopt.discovery.report import coarse_level as _coarse_level
from eqopt.discovery.search import _Search
from eqopt.options import SolveOptions
from eqopt.verdict import comparison_segments

OPTS = SolveOptions(stability=True, descend=False, verify=False, restart=False)


def test_coarse_level_of_a_found_state_is_the_coarse_solve_of_its_branch():
    cat = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=20)
    res = eqopt.solve(cat, verify=False)
    coarse = _coarse_level(res, OPTS)
    assert coarse is not None and coarse.success
    M = comparison_segments(20)
    assert coarse.scene.segments == M
    cold = eqopt.solve(cat.replace(segments=M), verify=False)
    # one equilibrium (the catenary): both solves converge to it, to ~1e-8 (solver tolerance); 1e-6 x0 leaves margin
    assert state_distance(coarse.scene, coarse.nodes, cold.nodes) < 1e-6


def test_mirror_images_of_soft_mode_starts_are_dropped_on_a_symmetric_scene():
    tent = eqopt.builtin_scene("tent").replace(segments=20)
    S = _Search(tent, OPTS, None)
    assert S.symmetric
    N = tent.segments
    s = np.linspace(0.0, 1.0, N + 1)
    X = np.column_stack([s * tent.x0, -0.3 * np.sin(np.pi * s)])          # a symmetric shape
    anti = np.column_stack([np.zeros(N + 1), 0.05 * np.sin(2 * np.pi * s)])  # y odd about the middle
    sym = np.column_stack([np.zeros(N + 1), 0.05 * np.sin(np.pi * s)])
    assert state_distance(tent, mirror_nodes(tent, X + anti), X - anti) < 1e-12   # the algebra the drop rests on
    kept = S.without_mirror_images([("+anti", X + anti), ("-anti", X - anti), ("+sym", X + sym), ("-sym", X - sym)])
    assert [k for k, _ in kept] == ["+anti", "+sym", "-sym"]
    other = eqopt.Scene(1.5, (1.0, 0.3), eqopt.Gravity(1), segments=20)   # sloped supports: no mirror symmetry
    S2 = _Search(other, OPTS, None)
    assert not S2.symmetric
    assert len(S2.without_mirror_images([("a", X + anti), ("b", X - anti)])) == 2


def _exploding_beads(positions):
    """A stand-in for the bead model whose run ends as a diverged wind-loaded run did (g - w, w/g = 1.5, the
    coverage study): the neighbour search raises ValueError("data must be finite") on the positions it met."""
    from eqopt.dynamics import BeadState

    class Exploding(BeadState):
        def run(self, *args, **kwargs):
            self._blown = positions
            raise ValueError("data must be finite")

        def nodes(self):
            return getattr(self, "_blown", None) if hasattr(self, "_blown") else super().nodes()
    return Exploding


def test_a_relaxation_whose_beads_diverge_is_returned_unsettled_not_raised(monkeypatch):
    """discover raised ValueError out of a g - w search when one relaxation's beads blew up between two velocity
    checks; relax must return that start as unusable (not settled, the start's own shape) instead."""
    import eqopt.discovery.starts as starts
    scene = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=10)
    start = eqopt.solve(scene, verify=False).nodes
    monkeypatch.setattr(starts, "BeadState", _exploding_beads(np.full((11, 2), np.nan)))
    out = starts.relax(scene, start)
    assert not out.settled and "diverged" in out.stopped
    assert np.array_equal(out.nodes, start)


def test_a_value_error_of_finite_beads_is_not_hidden(monkeypatch):
    """The same ValueError with finite, bounded positions is a bug, not a divergence: it propagates."""
    import pytest
    import eqopt.discovery.starts as starts
    scene = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=10)
    start = eqopt.solve(scene, verify=False).nodes
    monkeypatch.setattr(starts, "BeadState", _exploding_beads(start.copy()))
    with pytest.raises(ValueError, match="finite"):
        starts.relax(scene, start)
