"""Benchmark (not a test): a 121-point up-and-down gravity-vs-pressure sweep, warm vs cold.

The built-in tent (L/x0 = 1.5, N = 100, self-contact on) swept h/g = 0 -> 1.2 -> 0 in steps of
0.02 (61 values up, 60 back down = 121 points) with ``eqopt.sweep``:

* warm   : continuation (primal-dual warm starts, step refinement), in memory;
* warm+io: the same writing the CSV/NPZ/manifest folder (each shape fsynced, on the writer thread);
* cold   : every point solved from scratch (``warm=False``), the baseline, in the same run.

One-time costs (imports, CasADi/Clarabel problem construction) are paid by an untimed solve before
timing.  Target: warm <= 1.0 s on the 2-core project machine.  Writes
``studies/output/bench_sweep.csv`` (per point), ``bench_sweep.md`` (summary) and ``bench_sweep.png``.

Run: ``python studies/bench_sweep.py``
"""

from __future__ import annotations

import csv
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import eqopt  # noqa: E402
from eqopt.continuation.sweeps import scene_at, sweep  # noqa: E402
from eqopt.solvers import get_backend  # noqa: E402

OUT = ROOT / "studies" / "output"
TARGET = 1.0


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    scene = eqopt.builtin_scene("tent")
    values = np.linspace(0.0, 1.2, 61)
    # untimed: build and cache every back-end this sweep uses
    for v in (0.0, 0.5, 0.9):
        eqopt.solve(scene_at(scene, "h", v))

    # the NLP back-end remembers pressure continuations (a sweep's jump bisection asks for the same one
    # twice): forgotten before every timed run, so no run reuses another's, and kept from none during the
    # cold run (a cold solve has no memory; its down pass would reuse its up pass's ramps)
    memory = get_backend("nlp").continuation_cache
    memory.clear()
    t = time.perf_counter()
    warm = sweep(scene, "h", values, directions="up-down", progress=False)
    t_warm = time.perf_counter() - t
    memory.clear()
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        sweep(scene, "h", values, directions="up-down", progress=False, out=Path(tmp) / "s")
        t_io = time.perf_counter() - t
    memory.clear()
    size, memory.maxsize = memory.maxsize, 0   # (keeps none)
    try:
        t = time.perf_counter()
        cold = sweep(scene, "h", values, directions="up-down", warm=False, progress=False)
        t_cold = time.perf_counter() - t
    finally:
        memory.maxsize = size

    rows = []
    for a, b in zip(warm.points, cold.points):
        same = a.ok and b.ok
        d = float(np.max(np.hypot(*(a.nodes - b.nodes).T))) / scene.x0 if same else float("nan")
        rows.append({"index": a.record.index, "h_over_g": a.value, "direction": a.direction,
                     "warm_status": a.record.status, "cold_status": b.record.status,
                     "warm_regime": a.record.regime, "cold_regime": b.record.regime,
                     "warm_ms": 1e3 * a.record.solve_time, "cold_ms": 1e3 * b.record.solve_time,
                     "warm_iterations": a.record.iterations, "cold_iterations": b.record.iterations,
                     "warm_substeps": a.record.substeps, "warm_sag": a.record.sag, "cold_sag": b.record.sag,
                     "shape_diff_x0": d})
    with open(OUT / "bench_sweep.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    hy = warm.hysteresis()
    hy_cold = cold.hysteresis()
    differ = [r for r in rows if not (r["shape_diff_x0"] <= 1e-3)]
    n_ok_w = sum(p.ok for p in warm.points)
    n_ok_c = sum(p.ok for p in cold.points)
    wt = np.array([r["warm_ms"] for r in rows])
    ct = np.array([r["cold_ms"] for r in rows])
    md = [
        "# Sweep benchmark: gravity vs pressure, 121 points up and down",
        "",
        f"Scene: built-in tent, L/x0 = {scene.length_ratio:g}, N = {scene.segments}, self-contact on; "
        f"h/g = 0 -> 1.2 -> 0, step 0.02 (61 up + 60 down = {len(rows)} points). "
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores (shared), "
        f"Python {platform.python_version()}, eqopt {eqopt.__version__}. One run each, after an untimed "
        "warm-up solve that builds the cached solver structures.",
        "",
        "| run | wall time [s] | per point [ms] (median / max) | solves | SOLVED | target |",
        "|---|---|---|---|---|---|",
        f"| warm (continuation, in memory) | {t_warm:.3f} | {np.median(wt):.2f} / {wt.max():.1f} | "
        f"{sum(p.record.substeps for p in warm.points)} | {n_ok_w}/{len(rows)} | "
        f"{'met' if t_warm <= TARGET else 'MISSED'} (<= {TARGET:g} s) |",
        f"| warm + files (CSV/NPZ, fsynced on the writer thread) | {t_io:.3f} | - | - | - | - |",
        f"| cold (every point from scratch) | {t_cold:.3f} | {np.median(ct):.2f} / {ct.max():.1f} | "
        f"{len(rows)} | {n_ok_c}/{len(rows)} | baseline |",
        "",
        f"Speed-up warm vs cold: {t_cold / t_warm:.1f}x.",
        "",
        f"Warm branches: hysteresis loop (up and down shapes differ by > 1e-3 x0) at h/g in "
        f"{hy['loop']}, largest shape difference {hy['max_shape_diff']:.4f} x0 at h/g = {hy['at']}, largest "
        f"sag difference {hy['max_sag_diff']:.4f}; branch jumps: {len(warm.branch_jumps)}.",
        f"Cold solves have no memory, so their up and down passes agree (max difference "
        f"{hy_cold['max_shape_diff']:.2e} x0): a cold solve cannot show hysteresis.",
        f"Warm and cold differ (> 1e-3 x0, or one not SOLVED) at {len(differ)} of {len(rows)} points"
        + (": " + ", ".join(f"{r['h_over_g']:.2f} {r['direction']}" for r in differ[:12]) if differ else "") + ".",
    ]
    (OUT / "bench_sweep.md").write_text("\n".join(md) + "\n")

    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = Figure(figsize=(8, 6), dpi=110)
    FigureCanvasAgg(fig)
    ax0, ax1 = fig.subplots(2, 1, sharex=True)
    idx = np.arange(len(rows))
    ax0.semilogy(idx, wt, ".-", label=f"warm, total {t_warm:.2f} s")
    ax0.semilogy(idx, ct, ".-", label=f"cold, total {t_cold:.2f} s")
    ax0.set_ylabel("time per point [ms]")
    ax0.legend()
    ax0.grid(alpha=0.3)
    ax1.plot(idx, [r["warm_sag"] for r in rows], ".-", label="warm")
    ax1.plot(idx, [r["cold_sag"] for r in rows], ".", label="cold")
    ax1.axvline(60, color="k", lw=0.8, ls=":")
    ax1.set_xlabel("point index (0-60 h/g up, 61-120 down)")
    ax1.set_ylabel("sag")
    ax1.legend()
    ax1.grid(alpha=0.3)
    fig.suptitle("eqopt.sweep: tent, g - h, 121 points, N = 100")
    fig.tight_layout()
    fig.savefig(OUT / "bench_sweep.png")
    print("\n".join(md))


if __name__ == "__main__":
    main()
