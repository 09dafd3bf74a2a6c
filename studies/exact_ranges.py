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
  the smooth symmetric arch from large h/g finds that it ends at lambda* > 1: for L/x0
  = 1.01 by the tension vanishing at the supports, for 1.05..3 at a fold (saddle-node)
  with T > 0 and no contact, i.e. the arch snaps through before its top gets flat.
  Asymmetric branches are not searched (see eqopt.theory.ranges).
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from eqopt.theory import nonsmooth_range

OUT = Path(__file__).parent / "output"
KINDS = ("p", "w", "h")


def compute(ratios_closed, ratios_h):
    """Rows (kind, L/x0, corollary lower/upper, exact lower/upper, method, note)."""
    rows = []
    for kind in KINDS:
        for r in (ratios_h if kind == "h" else ratios_closed):
            co = nonsmooth_range(kind, float(r))
            ex = nonsmooth_range(kind, float(r), exact=True)
            rows.append({"kind": kind, "length_ratio": float(r), "corollary_lower": co.lower,
                         "corollary_upper": co.upper, "exact_lower": ex.lower, "exact_upper": ex.upper,
                         "method": ex.method.value, "note": ex.note})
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
        ax.set_xlabel("L / x0")
        ax.set_ylabel(f"{kind}/g (acting against gravity)")
        ax.set_title(f"gravity against {names[kind]}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.savefig(path, dpi=130)


def main(argv=None):
    OUT.mkdir(parents=True, exist_ok=True)
    rows = compute(np.linspace(1.01, 3.0, 200), np.round(np.concatenate([[1.01, 1.05], np.linspace(1.1, 3.0, 20)]), 4))
    write_csv(rows, OUT / "exact_ranges.csv")
    plot(rows, OUT / "exact_ranges.png")
    for kind in KINDS:
        for r in (1.2, 1.5, 2.0, 3.0):
            co = nonsmooth_range(kind, r)
            ex = nonsmooth_range(kind, r, exact=True)
            print(f"{kind}  L/x0={r:<4}  corollary {co}   exact {ex}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
