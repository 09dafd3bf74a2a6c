"""Scaling of the equations back-end with N (not a test): time per cold solve, in one run.

Run:  python studies/bench_equations_scaling.py [--quick]

Loads at L/x0 = 1.5, span (1, 0): gravity g, g - 0.5 p (bridge), g - 0.5 w (wind), all with
``method="equations"`` (the back-end of non-conservative loads; gravity is the baseline of the
same run).  N = 100, 300, 1000, 3000, 10000 (``--quick``: up to 3000).  Each time is the median
of ``repeats`` cold solves (first call of each N discarded: scipy / CasADi imports and caches).

Writes ``studies/output/bench_equations_scaling.md`` (table, ratios against gravity at the same N,
log-log slope of time against N over 10^2..10^4 fitted by least squares) and
``studies/output/bench_equations_scaling.png``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from eqopt.loads import Bridge, Gravity, Wind  # noqa: E402
from eqopt.scene import Scene  # noqa: E402
from eqopt.solve import solve  # noqa: E402

LOADS = {"g": Gravity(1), "g - 0.5p": Gravity(1) - Bridge(0.5), "g - 0.5w": Gravity(1) - Wind(0.5)}


def measure(load, N, repeats):
    times, res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = solve(Scene(1.5, (1.0, 0.0), load, segments=N), method="equations")
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    Ns = [100, 300, 1000, 3000] + ([] if args.quick else [10000])
    out = ROOT / "studies" / "output"
    out.mkdir(parents=True, exist_ok=True)
    solve(Scene(1.5, (1.0, 0.0), Gravity(1), segments=50), method="equations")  # warm-up (imports)
    rows, table = {}, []
    for name, load in LOADS.items():
        for N in Ns:
            t, res = measure(load, N, 1 if N >= 10000 else args.repeats)
            rows[name, N] = t
            table.append((name, N, t, res.status.value, res.regime.value if res.regime else "-",
                          res.stats.iterations, res.residuals.force))
            print(f"{name:9s} N={N:6d} {t * 1e3:9.1f} ms  {res.status.value}  it={res.stats.iterations}", flush=True)
    lines = ["# Equations back-end: time per cold solve against N", "",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores (shared); L/x0 = 1.5, "
             "`method=\"equations\"`; median of cold solves.", "",
             "| load | N | time (ms) | / gravity at N | status | regime | iterations | force residual (nodal loads) |",
             "|---|---|---|---|---|---|---|---|"]
    for name, N, t, st, rg, it, f in table:
        lines.append(f"| {name} | {N} | {t * 1e3:.1f} | {t / rows['g', N]:.2f} | {st} | {rg} | {it} | {f:.1e} |")
    lines += ["", "| load | log-log slope of time vs N (least squares over all N) |", "|---|---|"]
    slopes = {}
    for name in LOADS:
        x = np.log([N for N in Ns])
        y = np.log([rows[name, N] for N in Ns])
        slopes[name] = float(np.polyfit(x, y, 1)[0])
        lines.append(f"| {name} | {slopes[name]:.2f} |")
    (out / "bench_equations_scaling.md").write_text("\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in LOADS:
        ax.loglog(Ns, [rows[name, N] for N in Ns], "o-", label=f"{name} (slope {slopes[name]:.2f})")
    ax.loglog(Ns, [rows["g", Ns[0]] * N / Ns[0] for N in Ns], "k:", label="O(N)")
    ax.set_xlabel("N (links)")
    ax.set_ylabel("time per cold solve (s)")
    ax.set_title("equations back-end, L/x0 = 1.5")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "bench_equations_scaling.png", dpi=120)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
