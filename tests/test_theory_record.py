"""The continuum route's result records (eqopt/theory/record.py) behave as the frozen dataclasses they replace.

Classical, GroundedCatenary, GroundedOutcome, SmoothSolution and ContinuumEquilibrium were frozen dataclasses;
they are plain classes now (creating a dataclass was ~1 ms a class of the route's first call, issue 24 goal 4).
What callers could rely on is checked here on the real objects of a continuum solve: assignment and deletion
raise dataclasses.FrozenInstanceError, the value classes compare and hash by their fields (the array-holding
ones by identity, as with eq=False), repr names the fields (not the callables repr=False left out), the
defaults are the dataclasses' ones, pickling round-trips, and replace() changes the named fields only.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from eqopt import Gravity, Ground, Scene
from eqopt.theory.closed import Classical, identify
from eqopt.theory.continuum import ContinuumEquilibrium, continuum_equilibrium
from eqopt.theory.grounded import GroundedCatenary, GroundedOutcome
from eqopt.theory.smooth import SmoothSolution, SolveStatus, smooth_solution

#: MoorPy's seabed line (tests/test_continuum_ground.py's) and a free catenary
SEABED = Scene(500.0, (400.0, 200.0), Gravity(800.0), segments=20, ground=Ground(0.0))
FREE = Scene(1.5, (1.0, 0.2), Gravity(1.0), segments=20)


@pytest.fixture(scope="module")
def records():
    grounded = continuum_equilibrium(SEABED)
    free = continuum_equilibrium(FREE)
    assert grounded.ok and free.ok and grounded.grounded is not None and free.smooth is not None
    return {"Classical": identify(Gravity(2.0)), "GroundedCatenary": grounded.grounded,
            "GroundedOutcome": GroundedOutcome("free", "clear of the line"), "SmoothSolution": free.smooth,
            "ContinuumEquilibrium": grounded}


@pytest.mark.parametrize("name", ["Classical", "GroundedCatenary", "GroundedOutcome", "SmoothSolution",
                                  "ContinuumEquilibrium"])
def test_frozen(records, name):
    rec = records[name]
    field = rec._fields[0]
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(rec, field, 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        delattr(rec, field)
    assert getattr(rec, field) is not None


def test_value_classes_compare_and_hash_by_fields(records):
    c = records["Classical"]
    assert c == Classical(2.0, 0.0, 0.0, 0.0) and hash(c) == hash(Classical(2.0, 0.0, 0.0, 0.0))
    assert c != Classical(2.0, 0.0, 0.0, 1.0) and c != (2.0, 0.0, 0.0, 0.0)
    assert c.kind == "catenary"
    g = records["GroundedCatenary"]
    assert g == GroundedCatenary(*(getattr(g, k) for k in g._fields)) and len({g, g.replace()}) == 1
    assert GroundedOutcome("free", "m") == GroundedOutcome("free", "m", None)   # the default curve
    assert GroundedOutcome("free", "m") != GroundedOutcome("slides", "m")


def test_array_records_compare_by_identity(records):
    eq = records["ContinuumEquilibrium"]
    same_fields = ContinuumEquilibrium(*(getattr(eq, k) for k in eq._fields))
    assert eq == eq and eq != same_fields and hash(eq) != hash(same_fields)
    sol = records["SmoothSolution"]
    assert sol != sol.replace() and sol.replace().x is sol.x


def test_defaults_and_repr(records):
    empty = ContinuumEquilibrium(SolveStatus.NOT_CONVERGED, "why", np.empty((0, 2)), np.empty(0), None)
    assert (empty.evaluate, empty.method, empty.grounded, empty.clear_of_ground, empty.node_state) == \
        (None, "", None, False, None)
    assert empty.obstacle_forces.shape == (0, 3)
    text = repr(records["ContinuumEquilibrium"])
    assert text.startswith("ContinuumEquilibrium(status=") and "grounded=GroundedCatenary(" in text
    assert "evaluate=" not in text and "node_state=" not in text           # field(repr=False) before
    assert "extrema=" not in repr(records["SmoothSolution"])
    assert repr(records["Classical"]) == "Classical(g=2.0, p=0.0, w=0.0, h=0.0)"


def test_pickle_round_trip(records):
    for name in ("Classical", "GroundedCatenary", "GroundedOutcome"):
        assert pickle.loads(pickle.dumps(records[name])) == records[name]
    eq = pickle.loads(pickle.dumps(records["ContinuumEquilibrium"]))
    assert type(eq) is ContinuumEquilibrium and eq.grounded == records["ContinuumEquilibrium"].grounded
    assert np.array_equal(eq.nodes, records["ContinuumEquilibrium"].nodes)
    x, y, a, t = eq.evaluate(np.array([0.0, 250.0]))     # the bound evaluate of the unpickled curve
    assert np.allclose([x[0], y[0]], 0.0)


def test_replace_and_cached_property():
    sol = smooth_solution(FREE)
    assert isinstance(sol, SmoothSolution) and sol.ok
    sag = sol.sag                                   # cached_property writes the instance dict directly
    assert sag == sol.sag > 0.0
    other = sol.replace(message="changed")
    assert other.message == "changed" and other.status is sol.status and other.T is sol.T
    with pytest.raises(TypeError, match="no field 'nope'"):
        sol.replace(nope=1)
