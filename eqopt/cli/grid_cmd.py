"""``eqopt grid [SCENE.toml] --param h --from 0 --to 1.2 --steps 25 --lengths 1.1,1.5,2 [--workers 2]
[--scheduler ADDR] [--out DIR] [--resume|--overwrite]``.

A regime map over (L/x0, load ratio): one continuation line per L/x0, run in
parallel on local processes (``--workers``) or on a Dask cluster
(``--scheduler tcp://host:8786``, needs ``eqopt[dask]``).  With ``--out DIR``:
``grid.csv``, one resumable sweep folder per line and ``regimes.png``; ``--resume``
continues an interrupted grid, ``--overwrite`` replaces one stored there.
"""

from __future__ import annotations

import sys

from .solve_cmd import load_scene, to_json
from .common import applied_loads, load_ratio_choices, stage
from .sweep_cmd import add_range_arguments, check_out_options, direction, ratio_values, sweep_options

__all__ = ["register", "run"]


def _lengths(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--lengths: must be comma-separated numbers such as 1.1,1.5,2 (got {text!r})") from None
    if not vals:
        raise ValueError(f"--lengths: needs at least one L/x0 (got {text!r})")
    return vals


def register(subparsers) -> None:
    p = subparsers.add_parser("grid", help="regime map over (L/x0, load ratio), lines in parallel",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    add_range_arguments(p, steps_default=25, stop_default=1.2)
    p.add_argument("--lengths", default="1.1,1.5,2", help="comma-separated L/x0 values (default 1.1,1.5,2)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default min(2, cpus))")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (runs the lines on that cluster; "
                   "an unreachable one is an error after --connect-timeout seconds)")
    p.add_argument("--connect-timeout", type=float, default=10.0,
                   help="seconds to wait for the --scheduler before giving up (default 10)")
    p.add_argument("--no-exact", action="store_true",
                   help="skip the theory's exact ranges (for h a continuation of seconds per line); "
                        "Corollary ranges are always drawn")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..continuation.grids import grid
    scene = load_scene(args.scene, args.segments)
    values = ratio_values(args)
    if args.param == "L":
        raise ValueError(f"--param: a grid sweeps a load ratio ({', '.join(load_ratio_choices())}); L/x0 is the "
                         "other axis (--lengths)")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers: must be at least 1 (got {args.workers})")
    check_out_options(args)
    for v in _lengths(args.lengths):
        if not v * scene.x0 > scene.chord:
            raise ValueError(f"--lengths: L/x0 = {v:g} is not longer than the chord ({scene.chord / scene.x0:g} x0)")
    if not args.connect_timeout > 0:
        raise ValueError(f"--connect-timeout: must be positive (got {args.connect_timeout:g})")
    if not args.json:
        print(applied_loads(scene, args.param, values[0], values[-1]), file=sys.stderr, flush=True)
    res = grid(scene, args.param, values, _lengths(args.lengths), directions=direction(args),
               workers=args.workers, scheduler=args.scheduler, out=args.out, resume=args.resume,
               progress=not args.json and sys.stderr.isatty(), exact_ranges=not args.no_exact,
               connect_timeout=args.connect_timeout,
               overwrite=args.overwrite, **sweep_options(args))
    figures = []
    if args.out and not args.no_plots:
        from pathlib import Path
        from ..plot import regime_map
        with stage(f"drawing the regime map into {args.out}", not args.json):
            figures.append(str(regime_map(res, Path(args.out) / "regimes.png")))
            if "down" in res.directions:
                figures.append(str(regime_map(res, Path(args.out) / "regimes_down.png", direction="down")))
    if args.json:
        print(to_json({"summary": res.summary_dict(), "figures": figures,
                       "lines": [{"length_ratio": L, "points": [r.as_dict() for r in line]}
                                 for L, line in zip(res.lengths, res.lines)]}))
    else:
        print(res.summary())
        for f in figures:
            print(f"figure    : {f}")
    return 0 if any(r.ok for line in res.lines for r in line) else 1
