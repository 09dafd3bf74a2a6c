"""The main job against the release and against an earlier revision in one run (issue 24 goal 5); not a test.

``bench_release.py`` compares two trees; a change's gain on a loaded machine is better seen with the revision before
it in the same run.  This runs ``bench_release.py``'s two main jobs (``main job (same options)``: no verdicts;
``main job (defaults)``: each version's defaults, the current one with every point's verdict) on three trees - the
release (``--release``, default ``c457795``), an earlier revision (``--before``, default ``main``) and this tree -
each in a fresh child process per repeat, the order rotated every repeat, with ``bench_release.run_job``'s harness;
the fastest CPU time of each is kept (medians in the JSON).

Writes ``studies/output/bench_jobcost.json``, ``.md`` and ``.png``.

Run: ``python studies/bench_jobcost.py [--before REV] [--release REV] [--repeat K]``
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"
sys.path.insert(0, str(ROOT / "studies"))

JOBS = ("main job (same options)", "main job (defaults)")


def _figure(rows, before: str, release: str, path) -> None:
    """The ratios to the release, of the earlier revision and of this tree, against the goal."""
    from eqopt.plot import new_figure
    fig = new_figure(7.0, 2.8)
    ax = fig.add_subplot(1, 1, 1)
    y = np.arange(len(rows))
    ax.barh(y + 0.2, [r["before_over_release"] for r in rows], height=0.4, color="tab:gray", label=before)
    ax.barh(y - 0.2, [r["current_over_release"] for r in rows], height=0.4, color="tab:blue", label="this tree")
    ax.set_yticks(y, [r["job"] for r in rows])
    ax.axvline(1.0, color="k", lw=0.8)
    ax.axvline(0.6, color="tab:red", lw=0.8, ls="--", label="goal 0.6x")
    ax.set_xlabel(f"CPU / release {release}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    from bench_release import BASELINE, export, run_job
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", default="main", help="the earlier revision (default main)")
    ap.add_argument("--release", default=BASELINE, help=f"the release (default {BASELINE})")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    trees = {"release": export(args.release), "before": export(args.before), "current": ROOT}
    order = list(trees)
    runs = {j: {w: [] for w in trees} for j in JOBS}
    for k in range(args.repeat):
        for j in JOBS:
            for w in order[k % 3:] + order[:k % 3]:   # rotated: each tree runs first once in three repeats
                runs[j][w].append(run_job(trees[w], j))
            print(f"[{k + 1}/{args.repeat}] {j}: " + ", ".join(
                f"{w} {r[-1].get('cpu', float('nan')):.3f} s CPU" for w, r in runs[j].items()), file=sys.stderr)
    rows = []
    for j in JOBS:
        cpu = {w: [r["cpu"] for r in rs if "error" not in r] for w, rs in runs[j].items()}
        best = {w: min(c) if c else float("nan") for w, c in cpu.items()}
        rows.append({"job": j, "cpu": best, "median_cpu": {w: float(np.median(c)) if c else float("nan")
                                                             for w, c in cpu.items()},
                     "current_over_release": best["current"] / best["release"],
                     "before_over_release": best["before"] / best["release"],
                     "current_over_before": best["current"] / best["before"]})
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_jobcost.json").write_text(json.dumps({"release": args.release, "before": args.before,
                                                        "repeat": args.repeat, "rows": rows}, indent=2))
    lines = [f"# The main job: release {args.release}, before ({args.before}) and this tree, interleaved "
             f"(fastest CPU of {args.repeat})", "",
             "| job | release CPU s | before CPU s | current CPU s | before / release | current / release | "
             "current / before |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r["cpu"]
        lines.append(f"| {r['job']} | {c['release']:.3f} | {c['before']:.3f} | {c['current']:.3f} | "
                     f"{r['before_over_release']:.2f} | {r['current_over_release']:.2f} | "
                     f"{r['current_over_before']:.2f} |")
    (OUT / "bench_jobcost.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    _figure(rows, args.before, args.release, OUT / "bench_jobcost.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
