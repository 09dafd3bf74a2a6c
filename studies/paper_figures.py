"""Reproduce the paper's figures with eqopt (writes PNGs and a short index to --out, default studies/output/new/).

* ``paper_gh_bifurcation.png`` - Fig. "mainfig", g - h column: critical roots alpha* = +-arccos(h/g)
  against h/g with the Corollary 3 range shaded and the exact range dotted, overlaid with the measured
  end slope, sag and min tension of a sweep up and down (the tent, L/x0 = 1.5, N = 100).
* ``paper_gh_bifurcation_wide.png`` / ``paper_gh_fan_wide.png`` - the tent swept to h/g = 2.4 and back:
  the self-contact branch persists to h/g = 1.8 and snaps to the inflated arch; the arch persists down to
  1.5 and snaps back (the paper's up/down difference).
* ``paper_gh_bifurcation_L1.1.png`` - the same for L/x0 = 1.1, where the hanging string snaps through
  to the inflated one and back at a lower ratio (a hysteresis loop with branch jumps).
* ``paper_gp_bifurcation.png`` - g - p column: roots +-pi/2 and +-arccos(g/p); below p/g = 1 the sagging
  family, above L/x0 the arch family (swept down from p/g = 2.4), and no equilibrium in between.
* ``paper_limiting_shapes.png`` - limiting geometries: g - h at h/g = 0, x0/L (downward wedge),
  inside the range (self-contact), 1 and above; g - p near 1 (flat, vertical ends) and near L/x0 (upward
  wedge / arch).
* ``paper_simulation.png`` - Fig. "numfig" analogue: shape fans for h/g increasing, h/g decreasing and
  p/g (increasing below the range, decreasing above it).
* ``paper_phase_gh.png`` / ``paper_phase_gp.png`` - phase portraits [alpha, T] with critical lines.
* ``paper_regimes_gh.png`` - regime map over (h/g, L/x0) with Corollary 3 and exact boundaries.

Run: ``python studies/paper_figures.py [--out DIR]`` (default ``studies/output/new/``, not tracked by git;
``--out studies/output`` refreshes the tracked figures the README shows; a few minutes: the exact g - h ranges and the bridge-load
solves near the critical range are the slow parts).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import eqopt  # noqa: E402
from eqopt import plot  # noqa: E402
from eqopt.continuation.grids import grid, write_grid_table  # noqa: E402
from eqopt.continuation.sweeps import sweep  # noqa: E402
from matplotlib import cm  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402

#: default output folder: not tracked by git, so a run never overwrites the committed figures unless asked
DEFAULT_OUT = ROOT / "studies" / "output" / "new"


def _fan(ax, pts, norm, title):
    for p in pts:
        if p.ok:
            ax.plot(p.nodes[:, 0], p.nodes[:, 1], color=cm.viridis(norm(p.value)), lw=0.9)
    ax.set_xlabel("x / x0")
    ax.set_ylabel("y / x0")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"output folder (default {DEFAULT_OUT.relative_to(ROOT)}; studies/output holds the "
                         "committed figures)")
    OUT = ap.parse_args(argv).out
    OUT.mkdir(parents=True, exist_ok=True)
    print(f"writing into {OUT}", flush=True)
    t0 = time.perf_counter()
    log = []
    tent = eqopt.builtin_scene("tent")

    gh = sweep(tent, "h", np.linspace(0.0, 1.2, 61), directions="up-down", progress=False)
    log.append(gh.summary())
    plot.bifurcation(gh, OUT / "paper_gh_bifurcation.png")
    plot.phase_portrait(gh, OUT / "paper_phase_gh.png", title="g - h, L/x0 = 1.5: [alpha, T] along h/g up")

    wide = sweep(tent, "h", np.linspace(0.0, 2.4, 49), directions="up-down", progress=False)
    log.append(wide.summary())
    plot.bifurcation(wide, OUT / "paper_gh_bifurcation_wide.png",
                     title="tent: g - h, L/x0 = 1.5, N = 100, h/g up to 2.4: the hysteresis loop")
    plot.shape_fan(wide, OUT / "paper_gh_fan_wide.png", every=2)

    short = tent.replace(length=1.1)
    gh11 = sweep(short, "h", np.linspace(0.0, 1.6, 33), directions="up-down", progress=False)
    log.append(gh11.summary())
    plot.bifurcation(gh11, OUT / "paper_gh_bifurcation_L1.1.png")

    grav = tent.replace(load=eqopt.Gravity(1.0))
    gp_low = sweep(grav, "p", np.linspace(0.0, 0.96, 25), directions="up-down", progress=False)
    gp_high = sweep(grav, "p", np.linspace(1.56, 2.4, 15), directions="down-up", progress=False)
    # inside the critical range [1, L/x0]: no tensile equilibrium (or a degenerate family where the link counts
    # fit); the O(N) equations back-end answers each point in about a second
    gp_mid = sweep(grav, "p", np.linspace(1.0, 1.5, 11), directions="up", progress=False)
    log.append(gp_low.summary())
    log.append(gp_mid.summary())
    log.append(gp_high.summary())
    plot.bifurcation([gp_low, gp_mid, gp_high], OUT / "paper_gp_bifurcation.png",
                     title="tent span, g - p, L/x0 = 1.5, N = 100 (1 <= p/g <= L/x0: degenerate families or no equilibrium)")
    plot.phase_portrait(gp_low, OUT / "paper_phase_gp.png", title="g - p, L/x0 = 1.5: [alpha, T] below p/g = 1")

    # limiting shapes
    fig = plot.new_figure(10.0, 4.2)
    ax_h, ax_p = fig.subplots(1, 2)
    up = {round(p.value, 6): p for p in gh.branch("up")}
    for lam, lab in ((0.0, "h/g = 0 (catenary)"), (0.66, "h/g = 0.66 ~ x0/L (downward wedge)"),
                     (0.84, "h/g = 0.84 (self-contact)"), (1.0, "h/g = 1"), (1.2, "h/g = 1.2")):
        p = up[round(lam, 6)]
        ax_h.plot(p.nodes[:, 0], p.nodes[:, 1], lw=1.1, label=lab)
    ax_h.set_title("g - h limiting geometries (h/g up), L/x0 = 1.5", fontsize=9)
    lowp = gp_low.branch("up")[-1]
    highp = gp_high.branch("down")[-1]
    ax_p.plot(lowp.nodes[:, 0], lowp.nodes[:, 1], lw=1.1, label=f"p/g = {lowp.value:.2f} (flat, steep ends)")
    ax_p.plot(highp.nodes[:, 0], highp.nodes[:, 1], lw=1.1, label=f"p/g = {highp.value:.2f} (upward wedge)")
    ax_p.set_title("g - p limiting geometries, L/x0 = 1.5", fontsize=9)
    for ax in (ax_h, ax_p):
        ax.set_xlabel("x / x0")
        ax.set_ylabel("y / x0")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "paper_limiting_shapes.png")

    # simulation-figure analogue: fans
    fig = plot.new_figure(12.0, 4.4)
    axes = fig.subplots(1, 3)
    nh = Normalize(0.0, 1.2)
    _fan(axes[0], gh.branch("up"), nh, "h/g increasing 0 -> 1.2")
    _fan(axes[1], gh.branch("down"), nh, "h/g decreasing 1.2 -> 0")
    npn = Normalize(0.0, 2.4)
    _fan(axes[2], gp_low.branch("up") + gp_high.branch("down"), npn,
         "p/g: 0 -> 0.96 and 2.4 -> 1.56 (no tensile state in [1, 1.5])")
    fig.colorbar(cm.ScalarMappable(norm=nh, cmap=cm.viridis), ax=list(axes[:2]), label="h/g", shrink=0.8)
    fig.colorbar(cm.ScalarMappable(norm=npn, cmap=cm.viridis), ax=axes[2], label="p/g", shrink=0.8)
    fig.savefig(OUT / "paper_simulation.png")

    # regime map
    g = grid(tent, "h", np.linspace(0.0, 1.3, 27), [1.1, 1.25, 1.5, 1.75, 2.0], directions="up-down",
             progress=False)
    write_grid_table(g, OUT / "paper_regimes_gh.csv")
    log.append(g.summary())
    plot.regime_map(g, OUT / "paper_regimes_gh.png")
    plot.regime_map(g, OUT / "paper_regimes_gh_down.png", direction="down")

    log.append(f"total {time.perf_counter() - t0:.1f} s")
    (OUT / "paper_figures.txt").write_text("\n\n".join(log) + "\n")
    print("\n\n".join(log))


if __name__ == "__main__":
    main()
