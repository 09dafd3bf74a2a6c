"""The tent's g - h bifurcation diagram by pseudo-arclength continuation (eqopt.continuation.trace).

Writes studies/output/trace/:
  tent_diagram.png   the L/x0 = 1.5 diagram (N = 100): the arch branch traced down from h/g = 2.5 through
                     its branch point and fold, the sagging branch traced up from h/g = 0, stable solid,
                     unstable dashed, members failing the independent check grey, with the sweep's
                     (up-down, step 0.02) points and jump points on top;
  fold_vs_N.png      the arch's fold and branch point against N with the continuum fold;
  tent_diagram.md    the tables: special points (N = 100), fold / branch point vs N (Richardson estimate,
                     comparison with eqopt.theory's continuum fold), cost of a branch vs a sweep.

Run:  OPENBLAS_NUM_THREADS=1 python studies/tent_diagram.py   (the script sets it itself if unset; dense
BLAS threads contend on a shared machine and make the stability SVDs ~100x slower).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import sweep, trace  # noqa: E402
from eqopt.plot import new_figure, _finish  # noqa: E402
from eqopt.plot_trace import trace_diagram  # noqa: E402
from eqopt.theory.arch import pressure_arch_end  # noqa: E402

OUT = Path(__file__).resolve().parent / "output" / "trace"
L_RATIO = 1.5
NS = (50, 100, 200, 400)
QUICK = "--quick" in sys.argv


def tent(N):
    return eqopt.builtin_scene("tent").replace(segments=N, length=L_RATIO)


def arch_branch(N, max_points=90, max_folds=None, **kw):
    return trace(tent(N), "h", 2.5, 0.0, ds=0.05, ds_max=0.15, max_points=max_points, max_folds=max_folds, **kw)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    md = ["# The tent's g - h diagram by pseudo-arclength continuation", "",
          f"Built-in tent, L/x0 = {L_RATIO}, self-contact on in the sweep (the trace does not handle self-contact: "
          "members that cross themselves are followed and flagged, they fail the independent check). "
          f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}. "
          "One run each.", ""]
    cont = pressure_arch_end(L_RATIO)

    # ---- the diagram at N = 100 ----
    N = 100
    arch = arch_branch(N, max_points=40 if QUICK else 90)
    sag = trace(tent(N), "h", 0.0, 2.5, ds=0.05, ds_max=0.15, max_points=30 if QUICK else 70)
    sw = sweep(tent(N), "h", np.round(np.arange(0.0, 2.5001, 0.02), 10), directions="up-down", progress=False)
    markers = []
    for d, style in (("up", dict(marker="o", ms=2.5, color="tab:cyan")), ("down", dict(marker="s", ms=3,
                                                                                        mfc="none", color="k"))):
        pts = [p for p in sw.points if p.direction == d and p.ok]
        markers.append(([p.value for p in pts], [p.record.rise - p.record.sag for p in pts], style, f"sweep {d}"))
    jumps = [p for p in sw.points if p.record.branch_jump]
    if jumps:
        markers.append(([p.value for p in jumps], [p.record.rise - p.record.sag for p in jumps],
                        dict(marker="*", ms=13, color="gold", mec="k"), "sweep branch jumps"))
    trace_diagram([arch, sag], OUT / "tent_diagram.png", labels=["arch (traced down from h/g = 2.5)",
                                                                  "sagging (traced up from h/g = 0)"],
                  markers=markers, title=f"tent L/x0 = {L_RATIO}, N = {N}: continuum arch fold "
                                         f"{cont.fold:.5f}, self-intersection end {cont.self_intersection_end:.5f}")
    md += ["## Special points at N = 100", "",
           "| branch | kind | h/g | detail | state at the point | passes the independent check |",
           "|---|---|---|---|---|---|"]
    for name, tr in (("arch", arch), ("sagging", sag)):
        for sp in tr.special:
            md.append(f"| {name} | {sp.kind} | {sp.value:.8f} | {sp.detail} | rise {sp.rise:.4f}, sag {sp.sag:.4f} | "
                      f"{'yes' if sp.check_ok else 'no'} |")
        md.append(f"| {name} | (end) | {tr.points[-1].value:.6f} | {tr.status}: {tr.message} | {len(tr)} points | |")
    up_jumps = [(p.value, p.direction, p.record.events) for p in jumps]
    hy = sw.hysteresis()
    md += ["", f"Sweep (up-down, step 0.02, {len(sw)} points, {sw.elapsed:.1f} s): branch jumps "
           f"{up_jumps or 'none'}; hysteresis loops {hy['loops']}.", ""]
    md += ["Sweep jump points against the located special points (nearest on either traced branch; the sweep "
           "step is 0.02, a jump is marked at the first value past the end of the branch it followed):", ""]
    for p in jumps:
        if p.direction == "down":   # the down pass follows the arch from h/g = 2.5
            cands = [(abs(sp.value - p.value), sp) for sp in arch.special if sp.kind != "event" and sp.check_ok]
            d, sp = min(cands, key=lambda c: c[0])
            md.append(f"- down jump at h/g = {p.value:.2f} ({p.record.events}): the arch's nearest admissible special "
                      f"point is its {sp.kind} at {sp.value:.6f} (distance {d:.3f}, one sweep step): the sweep leaves "
                      "the arch where it loses stability, at the branch point, not at the fold")
        else:
            md.append(f"- up jump at h/g = {p.value:.2f} ({p.record.events}): the up pass follows the self-contact "
                      "branch, which the trace does not follow (self-contact is not handled): not compared")
    md.append("")
    first_bad = next((p.value for p in arch.points if not p.row.check_ok), None)
    md += [f"Arch branch: first member failing the independent check at h/g = {first_bad} "
           f"(self-intersecting: {next((p.row.self_intersecting for p in arch.points if not p.row.check_ok), None)}); "
           f"continuum end of self-intersection {cont.self_intersection_end:.6f}, continuum fold {cont.fold:.6f}.", ""]

    # ---- the fold and the branch point against N ----
    rows = []
    for n in NS if not QUICK else NS[:2]:
        t0 = time.perf_counter()
        tr = arch_branch(n, max_points=200, max_folds=1)
        el = time.perf_counter() - t0
        fold = tr.folds[0].value if tr.folds else np.nan
        bps = [s.value for s in tr.branch_points if s.value > fold]
        rows.append((n, fold, bps[0] if bps else np.nan, len(tr), el, tr.status))
    md += ["## Arch fold and branch point vs N", "",
           "| N | fold h/g | fold - continuum | branch point h/g | points | time [s] | status |", "|---|---|---|---|---|---|---|"]
    for n, f, b, npts, el, st in rows:
        md.append(f"| {n} | {f:.8f} | {f - cont.fold:+.2e} | {b:.8f} | {npts} | {el:.1f} | {st} |")
    if len(rows) >= 2:
        (n1, f1, b1, *_), (n2, f2, b2, *_) = rows[-2], rows[-1]
        r = (n2 / n1) ** 2
        f_inf, b_inf = f2 + (f2 - f1) / (r - 1), b2 + (b2 - b1) / (r - 1)
        md += ["", f"Richardson (O(1/N^2), N = {n1}, {n2}): fold {f_inf:.7f} (estimated error of N = {n2}: "
               f"{abs(f2 - f_inf):.1e}; continuum {cont.fold:.7f}, difference {f_inf - cont.fold:+.1e}); "
               f"branch point {b_inf:.7f} (L/x0 = {L_RATIO}).", ""]
    fig = new_figure(6.5, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    ns = np.array([r[0] for r in rows], float)
    ax.loglog(ns, np.abs([r[1] - cont.fold for r in rows]), "o-", label="|fold(N) - continuum fold|")
    ax.loglog(ns, np.abs([r[2] - L_RATIO for r in rows]), "s--", label="|branch point(N) - L/x0|")
    ax.loglog(ns, 0.5 * np.abs(rows[0][1] - cont.fold) * (ns[0] / ns) ** 2, "k:", label="slope -2")
    ax.set_xlabel("N")
    ax.set_ylabel("h/g difference")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    _finish(fig, OUT / "fold_vs_N.png")

    # ---- other length ratios: where the arch branch ends (N = 100, 200) ----
    md += ["## Other length ratios: the arch branch traced down from h/g = 2.5 (3 for L/x0 = 2)", "",
           "| L/x0 | N | special points (kind h/g) | end of the trace | continuum fold | continuum self-intersection end |",
           "|---|---|---|---|---|---|"]
    for ell in (1.1, 2.0):
        c = pressure_arch_end(ell)
        for n in ((100,) if QUICK else (100, 200, 400)):
            sc = tent(n).replace(length=ell)
            tr = trace(sc, "h", 3.0 if ell >= 2 else 2.5, 0.0, ds=0.05, ds_max=0.15, max_points=200, max_folds=1)
            sps = ", ".join(f"{sp.kind} {sp.value:.6f}" for sp in tr.special)
            md.append(f"| {ell} | {n} | {sps} | {tr.status}: {tr.message} | {c.fold:.6f} | "
                      f"{c.self_intersection_end if c.self_intersection_end is not None else '-'} |")
    md += ["", "Reading: the symmetric arch loses stability at a symmetry-breaking branch point (antisymmetric "
           "null vector) that converges to h/g = L/x0 with N, before its fold; the fold converges to the "
           "continuum fold as O(1/N^2) (slowly for L/x0 = 1.1, whose arch is tightly curled near the fold). "
           "At L/x0 = 1.1, N = 100 the end links reach zero tension first and the branch ends there.", ""]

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
