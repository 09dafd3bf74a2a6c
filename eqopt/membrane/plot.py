"""Figures of a membrane result (matplotlib Agg, no pyplot state; never solves anything).

:func:`figure` draws three panels: the meridian (wrinkled nodes and kinks marked, the pattern radius
R0 dashed), a 3-D view of the surface of revolution with wrinkled bands shaded, and the stress
resultants T1 (per link) and T2 (per node) along the material arc length.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

__all__ = ["figure"]


def _new(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def figure(res, path=None, *, n_theta: int = 48):
    """The three-panel figure of ``res`` (a :class:`~eqopt.membrane.MembraneResult`); saved to ``path``
    (atomically, PNG) and the path returned, or the Figure when ``path`` is None."""
    r, z, m = res.r, res.z, res.membrane
    fig = _new(13.0, 4.4)
    ax = fig.add_subplot(1, 3, 1)
    rr, zz = r, z
    if m.mirrored:  # draw the mirror sheet too
        from .scene import Seam
        z0 = m.start.z if isinstance(m.start, Seam) else m.end.z
        rr = np.concatenate([r, r[::-1]])
        zz = np.concatenate([z, 2 * z0 - z[::-1]])
    ax.plot(rr, zz, "-", color="#1f4e8c", lw=1.5, label="meridian")
    ax.plot(-rr, zz, "-", color="#1f4e8c", lw=0.6, alpha=0.4)
    w = res.wrinkled
    ax.plot(r[w], z[w], "o", ms=3, color="#e0533d", label="wrinkled (T2 = 0)")
    if res.kinks.size:
        ax.plot(r[res.kinks], z[res.kinks], "k^", ms=7, label="kink")
    ax.set_aspect("equal")
    ax.set_xlabel("r")
    ax.set_ylabel("z")
    ax.set_title(f"{m.name}: N = {res.N}, {res.status.value}")
    ax.legend(fontsize=7, loc="best")

    ax3 = fig.add_subplot(1, 3, 2, projection="3d")
    th = np.linspace(0.0, 2 * np.pi, n_theta)
    R, TH = np.meshgrid(rr, th)
    Z = np.meshgrid(zz, th)[0]
    wr = np.concatenate([w, w[::-1]]) if m.mirrored else w
    colors = np.where(np.meshgrid(wr, th)[0], 0.85, 0.35)
    import matplotlib.cm as cm
    ax3.plot_surface(R * np.cos(TH), R * np.sin(TH), Z, facecolors=cm.coolwarm(colors), linewidth=0,
                     antialiased=False, shade=True, rstride=1, cstride=1)
    for k in res.kinks:   # a kink is a ring: draw it
        ax3.plot(r[k] * np.cos(th), r[k] * np.sin(th), np.full(th.size, z[k]), "k-", lw=1.2)
    ax3.set_box_aspect((1, 1, max(np.ptp(zz) / max(2 * np.max(rr), 1e-12), 0.05)))
    ax3.set_title("surface (red: wrinkled, black rings: kinks)", fontsize=9)
    ax3.set_axis_off()

    axt = fig.add_subplot(1, 3, 3)
    sm = 0.5 * (res.s[1:] + res.s[:-1])
    axt.plot(sm, res.T1, "-", label="T1 meridian [N/m]")
    axt.plot(res.s, res.T2, ".-", ms=3, label="T2 hoop [N/m]")
    axt.set_xlabel("material arc length s")
    axt.set_ylabel("stress resultant")
    axt.legend(fontsize=7)
    axt.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0, 1, 0.94))   # room for the 3-D panel's title
    if path is None:
        return fig
    path = os.fspath(path)
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(suffix=".png", dir=d)
    os.close(fd)
    try:
        fig.savefig(tmp, format="png")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path
