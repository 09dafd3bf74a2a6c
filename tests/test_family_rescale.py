"""Family.at's shared constraint set and rescaled load term, and the linear dR/dlam (issue 20's cheaper traces).

References: a fresh ``DiscreteProblem.from_scene`` + ``ConstraintSet.build`` at the same parameter value (what
Family.at did before it shared them), and the central difference of the residual in the parameter, which is what
the continuation uses for kinds that do not declare ``linear_in_intensity``.
"""

import numpy as np
import pytest

import eqopt
from eqopt.constraints import ConstraintSet
from eqopt.continuation import bordered, sweeps
from eqopt.loads.registry import load_kinds
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.newton import ActiveSystem

#: the built-in kinds that are sweep parameters and declare their forces linear in the intensity
LINEAR = [k.parameter for k in load_kinds() if k.parameter is not None and k.linear_in_intensity]
PAIRS = np.array([[3, 9], [4, 12]])


def scene():
    # the built-in tent (gravity + pressure) at a small N, with snow shedding so that a term's shape is kept
    sc = eqopt.builtin_scene("tent").replace(segments=20)
    return sc.replace(load=sc.load + eqopt.Load(terms=(eqopt.loads.snow.SnowTerm(
        0.2, shedding=eqopt.loads.snow.Shedding()),)))


def state(cons):
    active = np.zeros(cons.size, dtype=bool)
    active[:20] = True
    active[-1] = True      # one self-contact pair row
    return active


def test_every_builtin_parameter_kind_is_declared_linear():
    # pressure, wind, bridge and snow: their link forces are intensity times a function of the shape
    assert set(LINEAR) >= {"h", "w", "p", "s"}


@pytest.mark.parametrize("parameter", LINEAR)
@pytest.mark.parametrize("value", [0.0, 0.37, 1.0, 1.8])
def test_shared_constraint_set_gives_a_fresh_builds_residual(parameter, value):
    sc = scene()
    fam = bordered.Family(sc, parameter, PAIRS)
    fam.at(0.5)    # the shared pieces are built at another value first
    prob, cons = fam.at(value)
    fresh = DiscreteProblem.from_scene(sweeps.scene_at(sc, parameter, value), load_unit=fam.q)
    fresh_cons = ConstraintSet.build(fresh, PAIRS)
    assert prob.scene == fresh.scene and prob.model.terms == fresh.model.terms
    np.testing.assert_array_equal(cons.kind, fresh_cons.kind)
    rng = np.random.default_rng(0)
    active = state(cons)
    a, b = ActiveSystem(prob, cons, active), ActiveSystem(fresh, fresh_cons, active)
    z = rng.standard_normal(a.size)
    # the same operations in the same order: equal up to round-off (O(1) entries, 1e-14 allows a few ulps)
    np.testing.assert_allclose(a.residual(z), b.residual(z), rtol=0, atol=1e-14)
    ra, ca, va = a.jacobian(z)
    rb, cb, vb = b.jacobian(z)
    np.testing.assert_array_equal(ra, rb)
    np.testing.assert_array_equal(ca, cb)
    np.testing.assert_allclose(va, vb, rtol=0, atol=1e-14)


@pytest.mark.parametrize("parameter", LINEAR)
@pytest.mark.parametrize("value", [0.0, 0.37, 1.8])
def test_linear_d_residual_equals_the_central_difference(parameter, value):
    fam = bordered.Family(scene(), parameter, PAIRS)
    assert fam.linear
    rng = np.random.default_rng(1)
    active = state(fam.at(value)[1])
    z = rng.standard_normal(ActiveSystem(*fam.at(value), active).size)
    lin = fam.d_residual(z, value, active)
    cd = fam.central_difference(z, value, active)
    # R is affine in lam, so the central difference has no truncation error, only round-off eps / FD_STEP ~ 1e-10
    # relative to the column's size; 1e-8 leaves two orders for the BLAS kernel
    assert np.max(np.abs(lin - cd)) <= 1e-8 * np.max(np.abs(lin))
    assert np.max(np.abs(lin)) > 0.1     # the column is not zero (the parameter moves the nodal balances)


def test_length_ratio_and_undeclared_kinds_keep_the_central_difference():
    sc = scene()
    assert not bordered.Family(sc, "L").linear
    kind = next(k for k in load_kinds() if k.parameter == "h")
    assert kind.linear_in_intensity
    assert eqopt.loads.registry.LoadKind("x", "x", object).linear_in_intensity is False   # a user kind's default
