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
:mod:`eqopt.io` / :mod:`eqopt.continuation`, draws on a fresh Agg figure (no pyplot
state, no global backend switch) and, given ``path``, saves a PNG and returns
the path; otherwise it returns the figure.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
from matplotlib import cm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .files import atomic_write_bytes
from .loads import Load
from .loads.registry import LiveMapping, parameter_label, parameters

__all__ = ["bifurcation", "shape_fan", "phase_portrait", "regime_map", "solution", "sweep_figures", "new_figure",
           "prepare_sweep_figures", "SWEEP_FIGURES", "sweep_figure_names"]

#: zlib level of the PNGs (0-9; see :func:`_finish`)
PNG_COMPRESS_LEVEL = 3

#: fixed margins of the two sweep figures whose labels do not depend on the data (what ``tight_layout`` chose
#: for them, rounded outwards): tight_layout draws the whole figure once more to measure it, 0.08 - 0.1 s a
#: figure, a tenth of the quick start's figure time
_BIFURCATION_MARGINS = dict(left=0.14, right=0.975, bottom=0.085, top=0.95, hspace=0.21)
_PHASE_MARGINS = dict(left=0.1, right=0.975, bottom=0.125, top=0.93)

_DIR_STYLE = {"up": dict(ls="-", marker="o", ms=2.2), "down": dict(ls="--", marker="s", ms=4.5, mfc="none")}
_DIR_Z = {"up": 4, "down": 3}
_JUMP_STYLE = {"up": dict(marker="*", ms=12, color="tab:blue", mec="k"),
               "down": dict(marker="D", ms=7, color="tab:red", mec="k")}
_DIR_COLOR = {"up": "tab:blue", "down": "tab:red"}
#: axis labels of the sweep parameters (the registered load ratios, live, and L/x0)
_LABEL = LiveMapping(lambda: {k: parameter_label(k) for k in (*parameters(), "L")})
_REGIME_COLORS = {"smooth": "#4c9be8", "kinked": "#f2b134", "self_contact": "#e0533d", "ground_contact": "#8a5ac2",
                  "degenerate": "#6b6b6b", "no_equilibrium": "#f0f0f0", "unknown": "#000000"}


def new_figure(w=7.0, h=5.0) -> Figure:
    """A fresh Agg figure (no pyplot state, no global backend switch), as every figure here uses."""
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _finish(fig: Figure, path):
    """Save atomically (a reader never sees half a PNG) and return the path; no path: the figure."""
    if path is None:
        return fig
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    # zlib level 3 instead of PIL's 6: measured on the quick start's figures, PNG encoding ~30 % cheaper
    # (~40 ms a figure) for files ~30 % larger
    fig.savefig(buf, format="png", pil_kwargs={"compress_level": PNG_COMPRESS_LEVEL})
    atomic_write_bytes(path, buf.getvalue())
    return path


def _as_sweep(obj):
    if isinstance(obj, (str, Path)):
        from .continuation.sweeps import load_sweep
        return load_sweep(obj)
    return obj


def _as_grid(obj):
    if isinstance(obj, (str, Path)):
        from .continuation.grids import load_grid
        return load_grid(obj)
    return obj


# ---------------------------------------------------------------------------
# theory lookups (critical roots and ranges come from eqopt.theory)
# ---------------------------------------------------------------------------
def _ratio_load(scene, parameter: str, ratio: float) -> Load:
    load = scene.load  # the theory's part: slope-only terms (a non-uniform weight has no critical roots)
    slope = Load(terms=tuple(t for t in load.terms if t.is_slope_only))
    from .loads.registry import parameter_sense
    return slope.with_intensity(parameter, parameter_sense(parameter) * ratio * load.intensity("g"))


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
    from .continuation.grids import nonsmooth_interval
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
    fig = new_figure(7.0, 9.6)
    ax0, ax1, ax2, ax3 = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [1.4, 1, 1, 0.38]})
    lo = min(min(r.values) for r in many)
    hi = max(max(r.values) for r in many)
    pad = 0.02 * (hi - lo or 1.0)
    fine = np.linspace(lo - pad, hi + pad, 801)
    xs, ys = _root_branches(res.scene, par, fine)
    ax0.plot(xs, ys, ".", ms=1.2, color="k", label=r"critical roots $\alpha^\star$ ($f_n=0$)")
    Lr = res.scene.length_ratio
    rng, ex = _nonsmooth(par, Lr, False), _nonsmooth(par, Lr, True)
    for ax in (ax0, ax1, ax2, ax3):
        if rng:
            ax.axvspan(*rng, color="0.85", zorder=0)
        if ex:
            for v in ex:
                ax.axvline(v, color="0.4", lw=0.8, ls=":")
    x0 = res.scene.x0
    tunit = abs(res.scene.load.intensity("g")) * x0  # tension in units of g x0 (g: the gravity intensity)
    labelled = set()
    regimes_seen: dict[str, None] = {}
    for one in many:
        for direction in ("up", "down"):
            branch = one.branch(direction)
            pts = [p for p in branch if p.ok]
            if not pts:
                continue
            v = np.array([p.value for p in pts])
            # the lines break where the branch has no solved point (a no-equilibrium gap): NaN between
            gap = np.array([not p.ok for p in branch])
            v_line = np.array([p.value for p in branch])

            def broken(values):
                out = np.full(len(branch), np.nan)
                out[~gap] = values
                return out
            lab = direction not in labelled
            labelled.add(direction)
            # up on top with filled small markers, down below with larger hollow ones: both stay visible
            st = dict(_DIR_STYLE[direction], color=_DIR_COLOR[direction], lw=1.2, zorder=_DIR_Z[direction])
            ax0.plot(v_line, broken([p.slopes[0] for p in pts]), **st,
                     label=rf"end slope $\alpha(0)$, {par}/g {direction}" if lab else None)
            sag = np.array([p.record.sag - p.record.rise for p in pts]) / x0
            ax1.plot(v_line, broken(sag), **st, label=f"{par}/g {direction}" if lab else None)
            ax2.plot(v_line, broken([p.record.min_tension / tunit for p in pts]), **st,
                     label=f"{par}/g {direction}" if lab else None)
            jumps = [k for k, p in enumerate(pts) if p.record.branch_jump]
            if jumps:
                ax1.plot(v[jumps], sag[jumps], ls="none", zorder=5, label=f"branch jump, {direction} (snap)",
                         **_JUMP_STYLE[direction])
            row = 1.0 if direction == "up" else 0.0
            width = np.min(np.diff(np.unique(v))) if len(np.unique(v)) > 1 else 0.05
            for p in pts:
                regimes_seen[p.record.regime] = None
            # one collection for the whole strip (ax.bar makes a patch per point: ~1 ms each to draw)
            ax3.broken_barh([(x - 0.5 * width, width) for x in v], (row - 0.4, 0.8), linewidth=0,
                            facecolors=[_REGIME_COLORS.get(p.record.regime, "k") for p in pts])
            none = [p.value for p in one.points if p.direction == direction and p.record.status == "no_equilibrium"]
            if none:
                ax2.plot(none, np.zeros(len(none)), "x", color=_DIR_COLOR[direction], ms=6,
                         label=f"no equilibrium ({direction})")
                ax3.plot(none, np.full(len(none), row), "x", color="k", ms=4)
    ax0.set_ylabel(r"end slope $\alpha$ [rad]")
    ax0.set_ylim(-np.pi - 0.1, np.pi + 0.1)
    ax0.set_yticks([-np.pi, -np.pi / 2, 0, np.pi / 2, np.pi])
    ax0.set_yticklabels([r"$-\pi$", r"$-\pi/2$", "0", r"$\pi/2$", r"$\pi$"])
    ax0.legend(fontsize=7, loc="lower left")
    ax1.set_ylabel("(sag - rise) / $x_0$\n(> 0: below the chord)")
    ax1.legend(fontsize=7)
    ax2.set_ylabel("min tension / ($g x_0$)")
    ax2.legend(fontsize=7)
    rows = [(r, d) for r, d in ((0, "down"), (1, "up")) if any(one.branch(d) for one in many)]
    ax3.set_yticks([r for r, _ in rows])   # a one-way sweep has one strip, not an empty second one
    ax3.set_yticklabels([f"{par}/g {d}" for _, d in rows], fontsize=7)
    ax3.set_ylim(-0.6, 1.6)
    ax3.legend(handles=[Patch(color=_REGIME_COLORS.get(n, "k"), label=n) for n in regimes_seen], fontsize=6,
               ncol=min(4, max(1, len(regimes_seen))), loc="upper center", bbox_to_anchor=(0.5, -0.75))
    ax3.set_xlabel(_LABEL[par] + " (dimensionless)   grey band: Corollary range; dotted: exact range")
    ax3.set_title("regime of each branch", fontsize=8, loc="left")
    for ax in (ax0, ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle(title or f"{res.scene.name}: g - {par}, L/x0 = {Lr:.4g}, N = {res.scene.segments}")
    fig.subplots_adjust(**_BIFURCATION_MARGINS)
    return _finish(fig, path)


def shape_fan(sweep, path=None, *, directions=None, every: int = 1, title: str | None = None):
    """Shapes coloured by the parameter value, one panel per direction."""
    res = _as_sweep(sweep)
    dirs = directions or [d for d in ("up", "down") if any(p.direction == d for p in res.points)]
    fig = new_figure(4.2 * len(dirs) + 1.0, 4.2)
    axes = np.atleast_1d(fig.subplots(1, len(dirs), squeeze=False)[0])
    norm = Normalize(min(res.values), max(res.values))
    cmap = cm.viridis
    for ax, d in zip(axes, dirs):
        pts = [p for p in res.branch(d)[::every] if p.ok]
        # two collections (shapes, then contact segments on top) instead of an artist per line
        ax.add_collection(LineCollection([p.nodes for p in pts], colors=[cmap(norm(p.value)) for p in pts], lw=0.9))
        segs = [p.nodes[[int(i), int(j)]] for p in pts for i, j, _ in np.asarray(p.contacts).reshape(-1, 3)]
        if segs:
            ax.add_collection(LineCollection(segs, colors="k", lw=0.6, alpha=0.5))
        ax.autoscale_view()
        if res.scene.all_obstacles and pts:   # the ground and obstacles the shapes rest on
            allnodes = np.concatenate([p.nodes for p in pts])
            _draw_obstacles(ax, res.scene, allnodes[:, 0], allnodes[:, 1])
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{_LABEL[res.parameter]} {d}")
        ax.set_xlabel("x (the scene's length unit)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("y")
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), label=_LABEL[res.parameter])
    fig.suptitle(title or f"{res.scene.name}: shapes along the sweep")
    return _finish(fig, path)


def phase_portrait(obj, path=None, *, every: int | None = None, title: str | None = None):
    """[alpha, T] plane: critical lines alpha = alpha*_k and the discrete (alpha_i, T_i).

    ``obj``: an Equilibrium, a sweep result or a sweep folder (then up to ~8 points of each branch, coloured by
    the ratio: the up branch solid, the down branch dashed).  Tensions in units of g x0 (g: the gravity
    intensity; the largest load intensity where there is no gravity).
    """
    from .result import Equilibrium
    fig = new_figure(7.0, 4.8)
    ax = fig.subplots()
    scene = obj.scene if isinstance(obj, Equilibrium) else _as_sweep(obj).scene
    g = abs(scene.load.intensity("g")) or scene.load.scale
    tunit = g * scene.x0
    if isinstance(obj, Equilibrium):
        items = [(None, obj.slopes, obj.tension, obj.kinks, "-")]
        load, lab = obj.scene.load, None
        norm = None
    else:
        res = _as_sweep(obj)
        items, counts = [], []
        for d, ls in (("up", "-"), ("down", "--")):
            pts = [p for p in res.branch(d) if p.ok]
            if not pts:
                continue
            step = every or max(1, len(pts) // 8)
            counts.append(f"{len(pts[::step])} of the {len(pts)} solved {d}-branch states "
                          f"({'solid' if ls == '-' else 'dashed'}, every {step})")
            items += [(p.value, p.slopes, p.tension, p.kinks, ls) for p in pts[::step]]
        shown = "\n".join(counts)
        lab = res.parameter
        norm = Normalize(min(res.values), max(res.values))
        load = None
    top = 0.0
    for value, a, T, kinks, ls in items:
        color = "tab:blue" if norm is None else cm.viridis(norm(value))
        ax.plot(a, np.asarray(T) / tunit, ".", ls=ls, ms=2, lw=0.6, color=color)
        top = max(top, float(np.max(T)) / tunit)
        if lab is not None and load is None:
            roots = _critical_roots(_ratio_load(res.scene, lab, value))
            for r in roots:
                ax.axvline(r, color=color, lw=0.8, ls="--", alpha=0.7)
    if load is not None:
        for r in _critical_roots(load):
            ax.axvline(r, color="k", lw=0.9, ls="--")
    ax.set_xlim(-np.pi, np.pi)
    ax.set_xlabel(r"slope $\alpha_i$ [rad]  (dashed: critical lines $\alpha = \alpha^\star_k$)")
    ax.set_ylabel(r"link tension $T_i$ / ($g x_0$)")
    ax.set_ylim(0.0, 1.15 * top if top > 0 else None)   # room above the largest tension and the legend box
    ax.grid(alpha=0.3)
    if norm is not None:
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cm.viridis), ax=ax, label=_LABEL[lab])
    ax.set_title(title or "phase portrait [alpha, T]", fontsize=10)
    if norm is not None:  # say which states are drawn
        ax.text(0.01, 0.98, shown + "\ncoloured by " + _LABEL[lab], transform=ax.transAxes, va="top",
                fontsize=7, bbox=dict(fc="white", ec="0.8", alpha=0.9))
    fig.subplots_adjust(**_PHASE_MARGINS)
    return _finish(fig, path)


# ---------------------------------------------------------------------------
# grids
# ---------------------------------------------------------------------------
def regime_map(grid, path=None, *, direction: str = "up", title: str | None = None):
    """Regimes over (ratio, L/x0): one thin strip per computed L/x0 (nothing is drawn between lines, where
    nothing was computed), the Corollary range boundaries as curves and the exact ones as markers."""
    res = _as_grid(grid)
    mat = res.regime_matrix(direction)
    names = list(_REGIME_COLORS)
    codes = np.array([[names.index(v) if v in names else names.index("unknown") for v in row] for row in mat],
                     dtype=float)
    codes[np.array([[v == "" for v in row] for row in mat])] = np.nan
    fig = new_figure(7.5, 4.8)
    ax = fig.subplots()
    v = np.asarray(res.values)
    L = np.asarray(res.lengths)
    cmap = ListedColormap([_REGIME_COLORS[n] for n in names])
    norm = BoundaryNorm(np.arange(len(names) + 1) - 0.5, len(names))
    gap = float(np.min(np.diff(np.sort(L)))) if L.size > 1 else 0.2 * float(L[0])
    half = 0.18 * gap  # strip half-height: clearly a line of computed points, not an area
    for k, Lk in enumerate(L):
        ax.pcolormesh(_edges(v), [Lk - half, Lk + half], codes[k:k + 1], cmap=cmap, norm=norm, shading="flat")
    if res.parameter in parameters() and L.size:
        fine = np.linspace(max(L.min() - half, 1.0 + 1e-6), L.max() + half, 60)
        co = [nonsmooth for nonsmooth in (_nonsmooth(res.parameter, x, False) for x in fine)]
        lo = [c[0] if c else np.nan for c in co]
        hi = [c[1] if c else np.nan for c in co]
        ax.plot(lo, fine, color="k", lw=1.5)
        ax.plot(hi, fine, color="k", lw=1.5)
    for Lk, r in zip(L, res.ranges):
        ex = r.get("exact") if r else None
        if ex:
            ax.plot(ex, [Lk, Lk], ls="none", marker="|", ms=22, mew=2.0, color="k")
    ax.set_xlim(_edges(v)[0], _edges(v)[-1])
    ax.set_ylim(L.min() - 2.5 * half, L.max() + 2.5 * half)
    ax.set_yticks(L)
    used = [n for n in names if (mat == n).any()]
    handles = [Patch(color=_REGIME_COLORS[n], label=n) for n in used]
    handles += [Line2D([], [], color="k", lw=1.5, label="Corollary range (theory)"),
                Line2D([], [], color="k", ls="none", marker="|", ms=12, mew=2, label="exact range (at each line)")]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_xlabel(_LABEL[res.parameter] + f" (dimensionless), swept {direction}")
    ax.set_ylabel("L/x0 (one strip per computed length)")
    ax.set_title(title or f"{res.scene.name}: regimes, g - {res.parameter}, N = {res.scene.segments}")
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
    fig = new_figure(7.0, 7.0)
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
    _draw_obstacles(ax0, eq.scene, x, y)
    if eq.contacts:
        _contact_inset(ax0, eq)
    ax0.set_aspect("equal", adjustable="box")
    ax0.grid(alpha=0.3)
    ax0.legend(fontsize=7, loc="upper center" if eq.contacts else "best")
    ax0.set_xlabel("x (the scene's length unit)")
    ax0.set_ylabel("y")
    s_mid = (np.arange(eq.scene.segments) + 0.5) * eq.scene.link_length
    ax1.plot(s_mid, eq.tension, "-", color="tab:green", lw=1.2, label="link tension")
    if kinks.size:
        s_k = kinks * eq.scene.link_length
        t_k = np.minimum(eq.tension[kinks - 1], eq.tension[np.minimum(kinks, eq.scene.segments - 1)])
        ax1.plot(s_k, t_k, "o", color="tab:red", ms=6, label="kinks")
    ax1.set_xlabel("arc length s (the scene's length unit)")
    ax1.set_ylabel("link tension T\n(load intensity x length)")
    ax1.set_ylim(bottom=min(0.0, float(np.min(eq.tension))))
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=7)
    fig.suptitle(title or f"{eq.scene.name}: {eq.status.value}, {eq.regime.value}, method {eq.method}, "
                 f"N = {eq.scene.segments}")
    fig.tight_layout()
    return _finish(fig, path)


def _draw_obstacles(ax, scene, x, y) -> None:
    """The ground and the obstacles of a scene, each drawn by its kind (:meth:`Obstacle.draw`: a line
    hatched on the forbidden side, a hatched region) around the shape."""
    span = max(float(np.ptp(x)), float(np.ptp(y)), scene.x0)
    cx, cy = 0.5 * (x.min() + x.max()), 0.5 * (y.min() + y.max())
    reach = 1.5 * span
    for k, ob in enumerate(scene.all_obstacles):
        is_ground = scene.ground is not None and k == 0
        color = "saddlebrown" if is_ground else "0.35"
        label = "ground" if is_ground else ("obstacle" if k == (scene.ground is not None) else None)
        ob.draw(ax, (cx, cy), reach, color=color, label=label)
    ax.set_xlim(x.min() - 0.15 * span, x.max() + 0.15 * span)
    ax.set_ylim(y.min() - 0.15 * span, y.max() + 0.15 * span)


def _contact_inset(ax, eq) -> None:
    """A magnified view of the self-contact region: a double strand is thinner than a line at full size."""
    idx = sorted({n for c in eq.contacts for n in (c.i, c.j, c.i + 1, c.j + 1)})
    lo, hi = max(idx[0] - 3, 0), min(idx[-1] + 3, eq.scene.segments)
    sub = eq.nodes[lo:hi + 1]
    pad = 0.6 * eq.scene.link_length
    ins = ax.inset_axes([0.68, 0.04, 0.3, 0.42])
    ins.plot(eq.nodes[:, 0], eq.nodes[:, 1], "-", color="tab:blue", lw=1.0, marker=".", ms=3)
    for c in eq.contacts:
        ins.plot([eq.nodes[c.i, 0], eq.nodes[c.j, 0]], [eq.nodes[c.i, 1], eq.nodes[c.j, 1]], color="0.4", lw=0.8)
    kinks = np.asarray(eq.kinks, dtype=int)
    if kinks.size:
        ins.plot(eq.nodes[kinks, 0], eq.nodes[kinks, 1], "o", color="tab:red", ms=4)
    ins.set_xlim(sub[:, 0].min() - pad, sub[:, 0].max() + pad)
    ins.set_ylim(sub[:, 1].min() - pad, sub[:, 1].max() + pad)
    ins.set_aspect("equal", adjustable="box")
    ins.set_xticks([])
    ins.set_yticks([])
    ins.set_title("zoom: self-contact", fontsize=7)
    ax.indicate_inset_zoom(ins, edgecolor="0.3")


def prepare_sweep_figures(parameter: str, length_ratio: float) -> None:
    """Compute (and keep, in this process's caches) the theory :func:`sweep_figures` draws for a sweep of
    ``parameter`` at ``length_ratio``: the critical roots' module and both ranges without smooth
    solutions.  Used by the CLI's figure worker (:mod:`eqopt.cli.figure_worker`) while the sweep solves."""
    from . import theory  # noqa: F401 - imported here, in the worker, not when the figures are due
    if parameter != "L":
        _nonsmooth(parameter, length_ratio, False)
        _nonsmooth(parameter, length_ratio, True)


#: the standard figures of a sweep: file name, drawing function, drawn for a sweep over L/x0 too?
SWEEP_FIGURES = (("bifurcation.png", bifurcation, False), ("shapes.png", shape_fan, True),
                 ("phase.png", phase_portrait, False))


def sweep_figure_names(res) -> list[str]:
    """The file names of the standard figures of the sweep result ``res``, in order (:data:`SWEEP_FIGURES`:
    bifurcation, fan, phase; the first and last only over a load ratio)."""
    return [name for name, _, over_length in SWEEP_FIGURES if over_length or res.parameter != "L"]


def sweep_figures(sweep, directory, names=None) -> list[Path]:
    """The standard figures of a sweep (:func:`sweep_figure_names`) written into ``directory``, or those of
    them named in ``names``."""
    res = _as_sweep(sweep)
    directory = Path(directory)
    draw = {name: fn for name, fn, _ in SWEEP_FIGURES}
    return [draw[name](res, directory / name) for name in sweep_figure_names(res) if names is None or name in names]
