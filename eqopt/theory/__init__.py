"""The paper's theory for any slope-dependent load (critical roots, stripes,
relevant roots, the Theorem's critical length, Corollaries 1-3, exact ranges,
limiting geometries, Table 1) and a reference smooth solver of the ODEs.

Sign convention (eqopt-wide): every load intensity is positive when it acts like
gravity; the paper's pairs are ``Gravity(1) - Bridge(lam)``, ``Gravity(1) - Wind(lam)``,
``Gravity(1) - Pressure(lam)``.

The names below are loaded on first use (PEP 562 ``__getattr__``): ``from eqopt.theory import X`` imports
only X's module, so the closed forms of ``solve(method="continuum")`` never pay for the reference solver's
scipy (integrate, optimize, sparse.linalg; ~0.3 s of imports, issue 24 goal 4).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: every public name and the submodule that defines it
_EXPORTS = {
    "continuum": ("ContinuumEquilibrium", "continuum_equilibrium"),
    "limiting": ("limiting_geometry", "polyline_nodes"),
    "pairs": ("LoadPair", "identify_pair"),
    "ranges": ("ArchBranchEnd", "ArchFamilyEnd", "NonsmoothRange", "PressureArchEnd", "RangeMethod",
               "catenary_parameter", "nonsmooth_range", "pressure_arch_end"),
    "roots": ("RelevantRoots", "Stripe", "critical_length", "critical_roots", "relevant_roots", "stripes"),
    "smooth": ("Branch", "SmoothSolution", "SmoothSolveError", "SolveStatus", "smooth_solution"),
    "table": ("Table1Row", "render_table1", "table1"),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = [
    "critical_roots", "stripes", "Stripe", "relevant_roots", "RelevantRoots", "critical_length",
    "nonsmooth_range", "NonsmoothRange", "RangeMethod", "catenary_parameter", "pressure_arch_end",
    "PressureArchEnd", "ArchFamilyEnd", "ArchBranchEnd", "limiting_geometry", "polyline_nodes", "table1", "render_table1",
    "Table1Row", "smooth_solution", "SmoothSolution", "SolveStatus", "SmoothSolveError", "Branch",
    "identify_pair", "LoadPair", "continuum_equilibrium", "ContinuumEquilibrium",
]


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'eqopt.theory' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value          # later lookups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # static tools see the names as before
    from .continuum import ContinuumEquilibrium, continuum_equilibrium  # noqa: F401
    from .limiting import limiting_geometry, polyline_nodes  # noqa: F401
    from .pairs import LoadPair, identify_pair  # noqa: F401
    from .ranges import (ArchBranchEnd, ArchFamilyEnd, NonsmoothRange, PressureArchEnd, RangeMethod,  # noqa: F401
                         catenary_parameter, nonsmooth_range, pressure_arch_end)
    from .roots import RelevantRoots, Stripe, critical_length, critical_roots, relevant_roots, stripes  # noqa: F401
    from .smooth import Branch, SmoothSolution, SmoothSolveError, SolveStatus, smooth_solution  # noqa: F401
    from .table import Table1Row, render_table1, table1  # noqa: F401
