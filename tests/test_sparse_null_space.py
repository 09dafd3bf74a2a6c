"""The O(N) null-space estimate of the equations back-end against a dense SVD (the reference).

:func:`eqopt.solvers.newton.linalg.smallest_singular_values` replaces ``scipy.linalg.svdvals``
(98 % of the time at N = 500 before issue 9).  Reference: LAPACK's dense SVD of the same matrix,
computed here.  Tolerances: the estimate is a Rayleigh-Ritz upper bound converging like
(sigma_i / sigma_{k+1})^(2 sweeps), so well separated values agree to ~1e-8 relative (clustered ones are upper bounds); exact null
vectors come out at round-off (<= 1e-12 of the largest).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from eqopt.loads import Bridge, Gravity
from eqopt.scene import Scene
from eqopt.solve import solve
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.equations import ConstraintSet, kkt_system
from eqopt.solvers.newton.linalg import smallest_singular_values


def test_smallest_singular_values_match_dense_svd_on_a_newton_matrix():
    """A converged g - 0.5p state at N = 60: its Newton matrix's four smallest singular values."""
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.5), segments=60), method="equations")
    p = DiscreteProblem.from_scene(res.scene)
    cons = ConstraintSet.build(p, None)
    lam = np.zeros(cons.size)
    lam[:60] = res.tension / p.tension_unit
    active = np.zeros(cons.size, dtype=bool)
    active[:60] = True
    _, J, _, _ = kkt_system(p, cons, res.nodes / p.length_unit, lam, active)
    s_ref = np.sort(sla.svdvals(J.toarray()))
    s, smax = smallest_singular_values(J, 4)
    np.testing.assert_allclose(s, s_ref[:4], rtol=1e-6)
    assert smax == np.float64(smax) and 0.5 * s_ref[-1] <= smax <= 1.0 + 1e-9 * s_ref[-1] + s_ref[-1]


def test_exact_null_space_is_found_at_round_off():
    """A banded matrix with two exactly zero singular values (two zero rows/columns), n = 400."""
    n = 400
    rng = np.random.default_rng(3)
    A = sp.diags([rng.uniform(1, 2, n), rng.uniform(-0.3, 0.3, n - 1), rng.uniform(-0.3, 0.3, n - 1)],
                 [0, 1, -1], format="lil")
    for k in (17, 250):
        A[k, :] = 0.0
        A[:, k] = 0.0
    A = A.tocsc()
    s, smax = smallest_singular_values(A, 4)
    s_ref = np.sort(sla.svdvals(A.toarray()))
    assert np.all(s[:2] <= 1e-12 * s_ref[-1])
    # the next values are clustered (0.83, 0.84, ...), so a few sweeps do not resolve them; Ritz
    # values are upper bounds, and what the null-space count needs is that they are far from zero
    assert np.all(s[2:] >= s_ref[2:4] * (1 - 1e-12)) and np.all(s[2:] > 1e-3 * s_ref[-1])
    # sigma_max: 12 power steps from a random start, a lower bound; it only scales the 1e-9 null threshold
    assert 0.9 * s_ref[-1] <= smax <= s_ref[-1] * (1 + 1e-12)
