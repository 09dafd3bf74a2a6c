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
from eqopt.continuation.trace_files import TraceWriter as _REAL_WRITER  # noqa: E402
from eqopt.plot import _finish, new_figure  # noqa: E402

OUT = Path(__file__).resolve().parent / "output" / "trace"
QUICK = "--quick" in sys.argv
REPEATS = 1 if QUICK else 3


def tent(N, ell=1.5):
    return eqopt.builtin_scene("tent").replace(segments=N, length=ell)


def pair(N, ell=1.5):
    return eqopt.Scene(ell, (1.0, 0.0), eqopt.Load(g=1.0, p=0.0), segments=N)


#: (label, scene factory, parameter, start, stop, trace keywords)
CASES = [
    ("tent g-h, N=100, h/g 2.5 -> 1.3 (arch: branch point)", lambda: tent(100), "h", 2.5, 1.3,
     dict(ds=0.05, ds_max=0.15, max_points=400)),
    ("tent g-h, N=100, arch from h/g 2.5, 20 points", lambda: tent(100), "h", 2.5, 0.0,
     dict(ds=0.05, ds_max=0.15, max_points=20)),
    ("tent g-h, N=200, arch from h/g 2.5, 20 points", lambda: tent(200), "h", 2.5, 0.0,
     dict(ds=0.05, ds_max=0.15, max_points=20)),
    ("tent g-h, N=100, arch from h/g 2.5, 60 points", lambda: tent(100), "h", 2.5, 0.0,
     dict(ds=0.05, ds_max=0.15, max_points=60)),
    ("g-w, N=100, w/g 0 -> 4: events, kinked V, its fold and return", lambda: pair(100), "w", 0.0, 4.0,
     dict(ds=0.05, ds_max=0.15, max_points=150)),
    ("g-p, N=100, p/g 0 -> 3: sagging branch into its kinked end", lambda: pair(100), "p", 0.0, 3.0,
     dict(ds=0.05, ds_max=0.15, max_points=150)),
]


def run(case, locate):
    """(wall time, CPU time of this process, result): CPU time is the robust measure on a shared machine
    (other engineers' jobs stretch the wall time of a run, not its CPU time)."""
    label, make, par, a, b, kw = case
    t0, c0 = time.perf_counter(), time.process_time()
    tr = trace(make(), par, a, b, locate=locate, **kw)
    return time.perf_counter() - t0, time.process_time() - c0, tr


class _RewriteWriter:
    """The previous scheme, re-enacted for the comparison: every save rewrites the whole table, the
    shapes and the special points (trace_files._write, the finished format) and the state."""

    def __init__(self, *a, **k):
        self.inner = _REAL_WRITER(*a, **k)

    def write(self, points, special, state, status, message, elapsed):
        from eqopt.continuation import trace_files as tf
        w = self.inner
        tf._write(w.folder, w.scene, w.parameter, w.start, w.stop, points, special, status, message, elapsed)
        tf.atomic_write_bytes(w.folder / "state.npz", tf._npz_bytes(dict(state)))


def files_cost():
    """Writing the trace to a folder: the same trace without out=, with out= (append-only), and with the
    previous whole-rewrite scheme re-enacted; bytes each save writes."""
    import tempfile
    from eqopt.continuation import trace_files as tf
    case = ("g-w, N=200, w/g 0 -> 4, fixed step ds 0.01", lambda: pair(200), "w", 0.0, 4.0,
            dict(ds=0.01, ds_max=0.01, max_points=600, stability=False))
    modes = ("none", "append", "rewrite")
    wall, cpu, n = {m: np.inf for m in modes}, {m: np.inf for m in modes}, 0
    real_writer = tf.TraceWriter
    for _ in range(REPEATS):
        for mode in modes:
            with tempfile.TemporaryDirectory() as d:
                kw = dict(case[5]) if mode == "none" else dict(case[5], out=Path(d) / "t")
                tf.TraceWriter = _RewriteWriter if mode == "rewrite" else real_writer
                try:
                    t0, c0 = time.perf_counter(), time.process_time()
                    tr = trace(case[1](), case[2], case[3], case[4], **kw)
                    wall[mode] = min(wall[mode], time.perf_counter() - t0)
                    cpu[mode] = min(cpu[mode], time.process_time() - c0)
                finally:
                    tf.TraceWriter = real_writer
                n = len(tr)
    real_append, real_atomic = tf._append, tf.atomic_write_bytes
    saves = {}
    for mode in modes[1:]:   # bytes per save, counted once per writer
        per = []

        def count(fn):
            def f(path, data):
                per.append((Path(path).name, len(data)))
                return fn(path, data)
            return f
        with tempfile.TemporaryDirectory() as d:
            tf._append, tf.atomic_write_bytes = count(real_append), count(real_atomic)
            tf.TraceWriter = _RewriteWriter if mode == "rewrite" else real_writer
            try:
                trace(case[1](), case[2], case[3], case[4], out=Path(d) / "t", **case[5])
            finally:
                tf._append, tf.atomic_write_bytes, tf.TraceWriter = real_append, real_atomic, real_writer
        saves[mode], cur = [], 0
        for name, b in per:
            cur += b
            if name == "state.npz":
                saves[mode].append(cur)
                cur = 0
    md = ["## Writing the trace to a folder (out=)", "",
          f"{case[0]}, no stability, {n} points, best of {REPEATS}; bytes per save over all files (first, median, "
          "second to last; the last save writes the finished folder):", "",
          "| writer | CPU [s] | wall [s] | wall per save [ms] | bytes per save (first / median / 2nd to last) | "
          "bytes in all |", "|---|---|---|---|---|---|"]
    for mode, label in zip(modes, ("no out=", "append-only (this change)", "whole rewrite per save (before)")):
        per_save = "" if mode == "none" else f"{1e3 * (wall[mode] - wall['none']) / n:.1f}"
        sv = saves.get(mode)
        by = "" if sv is None else f"{sv[0]} / {int(np.median(sv))} / {sv[-2]}"
        md.append(f"| {label} | {cpu[mode]:.2f} | {wall[mode]:.2f} | {per_save} | {by} | "
                  f"{'' if sv is None else sum(sv)} |")
    md += ["", "An append-only save appends one CSV row and one shape record and rewrites the state (and the "
               "special-point files when one was added), so its size does not grow with the trace; the previous "
               "scheme rewrote the whole table and all shapes every time (O(points^2) bytes in all). Each "
               "append-only save fsyncs three files (two appends, the state): its wall cost is mostly disk "
               "latency.", ""]
    return md


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for case in (CASES[:2] if QUICK else CASES):
        best = {True: np.inf, False: np.inf}
        cpu = {True: np.inf, False: np.inf}
        res = {}
        for _ in range(REPEATS):
            for loc in (False, True):
                el, c, tr = run(case, loc)
                best[loc], cpu[loc] = min(best[loc], el), min(cpu[loc], c)
                res[loc] = tr
        same = len(res[True]) == len(res[False])
        rows.append((case[0], cpu[False], cpu[True], best[False], best[True], len(res[False]), len(res[True]), same,
                     [(s.kind, s.value, s.accuracy) for s in res[True].special if s.kind != "event"]))
        print(rows[-1])
    md = ["# Cost of locating special points (trace with locate=True vs locate=False)", "",
          f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}, "
          f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}. Best of {REPEATS} runs each, "
          "alternating, in one process; stability of every point on (the default). The overhead is measured on "
          "the process's CPU time (single-threaded BLAS; other jobs on the shared cores stretch wall times by "
          "up to 2x between runs, see the wall columns).", "",
          "Location: regula falsi (Anderson-Bjoerck) on a smooth test function per special point (fold: the "
          "tangent's parameter component; branch point: a bordered test function ~ the smallest singular value "
          "of the bordered Newton matrix), each corrector started from the interpolation of the two bracketing "
          "states (1-2 Newton steps); the special point's record skips the stability eigenvalues. "
          "(Before: bisection on the sign of the determinant from the predictor, about 35 correctors per branch "
          "point: +80 % on the first case in the brief, +45 % (no stability) in the cost table of "
          "studies/output/trace/tent_diagram.md as last generated on main.)", "",
          "| case | CPU locate=False [s] | CPU locate=True [s] | overhead (CPU) | wall F / T [s] | overhead (wall) | "
          "points (F / T) | located (kind, value, accuracy) |",
          "|---|---|---|---|---|---|---|---|"]
    for label, tf, tt, wf, wt, nf, nt, same, sps in rows:
        spl = "; ".join(f"{k} {v:.9f} (+-{a:.0e})" for k, v, a in sps[:4]) or "-"
        spl += f"; ... ({len(sps)} in all)" if len(sps) > 4 else ""
        md.append(f"| {label} | {tf:.3f} | {tt:.3f} | {100 * (tt / tf - 1):+.0f} % | {wf:.2f} / {wt:.2f} | "
                  f"{100 * (wt / wf - 1):+.0f} % | {nf} / {nt}"
                  f"{'' if same else ' (differ)'} | {spl} |")
    md.append("")
    md += files_cost()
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
    ax.set_xlabel(f"CPU time, best of {REPEATS} [s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    _finish(fig, OUT / "bench_trace.png")
    print("\n".join(md))


if __name__ == "__main__":
    main()
