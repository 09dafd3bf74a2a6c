"""The tent's g - h bifurcation diagram by pseudo-arclength continuation (eqopt.continuation.trace).

The trace handles self-contact (pairs grown along the branch, contact / release located as events), so the
diagram holds the sagging branch into self-contact, the two self-contact branches (the symmetric zipper,
which loses stability at a branch point soon after its second contact, and the offset zipper switched onto
there, stable up to its fold: the sweep's up-jump), and the arch (its symmetry-breaking branch point: the
sweep's down-jump; the curled arch touching itself near the supports).

Writes studies/output/trace/:
  tent_diagram.png   the L/x0 = 1.5 diagram (N = 100): the branches, stable solid, unstable dashed, members
                     failing the independent check grey, folds / branch points / corners marked, the sweep's
                     (up-down, step 0.02) points and jump points on top;
  fold_vs_N.png      the special points against N: the contact fold (the up-jump) and the contact branch point
                     against their Richardson estimates (O(1/N): the contact distance is l), the smooth arch's
                     fold against the continuum fold (O(1/N^2));
  tent_diagram.md    the tables: special points (N = 100), sweep jumps against them, special points vs N
                     (Richardson estimates), other length ratios, cost of a branch vs a sweep.

Run:  OPENBLAS_NUM_THREADS=1 python studies/tent_diagram.py [--quick]   (the script sets it itself if unset;
dense BLAS threads contend on a shared machine and make the stability SVDs ~100x slower).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import sweep, trace  # noqa: E402
from eqopt.continuation.events import CORNER  # noqa: E402
from eqopt.plot import new_figure, _finish  # noqa: E402
from eqopt.plot_trace import trace_diagram  # noqa: E402
from eqopt.theory.arch import pressure_arch_end  # noqa: E402

OUT = Path(__file__).resolve().parent / "output" / "trace"
L_RATIO = 1.5
NS = (50, 100, 200, 400)
QUICK = "--quick" in sys.argv


def tent(N, ell=L_RATIO, contact=True):
    return eqopt.builtin_scene("tent").replace(segments=N, length=ell, self_contact=contact)


def arch_branch(N, ell=L_RATIO, contact=False, max_points=90, max_folds=None, **kw):
    """The arch traced down from h/g = 2.5 (3 for L/x0 >= 2); ``contact=False``: the smooth family (members
    past the self-intersection followed and flagged), whose fold is the continuum fold's counterpart."""
    return trace(tent(N, ell, contact), "h", 3.0 if ell >= 2 else 2.5, 0.0, ds=0.05, ds_max=0.15,
                 max_points=max_points, max_folds=max_folds, **kw)


def contact_branches(N, ell=L_RATIO, stability=True, max_points=400, off_folds=1):
    """(symmetric, offset): the sagging branch traced up from h/g = 0 into self-contact to its first fold,
    and the branch switched onto at its first branch point past the first contact, to its ``off_folds``-th fold."""
    sym = trace(tent(N, ell), "h", 0.0, 3.0, ds=0.05, ds_max=0.15, max_points=max_points, max_folds=1,
                stability=stability)
    first = next((e.value for e in sym.events if "self-contact" in e.detail), np.inf)
    bps = [b for b in sym.branch_points if b.value > first]
    off = trace(tent(N, ell), "h", 0.0, 3.0, ds=0.02, ds_max=0.1, max_points=max_points, branch_from=bps[0],
                sense=1, max_folds=off_folds, stability=stability) if bps else None
    return sym, off


def shown(tr):
    """The trace with only the special points worth a label in the figure (folds, branch points, corners)."""
    return replace(tr, special=tuple(sp for sp in tr.special if sp.kind != "event" or CORNER in sp.detail))


def richardson(ns, vals):
    """(estimate, observed order, error estimate of the finest) from the last three values at doubling N."""
    (f1, f2, f3) = vals[-3:]
    d1, d2 = f2 - f1, f3 - f2
    if d1 == 0 or d2 == 0 or d1 * d2 < 0:
        return np.nan, np.nan, np.nan
    p = np.log(abs(d1 / d2)) / np.log(ns[-1] / ns[-2])
    est = f3 + d2 / ((ns[-1] / ns[-2]) ** p - 1)
    return est, p, abs(f3 - est)


def draw_diagram(traces, labels, markers, title, path):
    """The whole diagram and two zooms (the first contacts and branch point; the contact branches' folds)."""
    fig = new_figure(13.0, 5.5)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    trace_diagram(traces, labels=labels, markers=markers, title=title, ax=ax)
    for row, (xlim, ylim, what) in enumerate((((0.62, 0.86), (-0.565, -0.53), "first contacts, branch point"),
                                               ((1.70, 1.86), (-0.36, -0.10), "the contact branches' folds"))):
        z = fig.add_subplot(grid[row, 1])
        trace_diagram(traces, labels=labels, markers=markers, title=f"zoom: {what}", ax=z)
        z.set_xlim(*xlim)
        z.set_ylim(*ylim)
        z.get_legend().remove()
        z.set_ylabel("(rise - sag) / x0")
    fig.tight_layout()
    _finish(fig, path)


def jump_fold(branches, value, step=0.02):
    """(fold, branch name) for an up-jump at ``value``: a fold inside the sweep step before it that the branch
    approaches stably (the sweep follows stable states), else the nearest fold of any branch."""
    folds = [(sp, name, tr) for name, tr in branches if tr is not None for sp in tr.folds]
    if not folds:
        return None, None
    good = [f for f in folds if value - step < f[0].value <= value and approach(f[2], f[0]).startswith("stable")]
    sp, name, _ = min(good or folds, key=lambda f: abs(f[0].value - value))
    return sp, name


def approach(tr, sp):
    """The stability of the traced points just before a special point (how the branch arrives there)."""
    before = [p for p in tr.points if p.row.arclength < sp.arclength - 1e-12]
    return f"{before[-1].row.stability} before it" if before else "no point before it"


def special_rows(name, tr):
    out = []
    closes = [e for e in tr.events if e.detail.endswith("closes") and CORNER not in e.detail]
    for sp in tr.special:
        if sp in closes[1:]:
            continue
        out.append(f"| {name} | {sp.kind} | {sp.value:.8f} | {sp.detail} | rise {sp.rise:.4f}, sag {sp.sag:.4f} | "
                   f"{'yes' if sp.check_ok else 'no'} |")
    if len(closes) > 1:
        out.append(f"| {name} | (events) | {closes[1].value:.4f} - {closes[-1].value:.4f} | {len(closes) - 1} more "
                   "self-contact pairs close (zipper) | | |")
    out.append(f"| {name} | (end) | {tr.points[-1].value:.6f} | {tr.status}: {tr.message} | {len(tr)} points | |")
    return out


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    md = ["# The tent's g - h diagram by pseudo-arclength continuation", "",
          f"Built-in tent, L/x0 = {L_RATIO}, self-contact on (the trace grows the self-contact pairs along the "
          "branch and locates contact / release as events; the smooth arch family of the fold comparison is "
          "traced with self-contact off: its members past the self-intersection are followed and flagged). "
          f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}. "
          "One run each.", ""]
    cont = pressure_arch_end(L_RATIO)

    # ---- the diagram at N = 100 ----
    N = 100
    arch = arch_branch(N, contact=True, max_points=40 if QUICK else 120)
    sym, off = contact_branches(N)
    sw = sweep(tent(N), "h", np.round(np.arange(0.0, 2.5001, 0.02), 10), directions="up-down", progress=False)
    markers = []
    for d, style in (("up", dict(marker="o", ms=2, color="tab:cyan", alpha=0.6)),
                     ("down", dict(marker="s", ms=2.5, mfc="none", color="k", alpha=0.4))):
        pts = [p for p in sw.points if p.direction == d and p.ok]
        markers.append(([p.value for p in pts], [p.record.rise - p.record.sag for p in pts], style, f"sweep {d}"))
    jumps = [p for p in sw.points if p.record.branch_jump]
    if jumps:
        markers.append(([p.value for p in jumps], [p.record.rise - p.record.sag for p in jumps],
                        dict(marker="*", ms=13, color="gold", mec="k"), "sweep branch jumps"))
    branches = [("arch", arch, "arch (traced down from h/g = 2.5)"),
                ("symmetric contact", sym, "sagging -> symmetric self-contact (traced up from h/g = 0)")]
    if off is not None:
        branches.append(("offset contact", off, "offset self-contact (switched at the branch point)"))
    draw_diagram([shown(b) for _, b, _ in branches], [lab for *_, lab in branches], markers,
                 f"tent L/x0 = {L_RATIO}, N = {N} (F fold, B branch point, E corner); continuum arch fold "
                 f"{cont.fold:.5f}", OUT / "tent_diagram.png")
    md += ["## Special points at N = 100", "",
           "| branch | kind | h/g | detail | state at the point | passes the independent check |",
           "|---|---|---|---|---|---|"]
    for name, tr, _ in branches:
        md += special_rows(name, tr)
    hy = sw.hysteresis()
    md += ["", f"Sweep (up-down, step 0.02, {len(sw)} points, {sw.elapsed:.1f} s): branch jumps "
           f"{[(p.value, p.direction, p.record.events) for p in jumps] or 'none'}; hysteresis loops {hy['loops']}.",
           "", "Sweep jump points against the located special points (a jump is marked at the first sweep value "
           "past the end of the branch the sweep followed; step 0.02):", ""]
    for p in jumps:
        if p.direction == "down":   # the down pass follows the arch from h/g = 2.5
            cands = [sp for sp in arch.special if sp.kind == "branch point" and sp.check_ok]
            what = "the arch's branch point (where it loses stability; its fold lies further down)"
        else:                       # the up pass follows a stable self-contact branch
            cands = [jump_fold([(name, tr) for name, tr, _ in branches[1:]], p.value)[0]]
            what = "the fold of a self-contact branch"
        cands = [c for c in cands if c is not None]
        if not cands:
            md.append(f"- {p.direction} jump at h/g = {p.value:.2f}: no candidate special point was traced")
            continue
        sp = min(cands, key=lambda c: abs(c.value - p.value))
        inside = p.value - 0.02 < sp.value <= p.value if p.direction == "up" else p.value <= sp.value < p.value + 0.02
        owner = next(name for name, tr, _ in branches if sp in tr.special)
        md.append(f"- {p.direction} jump at h/g = {p.value:.2f} ({p.record.events}): {what} ({owner} branch, "
                  f"{approach(next(tr for name, tr, _ in branches if name == owner), sp)}) at {sp.value:.6f} "
                  f"({'inside' if inside else 'NOT inside'} the sweep step before the jump)")
    md.append("")

    # ---- the special points against N ----
    rows = []
    for n in NS if not QUICK else NS[:2]:
        t0 = time.perf_counter()
        s_, o_ = contact_branches(n, stability=False, max_points=1200)
        t_c = time.perf_counter() - t0
        t0 = time.perf_counter()
        a_ = arch_branch(n, max_points=200, max_folds=1)
        t_a = time.perf_counter() - t0
        first = next((e.value for e in s_.events if "self-contact" in e.detail), np.nan)
        sbp = next((b.value for b in s_.branch_points if b.value > first), np.nan)
        sfold = s_.folds[0].value if s_.folds else np.nan
        ofold = o_.folds[0].value if o_ is not None and o_.folds else np.nan
        afold = a_.folds[0].value if a_.folds else np.nan
        abp = next((b.value for b in a_.branch_points if b.value > afold), np.nan)
        rows.append(dict(N=n, first=first, sbp=sbp, sfold=sfold, ofold=ofold, afold=afold, abp=abp,
                         events=len(s_.events) + (len(o_.events) if o_ is not None else 0), t_c=t_c, t_a=t_a,
                         status=f"{s_.status} / {o_.status if o_ is not None else '-'}"))
    md += ["## Special points vs N (L/x0 = 1.5)", "",
           "Contact branches traced without stability (the special points do not need it); the arch with "
           "self-contact off (the smooth family).", "",
           "| N | first contact | symmetric contact branch point | symmetric contact fold | offset contact fold "
           "(up-jump) | smooth arch fold | fold - continuum | arch branch point | contact events | time contact / "
           "arch [s] | status (symmetric / offset) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['N']} | {r['first']:.8f} | {r['sbp']:.8f} | {r['sfold']:.8f} | {r['ofold']:.8f} | "
                  f"{r['afold']:.8f} | {r['afold'] - cont.fold:+.2e} | {r['abp']:.8f} | {r['events']} | "
                  f"{r['t_c']:.1f} / {r['t_a']:.1f} | {r['status']} |")
    ns = np.array([r["N"] for r in rows], float)
    if len(rows) >= 3:
        md += ["", "Richardson estimates from the three finest N (observed order p from their differences; error "
               "estimate of the finest = |value(N_max) - estimate|):", ""]
        for key, label in (("first", "first contact"), ("sbp", "symmetric contact branch point"),
                           ("sfold", "symmetric contact fold"), ("ofold", "offset contact fold (the up-jump)"),
                           ("afold", "smooth arch fold"), ("abp", "arch branch point")):
            est, p, err = richardson(ns, [r[key] for r in rows])
            extra = f" (continuum {cont.fold:.7f}, difference {est - cont.fold:+.1e})" if key == "afold" else ""
            md.append(f"- {label}: {est:.7f}, p = {p:.2f}, error estimate {err:.1e}{extra}"
                      if np.isfinite(est) else f"- {label}: differences not monotone, no estimate")
        md.append("")
    fig = new_figure(6.5, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    for key, style, label in (("ofold", "o-", "offset contact fold (up-jump)"),
                              ("sbp", "s-", "symmetric contact branch point"),
                              ("afold", "^--", "smooth arch fold")):
        v = np.array([r[key] for r in rows])
        ref = richardson(ns, v)[0] if len(rows) >= 3 else np.nan
        ref = cont.fold if key == "afold" else ref
        if np.isfinite(ref):
            ax.loglog(ns[:-1] if key != "afold" else ns, np.abs(v - ref)[:-1] if key != "afold" else np.abs(v - ref),
                      style, label=f"|{label} - {'continuum' if key == 'afold' else 'Richardson'}|")
    ax.loglog(ns, 0.5 * abs(rows[0]["afold"] - cont.fold) * (ns[0] / ns) ** 2, "k:", label="slope -2")
    ax.loglog(ns, 0.02 * (ns[0] / ns), "k-.", lw=0.8, label="slope -1")
    ax.set_xlabel("N")
    ax.set_ylabel("h/g difference")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    _finish(fig, OUT / "fold_vs_N.png")

    # ---- other length ratios (N = 100) ----
    md += ["## Other length ratios (N = 100)", "",
           "| L/x0 | first contact | contact branch point | symmetric contact fold | switched branch: first "
           "special points | sweep up-jump (step 0.02) | the traced fold at the up-jump | arch branch point | "
           "smooth arch fold | continuum fold | time [s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for ell in (1.1, 2.0):
        c = pressure_arch_end(ell)
        t0 = time.perf_counter()
        s_, o_ = contact_branches(100, ell, max_points=40 if QUICK else 600, off_folds=2)
        a_ = arch_branch(100, ell, max_points=200, max_folds=1)
        el = time.perf_counter() - t0
        swl = sweep(tent(100, ell), "h", np.round(np.arange(0.0, (3.0 if ell >= 2 else 2.5) + 1e-9, 0.02), 10),
                    directions="up", progress=False)
        up = [p.value for p in swl.points if p.record.branch_jump]
        first = next((e.value for e in s_.events if "self-contact" in e.detail), np.nan)
        sbp = next((b.value for b in s_.branch_points if b.value > first), np.nan)
        sfold = s_.folds[0].value if s_.folds else np.nan
        offs = "-" if o_ is None else ", ".join(f"{sp.kind}{' (corner)' if CORNER in sp.detail else ''} "
                                                f"{sp.value:.6f}" for sp in o_.special
                                                if sp.kind != "event" or CORNER in sp.detail)
        at = "-"
        sp, name = jump_fold([("symmetric", s_), ("switched", o_)], up[0]) if up else (None, None)
        if sp is not None:
            tr = s_ if name == "symmetric" else o_
            at = (f"{name} branch fold {sp.value:.6f} ({approach(tr, sp)}; "
                  f"{'inside' if up[0] - 0.02 < sp.value <= up[0] else 'NOT inside'} the step)")
        afold = a_.folds[0].value if a_.folds else np.nan
        abp = next((b.value for b in a_.branch_points if b.value > afold), np.nan)
        md.append(f"| {ell} | {first:.6f} | {sbp:.6f} | {sfold:.6f} | {offs} | {up or 'none'} | {at} | {abp:.6f} | "
                  f"{afold:.6f} | {c.fold:.6f} | {el:.1f} |")
    md += ["", "How to read the diagram: the sagging string (rise - sag < 0) folds onto itself at the first "
           "contact; the symmetric zipper (node pairs (N/2 - k, N/2 + k)) is stable only until its branch point, "
           "a few contacts later; the branch switched onto there, the offset zipper (pairs (i, j) and (i, j + 1) "
           "alternating: one strand half a link along the other), is stable up to its fold, where the sweep "
           "(the up pass) leaves it for the arch: the up-jump is that fold.  Down from h/g = 2.5 the arch is "
           "stable to its symmetry-breaking branch point (h/g -> L/x0 with N), where the down pass leaves it: "
           "the down-jump.  Below it the unstable arch curls until its ends touch the string near the supports "
           "(self-contact events), with further folds and corners (E: an event where the admissible continuation "
           "turns the parameter back, a non-smooth fold).", ""]

    # ---- cost: a branch vs a sweep over the same range ----
    N = 100
    vals = np.round(np.linspace(1.3, 2.5, 61), 10)
    t0 = time.perf_counter()
    sw2 = sweep(tent(N), "h", vals, directions="down", progress=False)
    t_sweep = time.perf_counter() - t0
    costs = []
    for label, kw in (("trace, no stability, no location", dict(stability=False, locate=False)),
                      ("trace, no stability", dict(stability=False)),
                      ("trace, stability + location (default)", dict())):
        t0 = time.perf_counter()
        tr = trace(tent(N), "h", 2.5, 1.3, ds=0.05, ds_max=0.15, max_points=400, **kw)
        costs.append((label, time.perf_counter() - t0, len(tr), tr.status))
    md += ["## Cost of a branch vs a sweep (N = 100, h/g from 2.5 down to 1.3, one run each)", "",
           "| run | time [s] | points | ratio to the sweep |", "|---|---|---|---|",
           f"| sweep down, step 0.02 | {t_sweep:.2f} | {len(sw2)} | 1 |"]
    for label, el, npts, st in costs:
        md.append(f"| {label} ({st}) | {el:.2f} | {npts} | {el / t_sweep:.2f} |")
    md.append("")
    (OUT / "tent_diagram.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
