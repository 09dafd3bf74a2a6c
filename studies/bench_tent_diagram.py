"""Benchmark (not a test): the complete tent diagram against the main job's sweep, as ratios in one run.

Issue 20 acceptance: "the full tent diagram within 20x the main job's sweep".

* baseline: the README quick start's solving work, ``eqopt sweep --both`` on the built-in tent (N = 100,
  L/x0 = 1.5, g - h, h/g 0 -> 2 -> 0, 101 points), here in-process without its files and figures
  (studies/bench_main.py times those phases separately); run before and after the diagram and averaged, so
  both see the same machine load;
* the diagram: what studies/tent_complete.py computes for its figure, uncached, at its N = 50: the main
  branches traced with stability (sagging string -> symmetric zipper, offset zipper switched onto at its
  branch point, arch traced down), discover's round 0 at h/g = 1.2 plus the two constructed starts, and every
  state off the main branches traced both ways to its ends (the bead load cycle and the N table are not
  part of "the diagram" and are left out).

Each phase is timed (wall and CPU), and the diagram's phases are profiled (cProfile, cumulative time of the
top functions in eqopt) to say where the time goes; ``--no-profile`` times them without the profiler's
overhead.  The json also lists every special point of the diagram; ``--compare OLD.json`` reports the largest
change of one against an earlier run (a speed-up must leave them alone).  Writes
studies/output/<--name, default bench_tent_diagram>.json and .png.

Run:  python studies/bench_tent_diagram.py [--segments 50] [--no-profile] [--compare OLD.json]
      (~2 min at load average 4 on the shared 2-core machine, ~15 min at 20)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import cProfile  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tent_complete as tc  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import sweeps  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
TARGET = 20.0   # issue 20: the full diagram within 20x the main job's sweep


def clock(fn):
    c, w = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main_sweep():
    res = sweeps.sweep(eqopt.builtin_scene("tent"), "h", np.linspace(0.0, 2.0, 51), directions="up-down",
                       progress=False)
    return len(res.points)


def diagram(N, phases):
    """tent_complete.all_branches(N) with its cache replaced by a timer: {phase key: (wall, cpu)}."""
    def timed(key, fn):
        out, wall, cpu = clock(fn)
        phases[key] = (wall, cpu)
        return out, wall
    tc.cached = timed
    branches, seeds, log, summary, _times = tc.all_branches(N)
    return dict(branches=len(branches), segments=sum(len(s) for s in branches.values()),
                points=sum(len(tr) for s in branches.values() for tr in s), discovered=len(log), new=len(seeds),
                special=special_points(branches))


def special_points(branches):
    """{branch: [[(kind, value, bracket width, detail), ...] per segment]}: what a change must leave alone."""
    return {name: [[(s.kind, s.value, s.accuracy, s.detail) for s in tr.special] + [("end", tr.points[-1].value,
                                                                                    0.0, tr.status)]
                   for tr in segs] for name, segs in branches.items()}


def compare(old_path, doc):
    """The largest change of a special point's parameter value against an earlier run's json (and whether the
    branches, segments, kinds and details are the same): what a speed-up must leave alone."""
    old = json.loads(Path(old_path).read_text())["diagram"]["special"]
    new = doc["diagram"]["special"]
    same = old.keys() == new.keys() and all(len(a) == len(b) and all(
        len(x) == len(y) and all(p[0] == q[0] and p[3] == q[3] for p, q in zip(x, y)) for x, y in zip(a, b))
        for a, b in zip(old.values(), new.values()))
    diff = max((abs(p[1] - q[1]) for a, b in zip(old.values(), new.values()) for x, y in zip(a, b)
                for p, q in zip(x, y)), default=0.0)
    return dict(against=str(old_path), same_structure=bool(same), max_value_change=float(diff),
                count=sum(len(x) for a in new.values() for x in a))


def top_functions(prof, n=25):
    st = pstats.Stats(prof)
    rows = []
    for (path, line, name), (_cc, nc, tt, ct, _callers) in st.stats.items():
        if "eqopt" in path or "tent_complete" in path:
            rows.append(dict(function=f"{Path(path).parent.name}/{Path(path).name}:{line} {name}", calls=nc,
                             own=tt, cumulative=ct))
    return sorted(rows, key=lambda r: -r["cumulative"])[:n]


def figure(doc, path):
    """CPU time of each phase and of the whole diagram over the main sweep's (the mean of the two runs)."""
    from eqopt.plot import _finish, new_figure
    fig = new_figure(9.0, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    base = float(np.mean(doc["baseline_cpu"]))
    names = ["main sweep (before)", "main sweep (after)"] + list(doc["diagram_phases"]) + ["whole diagram"]
    vals = [doc["baseline_cpu"][0] / base, doc["baseline_cpu"][1] / base] + \
        [v["cpu"] / base for v in doc["diagram_phases"].values()] + [doc["diagram_cpu"] / base]
    ax.barh(range(len(vals)), vals, color=["0.5", "0.5"] + ["tab:blue"] * (len(vals) - 3) + ["tab:red"])
    ax.set_yticks(range(len(vals)), names, fontsize=7)
    ax.axvline(TARGET, color="r", ls="--", lw=1, label=f"target: whole diagram {TARGET:g}x the sweep")
    ax.set_xlabel("CPU time / main sweep's CPU time")
    prof = " (under cProfile)" if doc.get("profiled") else ""
    ax.set_title(f"tent diagram (N = {doc['N']}){prof}: {doc['ratio_cpu']:.1f}x the main sweep in CPU time "
                 f"({doc['diagram_cpu']:.0f} s vs {base:.2f} s); wall {doc['ratio_wall']:.1f}x", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    _finish(fig, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--segments", type=int, default=50)
    ap.add_argument("--no-profile", action="store_true", help="time the diagram without cProfile (its overhead)")
    ap.add_argument("--compare", metavar="OLD_JSON",
                    help="an earlier run's json: report the largest change of a special point's value against it")
    ap.add_argument("--name", default="bench_tent_diagram", help="output file name (without .json / .png)")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    clock(main_sweep)   # first-call costs (imports, compiled problems) are not the sweep's
    _n, w0, c0 = clock(main_sweep)
    phases = {}
    prof = None if args.no_profile else cProfile.Profile()
    if prof is not None:
        prof.enable()
    info, wd, cd = clock(lambda: diagram(args.segments, phases))
    if prof is not None:
        prof.disable()
    _n, w1, c1 = clock(main_sweep)
    base = 0.5 * (w0 + w1)
    doc = dict(N=args.segments, baseline="eqopt.sweep(builtin tent, 'h', 0..2 in 51, up-down), in-process",
               baseline_wall=[w0, w1], baseline_cpu=[c0, c1], baseline_wall_mean=base,
               diagram_wall=wd, diagram_cpu=cd, ratio_wall=wd / base, ratio_cpu=cd / (0.5 * (c0 + c1)),
               target=TARGET, meets_target=bool(wd / base <= TARGET), diagram=info,
               diagram_phases={k: dict(wall=v[0], cpu=v[1], ratio=v[0] / base) for k, v in phases.items()},
               profiled=prof is not None, profile=top_functions(prof) if prof is not None else [],
               machine=platform.machine(), python=platform.python_version(),
               load_average=list(os.getloadavg()))
    if args.compare:
        doc["compared"] = compare(args.compare, doc)
        print(doc["compared"])
    name = args.name
    (OUT / f"{name}.json").write_text(json.dumps(doc, indent=1))
    figure(doc, OUT / f"{name}.png")
    print(json.dumps({k: doc[k] for k in ("baseline_wall", "diagram_wall", "ratio_wall", "ratio_cpu")}))
    for k, v in doc["diagram_phases"].items():
        print(f"{k}: {v['wall']:.1f} s = {v['ratio']:.1f}x")


if __name__ == "__main__":
    main()
