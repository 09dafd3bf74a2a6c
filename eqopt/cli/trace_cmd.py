"""``eqopt trace [SCENE.toml] --param h --from 2.5 --to 0 [--ds 0.05] [--max-points 200] [--out DIR]``.

Pseudo-arclength continuation of one branch of equilibria (default scene: the built-in inflated tent)
from the equilibrium ``solve`` finds at ``--from`` towards ``--to``, through folds, with the stability
of every point and the folds, branch points and active-set events located on the way.  Prints the
special points and how the trace ended; with ``--out DIR`` appends each point to the table and shapes
there and commits the state after it (``--resume`` continues an interrupted trace; the running folder
also holds ``shapes.bin`` and ``special.npz``, replaced by ``shapes.npz`` at the end) and writes the
diagram (``trace.png``; unless ``--no-plots``) at the end.  A stored trace too damaged to continue
(an unreadable ``state.npz``) is started again with a warning.  Exit code 0 whenever the continuation
worked, however the branch ended (reached ``--to``, left the range, closed on itself, a limit); 1 when
the continuation failed (step too small, an event's re-solve failed); 2 for bad input.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import applied_loads, output_dir, param_help, wall_time
from .solve_cmd import load_scene, to_json

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser("trace", help="pseudo-arclength continuation of one branch (folds, branch points)",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    p.add_argument("--param", default="h", help=param_help())
    p.add_argument("--from", dest="start", type=float, required=True, help="parameter value to start from")
    p.add_argument("--to", dest="stop", type=float, required=True, help="parameter value to head for")
    p.add_argument("--ds", type=float, default=0.05, help="first arclength step (default 0.05)")
    p.add_argument("--ds-max", type=float, default=None, help="largest arclength step (default 5 ds)")
    p.add_argument("--max-points", type=int, default=200, help="most points of the branch (default 200)")
    p.add_argument("--max-folds", type=int, default=None, help="stop after this many folds (at least 1; "
                                                                     "default: no limit)")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--no-stability", action="store_true", help="skip the stability of every point")
    p.add_argument("--json", action="store_true", help="print special points and the table as JSON")
    p.add_argument("--no-plots", action="store_true", help="do not write the diagram into --out")
    p.add_argument("--out", default=None, help="output folder (points.csv, special.json, shapes.npz, state.npz, "
                                               "trace.png)")
    p.add_argument("--resume", action="store_true", help="continue the trace stored in --out")
    p.set_defaults(func=run)


#: how a trace may end when the continuation worked: the answer is about the branch (it reached --to, left
#: the range, closed on itself, ended at a non-smooth point, turned into a family, or a limit was reached)
NORMAL_ENDS = ("stop", "left range", "folds", "max points", "closed loop", "active-set end", "no unique tangent")
#: the continuation itself failed (exit code 1): the corrector did not converge, an event's re-solve failed
FAILED_ENDS = ("step too small", "event failed")


def _check(args) -> None:
    """Every option checked before anything is solved (the messages name the option)."""
    import math
    if args.param not in ("h", "p", "w", "L"):
        raise ValueError(f"--param: must be one of h, p, w, L (got {args.param!r})")
    for flag, v in (("--from", args.start), ("--to", args.stop)):
        if not math.isfinite(v):
            raise ValueError(f"{flag}: must be a finite number (got {v:g})")
    if args.start == args.stop:
        raise ValueError(f"--to: must differ from --from (both {args.start:g})")
    if not (math.isfinite(args.ds) and args.ds > 0):
        raise ValueError(f"--ds: must be a positive number (got {args.ds:g})")
    if args.ds_max is not None and not (math.isfinite(args.ds_max) and args.ds_max >= args.ds):
        raise ValueError(f"--ds-max: must be a number >= --ds {args.ds:g} (got {args.ds_max:g})")
    if args.max_points < 2:
        raise ValueError(f"--max-points: must be at least 2 (got {args.max_points})")
    if args.max_folds is not None and args.max_folds < 1:
        raise ValueError(f"--max-folds: must be at least 1 (got {args.max_folds}); leave it out for no limit")
    if args.resume and not args.out:
        raise ValueError("--resume: needs --out DIR (the folder of the trace to continue)")
    if args.resume and not (Path(args.out) / "state.npz").is_file():
        left = any((Path(args.out) / name).exists() for name in ("points.csv", "shapes.bin", "shapes.npz"))
        why = "its continuation state state.npz is missing, so the trace there cannot be continued" if left \
            else "no trace is stored there: no state.npz"
        raise ValueError(f"--resume: nothing to resume in {args.out} ({why}); start it without --resume")


def distinct_special(special, x0: float) -> list[tuple]:
    """(special point, how many later special points repeat it) in order of first appearance.

    A branch that runs round a closed loop meets its events and folds again (same kind, detail,
    parameter and shape to :data:`~eqopt.continuation.events.LOOP_RTOL`): they are listed once."""
    import numpy as np
    from ..continuation.events import LOOP_RTOL
    out: list[list] = []
    for sp in special:
        for entry in out:
            first = entry[0]
            if (first.kind == sp.kind and first.detail == sp.detail
                    and abs(first.value - sp.value) <= LOOP_RTOL * max(1.0, abs(sp.value))
                    and first.nodes.shape == sp.nodes.shape
                    and float(np.max(np.abs(first.nodes - sp.nodes))) <= LOOP_RTOL * x0):
                entry[1] += 1
                break
        else:
            out.append([sp, 0])
    return [tuple(e) for e in out]


def _run_trace(args, scene, talk: bool):
    from ..continuation.arclength import trace
    return trace(scene, args.param, args.start, args.stop, ds=args.ds, ds_max=args.ds_max,
                 max_points=args.max_points, max_folds=args.max_folds, stability=not args.no_stability,
                 out=args.out, resume=args.resume, progress=talk and sys.stderr.isatty())


def run(args) -> int:
    _check(args)
    output_dir("--out", args.out)
    scene = load_scene(args.scene, args.segments)
    if args.param == "L" and min(args.start, args.stop) * scene.x0 <= scene.chord:
        raise ValueError(f"--from/--to: L/x0 must stay above the chord ratio {scene.chord / scene.x0:g} "
                         f"(got {min(args.start, args.stop):g})")
    talk = not args.json
    if talk:
        print(applied_loads(scene, args.param, args.start, args.stop), file=sys.stderr, flush=True)
        print(f"trace     : solving the start at {args.param} = {args.start:g}, then up to {args.max_points} "
              "points along the branch ...", file=sys.stderr, flush=True)
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        # as a sweep does with a damaged folder, never a traceback: a stored trace that cannot be continued is
        # started again by trace() itself (the damaged files replaced), with a warning saying which and why
        warnings.simplefilter("always", RuntimeWarning)
        res = _run_trace(args, scene, talk)
    for w in caught:
        if "started again" in str(w.message):
            print(f"eqopt trace: warning: {w.message}", file=sys.stderr)
    files = []
    if args.out:
        from ..continuation.trace_files import FILES
        files = [f"{args.out}/{name}" for name in FILES]
        if not args.no_plots:
            from ..plot_trace import trace_diagram
            from ..continuation.sweeps import scene_at
            title = (f"{scene.name}: {scene_at(scene, args.param, args.start).load.describe()} at the start, "
                     f"{args.param} traced towards {args.stop:g} (L/x0 = {scene.length_ratio:g}, "
                     f"N = {scene.segments}); {res.status}: {res.message}")
            files.append(str(trace_diagram(res, f"{args.out}/trace.png", title=title)))
    if args.json:
        print(to_json({"status": res.status, "message": res.message, "special": [s.as_dict() for s in res.special],
                       "files": files, "points": res.table()}))
    else:
        print(f"trace     : {args.param} from {args.start:g} towards {args.stop:g}, {len(res)} points; "
              f"{res.status}: {res.message}")
        for s, again in distinct_special(res.special, scene.x0):
            more = f" [met {again} more time(s) round the loop]" if again else ""
            print(f"{s.kind:<10}: {args.param} = {s.value:.8f} ({s.detail}){more}")
        for f in files:
            print(f"file      : {f}")
        print(f"wall time : {wall_time():.1f} s (the whole command)")
    return 1 if res.status in FAILED_ENDS else 0
