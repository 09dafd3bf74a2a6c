"""Bifurcation diagrams of traced branches (:func:`eqopt.continuation.trace`): stable solid, unstable dashed.

:func:`trace_diagram` draws one or more :class:`~eqopt.continuation.TraceResult` s over their parameter:
a shape measure (default ``rise - sag``: the arch's height above the chord, or minus the sag below it)
with stable runs solid, unstable (and neutral) runs dashed, members that fail the independent check
(self-intersecting, compressive) in grey, and the special points marked and labelled (F = fold, B =
branch point, E = active-set event; points that would overlap share one label with their counts and
value range).  Optional extra markers (e.g. a sweep's jump points) are drawn on
top.  Uses the same Agg figure helpers as :mod:`eqopt.plot`; never solves anything.
"""

from __future__ import annotations

import numpy as np

from .plot import _LABEL, _finish, new_figure

__all__ = ["trace_diagram", "MEASURES"]

_MARK = {"fold": ("o", "F"), "branch point": ("s", "B"), "event": ("^", "E")}
_MARK_WORDS = {"fold": "fold", "branch point": "branch point", "event": "active-set event (contact, slack link)"}
#: shape measures: name -> (row -> value, axis label)
MEASURES = {"height": (lambda r: r.rise - r.sag, "rise - sag (height of the string above its chord) / x0"),
            "sag": (lambda r: r.sag, "sag / x0"),
            "rise": (lambda r: r.rise, "rise / x0"),
            "energy": (lambda r: r.energy, "energy"),
            "min_tension": (lambda r: r.min_tension, "min tension")}


def trace_diagram(traces, path=None, *, measure: str = "height", title: str | None = None, markers=None,
                  labels=None, ax=None):
    """Draw traced branches (see the module docstring).

    ``traces``: a TraceResult or a list; ``labels``: one legend label per trace; ``markers``: a list of
    (values, measures, style dict, label) drawn on top (e.g. sweep jump points); ``ax``: draw into an
    existing axes (then the figure is not saved and the axes is returned).
    """
    if measure not in MEASURES:
        raise ValueError(f"measure must be one of {sorted(MEASURES)}, got {measure!r}")
    many = list(traces) if isinstance(traces, (list, tuple)) else [traces]
    if not many:
        raise ValueError("trace_diagram needs at least one trace")
    fn, ylabel = MEASURES[measure]
    own = ax is None
    if own:
        fig = new_figure(8.0, 5.5)
        ax = fig.add_subplot(1, 1, 1)
    x0 = many[0].scene.x0
    scale = 1.0 if measure in ("energy", "min_tension") else 1.0 / x0
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
    tags = []   # (value, y, tag) of every special point, labelled after all are drawn
    for k, tr in enumerate(many):
        c = colors[k % len(colors)]
        rows = [p.row for p in tr.points]
        xs = np.array([r.value for r in rows])
        ys = np.array([fn(r) for r in rows]) * scale
        ok = np.array([r.check_ok for r in rows])
        lab = labels[k] if labels else f"branch {k + 1}"
        first = True
        pieces = tr.pieces()
        ends = [_switch_point(tr, idx, measure, scale) for _st, idx in pieces[:-1]] + [None]
        for j, (st, idx) in enumerate(pieces):
            ls = "-" if st == "stable" else "--"
            subs = _runs(idx, ok)
            for i, sub in enumerate(subs):
                good = bool(ok[sub[0]])  # a run starts in its own state (its last point is shared)
                px, py = list(xs[sub]), list(ys[sub])
                # stability changes at the located fold or branch point, not at a traced point beside it
                if i == len(subs) - 1 and ends[j] is not None:
                    px[-1:], py[-1:] = [ends[j][0]], [ends[j][1]]
                if i == 0 and j > 0 and ends[j - 1] is not None:
                    px.insert(0, ends[j - 1][0])
                    py.insert(0, ends[j - 1][1])
                ax.plot(px, py, ls=ls, lw=1.6 if good else 1.0, color=c if good else "0.6",
                        label=lab if first and good else None, zorder=3 if good else 2)
                first = first and not good
        for sp in tr.special:
            mk, tag = _MARK.get(sp.kind, ("x", "?"))
            y = _special_y(sp, measure, scale)
            if not np.isfinite(y):
                continue
            ax.plot([sp.value], [y], mk, ms=7, mfc="none" if sp.kind == "event" else c, mec="k", zorder=5)
            tags.append((sp.value, y, tag))
    for vals, ys, style, lab in (markers or []):
        ax.plot(vals, np.asarray(ys) * scale, ls="none", label=lab, zorder=6, **style)
    _label_special(ax, tags)
    ax.plot([], [], "k-", label="stable")
    ax.plot([], [], "k--", label="unstable")
    ax.plot([], [], color="0.6", label="fails the independent check (e.g. self-intersecting)")
    kinds = {sp.kind for tr in many for sp in tr.special}
    for kind, (mk, tag) in _MARK.items():
        if kind in kinds:
            ax.plot([], [], mk, ms=7, mfc="none" if kind == "event" else "0.5", mec="k",
                    ls="none", label=f"{tag} = {_MARK_WORDS[kind]}")
    ax.set_xlabel(_LABEL.get(many[0].parameter, many[0].parameter))
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title, fontsize=9)
    return _finish(fig, path) if own else ax


def _special_y(sp, measure: str, scale: float) -> float:
    """A special point's ordinate in the diagram's measure (NaN for measures a special point does not store)."""
    if measure == "height":
        return (sp.rise - sp.sag) * scale
    return sp.sag * scale if measure == "sag" else sp.rise * scale if measure == "rise" else np.nan


def _switch_point(tr, idx, measure: str, scale: float):
    """Where the stability of piece ``idx`` ends: the fold or branch point located on its last interval (whose
    end is the next piece's first point), as (value, y); None when none was located there."""
    if idx.size < 2:
        return None
    a, b = (tr.points[int(i)].row.arclength for i in idx[-2:])
    for sp in tr.special:
        if sp.kind in ("fold", "branch point") and min(a, b) <= sp.arclength <= max(a, b):
            y = _special_y(sp, measure, scale)
            return (sp.value, y) if np.isfinite(y) else None
    return None


#: special points closer than these fractions of the axes' ranges share one label
_LABEL_MERGE_X, _LABEL_MERGE_Y = 0.04, 0.05


def _label_special(ax, tags) -> None:
    """Label special points ("F 1.2951"); points that would overlap share one label listing their kinds
    and value range ("F2 B3 E1 0.9999-1.028"), so a cluster (e.g. a kink's many near-zero-tension
    folds) stays readable."""
    if not tags:
        return
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    dx, dy = _LABEL_MERGE_X * abs(x1 - x0), _LABEL_MERGE_Y * abs(y1 - y0)
    groups: list[list] = []
    for t in sorted(tags, key=lambda t: (t[0], t[1])):
        for g in groups:
            if abs(t[0] - g[0][0]) <= dx and abs(t[1] - g[0][1]) <= dy:
                g.append(t)
                break
        else:
            groups.append([t])
    for g in groups:
        if len(g) == 1:
            text = f"{g[0][2]} {g[0][0]:.4f}"
        else:
            kinds = "".join(f"{k}{sum(t[2] == k for t in g)} " for k in sorted({t[2] for t in g}))
            lo, hi = min(t[0] for t in g), max(t[0] for t in g)
            text = kinds + (f"{lo:.4f}" if hi - lo < 5e-5 else f"{lo:.6g}-{hi:.6g}" if hi - lo < 1e-2 else
                            f"{lo:.4g}-{hi:.4g}")
        ax.annotate(text, (g[0][0], g[0][1]), textcoords="offset points", xytext=(5, 4), fontsize=7)


def _runs(idx: np.ndarray, ok: np.ndarray) -> list[np.ndarray]:
    """Split consecutive indices into runs of equal check outcome (runs share their end points)."""
    out, lo = [], 0
    for k in range(1, idx.size + 1):
        if k == idx.size or ok[idx[k]] != ok[idx[lo]]:
            out.append(idx[lo:min(k + 1, idx.size)])
            lo = k
    return [r for r in out if r.size >= 2] or [idx]
