"""Hopf (flutter) points along traced branches (eqopt.continuation.hopf) and the bead model's linearisation.

References, none taken from the code under test:

* **Symmetry** (conservative g - h): the linearised force of weight and pressure is the Hessian of a
  potential, so the reduced stiffness is symmetric to round-off and every nu is real: s is real or has
  Re s = -gamma / 2, and no Hopf point can exist.  A zero crossing of max Re s there is a real eigenvalue
  (the arch's symmetry-breaking branch point at h/g = L/x0 = 1.5: horizontal end tangents, exact for the
  continuum; 1.49826 for N = 30).
* **The quadratic eigenproblem's algebra**: at a damped Hopf point s = i omega solves
  s^2 + gamma s + nu = 0, i.e. nu = omega^2 - i gamma omega: Re nu = omega^2 and |Im nu| = gamma omega
  (checked to round-off), and a damped crossing needs (Im nu)^2 = gamma^2 Re nu > 0, so with
  mass-proportional damping the damped Hopf point lies past the undamped flutter onset (Im nu = 0 there).
* **Direct bead simulations** (eqopt.dynamics.simulate, an independent time integrator of the full
  nonlinear bead model) on each side of the bead model's own damped Hopf point: the envelope of the deviation
  from the bead equilibrium must decay on one side and grow on the other, at the linear rate Re s
  (measured on g - p, L/x0 = 1.5, N = 50: -1.03 vs -1.00, -0.62 vs -0.52, +0.55 vs +0.60, +1.36 vs +1.34 at
  p/g = 1.545, 1.535, 1.5175, 1.51; tolerance 0.2: the envelope is read from half-time windows of an
  oscillation of period ~1.4, so its slope carries an error ~0.1).
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation import trace
from eqopt.continuation.hopf import HopfKind, LinearModel, hopf_scan, linearise
from eqopt.dynamics import DynamicsOptions
from eqopt.dynamics.linear import bead_linearisation, simulated_growth


def arch(N=30, **load):
    return eqopt.builtin_scene("tent").replace(segments=N, self_contact=False, load=eqopt.Load(g=1.0, **load))


@pytest.fixture(scope="module")
def pressure_arch():
    # down from the inflated arch through its symmetry-breaking branch point at h/g = 1.5
    return trace(arch(), "h", 2.5, 1.35, ds=0.05, ds_max=0.05, max_points=80, stability=False)


def test_conservative_linearisation_is_symmetric(pressure_arch):
    for p in pressure_arch.points[::4]:
        K = linearise(p.equilibrium).stiffness
        assert np.max(np.abs(K - K.T)) <= 1e-10 * np.max(np.abs(K))   # round-off of a symmetric assembly


@pytest.mark.slow  # slow: three eigenvalue scans of the whole traced arch (reference case)
def test_no_hopf_point_for_gravity_and_pressure(pressure_arch):
    assert pressure_arch.branch_points, pressure_arch.message
    for damping in (0.0, None):
        scan = hopf_scan(pressure_arch, damping)
        assert not scan.points, [(p.kind, p.value) for p in scan.points]
        assert np.all(scan.max_imag_nu <= 1e-8)                      # every nu real
    # the damped test does cross zero - at the branch point, by a real eigenvalue (a divergence, not Hopf)
    scan = hopf_scan(pressure_arch)
    bp = pressure_arch.branch_points[0].value
    assert len(scan.divergences) == 1 and abs(scan.divergences[0] - bp) < 0.05
    assert abs(bp - 1.5) < 5e-3     # the discrete branch point: 1.49826 at N = 30, O(1/N^2) from 1.5


@pytest.fixture(scope="module")
def bridge_arch():
    # the g - p arch from p/g = 1.6 down towards the upward wedge at p/g = L/x0 = 1.5 (N = 30)
    return trace(arch(), "p", 1.6, 1.5, ds=0.01, ds_max=0.01, max_points=60, stability=False)


@pytest.mark.parametrize("model", [LinearModel.INEXTENSIBLE, LinearModel.BEAD])
def test_bridge_arch_has_a_damped_hopf_point(bridge_arch, model):
    scan = hopf_scan(bridge_arch, model=model)          # the bead model's own damping, 2
    assert scan.damping == DynamicsOptions().damping
    assert len(scan.points) == 1, [(p.value, p.located) for p in scan.points]
    hp = scan.points[0]
    assert hp.kind is HopfKind.DAMPED and hp.located and 1.5 < hp.value < 1.6
    # the trace points on either side decay / grow
    lo, hi = hp.bracket
    rates = dict(zip(scan.values, scan.growth_rate))
    assert rates[lo] * rates[hi] < 0
    # at the located point a pair sits on the imaginary axis: s = +-i omega, nu = omega^2 - i gamma omega
    lin = linearise(hp.equilibrium, 2.0) if model is LinearModel.INEXTENSIBLE else \
        bead_linearisation(hp.equilibrium.scene, hp.equilibrium.nodes)[0]
    s = lin.eigenvalues()
    assert abs(s[0].real) < 1e-6 * np.max(np.abs(s.imag))
    assert hp.frequency == pytest.approx(abs(s[0].imag), rel=1e-9) and hp.frequency > 0
    nu = lin.nu
    k = int(np.argmin(np.abs(nu - (hp.frequency ** 2 - 2j * hp.frequency))))
    assert abs(nu[k].real - hp.frequency ** 2) < 1e-6 * abs(nu[k])
    assert abs(abs(nu[k].imag) - 2.0 * hp.frequency) < 1e-6 * abs(nu[k])


@pytest.mark.parametrize("model", [LinearModel.INEXTENSIBLE, pytest.param(LinearModel.BEAD, marks=pytest.mark.slow)])
def test_undamped_flutter_starts_before_the_damped_hopf_point(bridge_arch, model):
    damped = hopf_scan(bridge_arch, model=model).points[0]
    undamped = hopf_scan(bridge_arch, 0.0, model=model)
    assert undamped.points and undamped.points[0].kind is HopfKind.UNDAMPED
    onset = undamped.points[0]
    # coming down in p/g the undamped system flutters first (mass-proportional damping stabilises)
    assert onset.value > damped.value
    assert onset.frequency > 0


def test_bad_input():
    with pytest.raises(ValueError, match="TraceResult"):
        hopf_scan("not a trace")
    with pytest.raises(ValueError, match="damping"):
        hopf_scan(trace(arch(10), "h", 2.5, 2.4, max_points=3, stability=False), -1.0)


@pytest.mark.slow
def test_bead_simulations_decay_and_grow_on_the_two_sides_of_the_hopf_point():
    tr = trace(arch(50), "p", 1.56, 1.5, ds=0.01, ds_max=0.01, max_points=60, stability=False)
    hp = hopf_scan(tr, model=LinearModel.BEAD).points[0]
    assert hp.located and 1.51 < hp.value < 1.55
    for side in (+0.015, -0.015):   # the trace points nearest to 0.015 above / below the Hopf point
        eq = min(tr.points, key=lambda p: abs(p.value - (hp.value + side))).equilibrium
        predicted, measured = simulated_growth(eq.scene, eq.nodes)
        assert (predicted < 0) == (side > 0) and (measured < 0) == (side > 0), (side, predicted, measured)
        assert abs(measured - predicted) < 0.2, (side, predicted, measured)


def test_inverted_wind_catenary_flutters_undamped_but_not_with_the_bead_damping():
    # g - w inverted catenary (N = 30) from w/g = 4.5 down to 2.6, above where its end links go slack: two
    # frequencies coalesce near w/g = 2.67 (undamped flutter), but with gamma = 2 no pair crosses.  Cross-check
    # by the algebra of s^2 + gamma s + nu = 0: a pair crosses iff (Im nu)^2 > gamma^2 Re nu, computed here
    # from the eigenvalues directly, not from the scan's growth rates
    tr = trace(arch(30), "w", 4.5, 2.6, ds=0.05, ds_max=0.05, max_points=100, stability=False)
    assert tr.status == "stop", tr.message
    undamped = hopf_scan(tr, 0.0)
    assert len(undamped.points) == 1 and undamped.points[0].kind is HopfKind.UNDAMPED
    assert 2.6 < undamped.points[0].value < 2.75 and undamped.points[0].reliable
    damped = hopf_scan(tr)
    assert not damped.points and np.nanmax(damped.growth_rate) < 0
    for p in tr.points:
        nu = linearise(p.equilibrium).nu
        assert np.all(nu.imag ** 2 < 4.0 * nu.real), p.value


def test_hopf_point_on_an_obstacle_contact_branch_is_located():
    # the g - p arch (N = 30) pressed at its crown against a disk: every state from p/g = 1.6 down to the wedge
    # touches it at one node, so the crossing lies inside a step whose two ends share the active set and is
    # located (before: only bracketed), the disk's reaction an unknown of the chord's corrector.  References: the
    # independent check of the located state (force balance with the disk's reaction), and the growth rate at
    # the states of a separate fine trace (its own corrector, steps 1e-4), whose sign change interpolated
    # linearly converges to the located value as ds^2 (measured 3.8e-6, 5.9e-7, 9.6e-8 at ds = 4.6e-4, 1.9e-4,
    # 9.3e-5; the tolerance is 5x the last).  Without the disk the point is at 1.5248: the contact moves it.
    from eqopt.check import check_equilibrium
    disk = eqopt.Disk((0.5, 0.55339883 + 0.19), 0.2)        # 0.01 below the free arch's crown at p/g = 1.55
    sc = arch(30).replace(obstacles=[disk])
    tr = trace(sc, "p", 1.6, 1.5, ds=0.01, ds_max=0.01, max_points=80, stability=False)
    assert all(len(p.equilibrium.obstacle_contacts) == 1 for p in tr.points), tr.message
    scan = hopf_scan(tr)
    assert len(scan.points) == 1 and scan.points[0].located and scan.points[0].kind is HopfKind.DAMPED
    hp = scan.points[0]
    eq = hp.equilibrium
    assert len(eq.obstacle_contacts) == 1 and eq.obstacle_contacts[0].force > 0
    assert check_equilibrium(eq.scene, eq.nodes, eq.tension, eq.contacts, eq.obstacle_contacts).ok
    fine = trace(sc, "p", hp.value + 5e-4, hp.value - 5e-4, ds=1e-4, ds_max=1e-4, max_points=30, stability=False)
    v = fine.column("value")
    g = np.array([linearise(p.equilibrium, 2.0).growth_rate() for p in fine.points])
    k = int(np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0])
    reference = v[k] - g[k] * (v[k + 1] - v[k]) / (g[k + 1] - g[k])
    assert abs(reference - hp.value) < 5e-7
    assert abs(hp.value - 1.5248) > 1e-2


@pytest.mark.slow
def test_bead_simulations_confirm_the_hopf_point_on_the_disk():
    # the disk-capped arch above with the bead model's own linearisation (its Hopf point 1.5518 at N = 30); direct
    # simulations of the nonlinear bead model with the disk 0.015 above / below decay / grow at the linear rate
    # (measured -0.73 vs -0.61 and +1.16 vs +1.17; tolerance 0.2 as for the free arch: the envelope's slope)
    disk = eqopt.Disk((0.5, 0.55339883 + 0.19), 0.2)
    tr = trace(arch(30).replace(obstacles=[disk]), "p", 1.6, 1.5, ds=0.01, ds_max=0.01, max_points=80, stability=False)
    hp = hopf_scan(tr, model=LinearModel.BEAD).points[0]
    assert hp.located and 1.53 < hp.value < 1.57
    for side in (+0.015, -0.015):
        eq = min(tr.points, key=lambda p: abs(p.value - (hp.value + side))).equilibrium
        assert len(eq.obstacle_contacts) == 1
        predicted, measured = simulated_growth(eq.scene, eq.nodes)
        assert (predicted < 0) == (side > 0) and (measured < 0) == (side > 0), (side, predicted, measured)
        assert abs(measured - predicted) < 0.2, (side, predicted, measured)
