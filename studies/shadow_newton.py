"""The coarse shadow's solves on the main job, by Newton (this tree) and by the warm NLP (main): CPU, one process.

The verdict's second resolution along the sweep (``continuation.stepper.CoarseShadow._continued``) solves each
point's N/2 level from the previous point's N/2 state.  This tree tries Newton on that state's active set first
(``newton_continued``) and falls back to the warm NLP solve (main's only path).  The saving is ~10 % of the job,
the size of the machine's run-to-run spread (``bench_jobcost.py``): here it is measured on the solves themselves.
The main job (``sweep(builtin_scene('tent'), 'h', linspace(0, 2, 51), 'up-down')``, verdicts on) runs once to
record every ``_continued`` call's arguments; then each call is timed both ways (``time.process_time``),
alternating, ``--repeat`` times, the fastest of each kept: the NLP path as main runs it, and this tree's (Newton,
and where it refuses, Newton's cost plus the NLP solve).  The two answers are compared too (largest node distance
/ x0, kinks, contact pairs).

Writes ``studies/output/shadow_newton.json``, ``.md`` and ``.png``.

Run: ``python studies/shadow_newton.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    import eqopt.continuation.stepper as st
    from eqopt.continuation import sweeps
    from eqopt.pipeline.core import solve_discrete
    from eqopt.scene import builtin_scene

    calls = []
    orig = st.CoarseShadow._continued

    def record(step, start, options):
        calls.append((step, start, options))
        return orig(step, start, options)

    st.CoarseShadow._continued = staticmethod(record)
    try:
        sweeps.sweep(builtin_scene("tent"), "h", np.linspace(0, 2, 51), directions="up-down", progress=False)
    finally:
        st.CoarseShadow._continued = staticmethod(orig)

    def nlp(step, start, options):
        sc = step.scene.replace(segments=start.scene.segments)
        return solve_discrete(sc, options.replace(restart=False, verify=False, stability=False, descend=False),
                              warm_start=start)

    def newton(step, start, options):
        return st.newton_continued(step.scene.replace(segments=start.scene.segments), start)

    rows = []
    for step, start, options in calls:
        t_nlp, t_newton, t_fallback = [], [], []
        for _ in range(args.repeat):
            c = time.process_time()
            a = nlp(step, start, options)
            t_nlp.append(time.process_time() - c)
            c = time.process_time()
            b = newton(step, start, options)
            t_newton.append(time.process_time() - c)
        row = {"accepted": b is not None, "cpu_nlp": min(t_nlp), "cpu_newton": min(t_newton),
               "pairs": len(start.contacts)}
        row["cpu_this_tree"] = row["cpu_newton"] + (0.0 if b is not None else row["cpu_nlp"])
        if b is not None and a.success:
            row["distance"] = float(np.max(np.hypot(*(a.nodes - b.nodes).T))) / a.scene.x0
            row["same_kinks"] = list(map(int, a.kinks)) == list(map(int, b.kinks))
            row["same_pairs"] = sorted((c.i, c.j) for c in a.contacts) == sorted((c.i, c.j) for c in b.contacts)
        rows.append(row)
    acc = [r for r in rows if r["accepted"]]
    s = {"calls": len(rows), "accepted": len(acc), "cpu_nlp_path": sum(r["cpu_nlp"] for r in rows),
         "cpu_this_tree": sum(r["cpu_this_tree"] for r in rows),
         "largest_distance": max((r.get("distance", 0.0) for r in acc), default=0.0),
         "all_same_kinks_and_pairs": all(r.get("same_kinks", True) and r.get("same_pairs", True) for r in acc)}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "shadow_newton.json").write_text(json.dumps({"repeat": args.repeat, "summary": s, "rows": rows}, indent=2))
    lines = [f"# The main job's coarse-shadow solves, NLP (main) against Newton first (this tree); fastest of "
             f"{args.repeat}, one process", "",
             f"* solves: {s['calls']}; Newton accepted: {s['accepted']}",
             f"* CPU: main's path {s['cpu_nlp_path']:.3f} s, this tree's {s['cpu_this_tree']:.3f} s "
             f"({s['cpu_this_tree'] / s['cpu_nlp_path']:.2f}x; saved {s['cpu_nlp_path'] - s['cpu_this_tree']:.3f} s)",
             f"* accepted Newton states against the NLP's: largest node distance {s['largest_distance']:.2g} x0, "
             f"same kinks and contact pairs: {s['all_same_kinks_and_pairs']}", ""]
    (OUT / "shadow_newton.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    from eqopt.plot import new_figure
    fig = new_figure(7.0, 3.0)
    ax = fig.add_subplot(1, 1, 1)
    k = np.arange(len(rows))
    ax.plot(k, [1e3 * r["cpu_nlp"] for r in rows], "o-", ms=3, label="warm NLP (main)")
    ax.plot(k, [1e3 * r["cpu_this_tree"] for r in rows], "s-", ms=3, label="Newton first (this tree)")
    ax.plot([i for i, r in enumerate(rows) if not r["accepted"]],
            [1e3 * r["cpu_this_tree"] for r in rows if not r["accepted"]], "x", color="k", label="Newton refused")
    ax.set_xlabel("coarse-shadow solve of the main job (sweep order)")
    ax.set_ylabel("CPU ms")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "shadow_newton.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
