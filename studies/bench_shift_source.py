"""Benchmark: the cost of discover's SHIFT source (eqopt.discovery.shifts), discover with and without it.

The tent g - h (``eqopt.builtin_scene("tent")``, L/x0 = 1.5) at h/g = 1.2, N = 50 and N = 100 (and h/g = 1.6,
N = 50, where the contact families are larger), in this process: default ``discover`` with the source (``search.MAX_SHIFT`` as shipped) and without it
(``MAX_SHIFT = 0``), interleaved (with, without, with, without ...), wall and CPU time of each, the states each
found and the per-source table; and a single default ``eqopt.solve`` of the same scene at N = 100, the
baseline of the issue's target (discover within 50x a solve).

Writes studies/output/bench_shift_source.json and .png.
Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_shift_source.py [--repeats K]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import Stable, discover  # noqa: E402
from eqopt.discovery import search  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
REPEATS = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 1
#: (h/g, N)
CASES = ((1.2, 50), (1.2, 100), (1.6, 50))
SHIPPED = search.MAX_SHIFT


def scene(N, ratio=1.2):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", ratio)


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def one(ratio, N, shifts):
    search.MAX_SHIFT = SHIPPED if shifts else 0
    try:
        found, wall, cpu = timed(lambda: discover(scene(N, ratio)))
    finally:
        search.MAX_SHIFT = SHIPPED
    return {"ratio": ratio, "N": N, "shifts": shifts, "wall": wall, "cpu": cpu, "states": len(found.states),
            "stable": len(found.stable), "exhausted": found.exhausted, "reason": found.reason,
            "unknown_verdicts": sum(s.regime.value == "unknown" for s in found.states),
            "searched": [r.as_dict() for r in found.searched],
            "from_shift": sum(s.source.value == "shift" for s in found.states),
            "labels": [f"{s.stable.value}: {s.label()}" for s in found.states]}


def main():
    rows = []
    solves = []
    for _ in range(REPEATS):
        res, w, c = timed(lambda: eqopt.solve(scene(100)))
        assert res.success, res.message
        solves.append({"wall": w, "cpu": c})
        for ratio, N in CASES:
            for shifts in (True, False):
                rows.append(one(ratio, N, shifts))
                r = rows[-1]
                print(f"h/g = {ratio}, N = {N}, shifts {'on ' if shifts else 'off'}: {r['states']} states ({r['stable']} stable, "
                      f"{r['from_shift']} from shift), {r['wall']:.1f} s wall, {r['cpu']:.1f} s CPU", flush=True)
    solve_cpu = min(s["cpu"] for s in solves)
    solve_wall = min(s["wall"] for s in solves)
    summary = {"solve_N100_cpu": solve_cpu, "solve_N100_wall": solve_wall, "max_shift": SHIPPED}
    for ratio, N in CASES:
        on = [r for r in rows if (r["ratio"], r["N"]) == (ratio, N) and r["shifts"]]
        off = [r for r in rows if (r["ratio"], r["N"]) == (ratio, N) and not r["shifts"]]
        summary[f"h{ratio}_N{N}"] = {
            "cpu_on": min(r["cpu"] for r in on), "cpu_off": min(r["cpu"] for r in off),
            "wall_on": min(r["wall"] for r in on), "wall_off": min(r["wall"] for r in off),
            "cpu_ratio_on_off": min(r["cpu"] for r in on) / min(r["cpu"] for r in off),
            "cpu_ratio_on_solve": min(r["cpu"] for r in on) / solve_cpu,
            "cpu_ratio_off_solve": min(r["cpu"] for r in off) / solve_cpu,
            "shift_source_seconds": [sum(x["seconds"] for x in r["searched"] if x["source"] == "shift") for r in on],
            "states_on": [r["states"] for r in on], "states_off": [r["states"] for r in off]}
    OUT.mkdir(exist_ok=True)
    (OUT / "bench_shift_source.json").write_text(json.dumps({"summary": summary, "runs": rows, "solves": solves},
                                                          indent=1, default=float))
    print(json.dumps(summary, indent=1, default=float))
    _plot(summary)


def _plot(summary):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(6, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    for k, (ratio, N) in enumerate(CASES):
        s = summary[f"h{ratio}_N{N}"]
        ax.bar([3 * k, 3 * k + 1], [s["cpu_ratio_off_solve"], s["cpu_ratio_on_solve"]], color=["C0", "C1"])
        ax.text(3 * k + 1, s["cpu_ratio_on_solve"], f"{s['cpu_ratio_on_off']:.2f}x", ha="center", va="bottom",
                fontsize=7)
    ax.axhline(50, color="k", ls="--", lw=0.8)
    ax.set_xticks([3 * k + j for k in range(len(CASES)) for j in (0, 1)])
    ax.set_xticklabels([f"{r}, {N}: {w}" for r, N in CASES for w in ("off", "on")], fontsize=6)
    ax.set_ylabel("discover CPU / one solve at N = 100", fontsize=7)
    ax.set_xlabel("h/g, N: the shift source off / on", fontsize=7)
    ax.set_title("tent: discover with and without the shift source (CPU, one process)", fontsize=8)
    _finish(fig, OUT / "bench_shift_source.png")


if __name__ == "__main__":
    main()
