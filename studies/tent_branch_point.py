"""The arch's symmetry-breaking branch point followed in L/x0, with the arch fold (issue 20 item 5).

The smooth symmetric arch of g - h (self-contact off) is traced down from h/g = 2.5 at L/x0 = 1.5 through its
branch point (h/g = L/x0 in the continuum: horizontal end tangents) to its fold.  The branch point is followed
in L/x0 over [1.1, 2.5] with ``branch_point_curve`` and the fold with ``fold_curve``, at N = 50, 100, 200;
both are located exactly at L/x0 = 1.2, 1.5, 2.0 (and 1.1, 1.7, 2.5) and compared with the closed form
h/g = L/x0 and, for the fold, with the continuum folds of studies/fold_curves.py (read from
studies/output/fold_curves.json: Chebyshev collocation, not recomputed here).  A check independent of the
curve: ``trace`` at L/x0 = 1.2 and 2.0 locates its own branch point, which must agree with the curve's.

Writes studies/output/tent_branch_point.json (located points, errors, ends of each leg, costs) and .png (the
curves over L/x0 with the exact line, and the branch point's error against N).

Run:  python studies/tent_branch_point.py
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import trace  # noqa: E402
from eqopt.continuation.branch_point_curve import branch_point_curve  # noqa: E402
from eqopt.plot import _finish, new_figure  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
NS = (50, 100, 200)
AT = (1.1, 1.2, 1.5, 1.7, 2.0, 2.5)
BOUNDS = (1.1, 2.5)
CHECK_L = (1.2, 2.0)


def arch(N, ell=1.5):
    return eqopt.builtin_scene("tent").replace(segments=N, length=ell, self_contact=False)


def main():
    theory = json.loads((OUT / "fold_curves.json").read_text())["theory_fold"]
    rows, curves = {}, {}
    for N in NS:
        t = time.perf_counter()
        tr = trace(arch(N), "h", 2.5, 1.0, ds=0.05, max_folds=1, stability=False)
        t_trace = time.perf_counter() - t
        t = time.perf_counter()
        bpc = branch_point_curve(arch(N), "h", "L", BOUNDS, branch_point=tr.branch_points[0], at=AT)
        t_bp = time.perf_counter() - t
        t = time.perf_counter()
        fc = eqopt.fold_curve(arch(N), "h", "L", BOUNDS, fold=tr.folds[0], at=AT)
        t_fold = time.perf_counter() - t
        direct = {}
        for ell in CHECK_L:
            d = trace(arch(N, ell), "h", ell + 0.2, ell - 0.2, ds=0.05, max_points=30, stability=False)
            direct[f"{ell:g}"] = d.branch_points[0].value if d.branch_points else None
        bp_at = {p.second: p.first for p in bpc.located}
        fold_at = {p.second: p.first for p in fc.located}
        curves[N] = (bpc, fc)
        rows[N] = dict(
            branch_point={f"{x:g}": bp_at.get(x) for x in AT},
            branch_point_error={f"{x:g}": (bp_at[x] - x) if x in bp_at else None for x in AT},
            branch_point_by_trace=direct,
            curve_minus_trace={k: (bp_at[float(k)] - v) if v is not None and float(k) in bp_at else None
                               for k, v in direct.items()},
            fold={f"{x:g}": fold_at.get(x) for x in AT},
            fold_error_vs_continuum={f"{x:g}": (fold_at[x] - theory[f"{x:g}"]) if x in fold_at else None
                                     for x in AT if f"{x:g}" in theory},
            branch_point_minus_fold={f"{x:g}": (bp_at[x] - fold_at[x]) if x in bp_at and x in fold_at else None
                                     for x in AT},
            max_transversality=float(max(p.transversality for p in bpc.points)),
            legs=dict(branch_point=[dict(sense=g.sense, status=g.status.value, message=g.message) for g in bpc.legs],
                      fold=[dict(sense=g.sense, status=g.status.value, message=g.message) for g in fc.legs]),
            L_range=dict(branch_point=[float(bpc.second_values.min()), float(bpc.second_values.max())],
                         fold=[float(fc.second_values.min()), float(fc.second_values.max())]),
            seconds=dict(trace=t_trace, branch_point_curve=t_bp, fold_curve=t_fold),
            points=dict(branch_point=len(bpc), fold=len(fc)), newton_steps=bpc.newton_steps)
        print(N, json.dumps(rows[N]["branch_point_error"]), json.dumps(rows[N]["curve_minus_trace"]), flush=True)
    doc = dict(N=list(NS), at=list(AT), bounds=list(BOUNDS), levels={str(N): r for N, r in rows.items()},
               continuum_fold=theory)
    (OUT / "tent_branch_point.json").write_text(json.dumps(doc, indent=1))
    figure(curves, rows, theory)


def figure(curves, rows, theory):
    fig = new_figure(11, 4.6)
    ax, ax2 = fig.subplots(1, 2)
    L = np.linspace(1.0, 2.6, 50)
    ax.plot(L, L, "k:", lw=1, label="h/g = L/x0 (closed form: horizontal end tangents)")
    Ls = sorted(float(x) for x in theory)
    ax.plot(Ls, [theory[f"{x:g}"] for x in Ls], "ko", ms=3, label="continuum arch fold (collocation)")
    for k, (N, (bpc, fc)) in enumerate(curves.items()):
        ax.plot(bpc.second_values, bpc.first_values, "-", color=f"C{k}", lw=1.2, label=f"branch point, N = {N}")
        ax.plot(fc.second_values, fc.first_values, "--", color=f"C{k}", lw=1.2, label=f"fold, N = {N}")
    ax.set_xlabel("L/x0")
    ax.set_ylabel("h/g")
    ax.set_title("g - h arch: symmetry-breaking branch point and fold over L/x0", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    for x in (1.2, 1.5, 2.0):
        e = [(N, abs(rows[N]["branch_point_error"][f"{x:g}"])) for N in rows
             if rows[N]["branch_point_error"][f"{x:g}"] is not None]
        ax2.semilogy(*zip(*[(N, max(v, 1e-16)) for N, v in e]), "o-", ms=4, label=f"L/x0 = {x:g}")
    ax2.set_xlabel("N")
    ax2.set_ylabel("|branch point - L/x0|")
    ax2.set_title("discrete branch point vs the closed form: exponential in N", fontsize=9)
    ax2.legend(fontsize=8)
    _finish(fig, OUT / "tent_branch_point.png")


if __name__ == "__main__":
    main()
