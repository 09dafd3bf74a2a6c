"""``eqopt mooring FILE.toml [--json] [--out report.json] [--plot system.png]``: solve a mooring file.

A mooring file (a ``[mooring]`` table: points, lines of segments with clump weights and buoys, an optional
seabed with friction; docs/mooring.md) is solved exactly: every line from its per-segment elastic catenaries,
the free points' positions by Newton on their force balance.  Prints the engineer's outputs: per line the end
forces (MoorPy's HF, VF, HA, VA), the grounded length, the largest tension, the fairlead stiffness and a
table per segment (grounded length, stretch, end tensions); the free points' positions; the loads on the
fixed points.  ``eqopt solve FILE.toml`` does the same for a file with a ``[mooring]`` table.  A built-in
name (``line``, ``system``: eqopt/examples/mooring/) works in place of a file.  Exit code 0 when solved,
1 when the solve fails (what happened is printed), 2 for bad input (the field is named).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import figure_file, output_file

__all__ = ["register", "run", "run_file", "is_mooring_file", "EXAMPLES"]

#: the built-in mooring examples
EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "mooring"


def register(subparsers) -> None:
    p = subparsers.add_parser("mooring", help="solve a mooring file: multi-segment elastic lines, clump weights, "
                                              "buoys, seabed friction, free connection points",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("file", help="mooring TOML file, or a built-in example name (line, system)")
    p.add_argument("--json", action="store_true", help="print the report as JSON (nothing else on stdout)")
    p.add_argument("--out", default=None, help="also write the report as JSON to this file")
    p.add_argument("--plot", default=None, help="write a figure (PNG): profile with seabed, segments and point "
                                               "loads; tension along each line")
    p.set_defaults(func=run)


def resolve(spec: str) -> Path:
    path = Path(spec)
    if not path.exists() and (EXAMPLES / f"{spec}.toml").is_file():
        return EXAMPLES / f"{spec}.toml"
    return path


def is_mooring_file(spec) -> bool:
    """Whether ``spec`` (a path or a built-in mooring name) is a TOML file with a ``[mooring]`` table."""
    if spec is None:
        return False
    from ..mooring.files import is_mooring_file as check
    return check(resolve(str(spec)))


def run(args) -> int:
    return run_file(args.file, json_out=args.json, out=args.out, plot=args.plot)


def run_file(spec: str, *, json_out: bool = False, out=None, plot=None) -> int:
    from ..mooring import CatenaryError
    from ..mooring.files import read_mooring, report
    from ..mooring.system import solve_system
    out, plot = output_file("--out", out), figure_file("--plot", plot)
    mf = read_mooring(resolve(spec))          # bad input raises ValueError naming the field: exit code 2
    try:
        res = solve_system(mf.system, nodes=mf.nodes)
    except CatenaryError as exc:
        print(f"eqopt mooring: not solved: {exc}", file=sys.stderr)
        return 1
    data = report(mf, res)
    if out:
        from ..files import atomic_write_text
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, to_json(data) + "\n")
    if plot:
        from ..mooring.plot import system_figure
        system_figure(res, plot, title=mf.name)
    if json_out:
        print(to_json(data))
    else:
        print("\n".join(text_lines(data)))
        for label, path in (("report", out), ("plot", plot)):
            if path:
                print(f"{label:<8}: {path}")
    return 0


def to_json(data) -> str:
    """The report as JSON (its numbers are plain floats, non-finite ones already None)."""
    import json
    return json.dumps(data, indent=2, allow_nan=False)


def _kN(v):
    return "n/a" if v is None else f"{v / 1e3:11.3f}"


def text_lines(d: dict) -> list[str]:
    sb = d["seabed"]
    bed = ("no seabed" if sb is None else
           f"seabed at depth {sb['depth']:g} m, slope {sb['slope_deg']:g} deg, friction CB {sb['friction']:g} "
           f"({sb['friction_convention']})")
    n = len(d["lines"])
    out = [f"mooring   : {d['name']} ({len(d['points'])} points, {n} line{'s' if n != 1 else ''}; {bed})",
           f"solved    : {d['iterations']} Newton step(s) on the free points, largest imbalance "
           f"{d['imbalance_N']:.3g} N"]
    free = [p for p in d["points"] if not p["fixed"]]
    if free:
        out.append("free points (x, z) [m]:")
        out += [f"  {p['name']:<16} {p['x']:12.4f} {p['z']:12.4f}" for p in free]
    out.append("loads on fixed points (force of the lines, x, z) [kN]:")
    out += [f"  {p['name']:<16} {_kN(p['force_x'])} {_kN(p['force_z'])}" for p in d["points"] if p["fixed"]]
    for p in d["points"]:
        K = p.get("stiffness")
        if free and K and all(v is not None for r in K for v in r):
            out.append(f"system stiffness at {p['name']} -d(force)/d(position), free points re-balanced "
                       f"[kN/m]: [[{K[0][0] / 1e3:.4f}, {K[0][1] / 1e3:.4f}], [{K[1][0] / 1e3:.4f}, "
                       f"{K[1][1] / 1e3:.4f}]]")
    for ln in d["lines"]:
        out.append(f"line {ln['name']!r} ({ln['solved_from']} -> {ln['solved_to']}; MoorPy's frame, end A = "
                   f"{ln['solved_from']}):")
        out.append(f"  HF, VF (end B) [kN] {_kN(ln['HF'])} {_kN(ln['VF'])}   fairlead angle "
                   f"{ln['fairlead_angle_deg']:.3f} deg")
        out.append(f"  HA, VA (end A) [kN] {_kN(ln['HA'])} {_kN(ln['VA'])}   LBot {ln['LBot']:.4f} m")
        out.append(f"  max tension {_kN(ln['max_tension'])} kN at s = {ln['max_tension_s']:.2f} m; stretch "
                   f"{ln['stretch']:.5f} m")
        K = ln["stiffnessB"]
        if all(v is not None for r in K for v in r):
            out.append(f"  stiffness d(HF, VF)/d(XF, ZF) [kN/m] [[{K[0][0] / 1e3:.4f}, {K[0][1] / 1e3:.4f}], "
                       f"[{K[1][0] / 1e3:.4f}, {K[1][1] / 1e3:.4f}]]")
        if "friction_range" in ln:
            lo, hi = ln["friction_range"]["fAH"]
            out.append(f"  friction: anchor horizontal force admissible from {_kN(lo)} to {_kN(hi)} kN "
                       "(MoorPy's convention is the least)")
        out.append(f"  {'segment':<16} {'length':>9} {'grounded':>9} {'stretch':>9} {'T at A':>11} {'T at B':>11}")
        for s in ln["segments"]:
            out.append(f"  {s['name']:<16} {s['length']:9.2f} {s['grounded']:9.2f} {s['stretch']:9.5f} "
                       f"{_kN(s['tension_A'])} {_kN(s['tension_B'])}")
    return out
