"""Drawing a discovery: every found state's shape, stable solid, unstable dashed (as eqopt.dynamics.plot, the
figure is built without pyplot state; matplotlib is imported only here)."""

from __future__ import annotations

import math

__all__ = ["states_figure"]


def states_figure(result, path=None):
    """One panel per found state (shape, stability, energy, contacts), written to ``path`` (PNG) or returned."""
    from .plot import _finish, new_figure
    n = max(len(result.states), 1)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig = new_figure(4.2 * cols, 2.6 * rows + 0.6)
    sc = result.scene
    fig.suptitle(f"{sc.name}: L/x0 = {sc.length_ratio:.4g}, {sc.load.describe()}, N = {sc.segments}: "
                 f"{len(result.states)} equilibria ({len(result.stable)} stable)", fontsize=9)
    if not result.states:
        ax = fig.add_subplot(1, 1, 1)
        ax.text(0.5, 0.5, "no equilibrium found\n" + result.reason, ha="center", va="center", fontsize=8,
                transform=ax.transAxes, wrap=True)
        ax.set_axis_off()
    for k, s in enumerate(result.states):
        ax = fig.add_subplot(rows, cols, k + 1)
        x, y = s.nodes[:, 0], s.nodes[:, 1]
        style = "-" if s.stable.value == "stable" else "--"
        ax.plot(x, y, style, color="C0" if s.stable.value == "stable" else "C3", lw=1.4)
        for i, j in s.contacts:
            ax.plot([x[i], x[j]], [y[i], y[j]], color="k", lw=0.6)
        ax.plot([0.0, sc.x0], [0.0, sc.y0], "ks", ms=3)
        e = "" if s.energy is None else f", E {s.energy:.4g}"
        ax.set_title(f"[{s.index}] {s.stable.value}{e}\n{s.label()}", fontsize=7)
        ax.set_aspect("equal", adjustable="datalim")
        ax.tick_params(labelsize=6)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=0.86 if rows == 1 else 0.9, hspace=0.6, wspace=0.3)
    return _finish(fig, path)
