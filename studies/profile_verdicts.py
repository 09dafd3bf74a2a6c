"""The main job's verdict cost point by point (issue 24 goal 5): which points need a second resolution, and what it
costs; a study, not a test.

The job is ``bench_release.py``'s "main job (defaults)": ``sweep(builtin_scene('tent'), 'h', linspace(0, 2, 51),
directions='up-down')`` with the default verdicts, in one fresh child process.  Timing wrappers
(``time.process_time``, no profiler) on ``CoarseShadow.follow`` (the coarse level continued along the sweep) and on
``verdict_stage`` (the verdict: its own comparison solves, repairs, candidates) record per point their CPU, the
verdict (regime, confidence), whether the continued coarse level was used and the resolutions compared.  The first
point's ``follow`` carries the verdict's imports, the first point above x0/L the theory's g - h bracket.

Writes ``studies/output/profile_verdicts.json``, ``.md`` and ``.png``.

Run: ``python studies/profile_verdicts.py``
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"


def _child() -> dict:
    import time
    import warnings

    import numpy as np

    import eqopt.continuation.stepper as stepper
    import eqopt.continuation.sweeps as sweeps
    from eqopt.scene import builtin_scene
    warnings.simplefilter("ignore")
    rows, cur = [], {}
    follow, stage = stepper.CoarseShadow.follow, sweeps.verdict_stage

    def timed_follow(self, step, options, value=None, jump=False):
        c = time.process_time()
        out = follow(self, step, options, value, jump)
        cur.update(follow=time.process_time() - c, continued=out is not None)
        return out

    def timed_stage(step, options, keep_state=False, coarse=None):
        c = time.process_time()
        r = stage(step, options, keep_state=keep_state, coarse=coarse)
        v = r.verdict
        cur.update(verdict=time.process_time() - c, regime=v.regime.value, confidence=v.confidence.value,
                   levels=[lv.segments for lv in v.levels])
        rows.append(dict(cur))
        cur.clear()
        return r

    stepper.CoarseShadow.follow, sweeps.verdict_stage = timed_follow, timed_stage
    c0 = time.process_time()
    res = sweeps.sweep(builtin_scene("tent"), "h", np.linspace(0, 2, 51), directions="up-down", progress=False)
    total = time.process_time() - c0
    for p, r in zip(res.points, rows):
        r.update(value=p.value, direction=p.direction)
    return {"total": total, "rows": rows}


def _figure(rows, path) -> None:
    """Each point's CPU: the continued coarse level below, the verdict stage on top (symlog)."""
    from eqopt.plot import new_figure
    fig = new_figure(8.0, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    k = list(range(len(rows)))
    ax.bar(k, [1e3 * r["follow"] for r in rows], color="tab:blue", label="coarse level continued (follow)")
    ax.bar(k, [1e3 * r["verdict"] for r in rows], bottom=[1e3 * r["follow"] for r in rows], color="tab:orange",
           label="verdict stage")
    ax.set_xlabel("sweep point (h/g 0 -> 2 -> 0)")
    ax.set_ylabel("CPU ms")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        print(json.dumps(_child()))
        return 0
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, __file__, "--child"], env=env, capture_output=True, text=True, check=True)
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    rows = got["rows"]
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "profile_verdicts.json").write_text(json.dumps(got, indent=1))
    groups: dict = {}
    for r in rows:
        g = groups.setdefault((r["regime"], r["confidence"], len(r["levels"])), [0, 0, 0.0, 0.0])
        g[0] += 1
        g[1] += r["continued"]
        g[2] += r["follow"]
        g[3] += r["verdict"]
    lines = [f"# The main job's verdicts point by point (one fresh process; job {got['total']:.3f} s CPU)", "",
             f"coarse level continued along the sweep (follow): {sum(r['follow'] for r in rows):.3f} s; verdict "
             f"stage: {sum(r['verdict'] for r in rows):.3f} s", "",
             "| regime | confidence | resolutions | points | continued coarse level | follow CPU s | verdict CPU s |",
             "|---|---|---|---|---|---|---|"]
    for (reg, conf, nlev), (n, k, f, v) in sorted(groups.items(), key=lambda kv: -kv[1][2] - kv[1][3]):
        lines.append(f"| {reg} | {conf} | {nlev} | {n} | {k} | {f:.3f} | {v:.3f} |")
    lines += ["", "| h/g | direction | follow ms | verdict ms | regime | confidence | resolutions |",
              "|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: -r["follow"] - r["verdict"])[:15]:
        lines.append(f"| {r['value']:.2f} | {r['direction']} | {1e3 * r['follow']:.1f} | {1e3 * r['verdict']:.1f} | "
                     f"{r['regime']} | {r['confidence']} | {r['levels']} |")
    (OUT / "profile_verdicts.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    _figure(rows, OUT / "profile_verdicts.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
