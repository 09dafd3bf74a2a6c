"""Benchmark (not a test): the README quick start, ``eqopt sweep --both --out eqopt-out --overwrite``.

The built-in tent (L/x0 = 1.5, N = 100, self-contact on), g - h, h/g 0 -> 2 -> 0 (101 points), with the
three figures, run as a user runs it: a fresh Python process per run, in a scratch folder that already
holds the previous run's output (so ``--overwrite`` deletes 101 shape files every time).

Two kinds of runs, each in a fresh subprocess, ``--repeats`` times per code tree:

* ``cli``    : ``python -m eqopt sweep --both --out eqopt-out --overwrite`` (what the user types);
  wall time and CPU time (user + system, of the child) of the whole process;
* ``phases`` : the same work from a small driver that times each phase (wall and CPU):
  import (eqopt, its CLI and the sweep module), solving (the sweep minus the time inside the
  output writer), files (the writer: folder clearing, shape files, table, manifest) and figures
  (matplotlib import and the three PNGs).

Code trees: this worktree ("current") and, with ``--baseline DIR``, another checkout of eqopt (e.g. the
``main`` branch exported with ``git archive main | tar -x -C DIR``), measured in the same run,
interleaved (so both see the same machine load).  The answers of the two trees are compared: the
jumps, regimes and hysteresis lines of the summary, and the largest node distance between the two
trees' shapes at every point.

Writes ``studies/output/bench_main.md`` and ``bench_main.png``.

Run: ``python studies/bench_main.py [--repeats 3] [--baseline DIR]``
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"
CMD = ["sweep", "--both", "--out", "eqopt-out", "--overwrite"]
TARGET = 3.0  # s, issue 10 item 2: "the main command under 3 s after install"
PHASES = ("import", "solving", "files", "figures")

#: the phase driver, run with ``python -c`` in the scratch folder (prints one JSON line)
DRIVER = r"""
import json, sys, time
c0, w0 = time.process_time(), time.perf_counter()
import eqopt
import eqopt.cli
from eqopt import io as eio
from eqopt.continuation import sweeps
import numpy as np
ph = {"import": (time.process_time() - c0, time.perf_counter() - w0)}
spent = [0.0, 0.0]
def timed(f):
    def g(*a, **k):
        c, w = time.process_time(), time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            spent[0] += time.process_time() - c
            spent[1] += time.perf_counter() - w
    return g
for name in ("__init__", "write", "close"):
    setattr(eio.SweepWriter, name, timed(getattr(eio.SweepWriter, name)))
scene = eqopt.builtin_scene("tent")
c, w = time.process_time(), time.perf_counter()
res = sweeps.sweep(scene, "h", np.linspace(0.0, 2.0, 51), directions="up-down", out="eqopt-out",
                   overwrite=True, progress=False)
ph["solving"] = (time.process_time() - c - spent[0], time.perf_counter() - w - spent[1])
ph["files"] = tuple(spent)
c, w = time.process_time(), time.perf_counter()
from eqopt.plot import sweep_figures
sweep_figures(res, "eqopt-out")
ph["figures"] = (time.process_time() - c, time.perf_counter() - w)
print(json.dumps({"phases": ph, "iterations": int(sum(p.record.iterations for p in res.points)),
                  "solves": int(sum(p.record.substeps for p in res.points))}))
"""


def _env(tree: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env["MPLBACKEND"] = "Agg"
    return env


def _child_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_cli(tree: Path, work: Path) -> dict:
    c0, w0 = _child_cpu(), time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "eqopt", *CMD], cwd=work, env=_env(tree), capture_output=True,
                       text=True)
    wall, cpu = time.perf_counter() - w0, _child_cpu() - c0
    if p.returncode != 0:
        raise RuntimeError(f"{tree}: the quick start failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return {"wall": wall, "cpu": cpu, "stdout": p.stdout}


def run_phases(tree: Path, work: Path) -> dict:
    p = subprocess.run([sys.executable, "-c", DRIVER], cwd=work, env=_env(tree), capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{tree}: the phase driver failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def _summary_lines(stdout: str) -> list[str]:
    """The answer lines of the summary (statuses, regimes, jumps, hysteresis), not the timings."""
    keep, lines = False, []
    for line in stdout.splitlines():
        if line.startswith(("statuses", "regimes", "jumps", "hysteresis")):
            keep = True
        elif not line.startswith("  - "):
            keep = False
        if keep:
            lines.append(line.rstrip())
    return lines


def _shape_difference(a: Path, b: Path) -> float:
    """Largest node distance (x0 = 1) between two sweep folders, over all points."""
    sys.path.insert(0, str(ROOT))
    from eqopt.continuation.sweeps import load_sweep
    ra, rb = load_sweep(a), load_sweep(b)
    if len(ra.points) != len(rb.points):
        return float("inf")
    return max(float(np.max(np.hypot(*(p.nodes - q.nodes).T))) for p, q in zip(ra.points, rb.points))


def _stats(xs) -> str:
    xs = np.asarray(xs, dtype=float)
    return f"{np.median(xs):.2f} (min {xs.min():.2f}, max {xs.max():.2f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="timed runs of each kind per tree (default 3)")
    ap.add_argument("--baseline", type=Path, default=None, help="another eqopt checkout to compare against")
    args = ap.parse_args()
    if args.repeats < 1:
        raise SystemExit(f"--repeats: must be >= 1 (got {args.repeats})")
    trees = {"current": ROOT}
    if args.baseline is not None:
        if not (args.baseline / "eqopt" / "__init__.py").is_file():
            raise SystemExit(f"--baseline: {args.baseline} holds no eqopt package")
        trees = {"baseline": args.baseline.resolve(), "current": ROOT}
    OUT.mkdir(parents=True, exist_ok=True)
    res: dict = {name: {"cli": [], "phases": []} for name in trees}
    with tempfile.TemporaryDirectory() as scratch:
        work = {name: Path(scratch) / name for name in trees}
        for name, tree in trees.items():
            work[name].mkdir()
            first = run_cli(tree, work[name])  # not in the medians: creates the folder the others overwrite
            res[name]["answer"], res[name]["first"] = _summary_lines(first["stdout"]), first
        for rep in range(args.repeats):
            for name, tree in trees.items():  # interleaved: both trees see the same machine load
                res[name]["cli"].append(run_cli(tree, work[name]))
                res[name]["phases"].append(run_phases(tree, work[name]))
                print(f"run {rep + 1}/{args.repeats} {name}: wall {res[name]['cli'][-1]['wall']:.2f} s, "
                      f"cpu {res[name]['cli'][-1]['cpu']:.2f} s", flush=True)
        same = None
        if "baseline" in trees:
            same = _shape_difference(work["baseline"] / "eqopt-out", work["current"] / "eqopt-out")

    md = ["# The quick start, timed (`eqopt sweep --both --out eqopt-out --overwrite`)", "",
          f"Written by `studies/bench_main.py` ({args.repeats} runs per tree and kind, each in a fresh process, "
          f"interleaved); {platform.platform()}, Python {platform.python_version()}, {os.cpu_count()} cores, "
          f"load average at the end {os.getloadavg()[0]:.2f}. Target: {TARGET:g} s (issue 10). "
          "Medians (min, max) in seconds; CPU = user + system time of the child process.", "",
          "| tree | wall (CLI) | CPU (CLI) | IPOPT iterations | solves |", "|---|---|---|---|---|"]
    for name in trees:
        cli, ph = res[name]["cli"], res[name]["phases"]
        md.append(f"| {name} | {_stats([c['wall'] for c in cli])} | {_stats([c['cpu'] for c in cli])} | "
                  f"{ph[0]['iterations']} | {ph[0]['solves']} |")
    md += ["", "First run of each tree (no output folder yet, so nothing to overwrite; not in the medians): " +
           ", ".join(f"{n} wall {res[n]['first']['wall']:.2f} s, CPU {res[n]['first']['cpu']:.2f} s" for n in trees)
           + "."]
    md += ["", "Phases (from the driver; CPU / wall, medians; they leave out the interpreter's start and the CLI's "
           "argument parser, which the CLI columns include; the CPU of --overwrite's background deletion thread "
           "falls in 'solving'; the driver draws the figures in its own process, one after the other, while "
           "the CLI hands them to a forked worker that imports matplotlib and computes the exact range while the "
           "sweep solves, eqopt.cli.figure_worker, so the CLI's wall time is below the sum of the phases):", "",
           "| tree | " + " | ".join(PHASES) + " |", "|---|" + "---|" * len(PHASES)]
    med = {}
    for name in trees:
        med[name] = {k: (float(np.median([p["phases"][k][0] for p in res[name]["phases"]])),
                         float(np.median([p["phases"][k][1] for p in res[name]["phases"]]))) for k in PHASES}
        md.append(f"| {name} | " + " | ".join(f"{med[name][k][0]:.2f} / {med[name][k][1]:.2f}" for k in PHASES) + " |")
    if "baseline" in trees:
        b, c = res["baseline"]["cli"], res["current"]["cli"]
        rw = np.median([x["wall"] for x in b]) / np.median([x["wall"] for x in c])
        rc = np.median([x["cpu"] for x in b]) / np.median([x["cpu"] for x in c])
        md += ["", f"Speed-up (baseline / current, medians): wall {rw:.2f}x, CPU {rc:.2f}x.", "",
               "Answers: summary lines " + ("identical" if res["baseline"]["answer"] == res["current"]["answer"]
                                           else "DIFFER") +
               f"; largest node distance between the two trees' shapes over all 101 points: {same:.3g} x0."]
        diff = [(a, b) for a, b in zip(res["baseline"]["answer"], res["current"]["answer"]) if a != b]
        if diff:
            md += ["", "Lines that differ (baseline, then current):", "", "```"]
            md += [x for a, b in diff for x in (a, b)] + ["```"]
    md += ["", "Summary of the current tree:", "", "```", *res["current"]["answer"], "```", ""]
    (OUT / "bench_main.md").write_text("\n".join(md))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(10, 3.8))
    names = list(trees)
    for ax, col, label in ((a0, 0, "CPU"), (a1, 1, "wall")):
        bottom = np.zeros(len(names))
        for k in PHASES:
            h = np.array([med[n][k][col] for n in names])
            ax.bar(names, h, bottom=bottom, label=k)
            bottom += h
        key = "cpu" if col == 0 else "wall"
        ax.plot(names, [np.median([x[key] for x in res[n]["cli"]]) for n in names], "k_", ms=40, mew=2,
                label="whole CLI run")
        ax.axhline(TARGET, color="r", ls="--", lw=1, label=f"target {TARGET:g} s")
        ax.set_ylabel(f"{label} time [s]")
        ax.set_title(f"quick start, {label} (medians of {args.repeats})")
    a0.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "bench_main.png", dpi=110)
    print("\n".join(md))


if __name__ == "__main__":
    main()
