"""Study (not a test): ``sweep(land="auto")`` against ``land="off"`` and ``land="on"`` on the main job.

The README quick start's sweep (tent, L/x0 = 1.5, N = 100, g - h, h/g 0 -> 2 -> 0 in 51 steps, 101 points, verdict
on) with each of the three landing modes, twice each, interleaved (off, auto, on, off, auto, on) in this process:
CPU time of each run (the ratio that means something on a shared machine, to the "off" run of the same round),
each landing's own CPU time, and how each jump was decided ("kept": the solver's state passed the rejection
tests of :func:`eqopt.discovery.landing.screen`; "flow" / "beads": a landing ran).  The check: at every jump
the state auto continues on is the one "on" continues on (largest node distance, x0), and every point of the
two sweeps is the same shape.

Writes ``studies/output/landing_auto.json`` and ``landing_auto.png``.
Run: ``python studies/landing_auto.py``
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import eqopt
from eqopt.continuation.sweeps import sweep
from eqopt.discovery import flow as _flow, landing  # noqa: F401 - imported untimed (dynamics, discovery)

OUT = Path(__file__).resolve().parent / "output"
MODES = ("off", "auto", "on")
ROUNDS = 2


def _largest(a, b, x0) -> float:
    return float(np.max(np.hypot(*(np.asarray(a) - np.asarray(b)).T))) / x0


def main() -> dict:
    tent = eqopt.builtin_scene("tent")
    eqopt.solve(tent)   # warm-up: imports and the first compiled structures, untimed
    values = np.linspace(0.0, 2.0, 51)
    land_fn = landing.land
    runs = {m: [] for m in MODES}
    results = {}
    for rnd in range(ROUNDS):
        for mode in MODES:
            cpu_each = []

            def timed(*a, **kw):
                c = time.process_time()
                la = land_fn(*a, **kw)
                cpu_each.append(time.process_time() - c)
                return la

            landing.land = timed
            try:
                w, c = time.perf_counter(), time.process_time()
                res = sweep(tent, "h", values, directions="up-down", progress=False, land=mode)
                wall, cpu = time.perf_counter() - w, time.process_time() - c
            finally:
                landing.land = land_fn
            results.setdefault(mode, res)
            runs[mode].append({"round": rnd, "cpu": cpu, "wall": wall, "landing_cpu": cpu_each,
                               "landings": [dict(la.as_dict(), cpu=t) for la, t in zip(res.landings, cpu_each)]})
    x0 = tent.x0
    auto, on = results["auto"], results["on"]
    jumps = []
    for la_a in auto.landings:
        la_o = next((la for la in on.landings if la.value == la_a.value and la.direction == la_a.direction), None)
        jumps.append({"value": la_a.value, "direction": la_a.direction, "auto_how": la_a.how,
                      "on_how": None if la_o is None else la_o.how,
                      "distance_auto_on": None if la_o is None else _largest(la_a.state.nodes, la_o.state.nodes, x0)})
    points = [_largest(p.nodes, q.nodes, x0) for p, q in zip(auto.points, on.points)]
    ratios = {m: [r["cpu"] / runs["off"][k]["cpu"] for k, r in enumerate(runs[m])] for m in MODES}
    out = {"runs": runs, "cpu_ratio_to_off": ratios, "jumps_auto_vs_on": jumps,
           "largest_point_distance_auto_on": max(points), "same_point_count": len(auto.points) == len(on.points),
           "summary": {m: results[m].summary() for m in MODES}}
    OUT.mkdir(exist_ok=True)
    (OUT / "landing_auto.json").write_text(json.dumps(out, indent=1, default=str))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 3))
    labels = [f"{m}\n(run {r['round'] + 1})" for r0 in zip(*(runs[m] for m in MODES)) for m, r in zip(MODES, r0)]
    order = [r for r0 in zip(*(runs[m] for m in MODES)) for r in r0]
    lc = [sum(r["landing_cpu"]) for r in order]
    ax.bar(labels, [r["cpu"] - c for r, c in zip(order, lc)], label="sweep")
    ax.bar(labels, lc, bottom=[r["cpu"] - c for r, c in zip(order, lc)], label="landings")
    ax.legend(fontsize=8)
    ax.set_ylabel("CPU time (s)")
    ax.set_title("main job, CPU / off: auto " + ", ".join(f"{v:.2f}" for v in ratios["auto"])
                 + "; on " + ", ".join(f"{v:.2f}" for v in ratios["on"]), fontsize=9)
    ax.tick_params(axis="x", labelsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "landing_auto.png", dpi=100)
    return out


if __name__ == "__main__":
    o = main()
    print(json.dumps(o["cpu_ratio_to_off"]), json.dumps(o["jumps_auto_vs_on"]),
          o["largest_point_distance_auto_on"])
    for m in MODES:
        print(f"--- {m}\n{o['summary'][m]}")
