"""Critical-range points against smooth points of the same load (issue 24, goal 2), in one run; not a test.

Run:  python studies/bench_critical.py [--quick] [--repeat K] [--sizes 100 400] [--profile K] [--answers REF]

The pooled grid of studies/bench_grid.py (g - p, g - w, g - h at L/x0 = 1.5, span (1, 0)) plus the point
p/g = 1.13 the issue names, at each N of ``--sizes`` (default 100 and 400), every point solved cold with the
default options (the string's verdict, stability).  The points of one (load, N) are timed interleaved (round
robin, ``--repeat`` rounds, default 3; the fastest round counts: the machine is shared, the minimum is the least
disturbed measurement).  A point is *smooth* when it is SOLVED with regime smooth, otherwise *critical*; each
critical point's cost is its time over the median smooth time of the same load and N.  Targets: median <= 3x,
worst <= 10x.  Each solve's CPU time (``time.process_time``, fastest round) is recorded too, with the same ratios
(``cpu_cost``): on a machine shared by many processes the wall time includes the time spent waiting for a core,
which moves the wall ratios by up to 2x between runs; the CPU ratios move far less.  ``--profile K`` runs cProfile on the K worst critical points at the end and writes the top of each
profile (cumulative time) to ``studies/output/bench_critical_profile.txt``.

Every run writes the per-point answers a speed-up must keep (status, the string's regime, the N-link regime, the
verdict's regime and confidence, the kink count) to ``studies/output/bench_critical_answers.json``; ``--answers REF``
compares them, point by point, with a previous run's file (e.g. one made on main) and lists every difference in the
summary and the ``.md``.

Writes ``studies/output/bench_critical.{json,md,png}`` and ``studies/output/bench_critical_answers.json``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "studies"))

from bench_grid import L_RATIO, pairs  # noqa: E402
from eqopt.scene import Scene  # noqa: E402
from eqopt.solve import solve  # noqa: E402
from eqopt.solvers import get_backend  # noqa: E402

OUT = ROOT / "studies" / "output"
EXTRA = {"g - p": (1.13,)}     # the point issue 24 names (a degenerate family since the truth issue)
TARGET_MEDIAN, TARGET_WORST = 3.0, 10.0
ANSWER_KEYS = ("status", "regime", "discrete_regime", "verdict", "confidence", "kinks")


def scene(make, r, n):
    return Scene(L_RATIO, (1.0, 0.0), make(float(r)), segments=n)


def cold_solve(sc):
    # a cold solve must not reuse the pressure continuation the NLP back-end remembers (bench_grid.py)
    get_backend("nlp").continuation_cache.clear()
    t0, c0 = time.perf_counter(), time.process_time()
    res = solve(sc)
    return time.perf_counter() - t0, time.process_time() - c0, res


def measure(quick, sizes, repeat, loads=None):
    rows = []
    for n in sizes:
        for name, (make, ratios, rng) in pairs(quick).items():
            if loads and name not in loads:
                continue
            pts = sorted(set(float(r) for r in ratios) | set(EXTRA.get(name, ())))
            best = {r: np.inf for r in pts}
            best_cpu = {r: np.inf for r in pts}
            last = {}
            for _ in range(max(repeat, 1)):
                for r in pts:                      # interleaved: one round over every point, then the next
                    t, c, res = cold_solve(scene(make, r, n))
                    best[r] = min(best[r], t)
                    best_cpu[r] = min(best_cpu[r], c)
                    last[r] = res
            smooth_t = [best[r] for r in pts if last[r].status.value == "solved"
                        and last[r].regime is not None and last[r].regime.value == "smooth"]
            ms = float(np.median(smooth_t)) if smooth_t else float("nan")
            ms_cpu = float(np.median([best_cpu[r] for r in pts if last[r].status.value == "solved"
                                      and last[r].regime is not None and last[r].regime.value == "smooth"] or [np.nan]))
            for r in pts:
                res = last[r]
                regime = res.regime.value if res.regime else "-"
                smooth = res.status.value == "solved" and regime == "smooth"
                row = {"load": name, "N": n, "ratio": r, "inside": bool(rng[0] < r < rng[1]),
                       "status": res.status.value, "regime": regime, "class": "smooth" if smooth else "critical",
                       "time_s": best[r], "cost": best[r] / ms, "method": res.method,
                       "cpu_s": best_cpu[r], "cpu_cost": best_cpu[r] / ms_cpu,
                       "found_by": str(res.evidence.start or res.stats.native_status),
                       # the answers a speed-up must keep (studies/output/bench_critical_answers.json compares them)
                       "discrete_regime": res.discrete_regime.value if res.discrete_regime else "-",
                       "verdict": res.verdict.regime.value if res.verdict else "-",
                       "confidence": res.verdict.confidence.value if res.verdict else "-",
                       "kinks": int(len(res.kinks)),
                       "verdict_s": float(res.verdict.cost) if res.verdict else 0.0}
                rows.append(row)
                print(f"N={n} {name} {r:.3f} {row['status']:15s} {regime:15s} {row['class']:8s} "
                      f"{best[r] * 1e3:8.1f} ms {row['cost']:6.1f}x cpu {row['cpu_cost']:6.1f}x  {row['found_by'][:60]}",
                      file=sys.stderr, flush=True)
    return rows


def summary(rows):
    out = []
    for n in sorted({r["N"] for r in rows}):
        for name in dict.fromkeys(r["load"] for r in rows):
            sel = [r for r in rows if r["N"] == n and r["load"] == name]
            crit = [r["cost"] for r in sel if r["class"] == "critical"]
            cpu = [r["cpu_cost"] for r in sel if r["class"] == "critical"]
            sm = [r["time_s"] for r in sel if r["class"] == "smooth"]
            out.append({"load": name, "N": n, "smooth": len(sm), "smooth_median_ms": float(np.median(sm)) * 1e3,
                        "critical": len(crit), "median": float(np.median(crit)) if crit else float("nan"),
                        "worst": float(max(crit)) if crit else float("nan"),
                        "cpu_median": float(np.median(cpu)) if cpu else float("nan"),
                        "cpu_worst": float(max(cpu)) if cpu else float("nan")})
        crit = [r["cost"] for r in rows if r["N"] == n and r["class"] == "critical"]
        cpu = [r["cpu_cost"] for r in rows if r["N"] == n and r["class"] == "critical"]
        out.append({"load": "pooled", "N": n, "smooth": sum(r["N"] == n and r["class"] == "smooth" for r in rows),
                    "smooth_median_ms": float("nan"), "critical": len(crit),
                    "median": float(np.median(crit)), "worst": float(max(crit)),
                    "cpu_median": float(np.median(cpu)), "cpu_worst": float(max(cpu))})
    return out


def answers(rows):
    return {f"{r['load']} {r['ratio']:.4f} N={r['N']}": {k: r[k] for k in ANSWER_KEYS} for r in rows}


def compare(now, ref):
    """The points whose answers differ from ``ref`` (or that only one of the two runs has)."""
    diff = []
    for key in sorted(set(now) | set(ref)):
        a, b = ref.get(key), now.get(key)
        if a != b:
            diff.append({"point": key, "before": a, "after": b})
    return diff


def profile(rows, k, quick):
    makers = {name: make for name, (make, _, _) in pairs(quick).items()}
    worst = sorted((r for r in rows if r["class"] == "critical"), key=lambda r: -r["cost"])[:k]
    text = []
    for r in worst:
        pr = cProfile.Profile()
        sc = scene(makers[r["load"]], r["ratio"], r["N"])
        get_backend("nlp").continuation_cache.clear()
        pr.enable()
        solve(sc)
        pr.disable()
        s = io.StringIO()
        pstats.Stats(pr, stream=s).sort_stats("cumulative").print_stats(45)
        text.append(f"===== {r['load']} {r['ratio']:.3f} N = {r['N']}: {r['cost']:.1f}x ({r['regime']})\n"
                    + s.getvalue())
    (OUT / "bench_critical_profile.txt").write_text("\n".join(text), encoding="utf-8")


def write(rows, summ, repeat, ref=None, ref_name=None):
    OUT.mkdir(parents=True, exist_ok=True)
    meta = {"machine": f"{platform.platform()}, {os.cpu_count()} cores (shared)", "L_over_x0": L_RATIO,
            "repeat": repeat, "targets": {"median": TARGET_MEDIAN, "worst": TARGET_WORST}}
    now = answers(rows)
    diff = compare(now, ref) if ref is not None else None
    (OUT / "bench_critical_answers.json").write_text(json.dumps(now, indent=1), encoding="utf-8")
    (OUT / "bench_critical.json").write_text(json.dumps({"meta": meta, "summary": summ, "rows": rows,
                                                         "answers_reference": ref_name, "answer_differences": diff},
                                                        indent=1), encoding="utf-8")
    lines = ["# Critical-range points against smooth points of the same load (studies/bench_critical.py)", "",
             f"{meta['machine']}; L/x0 = {L_RATIO}, default `solve` options (verdict, stability), the points of one "
             f"load and N interleaved, fastest of {repeat} cold solves each; cost = time / median smooth time of the "
             f"same load and N (targets: median <= {TARGET_MEDIAN:g}x, worst <= {TARGET_WORST:g}x).", "",
             "| load | N | smooth points | smooth median (ms) | critical points | median cost | worst cost | "
             "median CPU cost | worst CPU cost |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {s['load']} | {s['N']} | {s['smooth']} | {s['smooth_median_ms']:.1f} | {s['critical']} | "
              f"{s['median']:.1f} | {s['worst']:.1f} | {s['cpu_median']:.1f} | {s['cpu_worst']:.1f} |"
              for s in summ]
    if diff is not None:
        lines += ["", f"Answers ({', '.join(ANSWER_KEYS)}) against `{ref_name}`: "
                  + (f"identical at all {len(now)} points." if not diff else f"{len(diff)} point(s) differ:")]
        lines += [f"- {d['point']}: before {d['before']}, after {d['after']}" for d in diff]
    lines += ["", "| load | N | ratio | status | regime | class | time (ms) | cost | CPU cost | found by |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r['load']} | {r['N']} | {r['ratio']:.3f} | {r['status']} | {r['regime']} | {r['class']} | "
              f"{r['time_s'] * 1e3:.1f} | {r['cost']:.1f} | {r['cpu_cost']:.1f} | {r['method']}: "
              f"{r['found_by'][:90]} |" for r in rows]
    (OUT / "bench_critical.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    loads = list(dict.fromkeys(r["load"] for r in rows))
    fig, axes = plt.subplots(1, len(loads), figsize=(4 * len(loads), 3.6), sharey=True)
    for ax, name in zip(np.atleast_1d(axes), loads):
        for n, mk in zip(sorted({r["N"] for r in rows}), "os^d"):
            sel = [r for r in rows if r["load"] == name and r["N"] == n]
            ax.semilogy([r["ratio"] for r in sel], [r["cost"] for r in sel], mk + "-", ms=4, label=f"N = {n}")
            crit = [r for r in sel if r["class"] == "critical"]
            ax.semilogy([r["ratio"] for r in crit], [r["cost"] for r in crit], mk, ms=7, mfc="none", color="tab:red")
        ax.axhline(TARGET_MEDIAN, color="k", lw=0.8, ls=":")
        ax.axhline(TARGET_WORST, color="k", lw=0.8, ls="--")
        ax.set_title(name)
        ax.set_xlabel("load ratio against gravity")
    np.atleast_1d(axes)[0].set_ylabel("time / median smooth time (red: critical)")
    np.atleast_1d(axes)[0].legend()
    fig.tight_layout()
    fig.savefig(OUT / "bench_critical.png", dpi=120)
    plt.close(fig)
    print("\n".join(lines[:6 + len(summ) + (2 + len(diff) if diff is not None else 0)]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="6 ratios per load instead of 12")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 400])
    ap.add_argument("--profile", type=int, default=0, help="cProfile the K worst critical points")
    ap.add_argument("--out", type=Path, default=None, help="write the outputs here instead of studies/output")
    ap.add_argument("--loads", nargs="+", default=None, metavar="LOAD",
                    help='only these loads (e.g. "g - h"); the answers comparison then covers their points only')
    ap.add_argument("--answers", type=Path, default=None,
                    help="a previous run's bench_critical_answers.json to compare this run's answers with")
    args = ap.parse_args(argv)
    global OUT
    OUT = args.out or OUT
    # read before the run: the run overwrites studies/output/bench_critical_answers.json
    ref = json.loads(args.answers.read_text(encoding="utf-8")) if args.answers else None
    if ref is not None:   # a partial run (--loads, --sizes) is compared with the reference's points it has
        ref = {k: v for k, v in ref.items() if (not args.loads or any(k.startswith(name + " ") for name in args.loads))
               and int(k.rsplit("N=", 1)[1]) in args.sizes}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, (make, ratios, _) in pairs(True).items():       # imports, first compiles
            solve(scene(make, ratios[0], 20))
        rows = measure(args.quick, args.sizes, args.repeat, args.loads)
        summ = summary(rows)
        write(rows, summ, args.repeat, ref, str(args.answers) if args.answers else None)
        if args.profile:
            profile(rows, args.profile, args.quick)


if __name__ == "__main__":
    main()
