"""rtol= in sweep (and so in grid, which runs sweeps): every point meets the requested accuracy, and the
N found at one point is reused by the next, warm-started from its re-sampled shape.

Reference: the closed-form catenary (tests/cases.py, independent of eqopt's solvers), compared at the
nodes (positions relative to x0) and the link midpoints (tensions relative to the largest tension) - the
same measure ``rtol`` is defined on.  The bar is rtol itself: the estimate is Richardson's from two
levels and rtol is met when the estimate is, so a true error above rtol would be a real failure.
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Scene

from cases import catenary, catenary_positions

RTOL = 1e-6


def _true_error(nodes, tension, L):
    cat = catenary(L, 1.0, 0.0, 1.0)
    n = nodes.shape[0] - 1
    s = np.linspace(0.0, L, n + 1)
    mids = 0.5 * (s[:-1] + s[1:])
    pos = float(np.max(np.hypot(*(nodes - catenary_positions(cat, s)).T)))
    ten = float(np.max(np.abs(tension - cat.tension(mids)))) / float(np.max(np.abs(tension)))
    return max(pos, ten)


@pytest.mark.slow  # slow: seven adaptive-N solves up to N ~ 10^3 and the cold reference
def test_catenary_sweep_over_length_meets_rtol_at_every_point():
    values = np.linspace(1.2, 1.8, 7)
    res = eqopt.sweep(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=60), "L", values, directions="up",
                      progress=False, rtol=RTOL)
    Ns = []
    for p in res.points:
        assert p.ok, p.record.status
        Ns.append(p.nodes.shape[0] - 1)
        assert _true_error(p.nodes, p.tension, p.value) <= RTOL, (p.value, Ns[-1])
    # N never shrinks along the sweep (it is reused) and grows with L/x0 (the error does)
    assert all(b >= a for a, b in zip(Ns, Ns[1:])) and Ns[0] > 60
    # the point's N is the one solve(rtol=) would choose from scratch, or the larger one carried over
    cold = eqopt.solve(Scene(values[0], (1.0, 0.0), Gravity(1.0), segments=60), rtol=RTOL)
    assert Ns[0] == cold.scene.segments


def test_warm_rtol_solve_reuses_the_previous_N():
    prev = eqopt.solve(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=60), rtol=RTOL)
    nxt = eqopt.solve(Scene(1.52, (1.0, 0.0), Gravity(1.0), segments=60), rtol=RTOL, warm_start=prev)
    assert nxt.success and nxt.scene.segments == prev.scene.segments
    assert nxt.error.relative <= RTOL and nxt.evidence.accuracy.met
    assert _true_error(nxt.nodes, nxt.tension, 1.52) <= RTOL


def test_grid_passes_rtol_to_its_sweeps():
    """A grid line at h = 0 (gravity alone): its sag meets rtol against the closed form; at N = 40 without
    rtol it is ~1e-4 off (so the test fails if rtol does not reach the line's solves)."""
    cat = catenary(1.3, 1.0, 0.0, 1.0)
    exact_sag = float(-np.min(catenary_positions(cat, np.linspace(0.0, 1.3, 20001))[:, 1]))
    args = (Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=40), "h", [0.0], [1.3])
    with_rtol = eqopt.grid(*args, workers=1, progress=False, exact_ranges=False, rtol=1e-5)
    without = eqopt.grid(*args, workers=1, progress=False, exact_ranges=False)
    (rec,), (plain,) = with_rtol.lines[0], without.lines[0]
    assert rec.status == "solved" and abs(rec.sag - exact_sag) <= 1e-5
    assert abs(plain.sag - exact_sag) > 1e-5
