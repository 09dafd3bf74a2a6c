"""Regime maps over (L/x0, load ratio) for g - p, g - w and g - h: verdicts about the string.

    python studies/regime_maps.py [--segments 40] [--out studies/output]

Every point is ``solve(scene, verify=True)`` (eqopt.verdict: a second resolution N/2 and the
continuum theory); the marker is the verdict's regime, an open marker a verdict whose confidence
is "weak" (disagreement) or "unknown".  Lines: the Corollary ranges (dashed) and the exact ranges
(solid; g - w upper end cosh z, g - h upper end from eqopt.theory's arch continuation).
Writes regime_maps.png and regime_maps.json (per point: verdict, confidence, agreement, seconds).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from eqopt import Bridge, Gravity, Pressure, Scene, Wind, solve  # noqa: E402
from eqopt.theory import nonsmooth_range  # noqa: E402

LENGTHS = (1.2, 1.5, 2.0)
RATIOS = {"p": np.round(np.arange(0.7, 2.51, 0.3), 3), "w": np.round(np.arange(0.7, 3.81, 0.35), 3),
          "h": np.round(np.arange(0.35, 1.56, 0.15), 3)}
SECOND = {"p": Bridge, "w": Wind, "h": Pressure}
STYLE = {"smooth": ("o", "tab:green"), "kinked": ("^", "tab:red"), "degenerate": ("s", "tab:purple"),
         "self_contact": ("D", "tab:blue"), "ground_contact": ("v", "tab:brown"),
         "no_equilibrium": ("x", "black"), "unknown": ("o", "tab:gray")}


def run(segments: int) -> list[dict]:
    rows = []
    for kind, ratios in RATIOS.items():
        for r in LENGTHS:
            for lam in ratios:
                scene = Scene(length=r, span=(1.0, 0.0), load=Gravity(1.0) - SECOND[kind](float(lam)),
                              segments=segments)
                t0 = time.perf_counter()
                res = solve(scene, verify=True)
                v = res.verdict
                rows.append({"kind": kind, "length_ratio": r, "ratio": float(lam), "status": res.status.value,
                             "discrete_regime": res.regime.value, "verdict": v.regime.value,
                             "confidence": v.confidence.value, "agrees_with_theory": v.agrees_with_theory,
                             "seconds": time.perf_counter() - t0})
                print(kind, r, lam, rows[-1]["verdict"], rows[-1]["confidence"], f"{rows[-1]['seconds']:.2f}s",
                      flush=True)
    return rows


def plot(rows: list[dict], path: Path) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(15, 5), constrained_layout=True)
    ell = np.linspace(1.02, 2.6, 80)
    for ax, kind in zip(axes, ("p", "w", "h")):
        cor = [nonsmooth_range(kind, e) for e in ell]
        ax.plot(ell, [c.lower for c in cor], "k--", lw=0.8, label="Corollary range")
        ax.plot(ell, [c.upper for c in cor], "k--", lw=0.8)
        ex_ell = ell if kind != "h" else np.array(LENGTHS)
        ex = [nonsmooth_range(kind, e, exact=True) for e in ex_ell]
        ax.plot(ex_ell, [c.lower for c in ex], "k-", lw=1.2, label="exact range")
        ax.plot(ex_ell, [c.upper for c in ex], "k-", lw=1.2)
        for name, (m, c) in STYLE.items():
            pts = [row for row in rows if row["kind"] == kind and row["verdict"] == name]
            if not pts:
                continue
            weak = [row["confidence"] == "weak" for row in pts]
            x = np.array([row["length_ratio"] for row in pts])
            y = np.array([row["ratio"] for row in pts])
            w = np.array(weak)
            ax.scatter(x[~w], y[~w], marker=m, color=c, label=name, zorder=3)
            if w.any():
                ax.scatter(x[w], y[w], marker=m, facecolors="none", edgecolors=c, zorder=3)
        ax.set_xlabel("L / x0")
        ax.set_ylabel(f"{kind} / g")
        ax.set_title(f"gravity against {kind}: verdicts about the string")
        ax.legend(fontsize=7, loc="upper left")
    fig.savefig(path, dpi=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=40)
    ap.add_argument("--out", type=Path, default=ROOT / "studies" / "output")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = run(args.segments)
    (args.out / "regime_maps.json").write_text(json.dumps({"segments": args.segments, "points": rows,
                                                           "seconds": time.perf_counter() - t0}, indent=1))
    plot(rows, args.out / "regime_maps.png")
    sec = np.array([r["seconds"] for r in rows])
    print(f"{len(rows)} points in {time.perf_counter() - t0:.1f} s (median {np.median(sec):.2f} s, "
          f"max {sec.max():.2f} s); agree with theory: {sum(r['agrees_with_theory'] is True for r in rows)}, "
          f"disagree: {sum(r['agrees_with_theory'] is False for r in rows)}, silent: "
          f"{sum(r['agrees_with_theory'] is None for r in rows)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
