"""The paper's numerical figure ("numfig") from its own method, the bead model, beside eqopt's static answers.

The paper (Section 4) hangs 100 beads (99 links) with gravity fixed and raises the other load by constant
increments and back, holding each level until the beads settle or a time cap passes.  This study does the
same with :func:`eqopt.dynamics.load_cycle` at L/x0 = 1.5 and compares every level with
:func:`eqopt.sweep` (the static solver, continued along the same ratios, up and down):

* ``numfig.png`` - the three columns (h/g increasing, h/g decreasing, p/g up): bead shapes (dotted = never
  settled) with eqopt's static shapes drawn thin black; below, the sag of both against the ratio and the
  distance between them (max node distance, in x0).
* ``levels.csv`` - every level: bead settled / contacts / sag / motion character, static status / regime /
  sag, the distance and whether the regimes agree.
* ``summary.md`` - counts of agreement, where the methods differ and why.
* ``gp_critical.gif`` / ``gp_critical_history.png`` - the g - p critical range (p/g = 1.25): the motion
  that never settles, and its kinetic energy / velocity / depth histories.

Run: ``python studies/paper_dynamics.py [--segments N] [--quick]``.  Measured at the paper's 99 links:
374 s with the 2-core machine shared at load average ~6, 635 s at ~8 (the bead model's ~2.3 million steps
cost ~30 us each on an idle core, 120-250 us under that load): over the ~5 minute budget when the machine
is crowded.  ``--quick`` (50 links, h/g step 0.3, p/g step 0.25) took 120 s at load ~5.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import eqopt  # noqa: E402
from eqopt.dynamics import DynamicsOptions, load_cycle, simulate  # noqa: E402
from eqopt.dynamics import plot as dplot  # noqa: E402
from eqopt.continuation import scene_at, sweep  # noqa: E402

OUT = ROOT / "studies" / "output" / "dynamics"
RATIO = 1.5  # L/x0, the paper's figures


def bead_regime(level) -> str:
    if not level.settled:
        return "no_equilibrium"
    return "self_contact" if level.contacts > 0 else "smooth"


def static_regime(point) -> str:
    """The static answer in the bead model's three categories (kinked / degenerate states are equilibria
    without contact: 'smooth' here means 'an equilibrium without self-contact')."""
    if point is None or not point.ok:
        return "no_equilibrium"
    regime = point.record.regime
    if regime == "self_contact":
        return "self_contact"
    if regime == "no_equilibrium":
        return "no_equilibrium"
    return "smooth"


def mid_depth(nodes, span) -> float:
    """Depth of the middle node below the chord (negative for an arch above it), in x0."""
    x, y = nodes[nodes.shape[0] // 2]
    return float(x * span[1] / span[0] - y) / span[0]


def compare(cycle, static_sweep) -> list[dict]:
    by_key = {(round(p.value, 9), p.direction): p for p in static_sweep.points}
    rows = []
    for lv in cycle.levels:
        sp = by_key.get((round(lv.value, 9), lv.direction))
        dist = float(np.max(np.linalg.norm(lv.nodes - sp.nodes, axis=1))) if sp is not None and sp.ok else np.nan
        br, sr = bead_regime(lv), static_regime(sp)
        rows.append({"parameter": cycle.parameter, "value": lv.value, "direction": lv.direction,
                     "bead_settled": lv.settled, "bead_contacts": lv.contacts,
                     "bead_depth": mid_depth(lv.nodes, cycle.scene.span),
                     "bead_hold_time": lv.hold_time, "bead_motion": lv.character.get("kind", ""),
                     "bead_period": lv.character.get("period", ""),
                     "static_status": sp.record.status if sp is not None else "", "static_regime":
                     sp.record.regime if sp is not None else "", "static_depth": mid_depth(sp.nodes, cycle.scene.span)
                     if sp is not None and sp.ok else np.nan, "distance_x0": dist, "bead_regime": br, "static_class": sr,
                     "agree": br == sr})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--segments", type=int, default=99, help="links (default 99: the paper's 100 beads)")
    ap.add_argument("--quick", action="store_true", help="50 links, coarser load steps")
    args = ap.parse_args()
    n = 50 if args.quick else args.segments
    OUT.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    base = eqopt.Scene(RATIO, (1.0, 0.0), eqopt.Gravity(1.0), segments=n, name=f"L/x0={RATIO}")
    opts = DynamicsOptions()
    # h/g up to 2.4: the contact branch persists past h/g = 1 and snaps to the inflated arch near 1.8
    # (README / paper_figures); p/g up to 2: past L/x0 = 1.5 into the arch family
    h_values = np.round(np.arange(0.0, 2.4 + 1e-9, 0.3 if args.quick else 0.15), 10)
    p_values = np.round(np.arange(0.0, 2.0 + 1e-9, 0.25 if args.quick else 0.125), 10)
    runs = {}
    log = []
    # the p/g column is run upward only (the paper shows one p/g column; halves the runtime)
    for par, values, hold, dirs in (("h", h_values, 40.0, "up-down"), ("p", p_values, 30.0, "up")):
        t = time.perf_counter()
        cyc = load_cycle(base, par, values, directions=dirs, options=opts, hold_time=hold,
                         progress=sys.stderr.isatty())
        t_dyn = time.perf_counter() - t
        t = time.perf_counter()
        st = sweep(base, par, values, directions=dirs, progress=False)
        t_static = time.perf_counter() - t
        runs[par] = (cyc, st, compare(cyc, st))
        log.append(f"{par}/g: {len(cyc.levels)} levels, bead model {t_dyn:.1f} s ({cyc.run.steps} steps), "
                   f"static sweep {t_static:.2f} s")
        print(log[-1], flush=True)

    rows = runs["h"][2] + runs["p"][2]
    with open(OUT / "levels.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    # ---- the figure: three columns ---------------------------------------------------------------
    plt = dplot._plt()
    fig, axes = plt.subplots(3, 3, figsize=(14, 10), gridspec_kw={"height_ratios": [1.4, 1, 1]})
    columns = (("h", "up", "h/g increasing"), ("h", "down", "h/g decreasing"), ("p", "up", "p/g increasing"))
    for col, (par, direction, title) in enumerate(columns):
        cyc, st, table = runs[par]
        levels = cyc.branch(direction)
        static = {(p.value, p.direction): p.nodes for p in st.points if p.ok}
        dplot.cycle_fan(axes[0, col], levels, par, static=static, vmax=max(v for v in (h_values if par == "h"
                                                                                          else p_values)))
        axes[0, col].set_title(f"{title} (bead model; black: eqopt static)", fontsize=9)
        sub = [r for r in table if r["direction"] == direction or (r["direction"] == "up" and direction == "down"
                                                                     and r["value"] == max(h_values) and par == "h")]
        sub = sorted(sub, key=lambda r: r["value"])
        v = np.array([r["value"] for r in sub])
        settled = np.array([r["bead_settled"] for r in sub])
        bead_sag = np.array([r["bead_depth"] for r in sub])
        ax = axes[1, col]
        ax.plot(v, [r["static_depth"] for r in sub], "k.-", lw=1, label="eqopt static")
        ax.plot(v[settled], bead_sag[settled], "o", ms=5, label="beads, settled")
        ax.plot(v[~settled], bead_sag[~settled], "x", ms=7, color="C3", label="beads, never settled (end)")
        ax.set_ylabel("mid-node depth below chord / x0")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        ax = axes[2, col]
        d = np.array([r["distance_x0"] for r in sub], dtype=float)
        ax.semilogy(v, np.where(np.isfinite(d), d, np.nan), "s-", ms=4)
        ax.axhline(base.link_length, color="k", ls=":", lw=0.8, label="one link l")
        for r in sub:
            if not r["agree"]:
                ax.axvline(r["value"], color="C3", alpha=0.25, lw=6)
        ax.set_xlabel(f"{par}/g")
        ax.set_ylabel("max node distance / x0")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(f"numfig from the bead model, L/x0 = {RATIO}, {n} links (red bands: regimes disagree)",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(OUT / "numfig.png", dpi=110)
    plt.close(fig)

    # ---- the g - p critical range: animation and histories --------------------------------------
    crit = scene_at(base, "p", 1.25)
    start = next(lv for lv in runs["p"][0].levels if lv.direction == "up" and lv.value <= 1.0 and
                 lv.value == max(x for x in p_values if x <= 1.0))
    t = time.perf_counter()
    mov = simulate(crit.replace(name="g - 1.25 p"), initial=start.nodes,
                   options=opts.replace(record_interval=0.1), max_time=30.0)
    log.append(f"p/g = 1.25 from the p/g = {start.value:g} state: settled={mov.settled}, "
               f"{mov.steps} steps, {time.perf_counter() - t:.1f} s")
    dplot.animate(mov.times, mov.trajectory, OUT / "gp_critical.gif", title="g - 1.25 p, L/x0 = 1.5")
    dplot.history_figure(mov, OUT / "gp_critical_history.png")

    # ---- summary ------------------------------------------------------------------------------------
    lines = [f"# numfig from the bead model (L/x0 = {RATIO}, {n} links)", "",
             f"Options: {opts}", "", *[f"- {x}" for x in log], ""]
    lines += ["| parameter | levels | regimes agree | bead never settled | static no equilibrium | "
              "median distance (both settled) / x0 |", "|---|---|---|---|---|---|"]
    for par in ("h", "p"):
        table = runs[par][2]
        d = [r["distance_x0"] for r in table if r["bead_settled"] and np.isfinite(r["distance_x0"])]
        lines.append(f"| {par}/g | {len(table)} | {sum(r['agree'] for r in table)} | "
                     f"{sum(not r['bead_settled'] for r in table)} | "
                     f"{sum(r['static_class'] == 'no_equilibrium' for r in table)} | "
                     f"{np.median(d) if d else float('nan'):.2e} |")
    lines += ["", "Disagreements:", ""]
    for r in rows:
        if not r["agree"]:
            lines.append(f"- {r['parameter']}/g = {r['value']:g} ({r['direction']}): beads {r['bead_regime']} "
                         f"(motion {r['bead_motion'] or '-'}), static {r['static_status']} / "
                         f"{r['static_regime']}, distance {r['distance_x0']:.3g}")
    lines += ["", f"Total wall time {time.perf_counter() - wall0:.0f} s."]
    (OUT / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
