"""Figures from results and result files (matplotlib, Agg; never solves anything).

* :func:`bifurcation` - the paper's bifurcation diagram (critical roots alpha*
  of f_n against the load ratio, Corollary range shaded) overlaid with the
  measured end slope, sag and minimum tension of a sweep, both directions.
* :func:`shape_fan` - the shapes of a sweep coloured by the ratio, one panel
  per direction.
* :func:`phase_portrait` - the [alpha, T] plane with the critical lines
  alpha = alpha*_k and the discrete solutions' (alpha_i, T_i).
* :func:`regime_map` - regimes of a grid over (ratio, L/x0) with the
  Corollary and exact range boundaries.
* :func:`solution` - one equilibrium: shape (kinks, contacts marked) and the
  tension along the arc (used by ``eqopt solve --plot``).

Every function takes a result object or a folder written by
:mod:`eqopt.io` / :mod:`eqopt.grid`, draws on a fresh Agg figure (no pyplot
state, no global backend switch) and, given ``path``, saves a PNG and returns
the path; otherwise it returns the figure.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
from matplotlib import cm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .loads import Load

__all__ = ["bifurcation", "shape_fan", "phase_portrait", "regime_map", "solution", "sweep_figures"]

_DIR_STYLE = {"up": dict(ls="-", marker="o", ms=2.5), "down": dict(ls="--", marker="s", ms=2.5, mfc="none")}
_DIR_COLOR = {"up": "tab:blue", "down": "tab:red"}
_LABEL = {"h": "h/g", "p": "p/g", "w": "w/g", "L": "L/x0"}
_REGIME_COLORS = {"smooth": "#4c9be8", "kinked": "#f2b134", "self_contact": "#e0533d", "ground_contact": "#8a5ac2",
                  "degenerate": "#6b6b6b", "no_equilibrium": "#f0f0f0", "unknown": "#000000"}


def _figure(w=7.0, h=5.0) -> Figure:
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _finish(fig: Figure, path):
    if path is None:
        return fig
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _as_sweep(obj):
    if isinstance(obj, (str, Path)):
        from .sweep import load_sweep
        return load_sweep(obj)
    return obj


def _as_grid(obj):
    if isinstance(obj, (str, Path)):
        from .grid import load_grid
        return load_grid(obj)
    return obj


# ---------------------------------------------------------------------------
# theory lookups (critical roots and ranges come from eqopt.theory)
# ---------------------------------------------------------------------------
def _ratio_load(scene, parameter: str, ratio: float) -> Load:
    load = scene.load  # the theory's part: slope-only terms (a non-uniform weight has no critical roots)
    slope = Load(terms=tuple(t for t in load.terms if t.is_slope_only))
    return slope.with_intensity(parameter, -ratio * load.intensity("g"))


def _critical_roots(load: Load) -> np.ndarray:
    from .theory import critical_roots
    return np.asarray(critical_roots(load), dtype=float)


def _root_branches(scene, parameter, ratios):
    """Critical roots alpha* in [-pi, pi] on a fine ratio grid, as (ratio, root) point sets."""
    xs, ys = [], []
    for lam in ratios:
        try:
            roots = _critical_roots(_ratio_load(scene, parameter, lam))
        except ValueError:  # e.g. the load vanishes identically at this ratio
            continue
        xs += [lam] * len(roots)
        ys += list(roots)
    return np.array(xs), np.array(ys)


def _nonsmooth(parameter, length_ratio, exact):
    """(lower, upper) of eqopt.theory's range without smooth solutions, or None."""
    from .grid import nonsmooth_interval
    return nonsmooth_interval(parameter, length_ratio, exact)


# ---------------------------------------------------------------------------
# sweeps
# ---------------------------------------------------------------------------
def bifurcation(sweep, path=None, *, title: str | None = None):
    """Bifurcation diagram with measured end slope, sag and min tension (up solid, down dashed).

    ``sweep``: a sweep result or folder, or a list of them (same scene and parameter, e.g. the two
    sides of a critical range swept separately).
    """
    many = [_as_sweep(s) for s in (sweep if isinstance(sweep, (list, tuple)) else [sweep])]
    res = many[0]
    par = res.parameter
    if par == "L":
        raise ValueError("bifurcation diagrams are drawn over a load ratio (h, p or w), not L/x0")
    fig = _figure(7.0, 8.0)
    ax0, ax1, ax2 = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1.4, 1, 1]})
    lo = min(min(r.values) for r in many)
    hi = max(max(r.values) for r in many)
    pad = 0.02 * (hi - lo or 1.0)
    fine = np.linspace(lo - pad, hi + pad, 801)
    xs, ys = _root_branches(res.scene, par, fine)
    ax0.plot(xs, ys, ".", ms=1.2, color="k", label=r"critical roots $\alpha^\star$ ($f_n=0$)")
    Lr = res.scene.length_ratio
    rng, ex = _nonsmooth(par, Lr, False), _nonsmooth(par, Lr, True)
    for ax in (ax0, ax1, ax2):
        if rng:
            ax.axvspan(*rng, color="0.85", zorder=0)
        if ex:
            for v in ex:
                ax.axvline(v, color="0.4", lw=0.8, ls=":")
    labelled = set()
    for one in many:
        for direction in ("up", "down"):
            pts = [p for p in one.branch(direction) if p.ok]
            if not pts:
                continue
            v = np.array([p.value for p in pts])
            lab = direction not in labelled
            labelled.add(direction)
            st = dict(_DIR_STYLE[direction], color=_DIR_COLOR[direction], lw=1.2)
            a0 = np.array([p.slopes[0] for p in pts])
            ax0.plot(v, a0, **st, label=rf"end slope $\alpha(0)$, {par}/g {direction}" if lab else None)
            ax0.plot(v, -a0, **dict(st, alpha=0.35))
            ax1.plot(v, [p.record.sag - p.record.rise for p in pts], **st, label=direction if lab else None)
            ax2.plot(v, [p.record.min_tension for p in pts], **st, label=direction if lab else None)
            jumps = [p for p in pts if p.record.branch_jump]
            if jumps:
                ax1.plot([p.value for p in jumps], [p.record.sag - p.record.rise for p in jumps], "k*", ms=9,
                         label=f"branch jump ({direction})")
            none = [p.value for p in one.points if p.direction == direction and p.record.status == "no_equilibrium"]
            if none:
                ax2.plot(none, np.zeros(len(none)), "x", color=_DIR_COLOR[direction], ms=6,
                         label=f"no equilibrium ({direction})")
    ax0.set_ylabel(r"$\alpha$ [rad]")
    ax0.set_ylim(-np.pi - 0.1, np.pi + 0.1)
    ax0.set_yticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi])
    ax0.set_yticklabels([r"$-\pi$", r"$-\pi/2$", "0", r"$\pi/2$", r"$\pi$"])
    ax0.legend(fontsize=7, loc="lower left")
    ax1.set_ylabel("sag - rise\n(below - above chord)")
    ax1.legend(fontsize=7)
    ax2.set_ylabel("min tension")
    ax2.set_xlabel(_LABEL[par] + "  (grey: Corollary range; dotted: exact range)")
    for ax in (ax0, ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle(title or f"{res.scene.name}: g - {par}, L/x0 = {Lr:.4g}, N = {res.scene.segments}")
    fig.tight_layout()
    return _finish(fig, path)


def shape_fan(sweep, path=None, *, directions=None, every: int = 1, title: str | None = None):
    """Shapes coloured by the parameter value, one panel per direction."""
    res = _as_sweep(sweep)
    dirs = directions or [d for d in ("up", "down") if any(p.direction == d for p in res.points)]
    fig = _figure(4.2 * len(dirs) + 1.0, 4.2)
    axes = np.atleast_1d(fig.subplots(1, len(dirs), squeeze=False)[0])
    norm = Normalize(min(res.values), max(res.values))
    cmap = cm.viridis
    for ax, d in zip(axes, dirs):
        pts = res.branch(d)[::every]
        for p in pts:
            if not p.ok:
                continue
            ax.plot(p.nodes[:, 0], p.nodes[:, 1], color=cmap(norm(p.value)), lw=0.9)
            for i, j, _ in np.asarray(p.contacts).reshape(-1, 3):
                a, b = p.nodes[int(i)], p.nodes[int(j)]
                ax.plot([a[0], b[0]], [a[1], b[1]], color="k", lw=0.6, alpha=0.5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{_LABEL[res.parameter]} {d}")
        ax.set_xlabel("x")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), label=_LABEL[res.parameter])
    fig.suptitle(title or f"{res.scene.name}: shapes along the sweep")
    return _finish(fig, path)


def phase_portrait(obj, path=None, *, every: int | None = None, title: str | None = None):
    """[alpha, T] plane: critical lines alpha = alpha*_k and the discrete (alpha_i, T_i).

    ``obj``: an Equilibrium, a sweep result or a sweep folder (then up to ~8
    points of the up branch, coloured by the ratio).
    """
    from .result import Equilibrium
    fig = _figure(7.0, 4.8)
    ax = fig.subplots()
    if isinstance(obj, Equilibrium):
        items = [(None, obj.slopes, obj.tension, obj.kinks)]
        load, lab = obj.scene.load, None
        norm = None
    else:
        res = _as_sweep(obj)
        pts = [p for p in res.branch("up") if p.ok] or [p for p in res.points if p.ok]
        step = every or max(1, len(pts) // 8)
        pts = pts[::step]
        items = [(p.value, p.slopes, p.tension, p.kinks) for p in pts]
        lab = res.parameter
        norm = Normalize(min(res.values), max(res.values))
        load = None
    for value, a, T, kinks in items:
        color = "tab:blue" if norm is None else cm.viridis(norm(value))
        ax.plot(a, T, ".-", ms=2, lw=0.6, color=color)
        if lab is not None and load is None:
            roots = _critical_roots(_ratio_load(res.scene, lab, value))
            for r in roots:
                ax.axvline(r, color=color, lw=0.8, ls="--", alpha=0.7)
    if load is not None:
        for r in _critical_roots(load):
            ax.axvline(r, color="k", lw=0.9, ls="--")
    ax.set_xlim(-np.pi, np.pi)
    ax.set_xlabel(r"slope $\alpha_i$ [rad]  (dashed: critical lines $\alpha = \alpha^\star_k$)")
    ax.set_ylabel(r"link tension $T_i$")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    if norm is not None:
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cm.viridis), ax=ax, label=_LABEL[lab])
    ax.set_title(title or "phase portrait [alpha, T]")
    fig.tight_layout()
    return _finish(fig, path)


# ---------------------------------------------------------------------------
# grids
# ---------------------------------------------------------------------------
def regime_map(grid, path=None, *, direction: str = "up", title: str | None = None):
    """Regimes over (ratio, L/x0) with the Corollary (solid) and exact (dashed) range boundaries."""
    res = _as_grid(grid)
    mat = res.regime_matrix(direction)
    names = list(_REGIME_COLORS)
    codes = np.array([[names.index(v) if v in names else names.index("unknown") for v in row] for row in mat],
                     dtype=float)
    codes[np.array([[v == "" for v in row] for row in mat])] = np.nan
    fig = _figure(7.5, 4.8)
    ax = fig.subplots()
    v = np.asarray(res.values)
    L = np.asarray(res.lengths)
    cmap = ListedColormap([_REGIME_COLORS[n] for n in names])
    norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names))
    ax.pcolormesh(_edges(v), _edges(L), codes, cmap=cmap, norm=norm, shading="flat")
    for key, style in (("corollary", dict(color="k", lw=1.5)), ("exact", dict(color="k", lw=1.2, ls="--"))):
        lo, hi = [], []
        for Lr, r in zip(L, res.ranges):
            rng = r.get(key) if r else None
            lo.append(rng[0] if rng else np.nan)
            hi.append(rng[1] if rng else np.nan)
        if np.isfinite(lo).any():
            ax.plot(lo, L, marker="|", **style)
            ax.plot(hi, L, marker="|", **style)
    ax.set_xlim(_edges(v)[0], _edges(v)[-1])
    ax.set_ylim(_edges(L)[0], _edges(L)[-1])
    used = [n for n in names if (mat == n).any()]
    handles = [Patch(color=_REGIME_COLORS[n], label=n) for n in used]
    handles += [Line2D([], [], color="k", lw=1.5, label="Corollary range"),
                Line2D([], [], color="k", lw=1.2, ls="--", label="exact range")]
    ax.legend(handles=handles, fontsize=7, loc="upper right")
    ax.set_xlabel(_LABEL[res.parameter] + f" ({direction})")
    ax.set_ylabel("L/x0")
    ax.set_title(title or f"{res.scene.name}: regimes, g - {res.parameter}")
    fig.tight_layout()
    return _finish(fig, path)


def _edges(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5]) if c[0] == 0 else np.array([0.95 * c[0], 1.05 * c[0]])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


# ---------------------------------------------------------------------------
# one solution
# ---------------------------------------------------------------------------
def solution(eq, path=None, *, title: str | None = None):
    """Shape (kinks red, self-contacts grey links, obstacle contacts purple) and tension along the arc."""
    fig = _figure(7.0, 7.0)
    ax0, ax1 = fig.subplots(2, 1, gridspec_kw={"height_ratios": [1.4, 1]})
    x, y = eq.nodes[:, 0], eq.nodes[:, 1]
    ax0.plot(x, y, "-", color="tab:blue", lw=1.2, label="string")
    ax0.plot([0, eq.scene.x0], [0, eq.scene.y0], "k^", ms=7, label="supports")
    kinks = np.asarray(eq.kinks, dtype=int)
    if kinks.size:
        ax0.plot(x[kinks], y[kinks], "o", color="tab:red", ms=6, label=f"kinks ({kinks.size})")
    for n, c in enumerate(eq.contacts):
        ax0.plot([x[c.i], x[c.j]], [y[c.i], y[c.j]], color="0.4", lw=0.8,
                 label=f"self-contacts ({len(eq.contacts)})" if n == 0 else None)
    if eq.obstacle_contacts:
        idx = [c.node for c in eq.obstacle_contacts]
        ax0.plot(x[idx], y[idx], "s", color="tab:purple", ms=3, label=f"obstacle contacts ({len(idx)})")
    if eq.scene.ground is not None:
        gx = np.array([x.min(), x.max()])
        nx, ny = eq.scene.ground.normal
        px, py = eq.scene.ground.point
        if ny != 0:
            ax0.plot(gx, py - nx / ny * (gx - px), color="saddlebrown", lw=1.5, label="ground")
    ax0.set_aspect("equal", adjustable="datalim")
    ax0.grid(alpha=0.3)
    ax0.legend(fontsize=7)
    ax0.set_xlabel("x")
    ax0.set_ylabel("y")
    s_mid = (np.arange(eq.scene.segments) + 0.5) * eq.scene.link_length
    ax1.plot(s_mid, eq.tension, "-", color="tab:green", lw=1.2, label="link tension")
    if kinks.size:
        s_k = kinks * eq.scene.link_length
        t_k = np.minimum(eq.tension[kinks - 1], eq.tension[np.minimum(kinks, eq.scene.segments - 1)])
        ax1.plot(s_k, t_k, "o", color="tab:red", ms=6, label="kinks")
    ax1.set_xlabel("arc length s")
    ax1.set_ylabel("T")
    ax1.set_ylim(bottom=min(0.0, float(np.min(eq.tension))))
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=7)
    fig.suptitle(title or f"{eq.scene.name}: {eq.status.value}, {eq.regime.value}, method {eq.method}, "
                 f"N = {eq.scene.segments}")
    fig.tight_layout()
    return _finish(fig, path)


def sweep_figures(sweep, directory) -> list[Path]:
    """The standard figures of a sweep written into ``directory``: bifurcation, fan, phase."""
    res = _as_sweep(sweep)
    directory = Path(directory)
    out = []
    if res.parameter != "L":
        out.append(bifurcation(res, directory / "bifurcation.png"))
    out.append(shape_fan(res, directory / "shapes.png"))
    if res.parameter != "L":
        out.append(phase_portrait(res, directory / "phase.png"))
    return out
