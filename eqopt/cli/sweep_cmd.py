"""``eqopt sweep [SCENE.toml] --param h --from 0 --to 1.2 --steps 61 --both [--out DIR] [--resume] [--json]``.

Continuation of a scene (default: the built-in inflated tent) along a load
ratio against gravity (h, p, w) or L/x0.  ``--both`` goes up and back down
(hysteresis loops).  With ``--out DIR`` the table (``points.csv``), shapes
(``shapes/*.npz``), manifest and figures (unless ``--no-plots``) are written
there as points finish; ``--resume`` continues an interrupted sweep.
"""

from __future__ import annotations

import sys

import numpy as np

from .solve_cmd import load_scene, to_json

__all__ = ["register", "run", "add_range_arguments", "ratio_values"]


def add_range_arguments(p, *, steps_default: int = 61) -> None:
    p.add_argument("--param", default="h", help="h, p, w (load ratio against gravity) or L (L/x0); default h")
    p.add_argument("--from", dest="start", type=float, default=0.0, help="first value (default 0)")
    p.add_argument("--to", dest="stop", type=float, default=1.2, help="last value (default 1.2)")
    p.add_argument("--steps", type=int, default=steps_default, help=f"number of values (default {steps_default})")
    p.add_argument("--both", action="store_true", help="sweep up and back down (same as --direction up-down)")
    p.add_argument("--direction", default=None, choices=["up", "down", "up-down", "down-up"],
                   help="sweep direction (default up, or up-down with --both)")
    p.add_argument("--method", default="auto", help="solver method for every point (default auto)")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--max-refine", type=int, default=None, help="largest bisection depth per step (default 3)")
    p.add_argument("--cold", action="store_true", help="no warm starts or refinement (every point from scratch)")
    p.add_argument("--resume", action="store_true", help="continue the sweep stored in --out")
    p.add_argument("--json", action="store_true", help="print the summary and table as JSON; no progress bar")
    p.add_argument("--no-plots", action="store_true", help="do not write figures into --out")
    p.add_argument("--out", default=None, help="output folder (table, shapes, manifest, figures)")


def ratio_values(args) -> np.ndarray:
    if args.steps < 2:
        raise ValueError(f"--steps: must be at least 2 (got {args.steps})")
    if not args.stop > args.start:
        raise ValueError(f"--to: must be greater than --from (got --from {args.start:g} --to {args.stop:g})")
    if args.param not in ("h", "p", "w", "L"):
        raise ValueError(f"--param: must be one of h, p, w, L (got {args.param!r})")
    return np.linspace(args.start, args.stop, args.steps)


def direction(args) -> str:
    if args.both and args.direction not in (None, "up-down"):
        raise ValueError(f"--direction: {args.direction} contradicts --both")
    return "up-down" if args.both else (args.direction or "up")


def sweep_options(args) -> dict:
    opts = {"method": args.method, "warm": not args.cold}
    if args.max_refine is not None:
        if args.max_refine < 0:
            raise ValueError(f"--max-refine: must be >= 0 (got {args.max_refine})")
        opts["max_refine"] = args.max_refine
    return opts


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="continuation along a load ratio (up, down or both ways)",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    add_range_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from ..sweep import sweep
    scene = load_scene(args.scene, args.segments)
    values = ratio_values(args)
    if args.resume and not args.out:
        raise ValueError("--resume: needs --out DIR (the folder of the sweep to continue)")
    res = sweep(scene, args.param, values, directions=direction(args), out=args.out, resume=args.resume,
                progress=not args.json and sys.stderr.isatty(), **sweep_options(args))
    figures = []
    if args.out and not args.no_plots:
        from ..plot import sweep_figures
        figures = [str(f) for f in sweep_figures(res, args.out)]
    if args.json:
        print(to_json({"summary": res.summary_dict(), "figures": figures, "points": res.table()}))
    else:
        print(res.summary())
        for f in figures:
            print(f"figure    : {f}")
    return 0 if any(p.ok for p in res.points) else 1
