"""``import eqopt`` stays lazy (issue 24 goal 5): no solver back-end and no plotting library at import.

The back-ends are imported by :func:`eqopt.solvers.get_backend` when a scene first needs one, matplotlib by
:mod:`eqopt.plot` when a figure is drawn.  Importing any of them at ``import eqopt`` costs every user of the
package (and every CLI start) their import time: measured on a quiet machine, casadi ~0.1 s, cvxpy ~0.5 s,
matplotlib ~0.2 s, scipy.optimize (the theory's root finders, ~0.2 s, most of it scipy's docstring parsing)
against ~0.2 s for the whole lazy ``import eqopt``.  scipy as a whole too: ``scipy.sparse`` alone (the constraint
and stability matrices, imported where they are built) was 40 % of ``import eqopt``'s CPU time (measured by
studies/bench_first_call.py: 320-480 ms -> 160-250 ms on a loaded machine).  The check is on ``sys.modules`` of a fresh interpreter,
not a timing: it fails exactly when a module-level import chain reaches one of these packages.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: top-level packages that must not be loaded by ``import eqopt`` (the solver back-ends, the plotting
#: library, and scipy: the theory's scipy.optimize and the sparse matrices load on first use)
HEAVY = ("casadi", "cvxpy", "clarabel", "matplotlib", "scipy")


@pytest.fixture(scope="module")
def loaded_by_import():
    """The modules of a fresh interpreter after ``import eqopt`` (one start for every assertion below)."""
    code = "import json, sys\nimport eqopt\nprint(json.dumps(sorted(sys.modules)))\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(json.loads(out.splitlines()[-1]))


@pytest.mark.parametrize("package", HEAVY)
def test_import_eqopt_loads_no_heavy_package(package, loaded_by_import):
    loaded = sorted(m for m in loaded_by_import if m == package or m.startswith(package + "."))
    assert not loaded, f"import eqopt loaded {package}: {loaded[:5]}{' ...' if len(loaded) > 5 else ''}"


def test_the_check_sees_imports(loaded_by_import):
    """The subprocess really imported eqopt (so an empty answer above is not an artefact of the probe)."""
    assert "eqopt" in loaded_by_import and "eqopt.scene" in loaded_by_import and "numpy" in loaded_by_import
