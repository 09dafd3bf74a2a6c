"""The continuum draped catenary on a disk (eqopt.solvers.drape) and the fine Newton started from it.

References: the drape's own equilibrium (its reactions plus the disk's resultant, integrated independently from
the pressure p = T / R + q sin(theta), balance the weight q L), the discrete solves of the IPOPT route that the
drape start replaces (the same discrete equilibrium to round-off), and the continuum drape as the N -> infinity
limit of the discrete reactions (errors O(l^2), l = L / N).
"""

import math

import numpy as np
import pytest

import eqopt
import eqopt.solvers.multilevel as multilevel
from eqopt import Bridge, Disk, Gravity, Scene
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.drape import DRAPE_RTOL, drape, drape_start

#: the scaling benchmark's disk (off-centre: one drape, no mirror twin)
DISK = ((0.35, -0.45), 0.15)


def scene(N, disk=DISK, load=None):
    return Scene(1.5, (1.0, 0.0), load or Gravity(1.0), segments=N, obstacles=[Disk(*disk)])


def test_drape_is_an_equilibrium_of_the_continuum_string():
    """The five equations hold to DRAPE_RTOL, and the whole string's force balance (reactions + the disk's
    resultant = weight) holds to the quadrature's error (2000-point trapezoids of a smooth integrand: ~1e-7)."""
    q, L = 1.0, 1.5
    d = drape(q, L, (1.0, 0.0), *DISK)
    assert d is not None and d.turn == -1.0                  # the disk lifts the string: over its top
    assert np.max(np.abs(d.residual())) <= DRAPE_RTOL and abs(d.length - L) <= DRAPE_RTOL
    (hl, vl), (hr, vr) = d.reactions()
    th = np.linspace(d.theta1, d.theta2, 2001)
    (cx, cy), R = d.center, d.radius
    p = q * (cy + R * np.sin(th) + d.a) / R + q * np.sin(th)     # pressure on the arc (>= 0: d.valid)
    assert np.all(p >= 0.0)
    w = np.abs(np.diff(th)) * R
    fx = np.sum(0.5 * (p[1:] * np.cos(th[1:]) + p[:-1] * np.cos(th[:-1])) * w)
    fy = np.sum(0.5 * (p[1:] * np.sin(th[1:]) + p[:-1] * np.sin(th[:-1])) * w)
    assert abs(hl + hr + fx) < 1e-6 and abs(vl + vr + fy - q * L) < 1e-6
    # the tension is continuous across the touchdowns: T = q (y + a) on every piece (the frictionless disk)
    s1, s2 = d.touchdowns
    T = d.tension(np.array([s1 - 1e-9, s1 + 1e-9, s2 - 1e-9, s2 + 1e-9]))
    assert abs(T[0] - T[1]) < 1e-8 and abs(T[2] - T[3]) < 1e-8


def test_drape_start_gives_the_ipopt_routes_equilibrium():
    """At N = 1000 the drape start and the route it replaces (a coarse IPOPT level at N = 100, resampled) end at
    the same discrete equilibrium: nodes to 1e-10 x0 (both are Newton-converged states of one active set;
    measured 1e-14), the same contact nodes and stability verdict."""
    fast = eqopt.solve(scene(1000))
    assert "continuum drape" in fast.message
    saved = multilevel.drape_start
    try:
        multilevel.drape_start = lambda problem: None
        slow = eqopt.solve(scene(1000))
    finally:
        multilevel.drape_start = saved
    assert "continuum drape" not in slow.message
    assert fast.success and slow.success
    assert np.max(np.abs(fast.nodes - slow.nodes)) < 1e-10
    a, b = fast.obstacle_contacts.arrays[0], slow.obstacle_contacts.arrays[0]
    assert np.array_equal(a, b)
    assert fast.stability.verdict == slow.stability.verdict == "stable"


def test_discrete_reactions_converge_to_the_drape_as_l_squared():
    """|reaction - drape's| <= C l^2 at N = 1000, 2000, 4000: measured C = 0.11-1.4 from N = 1000 to 64000 (the
    coefficient moves with where the touchdowns fall between two nodes, studies/output/bench_disk.md), bound
    C = 3; a first-order error (a touchdown node's half link of weight, ~0.5 l) would exceed it by 100x at
    N = 1000."""
    ref = np.array(drape(1.0, 1.5, (1.0, 0.0), *DISK).reactions()).ravel()
    for N in (1000, 2000, 4000):
        r = eqopt.solve(scene(N))
        assert r.success and "continuum drape" in r.message
        err = np.max(np.abs(np.array([*r.reactions.left, *r.reactions.right]) - ref))
        assert err <= 3.0 * (1.5 / N) ** 2, (N, err)


def test_centred_disk_has_two_mirror_drapes_and_no_choice_is_made():
    """On a centred disk the symmetric drape is unstable (the string slides off to either side) and the two
    mirror drapes tie in energy: drape() returns None, the solve goes its ordinary route and ends stable."""
    disk = ((0.5, -0.4), 0.15)
    assert drape(1.0, 1.5, (1.0, 0.0), *disk) is None
    one_side = drape(1.0, 1.5, (1.0, 0.0), (0.5 + 0.02, -0.4), 0.15)   # off-centre: one of them is lower
    assert one_side is not None
    r = eqopt.solve(scene(1000, disk))
    assert r.success and "continuum drape" not in r.message and r.stability.verdict == "stable"


@pytest.mark.parametrize("case", ["wind-free dead load only", "two obstacles", "clear of the disk", "bridge"])
def test_drape_start_declines_what_it_does_not_model(case):
    if case == "two obstacles":
        sc = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=1000, obstacles=[Disk(*DISK), Disk((0.8, -0.3), 0.05)])
    elif case == "clear of the disk":
        sc = scene(1000, ((0.5, 0.3), 0.1))          # above the chord: the hanging string never touches it
    elif case == "bridge":
        sc = scene(1000, load=Gravity(1.0) - Bridge(0.3))
    else:
        sc = scene(1000)
    start = drape_start(DiscreteProblem.from_scene(sc))
    if case == "wind-free dead load only":
        nodes, T, rows = start
        assert nodes.shape == (1001, 2) and T.shape == (1000,) and len(rows) and np.all(T > 0.0)
        assert np.all(rows[:, 2] > 0.0)               # the pressure's nodal share, positive on the arc
        # nodes at the curve's arc lengths: each link is a chord, short by l^3 kappa^2 / 24 at most (kappa <= 1/R,
        # the disk's curvature being the largest on the string; 4.2e-6 l here)
        l, R = 1.5 / 1000, DISK[1]
        short = l - np.hypot(*np.diff(nodes, axis=0).T)
        assert np.all(short >= -1e-15) and np.max(short) <= 1.01 * l ** 3 / (24.0 * R * R)
    else:
        assert start is None


@pytest.mark.parametrize("turn, v", [(-1.0, [0.66, 1.4, 0.58, 0.5, 0.88]), (1.0, [0.8, -2.0, -1.0, 0.5, 0.7])])
def test_drape_jacobian_is_the_derivative_of_its_equations(turn, v):
    """The closed-form Jacobian against central differences (step 1e-6: truncation ~1e-12 x the third
    derivative, round-off ~1e-16 / 1e-6; agreement to 1e-8 of the entries' scale)."""
    from eqopt.solvers.drape import _equations
    args = (1.0, 1.5, 1.0, 0.0, 0.35, -0.45, 0.15, turn)
    _F, J = _equations(*args, *v)
    h = 1e-6
    for k in range(5):
        up, down = list(v), list(v)
        up[k] += h
        down[k] -= h
        fd = (np.array(_equations(*args, *up)[0]) - np.array(_equations(*args, *down)[0])) / (2.0 * h)
        assert np.allclose(np.array(J)[:, k], fd, rtol=1e-7, atol=1e-8), k


def test_one_blas_thread_inside_and_restored():
    from eqopt.solvers.blas_threads import _blas_thread_controls, single_blas_thread
    controls = _blas_thread_controls()
    before = [get() for get, _ in controls]
    with single_blas_thread():
        assert all(get() == 1 for get, _ in controls)
    assert [get() for get, _ in controls] == before
    assert math.isfinite(sum(before) + 0.0)
