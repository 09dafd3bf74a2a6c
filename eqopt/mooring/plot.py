"""Figures of solved mooring systems: the seabed, every line's segments (one colour each), clump weights and
buoys at joints and points, anchors, fairleads and free points; and the tension along each line.

Presentation only: it reads a :class:`~eqopt.mooring.system.SystemResult` and draws; nothing here solves.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["system_figure"]

SEGMENT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf")


def _line_points(st, spec, n_per_segment=80):
    """Global x, z of every segment of a solved line, and its joints' positions (s, x, z)."""
    prof = st.info["profile"]
    rA = st.origin
    out = []
    s0 = 0.0
    inset = 1e-9 * spec.length          # just inside the segment: a point load makes the tension jump at a joint
    for seg in spec.segments:
        s = np.linspace(s0 + inset, s0 + seg.length - inset, n_per_segment)
        x, z = prof.position_at(s)
        out.append((rA[0] + st.sign * x, rA[1] + z, s, prof.tension_at(s)))
        s0 += seg.length
    return out


def system_figure(res, path, *, title: str | None = None) -> Path:
    """Draw the solved system ``res`` to ``path`` (PNG): the profile with seabed and point loads above, the
    tension along each line below (segment joints marked)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sysm = res.system
    xs = [p[0] for p in res.positions.values()]
    zs = [p[1] for p in res.positions.values()]
    span = max(max(xs) - min(xs), 1.0)
    x_lo, x_hi = min(xs) - 0.05 * span, max(xs) + 0.05 * span
    z_lo = min(zs) if sysm.depth is None else min(min(zs), sysm.seabed_z(x_lo), sysm.seabed_z(x_hi))
    # the profile panel's height follows the data's aspect (drawn to scale), within reason
    h_top = min(max(8.0 * (max(zs) - z_lo + 0.15 * span) / (1.1 * span), 2.5), 6.0)
    fig, (ax, axT) = plt.subplots(2, 1, figsize=(9.0, h_top + 3.2),
                                  gridspec_kw=dict(height_ratios=[h_top, 2.2]))
    if sysm.depth is not None:
        xb = np.array([x_lo, x_hi])
        zb = np.array([sysm.seabed_z(x) for x in xb])
        bottom = min(zb.min(), min(zs)) - 0.04 * span
        ax.fill_between(xb, zb, bottom, color="#d8c8a0", zorder=0)
        ax.plot(xb, zb, color="#7a6235", lw=1.2, zorder=1, label="seabed")
    legend_done = set()
    colour = 0
    for ln in sysm.lines:
        st = res.lines[ln.name]
        spec = st.spec
        pieces = _line_points(st, spec)
        for i, (x, z, s, T) in enumerate(pieces):
            seg = spec.segments[i]
            label = f"{ln.name}: {seg.name or f'segment {i + 1}'}"
            c = SEGMENT_COLOURS[colour % len(SEGMENT_COLOURS)]
            colour += 1
            ax.plot(x, z, color=c, lw=2.0, zorder=3, label=label)
            axT.plot(s, T / 1e3, color=c, lw=1.6)
        for p in spec.points:
            x, z, s, _ = pieces[p.joint - 1]
            _point_load(ax, x[-1], z[-1], p.weight, p.buoyancy, legend_done)
            axT.axvline(s[-1], color="0.7", lw=0.8, ls=":")
        axT.annotate(ln.name, (pieces[-1][2][-1], pieces[-1][3][-1] / 1e3), fontsize=8, ha="right",
                     va="bottom")
    for p in sysm.points:
        x, z = res.positions[p.name]
        if p.fixed:
            on_bed = sysm.depth is not None and abs(z - sysm.seabed_z(x)) < 1e-6 * span
            marker, lab = ("^", "anchor") if on_bed else ("s", "fixed point (fairlead)")
            ax.plot(x, z, marker, color="k", ms=8, zorder=5, label=None if lab in legend_done else lab)
            legend_done.add(lab)
        else:
            ax.plot(x, z, "o", mfc="white", mec="k", ms=5, zorder=7,
                    label=None if "free point" in legend_done else "free point")
            legend_done.add("free point")
            _point_load(ax, x, z, p.weight, p.buoyancy, legend_done)
        right = x > 0.5 * (x_lo + x_hi)
        ax.annotate(p.name, (x, z), textcoords="offset points", xytext=(-6 if right else 6, 6), fontsize=8,
                    ha="right" if right else "left")
    ax.margins(x=0.0)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(title or "mooring system")
    ax.legend(fontsize=7, loc="best", ncol=2)
    axT.set_xlabel("unstretched arc length s from the line's start [m]")
    axT.set_ylabel("effective tension [kN]")
    axT.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _point_load(ax, x, z, weight, buoyancy, done):
    if weight > 0.0:
        ax.plot(x, z, "v", color="#444444", ms=11, zorder=4, label=None if "clump weight" in done else "clump weight")
        done.add("clump weight")
    if buoyancy > 0.0:
        ax.plot(x, z, "o", color="#f2c200", mec="k", ms=12, zorder=6, label=None if "buoy" in done else "buoy")
        done.add("buoy")
