"""Speed of the continuum reference (eqopt.theory) against the discrete solve, in one run.

For every smooth case of the brief (L/x0 = 1.5, level supports) times ``theory.smooth_solution``
and ``eqopt.solve`` of the same scene at N = 100 (default method), median of REPEATS after one
warm-up call each, and reports the ratio (target: smooth within 20x of discrete; a catenary faster
than discrete).  Also times the exact ranges of all three pairs at one L/x0 (cache cleared; target
< 0.3 s) and ``python -m eqopt theory`` as a subprocess (target < 1 s).  Writes
``studies/output/bench_theory.md`` and ``studies/output/bench_theory.png``.

The machine's load is printed with the table: the ratios are measured in the same run and are
what the targets are about; absolute times scale with the load.
"""

from __future__ import annotations

import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import eqopt
from eqopt import Bridge, Gravity, Pressure, Scene, Weight, Wind
from eqopt.theory import catenary_parameter, nonsmooth_range, pressure_arch_end, smooth_solution

OUT = Path(__file__).parent / "output"
REPEATS = 5
RATIO = 1.5


def cases():
    lam_w = 1.05 * math.cosh(catenary_parameter(RATIO))
    return [
        ("gravity (catenary)", Gravity(1.0)),
        ("bridge (parabola)", Bridge(1.0)),
        ("wind", Wind(1.0)),
        ("pressure (arc)", Pressure(1.0)),
        ("g - 0.6h", Gravity(1.0) - Pressure(0.6)),
        ("g - 1.3h", Gravity(1.0) - Pressure(1.3)),
        ("g - 0.5p", Gravity(1.0) - Bridge(0.5)),
        ("g - 0.5w", Gravity(1.0) - Wind(0.5)),
        (f"g - {lam_w:.3f}w (above exact range)", Gravity(1.0) - Wind(lam_w)),
        ("weight profile [1, 3, 1, 2] (corners at L/3, 2L/3)", Weight([1.0, 3.0, 1.0, 2.0])),
    ]


def _median_time(fn):
    fn()
    times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def _cpu(fn):
    """CPU seconds (this process) of one call: less sensitive to other processes' load than wall time."""
    t = time.process_time()
    fn()
    return time.process_time() - t


def _ranges_once():
    pressure_arch_end.cache_clear()
    from eqopt.theory.arch import _family_to_fold
    _family_to_fold.cache_clear()   # (the continuation to the fold, shared with pressure_arch_bracket)
    return [nonsmooth_range(k, RATIO, exact=True) for k in ("p", "w", "h")]


def _cli_time():
    """Median wall time and CPU time (user + sys of the child) of ``python -m eqopt theory``."""
    import resource

    env = dict(os.environ)
    times, cpus = [], []
    for _ in range(3):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "eqopt", "theory"], check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return statistics.median(times), statistics.median(cpus)


def main(argv=None):
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, load in cases():
        scene = Scene(RATIO, (1.0, 0.0), load, segments=100)
        t_s, sol = _median_time(lambda: smooth_solution(scene))
        t_d, res = _median_time(lambda: eqopt.solve(scene))
        rows.append((name, sol.method, sol.status.value, t_s, t_d, res.status.value))
        print(f"{name:34s} {sol.method:12s} {sol.status.value:18s} smooth {t_s * 1e3:8.2f} ms  "
              f"discrete {t_d * 1e3:8.2f} ms  ratio {t_s / t_d:6.2f}")
    t_r, _ = _median_time(_ranges_once)
    c_r = statistics.median(_cpu(_ranges_once) for _ in range(REPEATS))
    t_cli, c_cli = _cli_time()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = ["# Continuum reference vs discrete solve (N = 100), L/x0 = 1.5", "",
             f"Median of {REPEATS} after a warm-up; load average {load:.1f} on {os.cpu_count()} cores "
             "during the run (absolute times scale with it; ratios are same-run).", "",
             "| case | engine | smooth status | smooth_solution [ms] | discrete solve [ms] | discrete status | "
             "ratio smooth/discrete |",
             "|---|---|---|---|---|---|---|"]
    for name, method, st, t_s, t_d, st_d in rows:
        lines.append(f"| {name} | {method} | {st} | {t_s * 1e3:.2f} | {t_d * 1e3:.2f} | {st_d} | {t_s / t_d:.2f} |")
    lines += ["", f"Exact ranges of p, w and h at L/x0 = {RATIO} (cache cleared): {t_r:.3f} s wall, "
              f"{c_r:.3f} s CPU (target < 0.3 s).",
              f"`python -m eqopt theory` (subprocess, incl. interpreter start and imports): {t_cli:.3f} s wall, "
              f"{c_cli:.3f} s CPU (target < 1 s).", ""]
    (OUT / "bench_theory.md").write_text("\n".join(lines))
    print("\n".join(lines[-3:]))
    _plot(rows, OUT / "bench_theory.png")
    return 0


def _plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.2), constrained_layout=True)
    names = [r[0] for r in rows]
    ratios = [r[3] / r[4] for r in rows]
    ax.barh(names, ratios, color=["tab:green" if v < 1 else "tab:blue" for v in ratios])
    ax.axvline(1.0, color="k", lw=1)
    ax.axvline(20.0, color="tab:red", ls="--", lw=1, label="target: 20x")
    ax.set_xscale("log")
    ax.set_xlabel("smooth_solution time / discrete N = 100 solve time (same run)")
    ax.invert_yaxis()
    ax.legend()
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    sys.exit(main())
