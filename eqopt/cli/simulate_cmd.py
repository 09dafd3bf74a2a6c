"""``eqopt simulate [SCENE] [--param h --from 0 --to 1.2 --steps 13] [--out DIR] [--animate] [--json]``.

The paper's bead model (eqopt.dynamics).  Without ``--param`` the scene
(default: the built-in tent) is simulated from rest until the beads settle or
``--max-time`` passes.  With ``--param h|p|w`` the paper's load protocol runs
instead: gravity fixed, the other load ratio raised through ``--steps``
equally spaced values from ``--from`` to ``--to`` and back down (``--up``:
only up), each level held until the beads settle or ``--max-time``.  With
``--out DIR`` a table, the shapes, figures and (``--animate``) a GIF are
written there.  Exit code 0 also when the beads never settle (that is an
answer, reported per level); 2 for bad input.
"""

from __future__ import annotations

import csv
import math
import sys

import numpy as np

from .common import applied_loads, check_param, output_dir, param_help, stage
from .solve_cmd import load_scene, to_json

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser("simulate", help="the paper's bead dynamics: one scene or a load cycle",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    p.add_argument("--param", default=None, help=param_help(length=False) + ": run a load cycle over that ratio")
    p.add_argument("--from", dest="start", type=float, default=0.0, help="first value (default 0)")
    p.add_argument("--to", dest="stop", type=float, default=1.2, help="last value (default 1.2)")
    p.add_argument("--steps", type=int, default=13, help="number of values (default 13)")
    p.add_argument("--up", action="store_true", help="load cycle only upward (default: up and back down)")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--max-time", type=float, default=None,
                   help="time cap of the run / of each level (default: the options' max_time, 60)")
    p.add_argument("--stiffness", type=float, default=None, help="axial stiffness EA (default 1000)")
    p.add_argument("--damping", type=float, default=None, help="damping rate gamma (default 2)")
    p.add_argument("--velocity-tol", type=float, default=None, help="settling threshold (default 1e-4)")
    p.add_argument("--out", default=None, help="output folder (table, shapes, figures, animation)")
    p.add_argument("--animate", action="store_true", help="write a GIF of the motion into --out")
    p.add_argument("--json", action="store_true", help="print the result as JSON; no progress bar")
    p.set_defaults(func=run)


def _options(args):
    from ..dynamics import DynamicsError, DynamicsOptions
    changes = {name: v for name, v in (("axial_stiffness", args.stiffness), ("damping", args.damping),
                                       ("velocity_tol", args.velocity_tol), ("max_time", args.max_time))
               if v is not None}
    flag = {"axial_stiffness": "--stiffness", "damping": "--damping", "velocity_tol": "--velocity-tol",
            "max_time": "--max-time"}
    try:
        return DynamicsOptions(**changes)
    except DynamicsError as exc:
        raise ValueError(f"{flag[exc.field]}: {str(exc).split(': ', 1)[1]}") from None


def _values(args) -> np.ndarray:
    check_param(args.param, length=False)
    if args.steps < 2:
        raise ValueError(f"--steps: must be at least 2 (got {args.steps})")
    if not np.isfinite(args.start) or not np.isfinite(args.stop) or not args.stop > args.start:
        raise ValueError(f"--to: must be greater than --from (got --from {args.start:g} --to {args.stop:g})")
    return np.linspace(args.start, args.stop, args.steps)


def run(args) -> int:
    from ..progress import progress_bar
    from ..dynamics import load_cycle, simulate
    from ..dynamics import plot as dplot
    if args.animate and not args.out:
        raise ValueError("--animate: needs --out DIR (where the GIF goes)")
    values = _values(args) if args.param is not None else None
    options = _options(args)
    scene = load_scene(args.scene, args.segments)
    out = output_dir("--out", args.out)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    files = []
    if not args.json:
        print(applied_loads(scene, args.param, values[0], values[-1]) if values is not None
              else f"loads     : {scene.load.describe()}", file=sys.stderr, flush=True)
    if values is None:
        # a bar over the simulated time up to the cap (the run ends earlier when the beads settle)
        bar = progress_bar(max(1, math.ceil(options.max_time)), 0, not args.json and sys.stderr.isatty(),
                           "simulate", "time unit")
        shown = [0]

        def monitor(state):
            now = min(int(state.t), bar.total if hasattr(bar, "total") else int(state.t))
            if now > shown[0]:
                bar.update(now - shown[0])
                shown[0] = now
        try:
            res = simulate(scene, options=options, monitor=monitor)
        finally:
            bar.close()
        data = {"scene": scene.name, "settled": res.settled, "settle_time": res.settle_time, "time": res.time,
                "steps": res.steps, "wall_time": res.wall_time, "sag": res.sag, "max_strain": res.max_strain,
                "contacts": res.contacts, "final_max_velocity": float(res.max_velocity[-1])}
        text = res.summary()
        run_res, frames_title = res, scene.name
        if out is not None:
            np.savez(out / "shape.npz", nodes=res.nodes, times=res.times, trajectory=res.trajectory)
            files.append(out / "shape.npz")
    else:
        cyc = load_cycle(scene, args.param, values, directions="up" if args.up else "up-down", options=options,
                         record=args.animate, progress=not args.json and sys.stderr.isatty())
        data = {"scene": scene.name, "parameter": args.param, "wall_time": cyc.wall_time, "levels": cyc.table()}
        text = cyc.summary()
        run_res, frames_title = cyc.run, f"{scene.name}, {args.param}/g cycle"
        if out is not None:
            table = cyc.table()
            with open(out / "levels.csv", "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=list(table[0]))
                w.writeheader()
                w.writerows(table)
            np.savez(out / "shapes.npz", values=[lv.value for lv in cyc.levels],
                     directions=[lv.direction for lv in cyc.levels], nodes=np.array([lv.nodes for lv in cyc.levels]))
            files += [out / "levels.csv", out / "shapes.npz"]
            plt = dplot._plt()
            fig, ax = plt.subplots(figsize=(7, 4.5))
            dplot.cycle_fan(ax, cyc.levels, args.param)
            ax.set_title(f"{scene.name}: {args.param}/g cycle (dotted: not settled)", fontsize=10)
            fig.savefig(out / "cycle.png", dpi=110)
            plt.close(fig)
            files.append(out / "cycle.png")
    if out is not None:
        files.append(dplot.history_figure(run_res, out / "history.png"))
        if args.animate:
            with stage(f"writing the animation {out / 'motion.gif'}", not args.json):
                files.append(dplot.animate(run_res.times, run_res.trajectory, out / "motion.gif",
                                           title=frames_title))
    data["files"] = [str(f) for f in files]
    if args.json:
        print(to_json(data))
    else:
        print(text)
        for f in files:
            print(f"file      : {f}")
    return 0
