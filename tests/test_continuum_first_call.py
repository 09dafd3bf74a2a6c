"""The continuum route's first call stays light (issue 24 goal 4): it imports none of scipy's optimisation,
integration or dense linear-algebra packages, and the shortcut that skips Theorem 1 for gravity alone is exact.

The import check is on ``sys.modules`` of a fresh interpreter (not a timing, which the benchmark
studies/bench_first_call.py measures): it fails exactly when a module-level import chain of the route reaches
one of these packages (scipy.optimize alone cost ~0.2 s, 75 % of the first call before).  The same interpreter
records every class ``dataclasses.dataclass`` makes during the first solves: none may be made (each compiled
its methods from source, ~1 ms a class, half of the first call's module loading before; the route's records are
plain classes, eqopt/theory/record.py).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from eqopt import Gravity
from eqopt.theory.roots import critical_length

#: packages the closed-form continuum route must not load (the reference solver's and the spectra's; scipy as a
#: whole: the sparse matrices are built only by the discrete back-ends and the sparse stability path), nor
#: numpy's lazily imported numpy.ma / numpy.polynomial (np.unique and leggauss pulled them in: ~2x a steady call)
HEAVY = ("scipy", "casadi", "cvxpy", "clarabel", "matplotlib", "numpy.ma", "numpy.polynomial")

#: a free catenary, MoorPy's U line (both ends above the seabed) and a line with its anchor on the seabed
SCENES = {
    "free": "Scene(1.5, (1.0, 0.2), Gravity(1.0), segments=100)",
    "U line": "Scene(130.0, (100.0, 0.0), Gravity(100.0), segments=100, ground=Ground(-20.0))",
    "seabed": "Scene(500.0, (400.0, 200.0), Gravity(800.0), segments=100, ground=Ground(0.0))",
}


#: replaces dataclasses.dataclass (the modules imported after it take the spy with ``from dataclasses import
#: dataclass``) by a wrapper that records the qualified name of each class it makes
SPY_ON_DATACLASSES = """
made, _make = [], dataclasses.dataclass
def _spy(cls=None, /, **kw):
    def wrap(c):
        made.append(c.__module__ + "." + c.__qualname__)
        return _make(**kw)(c)
    return wrap if cls is None else wrap(cls)
dataclasses.dataclass = _spy
"""


@pytest.fixture(scope="module")
def loaded():
    """Per scene: the status of the first continuum solve of a fresh interpreter and the modules it loaded beyond
    those of ``import eqopt`` (one interpreter for all scenes: each scene's solve adds what it needs; the union is what is checked)."""
    code = ("import json, sys, dataclasses\nimport eqopt\nfrom eqopt import Scene, Gravity, Ground\nout = {}\n"
            "before = set(sys.modules)\n"     # what `import eqopt` loaded (numpy 1.x loads numpy.ma with numpy)
            + SPY_ON_DATACLASSES
            + "".join(f"r = eqopt.solve({sc}, method='continuum')\n"
                      f"out[{name!r}] = [r.status.value, sorted(set(sys.modules) - before)]\n"
                      for name, sc in SCENES.items())
            + "out['dataclasses made'] = made\nprint(json.dumps(out))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return json.loads(out.splitlines()[-1])


@pytest.mark.parametrize("scene", list(SCENES))
def test_first_continuum_solve_loads_no_heavy_package(scene, loaded):
    status, modules = loaded[scene]
    assert status == "solved"       # the probe really solved (an early error would import nothing)
    bad = sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in HEAVY))
    assert not bad, f"the first continuum solve ({scene}) loaded {bad[:6]}"


def test_first_continuum_solves_make_no_dataclass(loaded):
    """Every scene solved (the probe ran the route) and no dataclass was made on the way."""
    assert all(loaded[scene][0] == "solved" for scene in SCENES)
    assert loaded["dataclasses made"] == [], ("the continuum route's first call made dataclasses (~1 ms each of "
                                              "the first call): use eqopt.theory.record's plain classes")


@pytest.mark.parametrize("g", [1.0, -1.0, 800.0, 1e-6])
@pytest.mark.parametrize("span", [(1.0, 0.0), (1.0, 0.6), (1.0, -3.0), (400.0, 200.0), (1.0, 40.0)])
def test_gravity_alone_has_no_theorem_1_bound(g, span):
    """The continuum back-end skips Theorem 1 for loads of gravity terms only: f_n = g cos(alpha) has the critical
    roots +-pi/2, both stripes are pi wide, none is relevant, so the critical length is infinite whatever the
    sign of g or the span (the theory's own answer, computed here)."""
    assert critical_length(Gravity(g), span) == float("inf")
