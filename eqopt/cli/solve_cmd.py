"""``eqopt solve [SCENE.toml] [--method auto] [--segments N] [--json] [--out result.json] [--plot shape.png]``.

Without a scene file the built-in inflated tent is solved (a built-in name
such as ``catenary`` also works).  Exit code 0 when SOLVED, 1 otherwise (the
status and what to try are printed), 2 for bad input (the field is named).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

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
    if eq.stability is not None:
        out["stability"] = {"verdict": eq.stability.verdict, "method": eq.stability.method}
    if shape:
        out["nodes"] = eq.nodes.tolist()
        out["tension"] = eq.tension.tolist()
    return out


def register(subparsers) -> None:
    p = subparsers.add_parser("solve", help="solve one scene (default: the built-in inflated tent)",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    p.add_argument("--method", default="auto", help="auto (default), socp, nlp or equations")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--tol", type=float, default=None, help="solver tolerance (default 1e-9)")
    p.add_argument("--no-polish", action="store_true", help="skip the Newton polish on the active set")
    p.add_argument("--stability", action="store_true", help="also assess linear stability")
    p.add_argument("--descend", action="store_true",
                   help="with --stability: leave an unstable (saddle) state along its unstable mode")
    p.add_argument("--json", action="store_true", help="print the result as JSON (nothing else on stdout)")
    p.add_argument("--out", default=None, help="write the result (with the shape) as JSON to this file")
    p.add_argument("--plot", default=None, help="write a PNG: shape with kinks/contacts, tension along the arc")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..solve import solve
    scene = load_scene(args.scene, args.segments)
    eq = solve(scene, method=args.method, tol=args.tol, polish=not args.no_polish,
               stability=args.stability or args.descend, descend=args.descend)
    data = result_to_dict(eq)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(to_json(data) + "\n")
    if args.plot:
        from ..plot import solution
        solution(eq, args.plot)
    if args.json:
        print(to_json(data))
    else:
        print(eq.summary())
        for label, path in (("result", args.out), ("plot", args.plot)):
            if path:
                print(f"{label:<10}: {path}")
    if not eq.success:
        print(f"eqopt solve: {eq.status.value}: {eq.message or eq.status.advice}\n"
              f"  what to try: {eq.status.advice}", file=sys.stderr)
        return 1
    return 0
