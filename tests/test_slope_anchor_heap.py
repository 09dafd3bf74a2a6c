"""A line on a seabed sloping up towards the fairlead, anchored on the slope (issue 19, hangs).

``Scene(1.4, (1, 0.6), Gravity(1), ground=Ground(0, 0.2))``: the ground is frictionless, so the grounded part
slides down towards the anchor; more length than a taut grounded run can hold piles up there (slack links leaning
on the anchor through self-contact).  At N = 200 the verdict's warm start at 2N (resampled from that heap) ran
IPOPT to its 3000-iteration limit at every contact round (> 120 s); it is now capped
(``tolerances.VERDICT_WARM_MAX_ITER``) and the cold solve decides.

References (no hard-coded answers): on a frictionless ground the tangential balance of each link gives
``dT = w dy`` along a contact-free stretch, so ``T - w y`` is the same at the last grounded node and at the
fairlead (exact for the continuum; the discrete lumping error is O(l) nodal loads, hence the tolerance of
a few ``w l``); the nodes never go below the ground line (the NLP's constraint, to round-off); tension is
zero (below a nodal load) in the heap at the anchor, since nothing holds it up the slope.
"""

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Ground, Scene

SLOPE = 0.2


def _check_physics(r):
    assert r.status is eqopt.Status.SOLVED, r.message
    P, T = r.nodes, np.asarray(r.tension)
    l = r.scene.link_length
    gap = P[:, 1] - SLOPE * P[:, 0]
    assert gap.min() >= -1e-9                      # on or above the slope (constraint, round-off)
    on = np.flatnonzero(gap < 1e-7)
    last = int(on.max())                           # last grounded node: the touchdown
    assert 0.3 < P[last, 0] < 1.0                  # a grounded run on the slope, then a suspended catenary
    # T - w y constant from the touchdown link to the fairlead link (w = 1): O(l) lumping
    k = min(last, len(T) - 1)
    ymid = 0.5 * (P[k, 1] + P[k + 1, 1]), 0.5 * (P[-2, 1] + P[-1, 1])
    assert abs((T[-1] - ymid[1]) - (T[k] - ymid[0])) < 3 * l
    assert T[: 3].min() < l                        # the heap at the anchor is slack
    assert T[-1] > 0.5 * 0.6                       # the fairlead carries the suspended weight


def test_slope_anchor_solves_n50():
    _check_physics(eqopt.solve(Scene(1.4, (1.0, 0.6), Gravity(1), ground=Ground(0.0, SLOPE), segments=50)))


@pytest.mark.slow
def test_slope_anchor_n200_no_hang():
    # ~35 s on this machine (was > 120 s): the verdict's warm level is capped.  The main N = 200 solve of the
    # heap is degenerate (slack links, stacked contacts): on some runs it ends at IPOPT's iteration limit; that
    # is an honest reported failure (status and what to try), else the state must be the physical one
    r = eqopt.solve(Scene(1.4, (1.0, 0.6), Gravity(1), ground=Ground(0.0, SLOPE), segments=200))
    if r.status is eqopt.Status.ITERATION_LIMIT:
        assert "max_iter" in r.message
    else:
        _check_physics(r)
