"""Figures and animations of bead-model runs (reads results; never runs the model)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["history_figure", "cycle_fan", "animate"]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def history_figure(result, path) -> Path:
    """Kinetic energy, largest velocity component and the middle bead's depth against time."""
    plt = _plt()
    fig, ax = plt.subplots(3, 1, figsize=(7, 6.5), sharex=True)
    t = result.history_time
    ke, vm = result.kinetic_energy, result.max_velocity
    ax[0].semilogy(t[ke > 0], ke[ke > 0])  # the start from rest has none
    ax[0].set_ylabel("kinetic energy")
    ax[1].semilogy(t[vm > 0], vm[vm > 0])
    ax[1].axhline(result.options.velocity_tol, color="k", ls=":", lw=0.8, label="settling threshold")
    ax[1].set_ylabel("max |v component|")
    ax[1].legend(fontsize=8)
    ax[2].plot(t, result.depth_history)
    ax[2].set_ylabel("mid-bead depth / x0")
    ax[2].set_xlabel("time  [sqrt(rho x0 / q)]")
    fig.suptitle(f"{result.scene.name}: {'settled' if result.settled else 'not settled'}", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def cycle_fan(ax, levels, parameter: str, *, cmap="viridis", static=None, vmax=None) -> None:
    """Draw the final shapes of ``levels`` (settled solid, unsettled dotted) on ``ax``; ``static`` maps a
    level's (value, direction) to eqopt's static nodes, drawn thin black."""
    plt = _plt()
    values = [lv.value for lv in levels]
    top = vmax if vmax is not None else (max(values) if values else 1.0)
    colors = plt.get_cmap(cmap)
    for lv in levels:
        c = colors(lv.value / top if top else 0.0)
        ax.plot(lv.nodes[:, 0], lv.nodes[:, 1], color=c, lw=1.2, ls="-" if lv.settled else ":")
        if static is not None and (lv.value, lv.direction) in static:
            s = static[(lv.value, lv.direction)]
            ax.plot(s[:, 0], s[:, 1], color="k", lw=0.5, alpha=0.7)
    ax.set_aspect("equal")
    ax.set_xlabel("x / x0")
    ax.set_ylabel("y / x0")
    ax.grid(alpha=0.3)
    sm = plt.cm.ScalarMappable(cmap=colors, norm=plt.Normalize(0.0, top))
    plt.colorbar(sm, ax=ax, shrink=0.7, label=f"{parameter}/g")


def animate(times, frames, path, *, title: str = "", fps: int = 20, max_frames: int = 200) -> Path:
    """A GIF (matplotlib.animation + PillowWriter) of a decimated trajectory ``frames`` (K, N+1, 2)."""
    plt = _plt()
    from matplotlib.animation import FuncAnimation, PillowWriter
    frames = np.asarray(frames)
    times = np.asarray(times)
    pick = np.unique(np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).astype(int))
    lo, hi = frames.reshape(-1, 2).min(axis=0), frames.reshape(-1, 2).max(axis=0)
    pad = 0.05 * max(hi - lo)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    line, = ax.plot([], [], "o-", ms=2, lw=1)
    label = ax.set_title("")

    def draw(k):
        i = pick[k]
        line.set_data(frames[i, :, 0], frames[i, :, 1])
        label.set_text(f"{title}  t = {times[i]:.2f}")
        return line, label

    anim = FuncAnimation(fig, draw, frames=len(pick), blit=False)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path
