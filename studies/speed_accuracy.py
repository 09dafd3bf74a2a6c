"""The speed/accuracy trade, measured: error against time for every formulation.

For gravity (catenary), gravity against pressure (g - 0.6h) and gravity against bridge load
(g - 0.5p), all at L/x0 = 1.5, every method that can solve the scene is run over the number of
links N, the solver tolerance and polish on/off; the continuum method (no discretisation, sampled
at the same N) once per N.  The error is the largest distance of the nodes
from the continuum string at the same arc lengths, in units of x0: against the closed-form
catenary, and against eqopt's reference ODE solver (``theory.smooth_solution``, ~1e-13) for the
others.  Times are medians of repeated solves in this process, reported as ratios to the baseline
(``solve(catenary, N = 100)`` with the default settings, timed in the same run).

Writes studies/output/speed_accuracy.{csv,md,png}.  Run: ``python studies/speed_accuracy.py``
(``--quick`` for a reduced grid).
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import eqopt
from eqopt import Bridge, Gravity, Pressure, Scene
from eqopt.theory import smooth_solution

OUT = Path(__file__).resolve().parent / "output"

LOADS = {
    "gravity": Gravity(1.0),
    "g - 0.6h": Gravity(1.0) - Pressure(0.6),
    "g - 0.5p": Gravity(1.0) - Bridge(0.5),
}
METHODS = {"gravity": ("socp", "nlp", "equations", "continuum"), "g - 0.6h": ("nlp", "equations", "continuum"),
           "g - 0.5p": ("equations", "continuum")}
#: the equations back-end's regime label uses a dense SVD (issue: O(N) equations back-end), so it is
#: measured only up to this N
EQUATIONS_MAX_N = 400


def catenary_reference(length: float):
    """Closed-form catenary through (0, 0), (1, 0) of length L, weight 1: positions at arc length s."""
    from scipy.optimize import brentq
    z = brentq(lambda z: math.sinh(z) / z - length, 1e-9, 50.0, xtol=1e-15)
    a = 1.0 / (2.0 * z)

    def at(s):
        s = np.asarray(s, dtype=float) - 0.5 * length
        x = 0.5 + a * np.arcsinh(s / a)
        return np.column_stack([x, a * (np.cosh((x - 0.5) / a) - math.cosh(z))])
    return at


def ode_reference(scene: Scene):
    sol = smooth_solution(scene.replace(segments=100))
    if not sol.ok:
        raise RuntimeError(f"reference solve failed: {sol.message}")
    return lambda s: np.column_stack(sol.evaluate(np.asarray(s, dtype=float))[:2])


def timed(fn, repeats: int):
    fn()  # warm-up: compiled structures and caches
    times = []
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a reduced grid (N <= 400, one tolerance)")
    ap.add_argument("--out", default=str(OUT), help="output folder (default studies/output)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    Ns = (25, 50, 100, 200, 400) if args.quick else (25, 50, 100, 200, 400, 1000, 4000)
    tols = (1e-9,) if args.quick else (1e-6, 1e-9)
    repeats = 3
    L = 1.5
    base_scene = Scene(L, (1.0, 0.0), Gravity(1.0), segments=100)
    _, t_base = timed(lambda: eqopt.solve(base_scene), 7)
    refs = {"gravity": catenary_reference(L)}
    for name in ("g - 0.6h", "g - 0.5p"):
        refs[name] = ode_reference(Scene(L, (1.0, 0.0), LOADS[name]))
    rows = []
    total = sum(len(METHODS[k]) for k in LOADS) * len(Ns) * len(tols) * 2
    done = 0
    for name, load in LOADS.items():
        for method in METHODS[name]:
            for N in Ns:
                for tol in tols:
                    for polish in (True, False):
                        done += 1
                        if method == "equations" and N > EQUATIONS_MAX_N:
                            continue
                        if method == "continuum" and (tol != tols[-1] or not polish):
                            continue  # the continuum method has neither a solver tolerance nor a polish
                        sc = Scene(L, (1.0, 0.0), load, segments=N)
                        res, t = timed(lambda: eqopt.solve(sc, method=method, tol=tol, polish=polish), repeats)
                        s = np.linspace(0.0, L, N + 1)
                        err = float(np.max(np.hypot(*(res.nodes - refs[name](s)).T))) if np.all(
                            np.isfinite(res.nodes)) else float("nan")
                        rows.append({"load": name, "method": method, "N": N, "tol": tol, "polish": polish,
                                     "status": res.status.value, "error_x0": err, "time_s": t,
                                     "time_ratio": t / t_base})
                        print(f"[{done}/{total}] {name:9s} {method:9s} N={N:5d} tol={tol:g} polish={polish!s:5s} "
                              f"{res.status.value:13s} error {err:.2e}  {t / t_base:7.2f} x baseline",
                              file=sys.stderr, flush=True)
    with open(out / "speed_accuracy.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    _write_markdown(out / "speed_accuracy.md", rows, t_base)
    _plot(out / "speed_accuracy.png", rows)
    print(f"wrote {out / 'speed_accuracy.md'}, .csv, .png (baseline {1e3 * t_base:.2f} ms)")
    return 0


def _write_markdown(path: Path, rows, t_base: float) -> None:
    lines = ["# Speed against accuracy", "",
             f"Baseline: `solve(catenary L/x0 = 1.5, N = 100)` with default settings, {1e3 * t_base:.2f} ms "
             "(median, this run). Error: largest node distance from the continuum string at the same arc "
             "length, in x0.", "",
             "| load | method | N | tol | polish | status | error / x0 | time / baseline |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['load']} | {r['method']} | {r['N']} | {r['tol']:g} | {'on' if r['polish'] else 'off'} "
                     f"| {r['status']} | {r['error_x0']:.2e} | {r['time_ratio']:.2f} |")
    path.write_text("\n".join(lines) + "\n")


def _plot(path: Path, rows) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    loads = list(LOADS)
    fig, axes = plt.subplots(1, len(loads), figsize=(5 * len(loads), 4.4), sharey=True)
    colors = {"socp": "tab:blue", "nlp": "tab:orange", "equations": "tab:green", "continuum": "tab:red"}
    for ax, name in zip(axes, loads):
        for method in METHODS[name]:
            for polish, marker in ((True, "o"), (False, "x")):
                sel = [r for r in rows if r["load"] == name and r["method"] == method and r["polish"] == polish
                       and r["tol"] == 1e-9]
                ok = [r for r in sel if r["status"] == "solved"]
                if ok:
                    ax.loglog([r["time_ratio"] for r in ok], [max(r["error_x0"], 1e-16) for r in ok],
                              marker=marker, color=colors[method], linestyle="-" if polish else ":",
                              label=method if method == "continuum" else f"{method}, polish {'on' if polish else 'off'}")
                    for r in ok:
                        if polish and r["N"] in (100, 1000, 4000):
                            ax.annotate(f"N={r['N']}", (r["time_ratio"], r["error_x0"]), fontsize=7,
                                        xytext=(3, 3), textcoords="offset points")
        ax.set_title(f"{name}, L/x0 = 1.5 (tol 1e-9)")
        ax.set_xlabel("time / baseline (catenary, N = 100)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("largest node error / x0 (vs continuum)")
    fig.suptitle("eqopt: error against time; solved points only (un-polished points that are not SOLVED are omitted)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
