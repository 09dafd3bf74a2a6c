"""The continuum method against the discrete solve and against a mooring-line library, in one run.

1. **Smooth cases through solve()** (L/x0 = 1.5, level supports): ``solve(scene, method="continuum")``
   (sampled at N = 100, with its independent check: Gauss quadrature of the exact force balance for the
   catenary's dead load, RK4 for the others) against ``solve(scene)`` at N = 100 (the
   default discrete method), timed alternately, median of REPEATS after a warm-up; the ratio is the
   figure of merit (targets: a catenary faster than discrete, a general smooth solve within 3x).
2. **The mooring-line baseline**: the inextensible catenary without and with seabed contact, timed
   against MoorPy's analytic catenary (``moorpy.Catenary.catenary``, MoorPy is NOT a dependency of
   eqopt: ``pip install moorpy`` or ``pip install eqopt[bench]``; without it the rows say so), with
   MoorPy's EA set so large (1e14 w L) that its elastic stretch is below 1e-13 relative.  eqopt is
   timed twice: its closed-form engine alone (``eqopt.theory.continuum.continuum_equilibrium``: the
   same work as MoorPy plus sampling the shape at N + 1 points) and the full ``solve()`` (which adds
   the scene checks and the independent check of the answer, also timed alone, and its RK4 route on the
   same answer for comparison); all of a row's times are taken in turn in every repeat.  The support
   forces are compared (relative difference to the largest force).

3. **rtol in a sweep**: a 13-point catenary sweep over L/x0 = 1.2 ... 1.8 and a 13-point g - h sweep over
   h/g = 0 ... 0.3 (L/x0 = 1.5), plain (N = 100, warm) against ``rtol=1e-6`` with warm starts (the N of
   one point reused, its shape re-sampled to warm-start the next) and against ``rtol=1e-6`` with every
   point refined from scratch (``warm=False``); the ratios to the plain sweep, the N reached and, for the
   catenary, the largest true error against the closed form.

The first call of a process (imports included) against MoorPy's is measured in fresh processes by
``studies/bench_first_call.py``; this script times steady calls in one process.

Writes studies/output/bench_continuum.md, .json and .png.  Run: ``python studies/bench_continuum.py``
(``--quick``: fewer repeats).  Times on the shared machine vary; the ratios are measured in the same
run and are what the targets are about.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import eqopt
from eqopt import Bridge, Gravity, Ground, Pressure, Scene
from eqopt.solvers.continuum_check import check_continuum
from eqopt.theory.continuum import continuum_equilibrium

OUT = Path(__file__).resolve().parent / "output"

SMOOTH = {
    "catenary": Gravity(1.0),
    "g - 0.5p": Gravity(1.0) - Bridge(0.5),
    "g - 0.3h": Gravity(1.0) - Pressure(0.3),
    "g - 0.6h (near-wedge)": Gravity(1.0) - Pressure(0.6),
}
#: (label, length, span, weight, seabed height or None): anchor at (0, 0), fairlead at span
MOORING = [
    ("catenary, no contact", 1.5, (1.0, 0.2), 1.0, None),
    ("seabed, anchor on it", 1.4, (1.0, 0.6), 1.0, 0.0),
    ("seabed, 230 m line, 700 N/m", 230.0, (200.0, 50.0), 700.0, 0.0),
]


def _median_pair(fa, fb, repeats):
    """Median times of fa and fb, called alternately (so both see the same machine load)."""
    fa(), fb()
    ta, tb = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fa()
        ta.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        fb()
        tb.append(time.perf_counter() - t0)
    return statistics.median(ta), statistics.median(tb)


def _median_cycle(fns, repeats):
    """Median times of the callables ``fns``, called in turn in every repeat after a warm-up (so that all of
    them see the same machine load, and their ratios are measured in one run)."""
    for f in fns:
        f()
    ts = [[] for _ in fns]
    for _ in range(repeats):
        for f, t in zip(fns, ts):
            t0 = time.perf_counter()
            f()
            t.append(time.perf_counter() - t0)
    return [statistics.median(t) for t in ts]


def smooth_rows(repeats):
    rows = []
    for name, load in SMOOTH.items():
        sc = Scene(1.5, (1.0, 0.0), load, segments=100)
        res = eqopt.solve(sc, method="continuum")
        tc, td = _median_pair(lambda: eqopt.solve(sc, method="continuum"), lambda: eqopt.solve(sc), repeats)
        disc = eqopt.solve(sc)
        rows.append({"case": name, "status": res.status.value, "check": res.residuals.force,
                     "discrete_method": disc.method,
                     "discrete_error": float(np.max(np.hypot(*(disc.nodes - res.nodes).T))),
                     "t_cont": tc, "t_disc": td, "ratio": tc / td})
        print(f"{name:24s} continuum {1e3 * tc:7.2f} ms, discrete ({disc.method}) {1e3 * td:7.2f} ms, "
              f"ratio {tc / td:5.2f}", file=sys.stderr, flush=True)
    return rows


def mooring_rows(repeats):
    try:
        from moorpy.Catenary import catenary as moorpy_catenary
    except ImportError:
        moorpy_catenary = None
    rows = []
    for label, L, span, w, seabed in MOORING:
        x0, y0 = span
        sc = Scene(L, span, Gravity(w), segments=100, ground=None if seabed is None else Ground(seabed))
        res = eqopt.solve(sc, method="continuum")
        row = {"case": label, "status": res.status.value, "moorpy": moorpy_catenary is not None}
        state = res.evidence.continuum_state
        fns = [lambda: continuum_equilibrium(sc), lambda: eqopt.solve(sc, method="continuum"),
               lambda: eqopt.solve(sc), lambda: check_continuum(sc, res.nodes, res.tension, state),
               lambda: check_continuum(sc, res.nodes, res.tension, state, route="rk4")]
        if moorpy_catenary is not None:
            EA = 1e14 * w * L
            cb = 0.0 if seabed is not None else -100.0 * L   # CB < 0: no seabed within reach

            def mp():
                return moorpy_catenary(x0, y0, L, EA, w, CB=cb, Tol=1e-12 * L, nNodes=2)
            fns.append(mp)
        times = _median_cycle(fns, repeats)
        t_engine, t_solve, t_disc, t_check, t_rk4 = times[:5]
        row.update(t_engine=t_engine, t_solve=t_solve, t_disc=t_disc, t_check=t_check, t_rk4=t_rk4)
        if moorpy_catenary is not None:
            t_mp = times[5]
            fAH, fAV, fBH, fBV, info = mp()
            # MoorPy gives the line's forces on its ends; eqopt's reactions are the supports' forces on the line
            ref = np.array([[-fAH, -fAV], [-fBH, -fBV]])
            got = np.array([res.reactions.left, res.reactions.right])
            row.update(t_moorpy=t_mp, force_rdiff=float(np.max(np.abs(got - ref)) / np.max(np.abs(ref))),
                       lbot_moorpy=float(info.get("LBot", 0.0)), lbot_eqopt=res.grounded_length,
                       engine_ratio=t_engine / t_mp, solve_ratio=t_solve / t_mp)
            print(f"{label:30s} MoorPy {1e3 * t_mp:6.3f} ms, eqopt engine {1e3 * t_engine:6.3f} ms "
                  f"({t_engine / t_mp:5.2f}x), solve {1e3 * t_solve:6.2f} ms ({t_solve / t_mp:5.2f}x), discrete "
                  f"{1e3 * t_disc:6.2f} ms; forces differ by {row['force_rdiff']:.1e}", file=sys.stderr, flush=True)
        rows.append(row)
    return rows


def rtol_rows(repeats):
    from eqopt.theory.closed import catenary_curve
    cases = [("catenary over L/x0", Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=100), "L",
              np.linspace(1.2, 1.8, 13)),
             ("g - h over h/g", Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=100), "h", np.linspace(0.0, 0.3, 13))]
    rows = []
    for label, sc, par, vals in cases:
        runs = {"plain": {}, "rtol, warm": {"rtol": 1e-6}, "rtol, from scratch": {"rtol": 1e-6, "warm": False}}
        times = {k: [] for k in runs}
        out = {}
        for _ in range(max(1, repeats // 5)):
            for k, kw in runs.items():
                t0 = time.perf_counter()
                out[k] = eqopt.sweep(sc, par, vals, directions="up", progress=False, **kw)
                times[k].append(time.perf_counter() - t0)
        row = {"case": label, "points": len(vals)}
        for k in runs:
            row[k] = statistics.median(times[k])
            row["N " + k] = sorted({p.nodes.shape[0] - 1 for p in out[k].points})
            row["ok " + k] = all(p.ok for p in out[k].points)
        if par == "L":
            worst = 0.0
            for p in out["rtol, warm"].points:
                curve = catenary_curve(p.value, 1.0, 0.0, 1.0, 1.0)
                s = np.linspace(0.0, p.value, p.nodes.shape[0])
                x, y, _, _ = curve.evaluate(s)
                worst = max(worst, float(np.max(np.hypot(p.nodes[:, 0] - x, p.nodes[:, 1] - y))))
            row["true error"] = worst
        rows.append(row)
        print(f"{label:22s} plain {row['plain']:.3f} s, rtol warm {row['rtol, warm']:.3f} s "
              f"({row['rtol, warm'] / row['plain']:.1f}x), rtol from scratch {row['rtol, from scratch']:.3f} s "
              f"({row['rtol, from scratch'] / row['plain']:.1f}x); N {row['N rtol, warm']}", file=sys.stderr,
              flush=True)
    return rows


def write_markdown(path, smooth, mooring, repeats, rtol=()):
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = ["# The continuum method: speed against the discrete solve and a mooring library", "",
             f"One run, median of {repeats} alternating repeats after a warm-up; machine load average "
             f"{load:.1f} (2 cores, shared).  Generated by `studies/bench_continuum.py`.", "",
             "## Smooth cases through `solve()` (L/x0 = 1.5, N = 100)", "",
             "| case | status | check mismatch | discrete | discrete distance from it / x0 | continuum ms "
             "| discrete ms | ratio |", "|---|---|---|---|---|---|---|---|"]
    for r in smooth:
        lines.append(f"| {r['case']} | {r['status']} | {r['check']:.1e} | {r['discrete_method']} | "
                     f"{r['discrete_error']:.1e} | {1e3 * r['t_cont']:.2f} | {1e3 * r['t_disc']:.2f} | "
                     f"{r['ratio']:.2f} |")
    lines += ["", "## The inextensible catenary against MoorPy (`moorpy.Catenary.catenary`, EA = 1e14 w L)", ""]
    if not all(r["moorpy"] for r in mooring):
        lines += ["MoorPy is not installed (`pip install moorpy`): only eqopt's own times are listed.", ""]
    lines += ["| case | status | MoorPy ms | eqopt engine ms | engine / MoorPy | solve() ms | solve / MoorPy "
              "| check ms (RK4 route ms) | discrete N=100 ms | support forces, rel. diff. "
              "| grounded length MoorPy / eqopt |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in mooring:
        check = f"{1e3 * r['t_check']:.3f} ({1e3 * r['t_rk4']:.3f})"
        if r["moorpy"]:
            lines.append(f"| {r['case']} | {r['status']} | {1e3 * r['t_moorpy']:.3f} | {1e3 * r['t_engine']:.3f} | "
                         f"{r['engine_ratio']:.2f} | {1e3 * r['t_solve']:.2f} | {r['solve_ratio']:.1f} | {check} | "
                         f"{1e3 * r['t_disc']:.2f} | {r['force_rdiff']:.1e} | {r['lbot_moorpy']:.6g} / "
                         f"{r['lbot_eqopt']:.6g} |")
        else:
            lines.append(f"| {r['case']} | {r['status']} | - | {1e3 * r['t_engine']:.3f} | - | "
                         f"{1e3 * r['t_solve']:.2f} | - | {check} | {1e3 * r['t_disc']:.2f} | - | - |")
    lines += ["", "All times of a row are measured in turn in every repeat (the same machine load).  The engine is "
              "the closed form (brentq on one unknown for a level seabed) plus sampling the shape at N + 1 = 101 "
              "points; `solve()` adds the scene and option checks, the independent check of every link "
              "(`check ms`: for this dead load the exact force balance and Gauss quadrature of the tangent; in "
              "brackets the RK4 route it replaced, timed on the same answer) and the result's readouts.", ""]
    if rtol:
        lines += ["## `rtol=1e-6` in a 13-point sweep (directions up, N = 100 for the plain sweep)", "",
                  "| sweep | plain s | rtol, warm s | ratio | rtol, from scratch s | ratio | N (warm) | N (scratch) "
                  "| all solved | largest position error / x0 (closed form) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rtol:
            lines.append(f"| {r['case']} | {r['plain']:.3f} | {r['rtol, warm']:.3f} | "
                         f"{r['rtol, warm'] / r['plain']:.1f} | {r['rtol, from scratch']:.3f} | "
                         f"{r['rtol, from scratch'] / r['plain']:.1f} | {r['N rtol, warm']} | "
                         f"{r['N rtol, from scratch']} | {r['ok rtol, warm'] and r['ok rtol, from scratch']} | "
                         + (f"{r['true error']:.1e}" if "true error" in r else "-") + " |")
        lines.append("")
    path.write_text("\n".join(lines) + "\n")


def plot(path, smooth, mooring):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.2))
    names = [r["case"] for r in smooth]
    a1.barh(names, [r["ratio"] for r in smooth], color="tab:red")
    a1.axvline(1.0, color="k", lw=0.8)
    a1.axvline(3.0, color="tab:gray", ls="--", lw=0.8, label="target 3x")
    a1.set_xlabel("continuum solve() / discrete N = 100 solve() (same run)")
    a1.legend()
    labels = [r["case"] for r in mooring]
    y = np.arange(len(labels))
    if all(r["moorpy"] for r in mooring):
        a2.barh(y - 0.2, [r["engine_ratio"] for r in mooring], height=0.4, label="eqopt engine / MoorPy")
        a2.barh(y + 0.2, [r["solve_ratio"] for r in mooring], height=0.4, label="eqopt solve() / MoorPy")
        a2.axvline(3.0, color="tab:gray", ls="--", lw=0.8, label="target 3x")
        a2.set_xscale("log")
        a2.set_xlabel("time relative to MoorPy's catenary (same run)")
    else:
        a2.barh(y, [1e3 * r["t_engine"] for r in mooring], label="eqopt engine (MoorPy not installed)")
        a2.set_xlabel("ms")
    a2.set_yticks(y, labels)
    a2.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--out", default=str(OUT), help="output folder (default studies/output)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    repeats = 5 if args.quick else 15
    smooth = smooth_rows(repeats)
    mooring = mooring_rows(repeats)
    rtol = rtol_rows(repeats)
    write_markdown(out / "bench_continuum.md", smooth, mooring, repeats, rtol)
    import json
    (out / "bench_continuum.json").write_text(json.dumps({"repeats": repeats, "smooth": smooth, "mooring": mooring,
                                                          "rtol": rtol}, indent=1, default=str) + "\n")
    plot(out / "bench_continuum.png", smooth, mooring)
    print(f"wrote {out / 'bench_continuum.md'} and .png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
