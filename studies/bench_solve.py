"""Benchmark of eqopt.solve per method (not a test): time per solve, cold and warm, and error.

Run:  python studies/bench_solve.py [--quick]

Writes ``studies/output/bench_solve.csv`` (one row per measurement),
``studies/output/bench_solve.md`` (the tables) and ``studies/output/bench_solve.png``.

What is measured (median over repeats, wall clock, this machine):

* ``socp`` on a catenary (L/x0 = 1.5, gravity), N = 100, 1000, 4000:
  - *cold*: first solve of this N (matrices built, Clarabel set up, solve, polish, check);
  - *warm*: a re-solve of a nearby scene (L + 0.1%) with ``warm_start=`` the previous result,
    the cached Clarabel structure updated in place;
  - split into Clarabel (``backend``), Newton ``polish`` and the full ``eqopt.solve`` call
    (adds the independent check, kinks and regime);
* the baseline: the same SOCP written plainly in cvxpy, Clarabel with default settings,
  rebuilt on every call (:func:`eqopt.solvers.conic.plain_cvxpy_solve`), in the same run;
* ``nlp`` (if :mod:`eqopt.solvers.nlp` exists) on gravity against pressure (h/g = 0.3), cold
  and warm-started from the neighbouring h/g;
* errors against the closed-form catenary (max node distance at equal arc length, tension at
  link midpoints) and the solver error (distance to the polished state);
* accuracy controls: segments x tol x polish, time and error of each.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import eqopt  # noqa: E402
from eqopt import Gravity, Pressure, Scene  # noqa: E402
from eqopt.solvers import get_backend  # noqa: E402
from eqopt.solvers.base import DiscreteProblem, SolveOptions  # noqa: E402
from eqopt.solvers.conic import plain_cvxpy_solve  # noqa: E402
from eqopt.solvers.newton import polish  # noqa: E402

from cases import catenary, catenary_positions  # noqa: E402  (closed forms of the test suite)

OUT = ROOT / "studies" / "output"
L_CAT = 1.5
TARGETS_MS = {("socp", 100): 1.0, ("socp", 4000): 60.0, ("nlp", 100): 2.0}


def _median_time(fn, repeats):
    ts = []
    out = None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def catenary_errors(nodes, tension, L=L_CAT):
    cat = catenary(L)
    N = tension.size
    s = np.linspace(0.0, L, N + 1)
    pos = float(np.max(np.hypot(*(nodes - catenary_positions(cat, s)).T)))
    Tm = cat.tension((np.arange(N) + 0.5) * L / N)
    ten = float(np.max(np.abs(tension - Tm)) / np.max(Tm))
    return pos, ten


def scene_cat(N, L=L_CAT):
    return Scene(L, (1.0, 0.0), Gravity(1.0), segments=N, name="catenary")


def bench_socp(Ns, reps):
    rows = []
    be = get_backend("socp")
    opts = SolveOptions()
    for N in Ns:
        r = reps[N]
        # ---- cold: clear the structure cache before every repeat
        def cold():
            be._cache.clear()
            return eqopt.solve(scene_cat(N))
        t_cold, res = _median_time(cold, max(2, r // 3))
        # ---- warm: neighbouring scene, cached structure, warm_start
        prev = eqopt.solve(scene_cat(N))
        k = [0]

        def warm():
            k[0] += 1
            return eqopt.solve(scene_cat(N, L_CAT * (1 + 1e-3 * (k[0] % 2))), warm_start=prev)
        t_warm, _ = _median_time(warm, r)
        # ---- split: Clarabel only and polish only (warm structure)
        problem = DiscreteProblem.from_scene(scene_cat(N))
        t_back, raw = _median_time(lambda: be.solve(problem, opts), r)
        t_pol, pol = _median_time(lambda: polish(problem, raw, opts), r)
        pos, ten = catenary_errors(pol.nodes, pol.tension)
        pos_raw, ten_raw = catenary_errors(raw.nodes, raw.tension)
        solver_err = float(np.max(np.abs(raw.nodes - pol.nodes)))
        # ---- baseline: plain cvxpy, default settings, rebuilt every call
        t_base, base = _median_time(lambda: plain_cvxpy_solve(problem), max(2, r // 5))
        pos_b, ten_b = catenary_errors(base.nodes, base.tension)
        rows.append(dict(method="socp", case="catenary L/x0=1.5", N=N, cold_ms=1e3 * t_cold, warm_ms=1e3 * t_warm,
                         backend_ms=1e3 * t_back, polish_ms=1e3 * t_pol, baseline_ms=1e3 * t_base,
                         speedup_warm=t_base / t_warm, speedup_backend=t_base / t_back,
                         iterations=raw.iterations, polish_iterations=pol.polish_iterations,
                         err_pos=pos, err_T=ten, err_pos_unpolished=pos_raw, err_T_unpolished=ten_raw,
                         solver_err=solver_err, err_pos_baseline=pos_b, err_T_baseline=ten_b,
                         status=res.status.value))
        print(f"socp N={N}: cold {1e3*t_cold:.2f} ms, warm {1e3*t_warm:.2f} ms (clarabel {1e3*t_back:.2f}, "
              f"polish {1e3*t_pol:.2f}), baseline {1e3*t_base:.1f} ms, err {pos:.2e}", flush=True)
    return rows


def bench_nlp(Ns, reps):
    try:
        get_backend("nlp")
    except ValueError:
        print("nlp back-end missing: skipped")
        return []
    rows = []
    for N in Ns:
        r = reps[N]
        sc = lambda hg: Scene(L_CAT, (1.0, 0.0), Gravity(1.0) - Pressure(hg), segments=N,  # noqa: E731
                              name="gravity-pressure")
        be = get_backend("nlp")

        def cold():
            if hasattr(be, "_cache"):
                be._cache.clear()
            return eqopt.solve(sc(0.3), method="nlp")
        t_cold, res = _median_time(cold, max(2, r // 3))
        prev = eqopt.solve(sc(0.3), method="nlp")
        k = [0]

        def warm():
            k[0] += 1
            return eqopt.solve(sc(0.3 + 0.002 * (k[0] % 2)), method="nlp", warm_start=prev)
        t_warm, wres = _median_time(warm, r)
        rows.append(dict(method="nlp", case="gravity-pressure h/g=0.3", N=N, cold_ms=1e3 * t_cold,
                         warm_ms=1e3 * t_warm, iterations=wres.stats.iterations,
                         polish_iterations=wres.stats.polish_iterations, status=wres.status.value))
        print(f"nlp N={N}: cold {1e3*t_cold:.2f} ms, warm {1e3*t_warm:.2f} ms ({wres.status.value})", flush=True)
    return rows


def bench_controls(Ns, reps):
    """segments x tol x polish: time of eqopt.solve (warm structure) and error vs the closed form."""
    rows = []
    for N in Ns:
        for tol in (1e-6, 1e-9, 1e-12):
            for pol in (True, False):
                r = max(2, reps[N] // 2)
                t, res = _median_time(lambda: eqopt.solve(scene_cat(N), tol=tol, polish=pol), r)
                pos, ten = catenary_errors(res.nodes, res.tension)
                rows.append(dict(method="socp", case="controls", N=N, tol=tol, polish=pol, solve_ms=1e3 * t,
                                 err_pos=pos, err_T=ten, force_residual=res.residuals.force,
                                 iterations=res.stats.iterations, polish_iterations=res.stats.polish_iterations,
                                 status=res.status.value))
                print(f"controls N={N} tol={tol:g} polish={pol}: {1e3*t:.2f} ms, err {pos:.2e}, "
                      f"{res.status.value}", flush=True)
    return rows


def write_outputs(socp, nlp, controls, meta):
    OUT.mkdir(parents=True, exist_ok=True)
    allrows = socp + nlp + controls
    keys = []
    for row in allrows:
        keys += [k for k in row if k not in keys]
    with open(OUT / "bench_solve.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in allrows:
            w.writerow(row)
    lines = [f"# bench_solve ({meta})", "",
             "## Time per solve (median, ms) and error vs the closed-form catenary", "",
             "| method | case | N | cold | warm | Clarabel | polish | plain cvxpy | cvxpy / warm | target | "
             "error pos (polished) | error T | error pos (no polish) | solver error (no polish) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in socp:
        tgt = TARGETS_MS.get(("socp", r["N"]))
        lines.append(f"| socp | {r['case']} | {r['N']} | {r['cold_ms']:.2f} | {r['warm_ms']:.2f} | "
                     f"{r['backend_ms']:.2f} | {r['polish_ms']:.2f} | {r['baseline_ms']:.1f} | "
                     f"{r['speedup_warm']:.0f}x | {'<= %g' % tgt if tgt else '-'} | {r['err_pos']:.2e} | "
                     f"{r['err_T']:.2e} | {r['err_pos_unpolished']:.2e} | {r['solver_err']:.1e} |")
    for r in nlp:
        tgt = TARGETS_MS.get(("nlp", r["N"]))
        lines.append(f"| nlp | {r['case']} | {r['N']} | {r['cold_ms']:.2f} | {r['warm_ms']:.2f} | - | - | - | - | "
                     f"{'<= %g (warm)' % tgt if tgt else '-'} | - | - | - | - |")
    lines += ["", "Baseline errors (plain cvxpy, default Clarabel tolerances, no polish): " +
              ", ".join(f"N={r['N']}: pos {r['err_pos_baseline']:.2e}, T {r['err_T_baseline']:.2e}" for r in socp),
              "", "## Accuracy controls (socp, catenary L/x0 = 1.5; eqopt.solve with a warm structure)", "",
              "| N | tol | polish | time (ms) | error pos | error T | force residual | status |",
              "|---|---|---|---|---|---|---|---|"]
    for r in controls:
        lines.append(f"| {r['N']} | {r['tol']:g} | {'on' if r['polish'] else 'off'} | {r['solve_ms']:.2f} | "
                     f"{r['err_pos']:.2e} | {r['err_T']:.2e} | {r['force_residual']:.1e} | {r['status']} |")
    (OUT / "bench_solve.md").write_text("\n".join(lines) + "\n")

    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10, 4))
    ax1, ax2 = fig.subplots(1, 2)
    Ns = [r["N"] for r in socp]
    ax1.loglog(Ns, [r["warm_ms"] for r in socp], "o-", label="socp warm (eqopt.solve)")
    ax1.loglog(Ns, [r["cold_ms"] for r in socp], "s--", label="socp cold")
    ax1.loglog(Ns, [r["backend_ms"] for r in socp], "^:", label="socp Clarabel only")
    ax1.loglog(Ns, [r["baseline_ms"] for r in socp], "x-", label="plain cvxpy (baseline)")
    if nlp:
        ax1.loglog([r["N"] for r in nlp], [r["warm_ms"] for r in nlp], "d-", label="nlp warm (g - h)")
    for (m, n), t in TARGETS_MS.items():
        ax1.plot([n], [t], "k*", ms=10)
    ax1.set_xlabel("segments N"); ax1.set_ylabel("time per solve [ms]"); ax1.legend(fontsize=7)
    ax1.set_title("time (stars: targets)")
    ax2.loglog(Ns, [r["err_pos"] for r in socp], "o-", label="positions, polished")
    ax2.loglog(Ns, [r["err_T"] for r in socp], "s-", label="tensions, polished")
    ax2.loglog(Ns, [r["err_pos_unpolished"] for r in socp], "o:", label="positions, no polish")
    ax2.loglog(Ns, [r["err_pos_baseline"] for r in socp], "x--", label="positions, plain cvxpy")
    ref = np.array(Ns, float)
    ax2.loglog(ref, socp[0]["err_pos"] * (ref[0] / ref) ** 2, "k-", lw=0.5, label="1/N^2")
    ax2.set_xlabel("segments N"); ax2.set_ylabel("error vs closed-form catenary"); ax2.legend(fontsize=7)
    ax2.set_title("error")
    fig.tight_layout()
    fig.savefig(OUT / "bench_solve.png", dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats (smoke run)")
    args = ap.parse_args(argv)
    Ns = (100, 1000, 4000)
    reps = {100: 50, 1000: 10, 4000: 5} if not args.quick else {100: 5, 1000: 2, 4000: 2}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    eqopt.solve(scene_cat(50))  # import and JIT-free warm-up of the libraries
    socp = bench_socp(Ns, reps)
    nlp = bench_nlp(Ns, reps)
    controls = bench_controls(Ns, reps)
    load_end = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    meta = (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, python "
            f"{platform.python_version()}, load average {load:.1f} -> {load_end:.1f} (shared machine), "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    write_outputs(socp, nlp, controls, meta)
    print((OUT / "bench_solve.md").read_text())


if __name__ == "__main__":
    main()
