"""The tent's regime-boundary curves over L/x0: the arch fold followed in two parameters (eqopt.fold_curve).

The smooth symmetric arch of g - h (self-contact off: the family the continuum arch fold belongs to) is traced
down from h/g = 2.5 at L/x0 = 1.5 to its fold, and the fold is followed in L/x0 over [1.05, 2.5] with
``fold_curve`` at N = 100, 200, 400.  Overlaid: the continuum fold and the end of self-intersection of the
symmetric arch family (eqopt.theory.arch.pressure_arch_end, Chebyshev collocation), and the exact lines of
the regime diagram: h/g = x0/L (Theorem 1's lower end of the no-smooth range), h/g = 1, and h/g = L/x0 (the
arch's symmetry-breaking branch point: horizontal end tangents).

Writes studies/output/fold_curves.png (the curves) and studies/output/fold_curves.json (the located folds at
L/x0 = 1.1, 1.2, 1.5, 1.7, 2.0, 2.5 for each N, their errors against the continuum and the orders between
levels, where each curve ended and why, and the cost: each fold curve against a single trace of the same
scene from h/g = 2.5 to its fold, and against tracing once per theory L/x0, all in this run).

Run:  python studies/fold_curves.py [--quick]   (--quick: N = 100 and 200 only, fewer theory points)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import trace  # noqa: E402
from eqopt.plot import new_figure, _finish  # noqa: E402
from eqopt.theory.arch import pressure_arch_end  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
QUICK = "--quick" in sys.argv
NS = (100, 200) if QUICK else (100, 200, 400)
AT = (1.1, 1.2, 1.5, 1.7, 2.0, 2.5)
THEORY_L = (1.05, 1.1, 1.2, 1.35, 1.5, 1.7, 2.0, 2.5) if QUICK else \
    (1.05, 1.075, 1.1, 1.15, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.85, 2.0, 2.25, 2.5)


def arch(N, ell=1.5):
    return eqopt.builtin_scene("tent").replace(segments=N, length=ell, self_contact=False)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    theory = {L: pressure_arch_end(L) for L in THEORY_L + tuple(x for x in AT if x not in THEORY_L)}
    t_theory = time.perf_counter() - t0
    curves, rows = {}, {}
    for N in NS:
        t = time.perf_counter()
        tr = trace(arch(N), "h", 2.5, 1.0, ds=0.05, max_folds=1, stability=False)
        t_trace = time.perf_counter() - t
        t = time.perf_counter()
        fc = eqopt.fold_curve(arch(N), "h", "L", (1.05, 2.5), fold=tr.folds[0], at=AT)
        t_curve = time.perf_counter() - t
        t = time.perf_counter()
        per_L = [trace(arch(N, L), "h", 3.0 if L >= 2 else 2.5, 1.0, ds=0.05, max_folds=1, stability=False)
                 for L in (1.2, 2.0, 2.5)]   # a sample of per-L/x0 traces (the cost a user pays without fold_curve)
        t_per = (time.perf_counter() - t) / len(per_L)
        curves[N] = fc
        located = {p.second: p.first for p in fc.located}
        rows[N] = {
            "located": {f"{L:g}": located.get(L) for L in AT},
            "error_vs_continuum": {f"{L:g}": (located[L] - theory[L].fold) if L in located else None for L in AT},
            "ends": [{"sense": leg.sense, "status": leg.status.value, "message": leg.message} for leg in fc.legs],
            "L_range": [float(fc.second_values.min()), float(fc.second_values.max())],
            "points": len(fc), "newton_steps": fc.newton_steps,
            "seconds": {"trace_to_fold": t_trace, "fold_curve": t_curve, "mean_trace_per_L": t_per},
            "ratio_fold_curve_vs_single_trace": t_curve / t_trace,
            "ratio_fold_curve_vs_one_trace_per_theory_L": t_curve / (t_per * len(THEORY_L)),
        }
        print(f"N = {N}: curve over L/x0 {rows[N]['L_range']} in {t_curve:.2f} s ({len(fc)} points) = "
              f"{t_curve / t_trace:.2f} x a single trace; ends: {[leg.status.value for leg in fc.legs]}", flush=True)
    orders = {}
    for L in AT:
        e = [rows[N]["error_vs_continuum"][f"{L:g}"] for N in NS]
        orders[f"{L:g}"] = [float(np.log2(a / b)) if a and b and a / b > 0 else None for a, b in zip(e, e[1:])]
    out = {"N": list(NS), "at": list(AT), "theory_fold": {f"{L:g}": theory[L].fold for L in sorted(theory)},
           "theory_self_intersection_end": {f"{L:g}": theory[L].self_intersection_end for L in sorted(theory)},
           "theory_seconds": t_theory, "levels": rows, "orders_between_levels": orders,
           "machine": platform.machine(), "python": platform.python_version()}
    (OUT / "fold_curves.json").write_text(json.dumps(out, indent=1))
    figure(curves, theory)
    print(json.dumps(orders))


def figure(curves, theory):
    fig = new_figure(11, 4.6)
    ax, ax2 = fig.subplots(1, 2)
    L = np.linspace(1.0, 2.6, 200)
    ax.fill_between(L, 1 / L, 1.0, color="0.9", label="no smooth state (x0/L < h/g < 1)")
    ax.plot(L, L, "k:", lw=1, label="h/g = L/x0: arch branch point")
    Ls = sorted(theory)
    ax.plot(Ls, [theory[x].fold for x in Ls], "ko", ms=4, label="continuum arch fold (collocation)")
    si = [(x, theory[x].self_intersection_end) for x in Ls if theory[x].self_intersection_end is not None]
    if si:
        ax.plot(*zip(*si), "k^", ms=4, mfc="none", label="continuum: arch simple again (self-intersection end)")
    for N, fc in curves.items():
        ax.plot(fc.second_values, fc.first_values, "-", lw=1.2, label=f"discrete fold curve, N = {N}")
        p = fc.points[0]
        ax.plot([p.second], [p.first], "x", color="C3")
    ax.set_xlabel("L/x0")
    ax.set_ylabel("h/g")
    ax.set_title("g - h tent: arch fold vs L/x0 (x: curve ends, a link goes slack)")
    ax.set_xlim(1.0, 2.6)
    ax.set_ylim(0.6, 2.0)
    ax.legend(fontsize=7, loc="upper left")
    for N, fc in curves.items():
        pts = [(p.second, abs(p.first - theory[p.second].fold)) for p in fc.located]
        if pts:
            ax2.semilogy(*zip(*pts), "o-", ms=4, label=f"N = {N}")
    ax2.set_xlabel("L/x0")
    ax2.set_ylabel("|fold(N) - continuum fold|")
    ax2.set_title("error at the located L/x0: O(1/N^2) where resolved")
    ax2.legend(fontsize=8)
    _finish(fig, OUT / "fold_curves.png")


if __name__ == "__main__":
    main()
