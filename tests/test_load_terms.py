"""The load-term protocol: each term's lumping against the formulas it replaced, its Jacobian,
its CasADi forms, and the Load / LoadModel algebra built on the terms.

References: the "old" lumping below is the pre-refactoring LoadModel written out from the
discrete.py docstring (link weight, pressure h (dy, -dx), bridge (0, -p|dx|), wind
-(w/l^2) dx|dx| (-dy, dx), each half to the two end nodes).  Tolerances: the refactoring
evaluates the same floating-point expressions in the same order, so single-kind and
classical mixes agree to 1e-15 relative (a few ulps); mixes of gravity with a weight profile
sum the two link weights separately instead of summing densities first (still ~1e-16).
"""

import dataclasses
import math
import pickle

import casadi as ca
import numpy as np
import pytest

from eqopt import Bridge, Gravity, Load, Pressure, Scene, SceneError, SlopeLoad, Weight, Wind
from eqopt.discrete import LoadModel, shoelace_area

L, N = 1.7, 9


def random_nodes(rng, n=N, l=L / N, taut=False):
    ang = rng.uniform(-math.pi, math.pi, n)
    lens = np.full(n, l) if taut else l * rng.uniform(0.6, 1.0, n)
    d = lens[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    return np.vstack([[0.0, 0.0], np.cumsum(d, axis=0)])


def old_model(load, length, segments, scale=1.0):
    """(W, p, w, h, l) exactly as the old LoadModel.from_load computed them."""
    l = length / segments
    sigma = np.linspace(0.0, 1.0, segments + 1)
    mid = 0.5 * (sigma[:-1] + sigma[1:])
    if not load.is_slope_only:
        W = l * (load.weight_density(sigma[:-1]) + 4.0 * load.weight_density(mid)
                 + load.weight_density(sigma[1:])) / 6.0
    else:
        W = np.full(segments, load.intensity("g") * l)
    return W / scale, load.intensity("p") / scale, load.intensity("w") / scale, load.intensity("h") / scale, l


def old_forces(W, p, w, h, l, r):
    F = np.zeros_like(r)
    nodal = np.zeros(W.size + 1)
    nodal[:-1] += 0.5 * W
    nodal[1:] += 0.5 * W
    F[:, 1] -= nodal
    d = np.diff(r, axis=0)
    dx, dy = d[:, 0], d[:, 1]
    link = np.zeros_like(d)
    link[:, 0] += h * dy
    link[:, 1] -= h * dx
    link[:, 1] -= p * np.abs(dx)
    c = w / l ** 2
    link[:, 0] += c * dx * np.abs(dx) * dy
    link[:, 1] -= c * dx * np.abs(dx) * dx
    F[:-1] += 0.5 * link
    F[1:] += 0.5 * link
    return F


def old_energy(W, h, r):
    return float(np.dot(W, 0.5 * (r[:-1, 1] + r[1:, 1]))) - h * shoelace_area(r)


CLASSICAL = [Gravity(1.3), Pressure(-0.7), Bridge(1.1), Wind(0.9), Gravity(1) - Pressure(0.8),
             Gravity(1) - Bridge(1.2) + Wind(0.4) - Pressure(0.3), Weight([1.0, 3.0, 2.0]),
             Gravity(0.5) + Weight(lambda s: 1 + s * s) - Pressure(0.2)]
SLOPE = SlopeLoad(lambda a: np.cos(a) - 2.0 * np.cos(a) ** 3, lambda a: np.sin(a) * np.abs(np.cos(a)),
                  name="cubic")
ALL = CLASSICAL + [SLOPE, Gravity(1) + 0.5 * SLOPE]


@pytest.mark.parametrize("load", CLASSICAL)
@pytest.mark.parametrize("scale", [1.0, 1.7])
def test_lumped_forces_and_energy_match_the_old_formulas(load, scale):
    rng = np.random.default_rng(1)
    new = LoadModel.from_load(load, L, N, scale=scale)
    W, p, w, h, l = old_model(load, L, N, scale)
    np.testing.assert_allclose(new.link_weight, W, rtol=1e-15, atol=0)
    live = {t.kind: t.intensity for t in new.terms if not t.is_dead}
    assert live == {k: v for k, v in zip("pwh", (p, w, h)) if v}
    for _ in range(20):
        r = random_nodes(rng)
        F_old = old_forces(W, p, w, h, l, r)
        ref = np.max(np.abs(F_old))
        assert np.max(np.abs(new.forces(r) - F_old)) <= 1e-15 * ref
        if load.is_conservative:
            e_old = old_energy(W, h, r)
            assert abs(new.energy(r) - e_old) <= 1e-15 * max(abs(e_old), np.sum(np.abs(W)))


@pytest.mark.parametrize("load", ALL)
def test_force_jacobian_matches_central_differences(load):
    # central differences with step 1e-6 are accurate to ~1e-9 of the entries; the Jacobian's
    # own difference quotient for SlopeLoad (step 1e-6 in alpha) is accurate to ~1e-10
    rng = np.random.default_rng(2)
    model = LoadModel.from_load(load, L, N)
    for _ in range(3):
        r = random_nodes(rng)
        J = model.force_jacobian(r).toarray()
        eps = 1e-6
        Jfd = np.zeros_like(J)
        for k in range(r.size):
            rp, rm = r.copy().ravel(), r.copy().ravel()
            rp[k] += eps
            rm[k] -= eps
            Jfd[:, k] = (model.forces(rp.reshape(r.shape)) - model.forces(rm.reshape(r.shape))).ravel() / (2 * eps)
        np.testing.assert_allclose(J, Jfd, atol=1e-7 * max(1.0, np.max(np.abs(Jfd))))


def _casadi_eval(model, r):
    X = ca.SX.sym("X", N + 1, 2)
    Fx, Fy = model.casadi_forces(X)
    f = ca.Function("f", [X], [Fx, Fy])
    fx, fy = f(r)
    return np.column_stack([np.asarray(fx).ravel(), np.asarray(fy).ravel()])


@pytest.mark.parametrize("load", ALL)
def test_casadi_forces_transcribe_forces(load):
    # the CasADi sum groups the dead weight with the link forces before halving: ulps differ
    rng = np.random.default_rng(3)
    model = LoadModel.from_load(load, L, N, scale=1.3)
    for _ in range(5):
        r = random_nodes(rng)
        F = model.forces(r)
        assert np.max(np.abs(_casadi_eval(model, r) - F)) <= 1e-14 * np.max(np.abs(F))


@pytest.mark.parametrize("load", [Gravity(1.3), Gravity(1) - Pressure(0.8), Weight([1.0, 3.0]) + Pressure(0.4)])
def test_casadi_energy_matches_energy_for_any_parameter_values(load):
    rng = np.random.default_rng(4)
    model = LoadModel.from_load(load, L, N)
    X = ca.SX.sym("X", N + 1, 2)
    P = ca.SX.sym("P", model.parameters().size)
    f = ca.Function("e", [X, P], [model.casadi_energy(X, P)])
    other = LoadModel.from_load(2.5 * load, L, N)  # same structure, other values: the same function serves
    assert other.structure_key() == model.structure_key()
    for m in (model, other):
        for _ in range(5):
            r = random_nodes(rng)
            e = m.energy(r)
            assert abs(float(f(r, m.parameters())) - e) <= 1e-14 * max(1.0, abs(e))


def test_structure_key_and_parameters():
    a = LoadModel.from_load(Gravity(1) - Pressure(0.8), L, N)
    b = LoadModel.from_load(Gravity(2) - Pressure(0.1), L, N)
    c = LoadModel.from_load(Gravity(2), L, N)
    assert a.structure_key() == b.structure_key() != c.structure_key()
    np.testing.assert_array_equal(a.parameters(), np.concatenate([a.link_weight, [-0.8]]))
    assert c.parameters().size == N


def test_casadi_energy_refuses_non_conservative_terms():
    model = LoadModel.from_load(Gravity(1) - Bridge(0.5), L, N)
    with pytest.raises(TypeError, match="no discrete energy"):
        model.casadi_energy(ca.SX.sym("X", N + 1, 2), ca.SX.sym("P", model.parameters().size))


def test_ramped_and_dead_part():
    rng = np.random.default_rng(5)
    load = Gravity(1) - Pressure(0.8) + Bridge(0.3) + SLOPE
    model = LoadModel.from_load(load, L, N)
    dead = model.dead_part()
    live = LoadModel.from_load(load - load.dead_part(), L, N)
    assert dead.is_dead and not model.is_dead and model.has_live_terms and not dead.has_live_terms
    r = random_nodes(rng)
    for t in (0.0, 0.25, 1.0):
        np.testing.assert_allclose(model.ramped(t).forces(r), dead.forces(r) + t * live.forces(r),
                                   rtol=0, atol=1e-15 * np.max(np.abs(model.forces(r))) * 4)
    np.testing.assert_array_equal(model.ramped(0.0).forces(r), dead.forces(r))
    np.testing.assert_array_equal(model.ramped(1.0).forces(r), model.forces(r))
    # nodal scale: max(|intensity| l over live terms, largest nodal weight) = max(0.8, 0.3, peak) l
    assert model.nodal_scale == pytest.approx(max(0.8, 0.3, SLOPE.scale, 1.0) * L / N, rel=1e-15)


def test_replace_changes_one_intensity():
    # dataclasses.replace(load, h=...) goes through the keyword constructor: one kind changes
    load = Gravity(1) - Pressure(0.8) + Bridge(0.2)
    half = dataclasses.replace(load, h=-0.4)
    assert half == Gravity(1) - Pressure(0.4) + Bridge(0.2)
    assert load.ramped(0.5) == Gravity(1) - Pressure(0.4) + Bridge(0.1)


def test_load_algebra_on_terms():
    a = Gravity(1) + Gravity(0.5) - Pressure(0.8)
    assert len(a.terms) == 2 and a.intensity("g") == 1.5 and a.intensity("p") == 0.0
    assert a.with_intensity("h", -0.2) == Gravity(1.5) - Pressure(0.2)
    assert a.with_intensity("p", 0.0) == a and (a - a).terms == ()
    assert a.dead_part() == Gravity(1.5)
    assert hash(a) == hash(Gravity(1.5) - Pressure(0.8))
    assert a / 2 == 0.5 * a and -a == (-1) * a
    assert pickle.loads(pickle.dumps(a)) == a
    w = Weight([1.0, 2.0])
    assert pickle.loads(pickle.dumps(w + a)) == w + a
    assert (w + w).terms[0].intensity == 2.0 and len((w + w).terms) == 1
    assert repr(a) == "Gravity(1.5) + Pressure(-0.8)" and a.describe() == "g=1.5 - h=0.8"
    with pytest.raises(ValueError, match="kind"):
        a.intensity("x")
    with pytest.raises(ValueError, match="load.h"):
        Pressure(float("nan"))


@pytest.mark.parametrize("load", [Gravity(1.5), Bridge(-0.5), Wind(0.7), Pressure(-0.3), Weight([1.0, 0.5, 2.0]),
                                  Gravity(1) - Bridge(0.4) + Wind(0.2) - Pressure(0.1) + Weight([0.0, 1.0])])
def test_every_builtin_term_round_trips_through_toml(load):
    s = Scene(1.5, (1.0, 0.1), load, segments=20)
    back = Scene.from_dict(s.to_dict())
    assert back.load == s.load and hash(back) == hash(s)


def test_toml_keys_unchanged():
    d = Scene(1.5, (1.0, 0.0), Gravity(1) - Bridge(0.4) + Wind(0.2) - Pressure(0.1) + Weight([0.0, 1.0])).to_dict()
    assert d["load"] == {"gravity": 1.0, "bridge": -0.4, "wind": 0.2, "pressure": -0.1, "weight": [0.0, 1.0]}


def test_slope_load_refuses_toml_export():
    s = Scene(1.5, (1.0, 0.0), SLOPE)
    with pytest.raises(SceneError, match="load.*SlopeLoad 'cubic'.*cannot be written"):
        s.to_toml()
