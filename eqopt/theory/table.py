"""The paper's Table 1 (critical solutions of the classical and combined loads), regenerated.

Roots come from :func:`eqopt.theory.roots.critical_roots` with the physical ``|cos|``
forms; for |alpha| <= pi/2 these coincide with the paper's ``cos^2`` formulas.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..loads import Bridge, Gravity, Pressure, Wind
from .roots import critical_roots

__all__ = ["Table1Row", "table1", "render_table1", "DEFAULT_RATIOS"]

#: Default load ratios p/g, w/g, h/g for rows 5-7 (theta_p, theta_w < pi/2 as in the paper).
DEFAULT_RATIOS = {"p": 2.0, "w": 2.0, "h": 0.5}


@dataclass(frozen=True)
class Table1Row:
    row: int
    load: str
    formula: str
    index: int | None   # i (None: no roots, the paper's "-")
    root: float | None  # alpha*_i


def table1(ratios: dict | None = None) -> list[Table1Row]:
    """Rows 1-7 of Table 1 for the given ratios {"p": p/g, "w": w/g, "h": h/g}."""
    r = dict(DEFAULT_RATIOS)
    if ratios:
        unknown = set(ratios) - set(r)
        if unknown:
            raise ValueError(f"unknown ratio keys {sorted(unknown)}; use p, w, h")
        r.update({k: float(v) for k, v in ratios.items()})
    cases = [
        (1, "g", "g cos(a) = 0", Gravity(1.0)),
        (2, "p", "p cos(a)|cos(a)| = 0", Bridge(1.0)),
        (3, "w", "w cos(a)|cos(a)| = 0", Wind(1.0)),
        (4, "h", "h = 0", Pressure(1.0)),
        (5, f"g-p (p/g={r['p']:g})", "cos(a)(g - p|cos(a)|) = 0", Gravity(1.0) - Bridge(r["p"])),
        (6, f"g-w (w/g={r['w']:g})", "cos(a)(g - w|cos(a)|) = 0", Gravity(1.0) - Wind(r["w"])),
        (7, f"g-h (h/g={r['h']:g})", "g cos(a) - h = 0", Gravity(1.0) - Pressure(r["h"])),
    ]
    rows: list[Table1Row] = []
    for num, name, formula, load in cases:
        roots = critical_roots(load)
        if roots.size == 0:
            rows.append(Table1Row(num, name, formula, None, None))
        for i, a in enumerate(roots, start=1):
            rows.append(Table1Row(num, name, formula, i, float(a)))
    return rows


def render_table1(rows: list[Table1Row]) -> str:
    """Plain-text rendering of :func:`table1`."""
    lines = [f"{'row':>3}  {'load':<16} {'f_n = 0':<28} {'i':>2}  alpha*_i"]
    last = None
    for r in rows:
        head = (f"{r.row:>3}  {r.load:<16} {r.formula:<28}" if r.row != last else " " * 50)
        idx = "-" if r.index is None else str(r.index)
        val = "-" if r.root is None else f"{r.root:+.10f}"
        lines.append(f"{head} {idx:>2}  {val}")
        last = r.row
    return "\n".join(lines)
