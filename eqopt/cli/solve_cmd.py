"""``eqopt solve [SCENE.toml] [--method auto] [--segments N] [--json] [--out result.json] [--plot shape.png]``.

Without a scene file the built-in inflated tent is solved (a built-in name
such as ``catenary`` also works).  Exit code 0 when SOLVED, 1 otherwise (the
status and what to try are printed), 2 for bad input (the field is named).

By default the answer's linear stability is assessed and, for a conservative
load, a saddle (an interior-point method can stop on one) is left along its
unstable mode and re-minimised, so the state printed is stable; a line says so
whenever that happened, and a state that stays unstable is called a saddle
with what to do.  ``--no-descend`` only reports, ``--no-stability`` skips both.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from .common import check_solve_options, figure_file, output_file, ticker

__all__ = ["register", "run", "load_scene", "result_to_dict", "to_json"]


def load_scene(spec: str | None, segments: int | None = None):
    """A scene from a TOML path, a built-in name, or (None) the built-in tent; ``segments`` overrides N."""
    from ..scene import Scene, builtin_names, builtin_scene
    if spec is None:
        scene = builtin_scene("tent")
    elif not Path(spec).exists() and spec in builtin_names():
        scene = builtin_scene(spec)
    else:
        scene = Scene.from_toml(spec)
    if segments is not None:
        if segments < 2:
            raise ValueError(f"--segments: must be at least 2 (got {segments})")
        scene = scene.replace(segments=segments)
    return scene


def _clean(obj):
    """JSON-safe copy: NaN/inf -> None, numpy -> Python."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def to_json(obj) -> str:
    return json.dumps(_clean(obj), indent=2, allow_nan=False)


def result_to_dict(eq, *, shape: bool = True) -> dict:
    """An Equilibrium as plain data (physical units)."""
    out = {"scene": eq.scene.name, "status": eq.status.value, "success": eq.success,
           "message": eq.message or eq.status.advice, "method": eq.method, "method_reason": eq.method_reason,
           "regime": eq.regime.value, "segments": eq.scene.segments, "length": eq.scene.length,
           "span": list(eq.scene.span), "load": eq.scene.load.describe(), "energy": eq.energy,
           "sag": eq.sag, "rise": eq.rise, "min_tension": eq.min_tension, "max_tension": eq.max_tension,
           "kinks": [int(k) for k in eq.kinks],
           "contacts": [{"i": c.i, "j": c.j, "force": c.force} for c in eq.contacts],
           "obstacle_contacts": [{"node": c.node, "obstacle": c.obstacle, "force": c.force}
                                 for c in eq.obstacle_contacts],
           "residuals": eq.residuals.as_dict(),
           "stats": {"solver": eq.stats.solver, "native_status": eq.stats.native_status,
                     "iterations": eq.stats.iterations, "solve_time": eq.stats.solve_time,
                     "polish_iterations": eq.stats.polish_iterations, "contact_rounds": eq.stats.contact_rounds}}
    if eq.success:
        R = eq.reactions
        out["reactions"] = R.as_dict()
        out["touchdowns"] = [t.as_dict() for t in eq.touchdowns]
        out["grounded_length"] = eq.grounded_length
    if eq.error is not None:
        out["error"] = eq.error.as_dict()
    out["evidence"] = eq.evidence.as_dict()
    if eq.stability is not None:
        out["stability"] = {"verdict": eq.stability.verdict, "method": eq.stability.method,
                            "descent": eq.evidence.as_dict().get("descent")}
    if shape:
        out["nodes"] = eq.nodes.tolist()
        out["tension"] = eq.tension.tolist()
    return out


def register(subparsers) -> None:
    p = subparsers.add_parser("solve", help="solve one scene (default: the built-in inflated tent)",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    p.add_argument("--method", default="auto", help="auto (default), socp, nlp, equations or continuum")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--tol", type=float, default=None, help="solver tolerance (default 1e-9)")
    p.add_argument("--no-polish", action="store_true", help="skip the Newton polish on the active set")
    p.add_argument("--rtol", type=float, default=None,
                   help="requested accuracy against the continuum string: eqopt chooses the number of links")
    p.add_argument("--error", action="store_true",
                   help="estimate the error against the string (Richardson from a solve at N/2)")
    p.add_argument("--no-stability", action="store_true",
                   help="skip the stability assessment and the descent (faster; the state may be a saddle)")
    p.add_argument("--no-descend", action="store_true",
                   help="assess stability but do not leave a saddle (it is then reported as a saddle)")
    p.add_argument("--stability", action="store_true", help="(the default) assess linear stability")
    p.add_argument("--descend", action="store_true", help="(the default) leave a saddle along its unstable mode")
    p.add_argument("--json", action="store_true", help="print the result as JSON (nothing else on stdout)")
    p.add_argument("--out", default=None, help="write the result (with the shape) as JSON to this file")
    p.add_argument("--plot", default=None, help="write a PNG (a name ending in .png): shape with kinks/contacts, "
                                               "tension along the arc")
    p.set_defaults(func=run)


def stability_lines(eq, *, descend: bool) -> tuple[list[str], str | None]:
    """Plain lines on the stability of a result, and a warning (or None) when it is a saddle."""
    if eq.stability is None:
        if not eq.success:
            return [], None
        return ["stability : not assessed (--no-stability); an interior-point answer can be a saddle"], None
    lines, warning = [], None
    d = eq.evidence.descent
    if d is not None and d.left_saddle:
        lines.append(f"descent   : the solver first stopped on a saddle (smallest reduced-Hessian eigenvalue "
                     f"{d.from_smallest_eigenvalue:.3g}); eqopt moved along its unstable mode and re-minimised: "
                     f"energy {d.from_energy:.10g} -> {d.to_energy:.10g}, now {d.verdict}")
    if eq.stability.verdict == "unstable":
        if not descend:
            todo = "run without --no-descend to let eqopt descend to a stable state"
        elif not eq.scene.load.is_conservative:
            todo = ("the load is not conservative, so there is no energy to descend; reach this load by "
                    "continuation from a stable state (eqopt sweep) instead")
        else:
            todo = ("the descent found no lower stable state; try more --segments or reach this load by "
                    "continuation (eqopt sweep)")
        warning = ("this equilibrium is a SADDLE (unstable): any small disturbance moves the string away "
                   f"from it. What to do: {todo}")
        lines.append(f"WARNING   : {warning}")
    return lines, warning


def run(args) -> int:
    from ..files import atomic_write_text
    from ..solve import solve
    from .mooring_cmd import is_mooring_file, run_file
    if is_mooring_file(args.scene):     # a [mooring] table: the mooring solver (eqopt mooring FILE)
        for flag, given in (("--method", args.method != "auto"), ("--segments", args.segments is not None),
                            ("--tol", args.tol is not None), ("--rtol", args.rtol is not None),
                            ("--error", args.error)):
            if given:
                raise ValueError(f"{flag}: does not apply to a mooring file (solved exactly; see eqopt mooring)")
        return run_file(args.scene, json_out=args.json, out=args.out, plot=args.plot)
    from ..membrane.io import is_membrane_scene
    if args.scene is not None and is_membrane_scene(args.scene):   # a [membrane] table: eqopt.membrane solves it
        from ..membrane.command import run as run_membrane
        return run_membrane(args, output_file("--out", args.out), figure_file("--plot", args.plot))
    scene = load_scene(args.scene, args.segments)
    out, plot = output_file("--out", args.out), figure_file("--plot", args.plot)
    check_solve_options(("--method", "method", args.method), ("--tol", "tol", args.tol), ("--rtol", "rtol", args.rtol))
    if args.no_stability and (args.stability or args.descend):
        raise ValueError("--no-stability: contradicts --stability / --descend")
    if args.no_descend and args.descend:
        raise ValueError("--no-descend: contradicts --descend")
    stability = not args.no_stability
    descend = stability and not args.no_descend
    with ticker(f"solving {scene.name} (N = {scene.segments})", not args.json):   # long solves are not silent
        eq = solve(scene, method=args.method, tol=args.tol, polish=not args.no_polish, stability=stability,
                   descend=descend, rtol=args.rtol, estimate_error=args.error)
    data = result_to_dict(eq)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, to_json(data) + "\n")
    if plot:
        from ..plot import solution
        solution(eq, plot)
    notes, warning = stability_lines(eq, descend=descend)
    if args.json:
        print(to_json(data))
        if warning:
            print(f"eqopt solve: {warning}", file=sys.stderr)
    else:
        print("\n".join([eq.summary()] + notes))
        for label, path in (("result", out), ("plot", plot)):
            if path:
                print(f"{label:<10}: {path}")
    if not eq.success:
        print(f"eqopt solve: {eq.status.value}: {eq.message or eq.status.advice}\n"
              f"  what to try: {eq.status.advice}", file=sys.stderr)
        return 1
    return 0
