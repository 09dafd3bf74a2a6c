"""Scaling with N of every load, combination and contact (not a test): time, peak memory, log-log slope.

Run:  python studies/bench_scaling.py [--quick] [--timeout S] [--cases C ...] [--merge] [--repeat K]

Cases (``solve(scene)`` with the default options, L/x0 = 1.5 and level supports unless said):
g (gravity), p (bridge), w (wind), h (pressure alone, h > 0: a circular arc), g - 0.5p, g - 0.5w, g - 0.3h,
seabed (L = 1.4, fairlead (1, 0.6), anchor on a flat seabed at y = 0), the same line suspended (no seabed: the
baseline of the seabed ratio) and obstacle (the catenary resting on Disk((0.35, -0.45), 0.15), off-centre: on a centred disk the drape and
an asymmetric state coexist; baseline: g).
N = 10^3, 3 10^3, 10^4, 3 10^4, 10^5 (``--quick``: up to 10^4).

Each (case, N) runs in a fresh process (so one case's caches, compiled solvers and memory high-water mark do
not leak into the next, and a case that does not finish is stopped after ``--timeout`` seconds): the process
imports eqopt, solves the case once at N = 100 (imports, compiled structures of the small problem), then times
one solve at N: CPU time of the process (``time.process_time``: on the shared 2-core machine the wall time
mostly measures the other jobs) and wall time, and the peak resident memory it added (``ru_maxrss`` after
minus before the solve: what IPOPT/MUMPS, Clarabel and numpy allocate, which tracemalloc would not all see).

``--repeat K`` runs every (case, N) in K fresh processes, cases interleaved, and keeps the median CPU time (the
shared machine moves one sample by +-30 %; the samples go into the JSON).

Writes ``studies/output/bench_scaling.md`` (table; slope of log CPU time against log N by least squares over
the N that finished, memory slope likewise; ratio seabed / suspended and obstacle / g at every N; the largest
N solved per case) and ``studies/output/bench_scaling.png`` (log-log time and memory against N).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"

CASES = ["g", "p", "w", "h", "g - 0.5p", "g - 0.5w", "g - 0.3h", "seabed", "seabed suspended", "obstacle"]
#: (case, its baseline): the contact targets are ratios to the same line without the contact
RATIOS = [("seabed", "seabed suspended"), ("obstacle", "g")]

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {root!r})
import eqopt
from eqopt import Bridge, Disk, Gravity, Ground, Pressure, Scene, Wind

def scene(case, N):
    if case.startswith("seabed"):
        return Scene(1.4, (1.0, 0.6), Gravity(1.0), segments=N,
                     ground=None if case.endswith("suspended") else Ground(height=0.0))
    if case == "obstacle":
        return Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=N, obstacles=[Disk((0.35, -0.45), 0.15)])
    load = {{"g": Gravity(1.0), "p": Bridge(1.0), "w": Wind(1.0), "h": Pressure(1.0),
             "g - 0.5p": Gravity(1.0) - Bridge(0.5), "g - 0.5w": Gravity(1.0) - Wind(0.5),
             "g - 0.3h": Gravity(1.0) - Pressure(0.3)}}[case]
    return Scene(1.5, (1.0, 0.0), load, segments=N)

case, N = {case!r}, {N}
eqopt.solve(scene(case, 100))
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
c0, t0 = time.process_time(), time.perf_counter()
r = eqopt.solve(scene(case, N))
cpu, wall = time.process_time() - c0, time.perf_counter() - t0
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0
print(json.dumps(dict(cpu=cpu, wall=wall, mem_mb=rss / 1024.0, status=r.status.value, method=r.method,
                      regime=r.regime.value if r.regime else "-", message=r.message[:160],
                      contacts=len(r.obstacle_contacts),
                      contact_nodes=[int(a) for a in r.obstacle_contacts.arrays[0][[0, -1]]] if len(r.obstacle_contacts) else [],
                      touchdown_s=[t.s for t in r.touchdowns], reactions=[list(r.reactions.left), list(r.reactions.right)],
                      stability=r.stability.verdict if r.stability else None,
                      smallest_eigenvalue=float(r.stability.eigenvalues[0]) if r.stability and r.stability.eigenvalues.size else None)))
"""


def run_case(case: str, N: int, timeout: float, root: Path = ROOT) -> dict:
    """One (case, N) in a fresh process importing eqopt from ``root`` (another tree: studies/bench_disk.py)."""
    code = CHILD.format(root=str(root), case=case, N=N)
    env = dict(os.environ, PYTHONPATH=str(root))
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return dict(status=f"did not finish in {timeout:g} s")
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode or not lines:
        return dict(status=f"exit {out.returncode}: {out.stderr.strip().splitlines()[-1:] or ''}")
    return json.loads(lines[-1])


def _median_sample(samples: list[dict]) -> dict:
    """The sample of median CPU time among the solved ones (all CPU times listed), else the first."""
    ok = sorted((r for r in samples if r.get("status") == "solved"), key=lambda r: r["cpu"])
    if not ok:
        return samples[0]
    return dict(ok[(len(ok) - 1) // 2], cpu_samples=[r["cpu"] for r in ok])


def slope(Ns, ys) -> float | None:
    pts = [(n, y) for n, y in zip(Ns, ys) if y is not None and y > 0]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N up to 10^4")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per (case, N) process")
    ap.add_argument("--cases", nargs="*", default=CASES)
    ap.add_argument("--repeat", type=int, default=1, help="fresh processes per (case, N); the median CPU is kept")
    ap.add_argument("--merge", action="store_true", help="re-run only --cases, keep the other rows of the last "
                    "run's bench_scaling.json")
    args = ap.parse_args(argv)
    Ns = [1000, 3000, 10000] + ([] if args.quick else [30000, 100000])
    OUT.mkdir(parents=True, exist_ok=True)
    rows = {}
    if args.merge and (OUT / "bench_scaling.json").exists():
        for key, v in json.loads((OUT / "bench_scaling.json").read_text()).items():
            c, n = key.rsplit("|", 1)
            rows[c, int(n)] = v
    run_cases = args.cases
    args.cases = [c for c in CASES if c in run_cases or all((c, N) in rows for N in Ns)]
    for N in Ns:                     # N outermost: every case sees the machine load of the same minutes
        samples = {case: [] for case in run_cases}
        for _ in range(max(args.repeat, 1)):    # interleaved: every case sees the same minutes' load
            for case in run_cases:
                samples[case].append(run_case(case, N, args.timeout))
        for case in run_cases:
            r = rows[case, N] = _median_sample(samples[case])
            ok = r.get("status") == "solved"
            print(f"{case:17s} N={N:6d} " + (f"cpu {r['cpu']:7.2f} s wall {r['wall']:7.2f} s mem {r['mem_mb']:7.1f} MB "
                  f"{r['method']} {r['regime']}" if "cpu" in r else "") + f" {r['status']}", flush=True)
            (OUT / "bench_scaling.json").write_text(json.dumps({f"{c}|{n}": v for (c, n), v in rows.items()},
                                                               indent=1))
    def cpu(case, N):
        r = rows.get((case, N), {})
        return r["cpu"] if r.get("status") == "solved" else None

    def mem(case, N):
        r = rows.get((case, N), {})
        return max(r["mem_mb"], 0.1) if r.get("status") == "solved" else None
    lines = ["# Scaling with N: every load, combination and contact", "",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores (shared); `python studies/bench_scaling.py"
             f"{' --quick' if args.quick else ''}`; one fresh process per (case, N), default `solve()` options; "
             "CPU seconds of the process for one solve after a warm-up at N = 100; memory: peak resident memory "
             "the solve added (MB).", "",
             "| case | " + " | ".join(f"N = {N}" for N in Ns) + " | CPU slope | memory slope | largest N solved |",
             "|---|" + "---|" * (len(Ns) + 3)]
    summary = {}
    for case in args.cases:
        cells = []
        for N in Ns:
            r = rows[case, N]
            cells.append(f"{r['cpu']:.3g} s, {r['mem_mb']:.0f} MB ({r['method']})" if r.get("status") == "solved"
                         else r.get("status", "-"))
        s_t, s_m = slope(Ns, [cpu(case, N) for N in Ns]), slope(Ns, [mem(case, N) for N in Ns])
        largest = max([N for N in Ns if cpu(case, N) is not None], default=None)
        summary[case] = dict(cpu_slope=s_t, mem_slope=s_m, largest=largest)
        lines.append(f"| {case} | " + " | ".join(cells) + f" | {'-' if s_t is None else f'{s_t:.2f}'} | "
                     f"{'-' if s_m is None else f'{s_m:.2f}'} | {largest or '-'} |")
    lines += ["", "| contact / baseline (CPU) | " + " | ".join(f"N = {N}" for N in Ns) + " |",
              "|---|" + "---|" * len(Ns)]
    for a, b in RATIOS:
        if a in args.cases and b in args.cases:
            cells = [f"{cpu(a, N) / cpu(b, N):.2f}" if cpu(a, N) and cpu(b, N) else "-" for N in Ns]
            lines.append(f"| {a} / {b} | " + " | ".join(cells) + " |")
    (OUT / "bench_scaling.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for case in args.cases:
        xs = [N for N in Ns if cpu(case, N) is not None]
        if not xs:
            continue
        s = summary[case]["cpu_slope"]
        ax1.loglog(xs, [cpu(case, N) for N in xs], "o-", label=f"{case} ({'-' if s is None else f'{s:.2f}'})")
        ax2.loglog(xs, [mem(case, N) for N in xs], "o-", label=case)
    ref = Ns[0]
    ax1.loglog(Ns, [0.05 * N / ref for N in Ns], "k:", label="O(N)")
    for ax, what in ((ax1, "CPU time per solve (s)"), (ax2, "peak memory added (MB)")):
        ax.set_xlabel("N (links)")
        ax.set_ylabel(what)
    ax1.set_title("solve() with default options (slope)")
    ax2.set_title("memory")
    ax1.legend(fontsize=7)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "bench_scaling.png", dpi=110)


if __name__ == "__main__":
    main()
