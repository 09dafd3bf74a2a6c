"""Study (issue 22): air-supported roofs under accumulating snow.  Not a test.

Writes to ``studies/output/``:

* ``snow_collapse.json``: every number below, and the benchmark ratios;
* ``snow_collapse.md``: the tables (collapse boundary, reference path, claims, benchmark);
* ``snow_boundary.png``: s_c / g against h/g for several L/x0, uniform / shed / drifted, with the naive
  estimate s x0 + g L = h x0;
* ``snow_indicators.png``: early-warning indicators against s / s_c on the reference roof (uniform, drifted);
* ``snow_path.png``: the reference roof's shapes along the path and after the collapse (bead dynamics).

Benchmark (ratios in one run, as the issue asks): the main job (``python -m eqopt sweep --both --out ...``,
the README quick start, a fresh process) against one full accumulation path to collapse at N = 100
(target: within 5x), and against the whole collapse-boundary computation (target: within 100x).

Run: ``python studies/snow_collapse.py [--quick]`` (quick: fewer boundary points, N = 30 boundary).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from eqopt import Gravity, Pressure, Scene, Snow, Wind  # noqa: E402
from eqopt.loads.snow import Drift, mu3_cylindrical  # noqa: E402
from eqopt.progress import progress_bar  # noqa: E402
from eqopt.snow import accumulate, collapse_load, indicators, naive_collapse_load, post_collapse  # noqa: E402
from eqopt.snow.indicators import midspan_measures, warning_onset  # noqa: E402

OUT = ROOT / "studies" / "output"
LENGTHS = (1.05, 1.25, 1.5, 2.0)
#: h/g above L/x0 (the tent's arch at s = 0 needs h/g above about L/x0 to be stable)
H_OFFSETS = (0.15, 0.5, 1.0, 2.0)
DRIFT = Drift.linear(0.5, 1.5)          # mean 1: the same resultant as the uniform snow
VARIANTS = {"uniform": {}, "shed": {"shedding": True}, "drift": {"drift": DRIFT},
            "drift+shed": {"drift": DRIFT, "shedding": True}}


def roof(L, h, N, **snow) -> Scene:
    return Scene(L, (1.0, 0.0), Gravity(1) - Pressure(h) + Snow(0.0, **snow), segments=N)


def main_job_seconds() -> float:
    """Wall time of the README quick start in a fresh process (as studies/bench_main.py runs it)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    with tempfile.TemporaryDirectory() as work:
        t = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "eqopt", "sweep", "--both", "--out", "eqopt-out", "--overwrite"],
                           cwd=work, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"the main job failed: {p.stderr[-2000:]}")
    return wall


def boundary(N: int, quick: bool, bar) -> list[dict]:
    rows = []
    offsets = H_OFFSETS[1:3] if quick else H_OFFSETS
    for L in LENGTHS:
        for dh in offsets:
            h = L + dh
            for name, kw in VARIANTS.items():
                sc = roof(L, h, N, **kw)
                t = time.perf_counter()
                try:
                    c = collapse_load(sc, step=max(0.05 * naive_collapse_load(sc), 0.02), tol=1e-4)
                    s_c, kind = c.s_c, c.kind.value
                except ValueError as exc:  # the unloaded roof is not stable there
                    s_c, kind = float("nan"), f"no stable start ({exc})"[:60]
                rows.append({"L": L, "h": h, "variant": name, "s_c": s_c, "kind": kind,
                             "naive": naive_collapse_load(sc), "seconds": time.perf_counter() - t})
                bar.update()
    return rows


def path_record(acc) -> dict:
    c = acc.collapse
    ind = indicators(acc)
    return {"s_c": c.s_c, "kind": c.kind.value, "onset": c.onset, "onset_kind": c.onset_kind.value,
            "criticality": c.criticality, "detail": c.detail, "points": len(acc.points), "seconds": acc.elapsed,
            "warning_linear": warning_onset(ind.ratio, ind.s_c_branch, ind.s_c, 0.1),
            "warning_sqrt": warning_onset(ind.ratio, ind.s_c_fold, ind.s_c, 0.1),
            "curvature": [float(ind.midspan_curvature[0]), float(ind.midspan_curvature[-1])],
            "quarter_slope": [float(ind.quarter_slope[0]), float(ind.quarter_slope[-1])],
            "midspan_slope": [float(ind.midspan_slope[0]), float(ind.midspan_slope[-1])],
            "curvature_falls": bool(np.all(np.diff(ind.midspan_curvature) < 0))}


def critical_band(g: float, h: float, s: float, phis) -> list:
    """The paper's critical slopes of g c - h + s phi c|c| = 0 (c = cos a > 0) for each drift factor phi
    (degrees; None where g + s phi < h: no real root, f_n < 0 at every slope)."""
    out = []
    for phi in phis:
        q = s * phi
        c = (h / g) if q == 0 else (-g + np.sqrt(g * g + 4 * q * h)) / (2 * q)
        out.append(float(np.degrees(np.arccos(c))) if c <= 1.0 else None)
    return out


def wind_claim(N: int) -> dict:
    """Claim (b): pressurisation acting like Newtonian wind (upward, per horizontal projection) instead of h:
    snow raised at fixed w (accumulate), and weight raised at fixed wind (w/g traced down from 5)."""
    from eqopt.continuation.arclength import trace
    out = {}
    for w in (3.0, 5.0):
        sc = Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(w), segments=N)
        acc = accumulate(sc, s_max=2.0 * w)
        ind = indicators(acc)
        out[f"snow, w/g={w:g}"] = {"collapse": acc.collapse.kind.value, "s_c": acc.collapse.s_c,
                                   "detail": acc.collapse.detail[:160],
                                   "quarter_slope": [float(ind.quarter_slope[0]), float(ind.quarter_slope[-1])],
                                   "slope_increases": bool(np.all(np.diff(ind.quarter_slope) > 0)),
                                   "s_values": [float(ind.s[0]), float(ind.s[-1])], "points": len(acc.points)}
    sc = Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(5.0), segments=N)
    tr = trace(sc, "w", 5.0, 2.0, ds=0.05, max_points=40, max_folds=1)
    pts = list(tr.points)
    first = next((i for i, p in enumerate(pts) if p.row.stability != "stable"), len(pts))
    q = [midspan_measures(p.nodes, 1.0)[1] for p in pts[:first]]
    out["weight, w/g 5 -> 2"] = {"last_stable_w": pts[first - 1].value if first else float("nan"),
                                 "first_unstable_w": pts[first].value if first < len(pts) else float("nan"),
                                 "first_unstable_eigen": (pts[first].row.smallest_eigenvalue
                                                          if first < len(pts) else float("nan")),
                                 "quarter_slope": [float(q[0]), float(q[-1])] if q else [],
                                 "special": [(sp.kind, float(sp.value), sp.detail[:80]) for sp in tr.special][:4]}
    return out


def mu_comparison(acc) -> dict:
    """EN's cylindrical-roof mu3 against the local mu1 on the reference roof at s = 0 (its rise h over b)."""
    nodes = acc.points[0].nodes
    d = np.diff(nodes, axis=0)
    beta = np.degrees(np.arctan(np.abs(d[:, 1] / d[:, 0])))
    from eqopt.loads.snow import mu1
    w = np.abs(d[:, 0])
    local = float(np.sum(mu1(beta) * w) / np.sum(w))
    rise = float(np.max(nodes[:, 1]))
    inner = beta <= 60.0
    return {"rise_over_span": rise, "mu3": mu3_cylindrical(rise, 1.0), "mean_local_mu1": local,
            "share_below_60deg": float(np.sum(w[inner]) / np.sum(w)),
            "note": "EN case (i) undrifted: 0.8 on the part with slope <= 60 deg; case (ii): 0.5 mu3 / mu3"}


def figures(rows, ref, drifted, dyn) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(LENGTHS), figsize=(4 * len(LENGTHS), 3.6), sharey=True)
    styles = {"uniform": "o-", "shed": "s--", "drift": "^-.", "drift+shed": "v:"}
    for ax, L in zip(axes, LENGTHS):
        sub = [r for r in rows if r["L"] == L]
        for name, st in styles.items():
            rr = [r for r in sub if r["variant"] == name]
            ax.plot([r["h"] for r in rr], [r["s_c"] for r in rr], st, label=name, ms=4)
        hs = sorted({r["h"] for r in sub})
        ax.plot(hs, [h - L for h in hs], "k-", lw=0.8, label="naive: s x0 + g L = h x0")
        ax.set_title(f"L/x0 = {L:g}")
        ax.set_xlabel("h/g")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("collapse onset s_c / g")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "snow_boundary.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.4))
    for acc, lab in ((ref, "uniform"), (drifted, "drift 0.5 -> 1.5")):
        ind = indicators(acc)
        axes[0].plot(ind.ratio, ind.quarter_slope, "o-", ms=3, label=f"{lab}: x0/4")
        axes[0].plot(ind.ratio, ind.midspan_slope, "x--", ms=3, label=f"{lab}: x0/2")
        axes[1].plot(ind.ratio, ind.midspan_curvature, "o-", ms=3, label=lab)
        axes[2].plot(ind.ratio, ind.smallest_eigenvalue, "o-", ms=3, label=lab)
        axes[3].plot(ind.ratio, ind.remaining / ind.s_c, "o-", ms=3, label=f"{lab} ({ind.kind} law)")
    axes[3].plot([0, 1], [1, 0], "k-", lw=0.8, label="true remaining")
    for ax, t in zip(axes, ("slope (deg)", "midspan curvature (1/x0)", "smallest eigenvalue",
                            "remaining snow estimate / s_c")):
        ax.set_xlabel("s / s_c")
        ax.set_title(t, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    axes[3].set_ylim(-0.2, 1.5)
    fig.tight_layout()
    fig.savefig(OUT / "snow_indicators.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.6))
    pts = ref.stable_points
    for p in pts[:: max(1, len(pts) // 6)]:
        ax.plot(*p.nodes.T, "-", color="0.6", lw=0.8)
    ax.plot(*pts[-1].nodes.T, "b-", label=f"last stable, s/g = {pts[-1].value:.4f}")
    for name, col in (("below", "g"), ("above", "r")):
        if dyn.get(name) is not None:
            ax.plot(*dyn[name].nodes.T, col + "--", label=f"beads at {name} s_c (+-5 %)")
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    ax.set_title("reference roof L/x0 = 1.5, h/g = 2: shapes under snow", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "snow_path.png", dpi=120)
    plt.close(fig)


def table(rows) -> list[str]:
    lines = ["| L/x0 | h/g | variant | s_c/g | kind | naive | s_c / naive |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r["s_c"] / r["naive"] if r["naive"] > 0 else float("nan")
        lines.append(f"| {r['L']:g} | {r['h']:.3g} | {r['variant']} | {r['s_c']:.5f} | {r['kind']} | "
                     f"{r['naive']:.4f} | {ratio:.3f} |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-dynamics", action="store_true")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    N_b = 30 if args.quick else 50
    n_boundary = len(LENGTHS) * (2 if args.quick else len(H_OFFSETS)) * len(VARIANTS)
    bar = progress_bar(n_boundary + 6, desc="snow study", unit="task")
    main1 = main_job_seconds()
    bar.update()
    ref100 = accumulate(roof(1.5, 2.0, 100))                  # the benchmark's path, N = 100
    bar.update()
    main2 = main_job_seconds()
    bar.update()
    t = time.perf_counter()
    rows = boundary(N_b, args.quick, bar)
    t_boundary = time.perf_counter() - t
    main3 = main_job_seconds()
    bar.update()
    ref = accumulate(roof(1.5, 2.0, 50))
    drifted = accumulate(roof(1.5, 2.0, 50, drift=DRIFT))
    shed = accumulate(roof(1.5, 2.0, 50, shedding=True))
    bar.update()
    dyn = {} if args.no_dynamics else post_collapse(ref, delta=0.05, max_time=120.0)
    claims_b = wind_claim(30)
    bar.update()
    bar.close()
    main_s = float(np.median([main1, main2, main3]))
    res = {
        "benchmark": {"main_job_seconds": [main1, main2, main3], "path_N100_seconds": ref100.elapsed,
                      "path_ratio": ref100.elapsed / main_s, "path_target": 5.0,
                      "boundary_seconds": t_boundary, "boundary_ratio": t_boundary / main_s,
                      "boundary_target": 100.0, "boundary_points": len(rows), "boundary_N": N_b},
        "reference_N100": path_record(ref100), "reference_N50": path_record(ref),
        "drifted_N50": path_record(drifted), "shed_N50": path_record(shed),
        "boundary": rows, "wind_claim": claims_b,
        "critical_band": {f"s/g={sv:g}": {"uniform": critical_band(1.0, 2.0, sv, [1.0]),
                                          "drift 0.5..1.5": critical_band(1.0, 2.0, sv, [0.5, 1.0, 1.5])}
                          for sv in (drifted.collapse.s_c, 1.0, 2.0, 4.0)}, "mu3_vs_mu1": mu_comparison(ref),
        "dynamics": {k: {"settled": bool(v.settled), "time": v.time, "top": float(np.max(v.nodes[:, 1])),
                         "sag": v.sag, "contacts": int(v.contacts),
                         "midspan": [float(x) for x in midspan_measures(v.nodes, 1.0)]} for k, v in dyn.items()},
    }
    (OUT / "snow_collapse.json").write_text(json.dumps(res, indent=1, default=float))
    lines = ["# Snow collapse study (studies/snow_collapse.py)", "", "## Benchmark (one run)", "",
             f"main job (median of 3 fresh processes): {main_s:.2f} s; one accumulation path at N = 100: "
             f"{ref100.elapsed:.2f} s = **{ref100.elapsed / main_s:.2f}x** (target 5x); the boundary "
             f"({len(rows)} bisections at N = {N_b}): {t_boundary:.1f} s = **{t_boundary / main_s:.1f}x** "
             f"(target 100x)", "", "## Reference roof L/x0 = 1.5, h/g = 2", ""]
    for k in ("reference_N100", "reference_N50", "drifted_N50", "shed_N50"):
        lines.append(f"- {k}: " + ", ".join(f"{a} = {b}" for a, b in res[k].items()))
    lines += ["", "## Wind instead of pressure (claim b)", ""]
    lines += [f"- {k}: {v}" for k, v in claims_b.items()]
    lines += ["", "## Critical slopes of g - h + s phi (h/g = 2): bounded band for the drift", ""]
    lines += [f"- {k}: {v}" for k, v in res["critical_band"].items()]
    lines += ["", "## mu3 against mu1", "", f"- {res['mu3_vs_mu1']}", "", "## Dynamics", ""]
    lines += [f"- {k}: {v}" for k, v in res["dynamics"].items()]
    lines += ["", "## Collapse boundary", ""] + table(rows)
    (OUT / "snow_collapse.md").write_text("\n".join(lines) + "\n")
    figures(rows, ref, drifted, dyn)
    print("\n".join(lines[:8]))


if __name__ == "__main__":
    main()
