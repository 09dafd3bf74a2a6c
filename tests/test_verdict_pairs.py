"""The verdict's resampled start of a self-contact state carries its contact pairs (eqopt.verdict._with_contact_pairs).

References: the definition - every node pair of the resampled start closer than the contact distance of its own N
with the self-contact loop's margin, and no other - checked by brute force over all node pairs; and, at N = 400
(g - h inside its exact range), the second resolution N = 200 solved from that start by the warm route alone
(restart=False, the verdict's own options) is a state in self-contact the independent check accepts (its own
tolerances); from the start without pairs that route ends at its iteration limit (measured), and the verdict fell
back to a cold solve with the pressure ramp, 2.8 s of its 3.1 s on that point."""

import numpy as np
import pytest

from eqopt import Gravity, Pressure, Scene, solve
from eqopt import tolerances as tol
from eqopt.accuracy import resampled
from eqopt.options import SolveOptions
from eqopt.pipeline.core import solve_discrete
from eqopt.result import Regime
from eqopt.solvers.settings import CONTACT
from eqopt.verdict import _with_contact_pairs


def _contact_state(N):
    result = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(1.3), segments=N), verify=False, stability=False)
    assert result.success and result.contacts
    return result


def test_resampled_self_contact_start_has_exactly_the_close_pairs():
    start = _with_contact_pairs(resampled(_contact_state(60), 30))
    assert start.contacts == ()      # the fine state's contacts number the fine nodes
    r = start.nodes
    radius = tol.CONTACT_DISTANCE * (1.0 + CONTACT.margin) * start.scene.link_length
    i, j = np.triu_indices(len(r), k=2)
    want = {(int(a), int(b)) for a, b in zip(i, j) if np.hypot(*(r[a] - r[b])) < radius}
    got = {(int(a), int(b)) for a, b in start.warm.pairs()}
    assert want and got == want


def test_a_state_without_contacts_is_left_as_it_is():
    result = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(0.4), segments=40), verify=False, stability=False)
    start = resampled(result, 20)
    assert _with_contact_pairs(start) is start


@pytest.mark.slow
def test_second_resolution_from_the_start_with_pairs_is_a_contact_state():
    start = _with_contact_pairs(resampled(_contact_state(400), 200))
    opts = SolveOptions(method="nlp", restart=False, stability=False, max_iter=tol.VERDICT_WARM_MAX_ITER)
    coarse = solve_discrete(start.scene, opts, warm_start=start)
    assert coarse.success and coarse.residuals.ok and coarse.discrete_regime is Regime.SELF_CONTACT
