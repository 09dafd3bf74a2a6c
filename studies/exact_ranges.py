"""Corollary ranges versus exact ranges of load ratios without smooth equilibria.

For gravity g against an upward bridge load p, Newtonian wind w or pressure h (y0 = 0),
plotted against L/x0 in [1.01, 3]; writes ``studies/output/exact_ranges.csv`` and
``studies/output/exact_ranges.png``.

Where and why they differ
-------------------------
* p (bridge): no difference.  The resultant is vertical, H = T cos(alpha) is constant
  and L/x0 is a weighted mean of sec(alpha) < p/g on any arch, so Corollary 1's
  (1, L/x0) is exact (the exact set also contains both end points).
* w (wind): the upper end differs.  The shape is always a catenary (first integrals
  T - g y and T cos a / (g - w cos a)); the inverted one carries positive tension only
  for w/g > cosh z with sinh(z)/z = L/x0.  Since cosh z > L/x0 the exact range
  [1, cosh z] is wider than Corollary 2's and the gap grows fast with L/x0; the limit is
  an inverted catenary with T -> 0 at the supports, not the paper's upward wedge.
* h (pressure): the lower end x0/L is exact; the upper end is above 1.  Continuation of
  the smooth symmetric arch (collocation in its apex tension, eqopt.theory.arch) finds its
  fold (saddle-node) at lambda_f > 1; for L/x0 up to 1.6 the arches there cross
  themselves (arms curled past 300 degrees), so the admissible family ends a little higher,
  where self-intersection ends; for larger L/x0 the fold itself is admissible and ends the
  range.  Both are plotted.  Asymmetric solutions (windows of apex-symmetric curves) are
  searched by tests/test_exact_ranges_independent.py; none below the upper end.
  L/x0 below 1.1 is left out: the nearly slack supports make each L/x0 cost 10-30 s.

Run time is printed at the end (the brief: under 20 s).
"""

from __future__ import annotations

import csv
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from eqopt.theory import nonsmooth_range, pressure_arch_end

OUT = Path(__file__).parent / "output"
KINDS = ("p", "w", "h")


def compute(ratios_closed, ratios_h):
    """Rows (kind, L/x0, corollary lower/upper, exact lower/upper, method, note)."""
    rows = []
    jobs = [(kind, float(r)) for kind in KINDS for r in (ratios_h if kind == "h" else ratios_closed)]
    for kind, r in tqdm(jobs, desc="exact ranges", unit="L/x0"):
        co = nonsmooth_range(kind, r)
        ex = nonsmooth_range(kind, r, exact=True)
        fold = pressure_arch_end(r).fold if kind == "h" else float("nan")
        rows.append({"kind": kind, "length_ratio": r, "corollary_lower": co.lower,
                     "corollary_upper": co.upper, "exact_lower": ex.lower, "exact_upper": ex.upper,
                     "fold": fold, "method": ex.method.value, "note": ex.note})
    return rows


def write_csv(rows, path):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for row in rows:
            w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    names = {"p": "bridge p", "w": "wind w", "h": "pressure h"}
    for ax, kind in zip(axes, KINDS):
        sub = [r for r in rows if r["kind"] == kind]
        x = np.array([r["length_ratio"] for r in sub])
        ax.fill_between(x, [r["exact_lower"] for r in sub], [r["exact_upper"] for r in sub], color="tab:red",
                        alpha=0.25, label="exact (no smooth, T>0, simple solution)")
        ax.plot(x, [r["corollary_lower"] for r in sub], "k--", lw=1.2, label="Corollary bounds")
        ax.plot(x, [r["corollary_upper"] for r in sub], "k--", lw=1.2)
        ax.plot(x, [r["exact_upper"] for r in sub], color="tab:red", lw=1.5)
        if kind == "h":
            ax.plot(x, [r["fold"] for r in sub], color="tab:blue", lw=1.0, ls=":",
                    label="fold of the symmetric arches")
        ax.set_xlabel("L / x0")
        ax.set_ylabel(f"{kind}/g (acting against gravity)")
        ax.set_title(f"gravity against {names[kind]}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.savefig(path, dpi=130)


def main(argv=None):
    OUT.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    rows = compute(np.linspace(1.01, 3.0, 200), np.round(np.linspace(1.1, 3.0, 20), 4))
    write_csv(rows, OUT / "exact_ranges.csv")
    plot(rows, OUT / "exact_ranges.png")
    for kind in KINDS:
        for r in (1.2, 1.5, 2.0, 3.0):
            co = nonsmooth_range(kind, r)
            ex = nonsmooth_range(kind, r, exact=True)
            print(f"{kind}  L/x0={r:<4}  corollary {co}   exact {ex}")
    print(f"run time {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
