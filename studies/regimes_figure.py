"""One representative of every regime, solved through the public API, in one figure.

    python studies/regimes_figure.py          # writes regimes.png and regimes.json into --out DIR
    python studies/regimes_figure.py --scan   # also scans p/g, w/g inside the critical ranges for
                                              # N = 40, 50, 100 -> DIR/regimes.scan.txt

``--out`` defaults to studies/output/new/ (not tracked by git); ``--out studies/output`` refreshes the
committed figure the README shows.

Panels (all L/x0 = 1.5, supports (0, 0) and (1, 0)):

1. smooth          gravity against bridge load, p/g = 0.5 (equations back-end)
2. kinked          p/g = 1.52, just above L/x0: the upward wedge, one kink at the apex
3. self-contact    gravity against pressure, h/g = 0.85 (auto = nlp): the double strand
4. ground contact  gravity, string resting on the ground y = -0.25 (auto = socp)
5. degenerate      p/g = 1.2, N = 50: vertical strands + a zero-tension V at +-theta_p
6. no equilibrium  gravity against wind, w/g = 2.0 (inside the exact range (1, cosh z)):
                   the sign-free solution of the equations, compressive links in red

Shapes are coloured by tension (relative to the panel's largest), kinks are
red crosses, self-contact pairs grey segments, ground contacts black dots.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from eqopt.loads import Bridge, Gravity, Pressure, Wind  # noqa: E402
from eqopt.scene import Ground, Scene  # noqa: E402
from eqopt.solve import solve  # noqa: E402

#: default output folder: not tracked by git, so a run never overwrites the committed figures unless asked
DEFAULT_OUT = ROOT / "studies" / "output" / "new"


def cases():
    L = 1.5
    return [
        ("smooth: g - p, p/g = 0.5", Scene(L, (1, 0), Gravity(1) - Bridge(0.5), segments=100)),
        ("kinked: g - p, p/g = 1.52 (wedge)", Scene(L, (1, 0), Gravity(1) - Bridge(1.52), segments=100)),
        ("self-contact: g - h, h/g = 0.85", Scene(L, (1, 0), Gravity(1) - Pressure(0.85), segments=100)),
        ("ground contact: g on y = -0.25", Scene(1.3, (1, 0), Gravity(1), segments=100, ground=Ground(-0.25))),
        ("degenerate: g - p, p/g = 1.2, N = 50", Scene(L, (1, 0), Gravity(1) - Bridge(1.2), segments=50)),
        ("no equilibrium: g - w, w/g = 2.0", Scene(L, (1, 0), Gravity(1) - Wind(2.0), segments=60)),
    ]


def draw(ax, res, title):
    nodes, T = res.nodes, res.tension
    tmax = max(float(np.max(np.abs(T))), 1e-300)
    segs = np.stack([nodes[:-1], nodes[1:]], axis=1)
    lc = LineCollection(segs, cmap="viridis", linewidths=2.5)
    lc.set_array(np.clip(T / tmax, 0, 1))
    lc.set_clim(0, 1)
    ax.add_collection(lc)
    for c in res.contacts:
        p, q = nodes[c.i], nodes[c.j]
        ax.plot([p[0], q[0]], [p[1], q[1]], color="0.5", lw=0.8)
    if res.scene.ground is not None:
        g = res.scene.ground
        xs = np.array([-0.1, 1.1])
        n = np.asarray(g.normal)
        ys = g.point[1] - (xs - g.point[0]) * n[0] / n[1]
        ax.fill_between(xs, ys, ys - 0.08, color="0.85")
        on = [oc.node for oc in res.obstacle_contacts]
        ax.plot(nodes[on, 0], nodes[on, 1], "k.", ms=3)
    if len(res.kinks):
        ax.plot(nodes[res.kinks, 0], nodes[res.kinks, 1], "rx", ms=8, mew=2)
    ax.plot([0, res.scene.x0], [0, res.scene.y0], "ks", ms=4)
    _finish_axes(ax, title)
    return lc


def _finish_axes(ax, title):
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x / x0", fontsize=8)
    ax.set_ylabel("y / x0", fontsize=8)
    ax.set_aspect("equal")
    ax.margins(0.08)
    ax.autoscale_view()


def draw_none(ax, res, title):
    """No equilibrium: draw the sign-free solution (all links taut, any sign), compression in red."""
    ev = res.evidence
    if ev.get("sign_free_nodes") is None:
        ax.text(0.5, 0.5, "no equilibrium\n(sign-free solve failed)", ha="center", transform=ax.transAxes)
        return
    nodes = np.asarray(ev["sign_free_nodes"]) * res.scene.x0
    T = np.asarray(ev["sign_free_tension"])
    segs = np.stack([nodes[:-1], nodes[1:]], axis=1)
    colors = np.where(T < 0, "tab:red", "tab:blue")
    ax.add_collection(LineCollection(segs, colors=colors, linewidths=2.5))
    ax.plot([0, res.scene.x0], [0, res.scene.y0], "ks", ms=4)
    ax.text(0.5, 0.04, f"best residual with T>=0: {ev['best_force_residual']:.2g} nodal loads\n"
            f"red: compression needed ({len(ev['compressive_links'] or [])} links)",
            transform=ax.transAxes, ha="center", fontsize=7)
    _finish_axes(ax, title)


def main(OUT: Path = DEFAULT_OUT):
    OUT.mkdir(parents=True, exist_ok=True)
    print(f"writing into {OUT}", flush=True)
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.2))
    summary = []
    lc = None
    for ax, (title, sc) in zip(axes.ravel(), cases()):
        res = solve(sc)
        label = f"{title}\n[{res.status.value} / {res.method}]"
        if res.status.value == "no_equilibrium":
            draw_none(ax, res, label)
        else:
            lc = draw(ax, res, label)
        summary.append({"case": title, "status": res.status.value, "regime": res.regime.value,
                        "method": res.method, "kinks": [int(k) for k in res.kinks],
                        "self_contacts": len(res.contacts), "obstacle_contacts": len(res.obstacle_contacts),
                        "min_tension": res.min_tension, "force_residual": res.residuals.force,
                        "family_dimension": res.regime_evidence.get("family_dimension"),
                        "best_force_residual": res.evidence.get("best_force_residual")})
        print(f"{title:40s} {res.status.value:15s} {res.regime.value:15s} {res.method}")
    if lc is not None:
        cax = fig.add_axes([0.89, 0.2, 0.015, 0.6])
        cb = fig.colorbar(lc, cax=cax)
        cb.set_label("T / max T")
    fig.suptitle("eqopt regimes (L/x0 = 1.5 unless stated; kinks: red x; contacts: grey / black dots)")
    fig.subplots_adjust(left=0.05, right=0.86, top=0.86, bottom=0.08, wspace=0.22, hspace=0.45)
    fig.savefig(OUT / "regimes.png", dpi=130)
    (OUT / "regimes.json").write_text(json.dumps(summary, indent=2))
    return summary


def scan(path=DEFAULT_OUT / "regimes.scan.txt"):
    """Status and regime of g - p and g - w inside (and at the edges of) the critical ranges, L/x0 = 1.5."""
    import time
    lines = ["kind N lam status regime min_tension force_residual best_force_residual family_dim "
             "zero_tension_links slack_links zigzag_kinks kinks seconds"]
    for kind, lams in (("p", [1.05, 1.1, 1.2, 1.25, 1.3, 1.4, 1.45]), ("w", [1.2, 1.5, 2.0, 2.5, 2.6, 2.7])):
        for N in (40, 50, 100):
            for lam in lams:
                load = Gravity(1) - (Bridge(lam) if kind == "p" else Wind(lam))
                t = time.perf_counter()
                r = solve(Scene(1.5, (1, 0), load, segments=N))
                ev = r.regime_evidence
                lines.append(" ".join(str(v) for v in (
                    kind, N, lam, r.status.value, r.regime.value, f"{r.min_tension:.3g}",
                    f"{r.residuals.force:.2g}", f"{r.evidence.get('best_force_residual', float('nan')):.3g}",
                    ev.get("family_dimension"), len(ev.get("zero_tension_links", []) or []),
                    len(ev.get("slack_links", []) or []), ev.get("zigzag_kinks"), len(r.kinks),
                    f"{time.perf_counter() - t:.1f}")))
                print(lines[-1], flush=True)
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help=f"output folder (default {DEFAULT_OUT.relative_to(ROOT)}; studies/output holds the "
                         "committed figure)")
    ap.add_argument("--scan", action="store_true", help="also write the critical-range scan table")
    args = ap.parse_args()
    main(args.out)
    if args.scan:
        scan(args.out / "regimes.scan.txt")
