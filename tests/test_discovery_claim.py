"""discover's stability claim under a live load: the damped linearisation (eqopt.discovery.result.stability_claim).

References, none taken from the code under test:

* **The algebra of s^2 + gamma s + nu = 0** (Routh-Hurwitz for a complex coefficient): both roots have Re s < 0
  iff Re nu > 0 and (Im nu)^2 < gamma^2 Re nu.  With gamma = 2 and Re nu = 4 the boundary is |Im nu| = 4; the roots
  themselves are checked against numpy.roots of the polynomial.
* **The bead model's own linearisation** (eqopt.dynamics.linear.bead_linearisation: a central-difference Jacobian
  of the bead forces - springs of EA = 1000, the wind on the stretched links, no constraint - at the bead model's
  own equilibrium near the state), an independent route to the small motions of the damped beads.  Measured
  (g - w at w/g = 1.5, N = 30, discover seed 1): its max Re s agrees with the damped claim's to 2e-3 (stretch
  T / EA), and the smallest |max Re s| of the 20 states is 0.054, so its sign is the claim's sign (tolerance
  1e-2: five times the measured difference, five times below the smallest rate).  Newton finds no bead
  equilibrium near 4 of the 20 (kinked, max Re s 2 - 4.6: unstable by both routes).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import eqopt
from eqopt.discovery import discover
from eqopt.discovery.polish import polish
from eqopt.discovery.result import CLAIM_DAMPING, LinearisationKind, Stable, damped_growth_rate, stability_claim
from eqopt.dynamics.linear import bead_linearisation, stiffness_to_nu
from eqopt.result import Stability


def wind(N=30, w=1.5):
    return eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1) - w * eqopt.Wind(1), segments=N, self_contact=True,
                       name="g-w")


def test_damped_growth_rate_is_the_largest_real_root_and_crosses_zero_on_the_routh_hurwitz_boundary():
    g = 2.0
    for nu in (4 + 3.9j, 4 + 4.1j, 4 - 3j, 0.3 + 0j, -0.5 + 0j, 9 + 0j):
        roots = np.roots([1.0, g, nu])
        assert damped_growth_rate([nu], g) == pytest.approx(float(np.max(roots.real)), abs=1e-12)
    assert damped_growth_rate([4 + 3.9j], g) < 0 < damped_growth_rate([4 + 4.1j], g)   # |Im nu| = gamma sqrt(Re nu)
    assert damped_growth_rate([], g) == -np.inf


@pytest.fixture(scope="module")
def wind_state():
    res = eqopt.solve(wind(), stability=True)
    assert res.success and not res.scene.load.is_conservative
    return res


@pytest.mark.parametrize("imag, damped", [(3.9, Stable.STABLE), (4.1, Stable.UNSTABLE)])
def test_a_live_load_claim_is_the_damped_linearisation_and_keeps_the_undamped_verdict(wind_state, imag, damped):
    # a flutter pair nu = 4 +- i imag (in the bead model's units) beside a stiff real mode: undamped it is flutter
    # (eqopt.stability: unstable); with the bead damping gamma = 2 it decays iff imag < 4 (the boundary above)
    assert CLAIM_DAMPING == 2.0
    nu = np.array([4 - 1j * imag, 4 + 1j * imag, 30.0])
    res = replace(wind_state, stability=Stability("unstable", nu / stiffness_to_nu(wind_state.scene), "test",
                                                  "flutter (complex eigenvalues)"))
    claim = stability_claim(res)
    assert claim.linearisation is LinearisationKind.DAMPED and claim.undamped is Stable.UNSTABLE
    assert claim.stable is damped
    assert claim.growth_rate == pytest.approx(float(np.max(np.roots([1.0, 2.0, 4 + 1j * imag]).real)), abs=1e-9)
    assert (claim.describe() != "") == (damped is Stable.STABLE)   # both claims written out where they differ


def test_a_conservative_claim_is_the_hessian_verdict():
    res = eqopt.solve(eqopt.builtin_scene("tent").replace(segments=20), stability=True)
    claim = stability_claim(res)
    assert claim.linearisation is LinearisationKind.HESSIAN
    assert claim.stable is claim.undamped is Stable.of(res) and claim.describe() == ""
    with pytest.raises(ValueError, match="damping"):
        stability_claim(res, damping=0.0)


@pytest.mark.slow
def test_discover_wind_claims_agree_with_the_bead_models_own_linearisation():
    found = discover(wind(), verify=False, seed=1)
    flipped = compared = 0
    for s in found.states:
        try:
            bead, _ = bead_linearisation(found.scene, s.nodes)
        except RuntimeError:   # no bead equilibrium near it (measured: 4 strongly unstable kinked states, Re s > 2)
            assert s.stable is Stable.UNSTABLE and s.growth_rate > 1.0, (s.index, s.growth_rate)
            continue
        compared += 1
        rate = bead.growth_rate()
        assert abs(rate - s.growth_rate) < 1e-2, (s.index, rate, s.growth_rate)
        assert (s.stable is Stable.STABLE) == (rate < 0), (s.index, s.stable, rate)
        if s.stable is Stable.STABLE and s.stable_undamped is Stable.UNSTABLE:
            flipped += 1
            assert "unstable undamped" in found.stability_note(s.index)
            d = s.as_dict()
            assert d["stable"] == "stable" and d["stable_undamped"] == "unstable" and d["growth_rate"] < 0
            if flipped == 1:   # a bead rest polished onto it reports the same claim (the coverage study's label)
                pol = polish(found.scene, s.nodes, [s.result])
                assert pol.known == 0 and pol.stable is Stable.STABLE
    # measured 9 of the 20 (undamped flutter slower than the damping); without the damped claim the assertion on
    # the bead model's sign fails for each of them
    assert flipped >= 3 and compared >= 12


def test_a_singular_bead_jacobian_is_the_documented_runtime_error(monkeypatch):
    # measured: a tent h/g = 1.6 contact state (N = 30) gave an exactly singular central-difference Jacobian, and
    # numpy's LinAlgError escaped bead_linearisation (and would escape the rest check of simulate, which catches
    # RuntimeError); here the solve is made to fail the same way
    res = eqopt.solve(wind(), stability=True)

    def singular(*_args, **_kw):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr("eqopt.dynamics.spectrum.np.linalg.solve", singular)
    with pytest.raises(RuntimeError, match="singular force Jacobian"):
        bead_linearisation(res.scene, res.nodes)
