"""This code against an earlier release, in one run: the same jobs with the same options, interleaved; not a test.

Run:  python studies/bench_release.py [--baseline REV] [--repeat K] [--quick | --jobs NAME ...]

The baseline (default ``c457795``: the code before the architecture issue 18, version 0.1.0) is exported with
``git archive`` into a cache folder and imported from there in child processes; the current tree is imported the
same way, so both pay the same start-up.  Each job runs in a fresh child process per repeat (``--repeat``, default
3), the two versions alternating, and the fastest wall and CPU time of each is kept (medians are in the JSON).
Jobs (each a few lines in ``JOBS`` below; options that a version lacks are left out, so the work is the same):

* ``import``: ``import eqopt`` (the lazy import; issue 24 goal 5);
* single solves at N = 100 with the N-link answer only (``verify=False, stability=False``: the baseline's
  defaults): gravity, g - p smooth and critical, g - w, g - h smooth and self-contact, a seabed line;
* ``main job (same options)``: the quick start's sweep (h/g 0..2 both ways, 101 points) without verdicts;
* ``main job (defaults)``: the same sweep with each version's own defaults (the current one labels every point
  with the string's verdict; issue 24 goal 5 compares this CPU time with the baseline's);
* ``trace``: the tent's arch traced from h/g = 2 to 1.2 (stability on).

Ratios are current / baseline (below 1: faster now).  Issue 18 asks that the restructuring itself costs at most
10 % (the "same options" rows); the defaults row shows what the truth issue's verdicts cost on top.  Writes
``studies/output/bench_release.md``, ``.json`` and ``.png``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"
BASELINE = "c457795"

#: the child's harness: time the job's body (after the imports its setup needs) in wall and CPU seconds
HARNESS = r"""
import json, resource, sys, time, warnings, inspect
warnings.simplefilter("ignore")
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
def kw(fn, **opts):
    # keep only the options this version's function takes (the baseline has no verify= on sweep)
    params = inspect.signature(fn).parameters
    return {k: v for k, v in opts.items() if k in params or any(p.kind == p.VAR_KEYWORD for p in params.values())}
t0, c0 = time.perf_counter(), cpu()
%SETUP%
t1, c1 = time.perf_counter(), cpu()
%BODY%
t2, c2 = time.perf_counter(), cpu()
print(json.dumps({"wall": t2 - t1, "cpu": c2 - c1, "setup_wall": t1 - t0}))
"""

SOLVE_SETUP = "import eqopt\nfrom eqopt import Scene, Load, Ground\nfrom eqopt.solve import solve"
N_LINK = "verify=False, stability=False, descend=False"
JOBS = {
    "import": ("", "import eqopt"),
    "gravity": (SOLVE_SETUP, f"solve(Scene(1.5, (1, 0), Load(g=1), segments=100), {N_LINK})"),
    "g - p smooth (0.5)": (SOLVE_SETUP, f"solve(Scene(1.5, (1, 0), Load(g=1, p=-0.5), segments=100), {N_LINK})"),
    "g - p critical (1.3)": (SOLVE_SETUP, f"solve(Scene(1.5, (1, 0), Load(g=1, p=-1.3), segments=100), {N_LINK})"),
    "g - w (0.5)": (SOLVE_SETUP, f"solve(Scene(1.5, (1, 0), Load(g=1, w=-0.5), segments=100), {N_LINK})"),
    "g - h smooth (1.8)": (SOLVE_SETUP, f"solve(Scene(1.5, (1, 0), Load(g=1, h=-1.8), segments=100), {N_LINK})"),
    "g - h contact (0.9)": (SOLVE_SETUP, f"solve(Scene(1.5, (1, 0), Load(g=1, h=-0.9), segments=100), {N_LINK})"),
    "seabed line": (SOLVE_SETUP, "solve(Scene(2.0, (1, 0.3), Load(g=1), ground=Ground(height=-0.3), segments=100), "
                                 f"{N_LINK})"),
    "main job (same options)": (
        "import numpy as np\nfrom eqopt.scene import builtin_scene\nfrom eqopt.continuation.sweeps import sweep",
        "sweep(builtin_scene('tent'), 'h', np.linspace(0, 2, 51), directions='up-down', progress=False, "
        "**kw(sweep, verify=False))"),
    "main job (defaults)": (
        "import numpy as np\nfrom eqopt.scene import builtin_scene\nfrom eqopt.continuation.sweeps import sweep",
        "sweep(builtin_scene('tent'), 'h', np.linspace(0, 2, 51), directions='up-down', progress=False)"),
    "trace": ("from eqopt.scene import builtin_scene\nfrom eqopt.continuation.arclength import trace",
              "trace(builtin_scene('tent'), 'h', 2.0, 1.2, max_points=80)"),
}
QUICK = ("import", "gravity", "g - h smooth (1.8)", "main job (same options)")


def export(rev: str) -> Path:
    """The tree of ``rev`` in a cache folder (``git archive``; reused when it exists)."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], check=True, capture_output=True,
                         text=True).stdout.strip()
    dest = Path(tempfile.gettempdir()) / f"eqopt-baseline-{sha}"
    if not (dest / "eqopt" / "__init__.py").is_file():
        dest.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", sha, "eqopt"], check=True,
                                 capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def run_job(tree: Path, name: str) -> dict:
    setup, body = JOBS[name]
    code = HARNESS.replace("%SETUP%", setup).replace("%BODY%", body)
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tempfile.gettempdir())
    if proc.returncode != 0:
        return {"error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit {proc.returncode}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", default=BASELINE, help=f"git revision to compare with (default {BASELINE})")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    ap.add_argument("--jobs", nargs="+", default=None, metavar="JOB", help="only these jobs (names of JOBS)")
    ap.add_argument("--tag", default="", help="write bench_release_TAG.* instead of bench_release.* (a subset of "
                    "the jobs beside the full table)")
    args = ap.parse_args(argv)
    unknown = [j for j in args.jobs or () if j not in JOBS]
    if unknown:
        raise SystemExit(f"--jobs: unknown job(s) {unknown}; known: {list(JOBS)}")
    trees = {"baseline": export(args.baseline), "current": ROOT}
    names = list(args.jobs or (QUICK if args.quick else JOBS))
    runs: dict = {n: {"baseline": [], "current": []} for n in names}
    for k in range(args.repeat):
        for n in names:
            for which in (("baseline", "current") if k % 2 == 0 else ("current", "baseline")):   # interleaved
                runs[n][which].append(run_job(trees[which], n))
            print(f"[{k + 1}/{args.repeat}] {n}: " + ", ".join(
                f"{w} {r[-1].get('wall', float('nan')):.3f} s" for w, r in runs[n].items()), file=sys.stderr)
    rows = []
    for n in names:
        best = {}
        for which, rs in runs[n].items():
            ok = [r for r in rs if "error" not in r]
            best[which] = {"wall": min(r["wall"] for r in ok), "cpu": min(r["cpu"] for r in ok),
                           "median_wall": float(np.median([r["wall"] for r in ok]))} if ok else \
                {"error": rs[-1]["error"]}
        b, c = best["baseline"], best["current"]
        ratio = (c["wall"] / b["wall"], c["cpu"] / b["cpu"]) if "wall" in b and "wall" in c else (None, None)
        rows.append({"job": n, "baseline": b, "current": c, "wall_ratio": ratio[0], "cpu_ratio": ratio[1]})
    OUT.mkdir(parents=True, exist_ok=True)
    stem = "bench_release" + (f"_{args.tag}" if args.tag else "")
    (OUT / f"{stem}.json").write_text(json.dumps({"baseline": args.baseline, "repeat": args.repeat,
                                                        "rows": rows}, indent=2))
    lines = [f"# This code against {args.baseline} (same jobs, interleaved, fastest of {args.repeat})", "",
             "| job | baseline wall s | current wall s | wall ratio | CPU ratio |", "|---|---|---|---|---|"]
    for r in rows:
        b, c = r["baseline"], r["current"]
        fmt = (lambda d: f"{d['wall']:.3f}" if "wall" in d else d["error"][:60])
        ratios = " | ".join("" if r[key] is None else format(r[key], ".2f") for key in ("wall_ratio", "cpu_ratio"))
        lines.append(f"| {r['job']} | {fmt(b)} | {fmt(c)} | {ratios} |")
    (OUT / f"{stem}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    from eqopt.plot import new_figure
    fig = new_figure(8.0, 0.4 * len(rows) + 1.5)
    ax = fig.add_subplot(1, 1, 1)
    good = [r for r in rows if r["wall_ratio"] is not None]
    ax.barh([r["job"] for r in good], [r["wall_ratio"] for r in good], color="tab:blue", label="wall")
    ax.barh([r["job"] for r in good], [r["cpu_ratio"] for r in good], height=0.3, color="tab:orange", label="CPU")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.axvline(1.1, color="tab:red", lw=0.8, ls="--", label="+10 %")
    ax.set_xlabel(f"time ratio current / {args.baseline}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / f"{stem}.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
