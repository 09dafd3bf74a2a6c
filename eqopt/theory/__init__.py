"""The paper's theory for any slope-dependent load (critical roots, stripes,
relevant roots, the Theorem's critical length, Corollaries 1-3, exact ranges,
limiting geometries, Table 1) and a reference smooth solver of the ODEs.

Sign convention (eqopt-wide): every load intensity is positive when it acts like
gravity; the paper's pairs are ``Gravity(1) - Bridge(lam)``, ``Gravity(1) - Wind(lam)``,
``Gravity(1) - Pressure(lam)``.
"""

from .limiting import limiting_geometry, polyline_nodes
from .pairs import LoadPair, identify_pair
from .ranges import (ArchBranchEnd, ArchFamilyEnd, NonsmoothRange, PressureArchEnd, RangeMethod,
                     catenary_parameter, nonsmooth_range, pressure_arch_end)
from .roots import RelevantRoots, Stripe, critical_length, critical_roots, relevant_roots, stripes
from .smooth import Branch, SmoothSolution, SmoothSolveError, SolveStatus, smooth_solution
from .table import Table1Row, render_table1, table1

__all__ = [
    "critical_roots", "stripes", "Stripe", "relevant_roots", "RelevantRoots", "critical_length",
    "nonsmooth_range", "NonsmoothRange", "RangeMethod", "catenary_parameter", "pressure_arch_end",
    "PressureArchEnd", "ArchFamilyEnd", "ArchBranchEnd", "limiting_geometry", "polyline_nodes", "table1", "render_table1",
    "Table1Row", "smooth_solution", "SmoothSolution", "SolveStatus", "SmoothSolveError", "Branch",
    "identify_pair", "LoadPair",
]
