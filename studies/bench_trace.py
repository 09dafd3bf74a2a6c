"""Cost of locating special points on a traced branch: the same trace with locate=True and locate=False.

Writes studies/output/trace/bench_trace.md (table) and bench_trace.png (bars).  Each case is run
REPEATS times alternately with and without location, in one process; the table gives the best time
of each (the machine is shared: the best is the least disturbed) and the overhead ratio.  With
``locate=False`` the sign changes of the fold / branch-point test functions are still seen, but nothing
is located (active-set events and the end of the range are located in both runs: a trace needs them).

Run:  python studies/bench_trace.py [--quick]   (sets OPENBLAS_NUM_THREADS=1 unless set)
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
from eqopt.continuation import trace  # noqa: E402
from eqopt.plot import _finish, new_figure  # noqa: E402

OUT = Path(__file__).resolve().parent / "output" / "trace"
QUICK = "--quick" in sys.argv
REPEATS = 1 if QUICK else 3


def tent(N, ell=1.5):
    return eqopt.builtin_scene("tent").replace(segments=N, length=ell)


def bridge(N, ell=1.5):
    return eqopt.Scene(ell, (1.0, 0.0), eqopt.Load(g=1.0, p=0.0), segments=N)


#: (label, scene factory, parameter, start, stop, trace keywords)
CASES = [
    ("tent g-h, N=100, h/g 2.5 -> 1.3 (arch: branch point)", lambda: tent(100), "h", 2.5, 1.3,
     dict(ds=0.05, ds_max=0.15, max_points=400)),
    ("tent g-h, N=100, arch from h/g 2.5, 20 points (branch point, fold)", lambda: tent(100), "h", 2.5, 0.0,
     dict(ds=0.05, ds_max=0.15, max_points=20)),
    ("tent g-h, N=200, arch from h/g 2.5, 20 points (branch point, fold)", lambda: tent(200), "h", 2.5, 0.0,
     dict(ds=0.05, ds_max=0.15, max_points=20)),
    ("tent g-h, N=100, arch from h/g 2.5, 60 points", lambda: tent(100), "h", 2.5, 0.0,
     dict(ds=0.05, ds_max=0.15, max_points=60)),
]


def run(case, locate):
    label, make, par, a, b, kw = case
    t0 = time.perf_counter()
    tr = trace(make(), par, a, b, locate=locate, **kw)
    return time.perf_counter() - t0, tr


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for case in (CASES[:2] if QUICK else CASES):
        best = {True: np.inf, False: np.inf}
        res = {}
        for _ in range(REPEATS):
            for loc in (False, True):
                el, tr = run(case, loc)
                best[loc] = min(best[loc], el)
                res[loc] = tr
        same = len(res[True]) == len(res[False])
        rows.append((case[0], best[False], best[True], len(res[False]), len(res[True]), same,
                     [(s.kind, s.value, s.accuracy) for s in res[True].special if s.kind != "event"]))
        print(rows[-1])
    md = ["# Cost of locating special points (trace with locate=True vs locate=False)", "",
          f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}. Best of {REPEATS} runs each, "
          "alternating, in one process; stability of every point on (the default).", "",
          "Location: regula falsi (Anderson-Bjoerck) on a smooth test function per special point (fold: the "
          "tangent's parameter component; branch point: a bordered test function ~ the smallest singular value "
          "of the bordered Newton matrix), each corrector started from the interpolation of the two bracketing "
          "states (1-2 Newton steps); the special point's record skips the stability eigenvalues. "
          "(Before: bisection on the sign of the determinant from the predictor, about 35 correctors per branch "
          "point, +80 % on the first case, studies/output/trace/tent_diagram.md.)", "",
          "| case | locate=False [s] | locate=True [s] | overhead | points (F / T) | located (kind, value, accuracy) |",
          "|---|---|---|---|---|---|"]
    for label, tf, tt, nf, nt, same, sps in rows:
        spl = "; ".join(f"{k} {v:.9f} (+-{a:.0e})" for k, v, a in sps) or "-"
        md.append(f"| {label} | {tf:.3f} | {tt:.3f} | {100 * (tt / tf - 1):+.0f} % | {nf} / {nt}"
                  f"{'' if same else ' (differ)'} | {spl} |")
    md.append("")
    (OUT / "bench_trace.md").write_text("\n".join(md) + "\n")
    fig = new_figure(8.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    y = np.arange(len(rows))
    ax.barh(y - 0.2, [r[1] for r in rows], 0.4, label="locate=False")
    ax.barh(y + 0.2, [r[2] for r in rows], 0.4, label="locate=True")
    for k, r in enumerate(rows):
        ax.text(r[2], k + 0.2, f" {100 * (r[2] / r[1] - 1):+.0f} %", va="center", fontsize=8)
    ax.set_yticks(y)
    ax.set_yticklabels([r[0] for r in rows], fontsize=7)
    ax.set_xlabel(f"best of {REPEATS} [s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    _finish(fig, OUT / "bench_trace.png")
    print("\n".join(md))


if __name__ == "__main__":
    main()
