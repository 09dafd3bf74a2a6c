"""Cost of the critical load ranges against smooth points (issue 9, item 3), in one run; not a test.

Run:  python studies/bench_grid.py [--quick]

At N = 100, L/x0 = 1.5, span (1, 0), default ``solve`` (method "auto"), the fastest of ``--repeat``
(default 3) cold solves per point
over each pair's load ratios, inside and outside its critical range:

* g - p: p/g in (0.3, 2.0); critical range (1, L/x0) (Corollary 1: no smooth solution);
* g - w: w/g in (0.3, 3.2); critical range (1, cosh z) with sinh z / z = L/x0 (exact range);
* g - h: h/g in (0.3, 1.4); the wedge onset x0/L and the self-contact range above it.

A point is *critical* when its regime is no_equilibrium, degenerate, kinked or self_contact (or
its status is a failure such as iteration_limit: what a user meets in the critical range), and
*smooth* when it is SOLVED with regime smooth.  Reported: the median time of each class, the
ratio of the critical median and of the worst critical point to the smooth median (targets:
<= 10 and <= 100).  Writes ``studies/output/bench_grid.md`` and ``studies/output/bench_grid.png``.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from eqopt.loads import Bridge, Gravity, Pressure, Wind  # noqa: E402
from eqopt.scene import Scene  # noqa: E402
from eqopt.solve import solve  # noqa: E402
from eqopt.solvers import get_backend  # noqa: E402

L_RATIO, N = 1.5, 100
CRITICAL = {"no_equilibrium", "degenerate", "kinked", "self_contact"}


def wind_end(L):
    from scipy.optimize import brentq
    z = brentq(lambda z: math.sinh(z) / z - L, 1e-6, 20.0, xtol=1e-15)
    return math.cosh(z)


def pairs(quick):
    k = 6 if quick else 12
    return {"g - p": (lambda r: Gravity(1) - Bridge(r), np.linspace(0.3, 2.0, k), (1.0, L_RATIO)),
            "g - w": (lambda r: Gravity(1) - Wind(r), np.linspace(0.3, 3.2, k), (1.0, wind_end(L_RATIO))),
            "g - h": (lambda r: Gravity(1) - Pressure(r), np.linspace(0.3, 1.4, k), (1.0 / L_RATIO, 1.4))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=3,
                    help="cold solves per point; the fastest counts (the machine is shared: the minimum is the "
                         "least disturbed measurement, as timeit reports)")
    args = ap.parse_args(argv)
    out = ROOT / "studies" / "output"
    out.mkdir(parents=True, exist_ok=True)
    solve(Scene(L_RATIO, (1.0, 0.0), Gravity(1) - Wind(0.5), segments=20))  # warm-up (imports, JIT caches)
    rows = []
    for name, (make, ratios, rng) in pairs(args.quick).items():
        for r in ratios:
            t = math.inf
            for _ in range(max(args.repeat, 1)):
                # a cold solve must not reuse the pressure continuation the NLP back-end remembers from the
                # previous repeat (eqopt.solvers.contact: for a sweep's jump bisection)
                get_backend("nlp").continuation_cache.clear()
                t0 = time.perf_counter()
                res = solve(Scene(L_RATIO, (1.0, 0.0), make(float(r)), segments=N))
                t = min(t, time.perf_counter() - t0)
            regime = res.regime.value if res.regime else "-"
            kind = "smooth" if (res.status.value == "solved" and regime == "smooth") else \
                "critical" if (regime in CRITICAL or not res.status.ok) else "other"
            how = res.evidence.start or res.stats.native_status
            rows.append((name, float(r), rng[0] < r < rng[1], res.status.value, regime, kind, t, res.method, how))
            print(f"{name} {r:.3f} {res.status.value:15s} {regime:15s} {kind:8s} {t * 1e3:9.1f} ms  {res.method}: {how}",
                  flush=True)
    smooth = [row[6] for row in rows if row[5] == "smooth"]
    crit = [row[6] for row in rows if row[5] == "critical"]
    by_method = {}
    for row in rows:
        if row[5] == "critical":
            by_method.setdefault(row[7], []).append(row[6])
    ms = float(np.median(smooth)) if smooth else float("nan")
    mc = float(np.median(crit)) if crit else float("nan")
    worst = max(crit) if crit else float("nan")
    lines = ["# Critical load ranges against smooth points", "",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores (shared); N = {N}, L/x0 = {L_RATIO}, "
             f"default `solve`, the fastest of {max(args.repeat, 1)} cold solves per point.", "",
             f"* smooth points: {len(smooth)}, median {ms * 1e3:.1f} ms",
             f"* critical points: {len(crit)}, median {mc * 1e3:.1f} ms, worst {worst * 1e3:.1f} ms",
             f"* **median critical / median smooth = {mc / ms:.1f}** (target <= 10); "
             f"**worst critical / median smooth = {worst / ms:.1f}** (target <= 100)",
             "* critical points by back-end: " + "; ".join(
                 f"{m}: {len(v)}, median {np.median(v) * 1e3:.1f} ms" for m, v in sorted(by_method.items())), "",
             "| pair | ratio | inside critical range | status | regime | class | time (ms) | method: found by |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {n} | {r:.3f} | {'yes' if ins else 'no'} | {st} | {rg} | {k} | {t * 1e3:.1f} | {m}: {how} |"
              for n, r, ins, st, rg, k, t, m, how in rows]
    (out / "bench_grid.md").write_text("\n".join(lines) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    colours = {"smooth": "tab:blue", "critical": "tab:red", "other": "tab:grey"}
    for ax, (name, (_, _, rng)) in zip(axes, pairs(args.quick).items()):
        sel = [row for row in rows if row[0] == name]
        for k, c in colours.items():
            pts = [(row[1], row[6]) for row in sel if row[5] == k]
            if pts:
                ax.semilogy(*zip(*pts), "o", color=c, label=k)
        ax.axvspan(*rng, color="tab:red", alpha=0.08)
        ax.axhline(ms, color="k", ls=":", lw=0.8)
        ax.set_title(name)
        ax.set_xlabel("load ratio")
    axes[0].set_ylabel("time per solve (s)")
    axes[0].legend()
    fig.suptitle(f"N = {N}: median critical / smooth = {mc / ms:.1f}, worst / smooth = {worst / ms:.1f}")
    fig.tight_layout()
    fig.savefig(out / "bench_grid.png", dpi=120)
    print("\n".join(lines[:9]))


if __name__ == "__main__":
    main()
