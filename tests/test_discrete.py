"""The discrete load model, the independent check and the geometric queries.

References: finite differences (central, step 1e-6, so truncation error ~1e-12 relative) for the force
Jacobian and the energy gradient; exact statics for a hand-built chain.
"""

import math

import numpy as np
import pytest

from eqopt import Bridge, Gravity, Pressure, Scene, Weight, Wind
from eqopt.check import check_equilibrium
from eqopt.discrete import LoadModel, shoelace_area, turning_angles
from eqopt.geometry import close_node_pairs, crossing_link_pairs

FD_STEP = 1e-6
FD_RTOL = 1e-7  # central differences with h = 1e-6 on O(1) quantities leave ~1e-10; 1e-7 leaves margin


def _fd_jacobian(fun, r):
    x = r.ravel()
    cols = []
    for k in range(x.size):
        xp, xm = x.copy(), x.copy()
        xp[k] += FD_STEP
        xm[k] -= FD_STEP
        cols.append((fun(xp.reshape(r.shape)).ravel() - fun(xm.reshape(r.shape)).ravel()) / (2 * FD_STEP))
    return np.column_stack(cols)


@pytest.mark.parametrize("load", [Gravity(1), Pressure(0.7), Bridge(1.3), Wind(0.9),
                                  Gravity(1) - Bridge(1.2) + Wind(0.4) - Pressure(0.3)])
def test_force_jacobian_matches_finite_differences(load):
    rng = np.random.default_rng(1)
    N = 9
    model = LoadModel.from_load(load, 1.5, N)
    r = np.cumsum(rng.normal(scale=0.15, size=(N + 1, 2)) + [0.15, 0.0], axis=0)
    J = model.force_jacobian(r).toarray()
    Jfd = _fd_jacobian(model.forces, r)
    scale = max(np.abs(Jfd).max(), 1.0)
    np.testing.assert_allclose(J, Jfd, atol=FD_RTOL * scale)


@pytest.mark.parametrize("load", [Gravity(1.2), Pressure(0.7), Gravity(1) - Pressure(0.8), Weight([1.0, 3.0])])
def test_conservative_forces_are_minus_energy_gradient(load):
    rng = np.random.default_rng(2)
    N = 8
    model = LoadModel.from_load(load, 1.5, N)
    r = rng.normal(size=(N + 1, 2))
    grad = _fd_jacobian(lambda q: np.array([model.energy(q)]), r).reshape(-1, 2)
    np.testing.assert_allclose(-grad[1:-1], model.forces(r)[1:-1], atol=FD_RTOL * 10)


def test_total_weight_and_pressure_resultant():
    # Total weight = integral of g(s) ds: for g(sigma) = 1 + 2 sigma on L = 2, exactly 2 * (1 + 1) = 4
    # (Simpson's rule is exact for linear profiles).
    model = LoadModel.from_load(Weight(lambda s: 1 + 2 * s), 2.0, 10)
    assert model.link_weight.sum() == pytest.approx(4.0, rel=1e-14)
    # Uniform pressure on a closed-form semicircle polygon: the resultant of h/2 * rotated chords
    # equals h times the chord of the polygon, rotated (here the chord is (2R, 0) -> resultant (0, -2 R h)).
    R, N, h = 1.0, 32, 0.5
    phi = np.linspace(math.pi, 2 * math.pi, N + 1)
    r = np.column_stack([R * np.cos(phi), R * np.sin(phi)])
    F = LoadModel.from_load(Pressure(h), math.pi * R, N).forces(r)
    np.testing.assert_allclose(F.sum(axis=0), [0.0, -2 * R * h], atol=1e-14)
    assert shoelace_area(r) == pytest.approx(0.5 * N * R ** 2 * math.sin(math.pi / N), rel=1e-14)


def test_wind_load_is_normal_to_taut_links():
    model = LoadModel.from_load(Wind(1.0), 1.0, 4)
    l = 0.25
    a = 0.4
    r = np.array([[k * l * math.cos(a), k * l * math.sin(a)] for k in range(5)])
    F = model.forces(r)
    t = np.array([math.cos(a), math.sin(a)])
    np.testing.assert_allclose(F @ t, 0.0, atol=1e-15)
    # magnitude per interior node: w * l * cos^2(a)
    np.testing.assert_allclose(np.hypot(*F[1:-1].T), l * math.cos(a) ** 2, rtol=1e-14)


def _two_link_chain(g=1.0, depth=0.3):
    """A V-shaped chain of 2 links: exact statics of the apex node under its lumped weight."""
    half = 0.5
    l = math.hypot(half, depth)
    scene = Scene(2 * l, (1.0, 0.0), Gravity(g), segments=2, self_contact=False)
    nodes = np.array([[0.0, 0.0], [half, -depth], [1.0, 0.0]])
    W = g * l  # apex carries half of each link's weight
    T = W / (2 * depth / l)  # 2 T sin(beta) = W
    return scene, nodes, np.array([T, T])


def test_check_accepts_exact_statics_and_rejects_perturbations():
    scene, nodes, T = _two_link_chain()
    res = check_equilibrium(scene, nodes, T)
    assert res.ok, res.failures
    assert res.force < 1e-14
    bad = check_equilibrium(scene, nodes, T * 1.01)
    assert not bad.ok and any("force" in f for f in bad.failures)
    comp = check_equilibrium(scene, nodes, -T)
    assert not comp.ok and any("compression" in f for f in comp.failures)
    stretched = nodes.copy()
    stretched[1, 1] -= 1e-3
    assert not check_equilibrium(scene, stretched, T).ok


def test_check_rejects_crossings_and_bad_shapes():
    scene = Scene(4.0, (1.0, 0.0), Gravity(1), segments=4, self_contact=False)
    # a figure-eight: links 0 and 2 cross
    nodes = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0]]) * 0.7
    nodes[-1] = [1.0, 0.0]
    res = check_equilibrium(scene, nodes, np.ones(4))
    assert res.self_intersections >= 1 and not res.ok
    res = check_equilibrium(scene, nodes[:-1], np.ones(4))
    assert not res.ok and res.failures == ("shape or non-finite values",)


def test_geometry_queries_scale_and_find_pairs():
    # A zig-zag folded back on itself: nodes i and j = 2M - i are at distance 0.1 apart.
    M = 50
    x = np.concatenate([np.linspace(0, 1, M + 1), np.linspace(1, 0, M + 1)[1:]])
    y = np.concatenate([np.zeros(M + 1), np.full(M, 0.1)])
    r = np.column_stack([x, y])
    pairs = close_node_pairs(r, 0.1 + 1e-9)
    assert all(b - a >= 2 for a, b in pairs)
    assert len(pairs) >= M - 1
    assert crossing_link_pairs(r).shape == (0, 2)
    r2 = r.copy()
    r2[M + 10:, 1] *= -1  # flip part of the upper strand through the lower one
    assert crossing_link_pairs(r2).shape[0] >= 1


def test_turning_angles_of_a_polygon():
    phi = np.linspace(0, math.pi, 11)
    r = np.column_stack([np.cos(phi), np.sin(phi)])
    np.testing.assert_allclose(turning_angles(r), math.pi / 10, rtol=1e-13)


@pytest.mark.parametrize("n, radius", [(2, 0.1), (10, 0.3), (100, 0.05), (1000, 0.02), (50, 10.0), (40, 1e-30),
                                       (300, 0.0)])
def test_pairs_within_matches_a_kd_tree(n, radius):
    """The cell-grid pair search (eqopt.geometry.pairs_within) against scipy's k-d tree (an independent
    implementation of the same query: distance <= radius), on random points and a coincident pair."""
    from scipy.spatial import cKDTree
    from eqopt.geometry import pairs_within

    pts = np.random.default_rng(n).random((n, 2))
    pts[-1] = pts[0]  # a coincident pair: found at every radius, including 0
    ref = np.sort(cKDTree(pts).query_pairs(radius, output_type="ndarray").reshape(-1, 2), axis=1)
    got = pairs_within(pts, radius)
    assert np.all(got[:, 0] < got[:, 1])
    assert sorted(map(tuple, got.tolist())) == sorted(map(tuple, ref.tolist()))
    with pytest.raises(ValueError, match="finite"):
        pairs_within(np.vstack([pts, [np.nan, 0.0]]), radius)
