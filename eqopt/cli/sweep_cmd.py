"""``eqopt sweep [SCENE.toml] --param h --from 0 --to 2 --steps 51 --both [--out DIR] [--resume|--overwrite]``.

Continuation of a scene (default: the built-in inflated tent) along a load
ratio against gravity (h, p, w) or L/x0.  ``--both`` goes up and back down
(hysteresis loops; the default range 0..2 holds the tent's loop at h/g 1.5-1.85).
With ``--out DIR`` the table (``points.csv``), shapes (``shapes/*.npz``),
manifest and figures (unless ``--no-plots``) are written there as points
finish; ``--resume`` continues an interrupted sweep, ``--overwrite`` replaces
a finished one.  A folder is written by one process at a time (lock file).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..tolerances import SWEEP_MAX_REFINE_LIMIT
from .common import applied_loads, check_param, check_solve_options, output_dir, param_help, stage, wall_time
from .figure_worker import FigureWorker
from .solve_cmd import load_scene, to_json

__all__ = ["register", "run", "add_range_arguments", "ratio_values", "MAX_STEPS"]

#: most values a sweep or grid line may have on the command line (a 0.02 step over 0..2 is 101; at
#: ~0.1 s a point, 100001 values would run for hours without anything new to see)
MAX_STEPS = 100_001
#: deepest bisection of one step (eqopt.tolerances.SWEEP_MAX_REFINE_LIMIT says why)
MAX_REFINE = SWEEP_MAX_REFINE_LIMIT


def add_range_arguments(p, *, steps_default: int = 51, stop_default: float = 2.0) -> None:
    p.add_argument("--param", default="h", help=param_help())
    p.add_argument("--from", dest="start", type=float, default=0.0, help="first value (default 0)")
    p.add_argument("--to", dest="stop", type=float, default=stop_default, help=f"last value (default {stop_default:g})")
    p.add_argument("--steps", type=int, default=steps_default,
                   help=f"number of values (default {steps_default}, at most {MAX_STEPS})")
    p.add_argument("--both", action="store_true", help="sweep up and back down (same as --direction up-down)")
    p.add_argument("--direction", default=None, choices=["up", "down", "up-down", "down-up"],
                   help="sweep direction (default up, or up-down with --both)")
    p.add_argument("--method", default="auto", help="solver method for every point (default auto)")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--max-refine", type=int, default=None,
                   help=f"largest bisection depth per step (default 3, at most {MAX_REFINE})")
    p.add_argument("--cold", action="store_true", help="no warm starts or refinement (every point from scratch)")
    p.add_argument("--rtol", type=float, default=None,
                   help="requested accuracy against the continuum string at every point: eqopt chooses the number "
                        "of links (found at one point, reused at the next)")
    p.add_argument("--resume", action="store_true", help="continue the sweep stored in --out")
    p.add_argument("--overwrite", action="store_true", help="replace a sweep already stored in --out")
    p.add_argument("--json", action="store_true", help="print the summary and table as JSON; no progress bar")
    p.add_argument("--no-plots", action="store_true", help="do not write figures into --out")
    p.add_argument("--out", default=None, help="output folder (table, shapes, manifest, figures)")


def ratio_values(args) -> np.ndarray:
    if args.steps < 2:
        raise ValueError(f"--steps: must be at least 2 (got {args.steps})")
    if args.steps > MAX_STEPS:
        raise ValueError(f"--steps: at most {MAX_STEPS} values (got {args.steps}); a sweep that long runs for "
                         "hours, use a coarser step or a narrower --from/--to range")
    if not (np.isfinite(args.start) and np.isfinite(args.stop)):
        raise ValueError(f"--from/--to: must be finite (got {args.start:g}, {args.stop:g})")
    if not args.stop > args.start:
        raise ValueError(f"--to: must be greater than --from (got --from {args.start:g} --to {args.stop:g})")
    check_param(args.param)
    return np.linspace(args.start, args.stop, args.steps)


def direction(args) -> str:
    if args.both and args.direction not in (None, "up-down"):
        raise ValueError(f"--direction: {args.direction} contradicts --both")
    return "up-down" if args.both else (args.direction or "up")


def sweep_options(args) -> dict:
    check_solve_options(("--method", "method", args.method))
    opts = {"method": args.method, "warm": not args.cold}
    if args.max_refine is not None:
        if args.max_refine < 0:
            raise ValueError(f"--max-refine: must be >= 0 (got {args.max_refine})")
        if args.max_refine > MAX_REFINE:
            raise ValueError(f"--max-refine: at most {MAX_REFINE} (got {args.max_refine}): a sub-step {MAX_REFINE} "
                             f"halvings deep is 2^-{MAX_REFINE} ~ 1e-9 of the step, the solver's tolerance, so "
                             "deeper bisection only resolves round-off, and each level can double the solves")
        opts["max_refine"] = args.max_refine
    if args.rtol is not None:
        if not 1e-12 <= args.rtol < 1.0:
            raise ValueError(f"--rtol: must be in [1e-12, 1) (got {args.rtol:g})")
        opts["rtol"] = args.rtol
    return opts


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="continuation along a load ratio (up, down or both ways)",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    add_range_arguments(p)
    p.add_argument("--land", nargs="?", choices=("auto", "on", "off"), const="on", default="auto",
                   help="at a jump continue on the state the structure reaches (the energy's gradient flow, or a "
                        "damped bead run, from the lost state; eqopt.discovery.landing), not the solver's: 'on' "
                        "(also plain --land) always, slower; 'auto' (default) only where the solver's state fails "
                        "the energy or stability test (docs/landing.md); 'off' never")
    p.set_defaults(func=run)


def check_out_options(args) -> None:
    """--out / --resume / --overwrite consistency, and a usable --out folder (before any solve)."""
    output_dir("--out", args.out)
    if args.resume and not args.out:
        raise ValueError("--resume: needs --out DIR (the folder of the sweep to continue)")
    if args.resume and not (Path(args.out) / "manifest.json").is_file():
        raise ValueError(f"--resume: nothing to resume in {args.out} (no sweep is stored there: no manifest.json); "
                         "start it without --resume")
    if args.overwrite and not args.out:
        raise ValueError("--overwrite: needs --out DIR (the folder to replace)")
    if args.resume and args.overwrite:
        raise ValueError("--overwrite: contradicts --resume")


def run(args) -> int:
    from ..continuation.sweeps import sweep
    scene = load_scene(args.scene, args.segments)
    values = ratio_values(args)
    check_out_options(args)
    talk = not args.json
    if talk:
        print(applied_loads(scene, args.param, values[0], values[-1]), file=sys.stderr, flush=True)
    plots = bool(args.out and not args.no_plots)
    if plots and args.param == "h" and scene.length_ratio > 1.0:
        # what both processes read of the g - h theory, computed once here and inherited by the forked worker:
        # the arch family followed to its fold (~0.1 s), from which the verdicts decide (its bracket of the
        # exact range's upper end).  The end itself (the bisection to the first admissible arch and the
        # lower-branch scan, ~0.2 s) only the figures' dotted line needs: the worker computes it on the
        # second core while the sweep solves, with the rest of the figures' theory and imports
        from ..theory.arch import pressure_arch_bracket
        pressure_arch_bracket(scene.length_ratio)
    worker = FigureWorker(args.param, scene.length_ratio) if plots else None
    try:
        res = sweep(scene, args.param, values, directions=direction(args), out=args.out, resume=args.resume,
                    overwrite=args.overwrite, progress=talk and sys.stderr.isatty(), land=args.land,
                    **sweep_options(args))
        figures = []
        if plots:
            with stage(f"drawing the figures into {args.out}", talk):
                figures = worker.draw(res, args.out)
                if figures is None:
                    print(f"eqopt sweep: {worker.error}; drawing them in this process", file=sys.stderr)
                    from ..plot import sweep_figures
                    figures = [str(f) for f in sweep_figures(res, args.out)]
    finally:
        if worker is not None:
            worker.cancel()
    if args.json:
        print(to_json({"summary": res.summary_dict(), "figures": figures, "points": res.table()}))
    else:
        print(res.summary())
        for f in figures:
            print(f"figure    : {f}")
        print(f"wall time : {wall_time():.1f} s (the whole command: start-up, solving, files and figures)")
    return 0 if any(p.ok for p in res.points) else 1
