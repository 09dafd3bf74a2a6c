"""Benchmark (issue 20): the stopping rule for a Newton run that is not converging (``deflation.stalled``).

(1) **trace**: every Newton run (probes ``starts.probe_newton`` and deflations ``search._deflate_from``; all go
    through ``deflation.deflated_newton``) of cold default discovers of the tent (g - h, L/x0 = 1.5) at h/g = 1.2
    (N = 30, 50, 100), h/g = 1.6 (N = 30, 50) and g - w = 0.5 (N = 50), run with the rule off; its merit
    history (||M R|| before each step) and line-search fractions recorded.  The rule is a function of the history
    so far only, so what it would have done is read off exactly: the iteration it stops at, and whether that run
    went on to converge (must be none).  Candidate windows / factors tabulated.
(2) **A/B**: the discover with the rule off and on, alternating in one process, cold (the bead-run memo emptied)
    and warm (a second search, the bead runs replayed), CPU seconds and the ratio to one default solve; the
    state sets compared (kept / lost / gained, mirror-aware duplicate distance: ``bench_discover_cuts.compare``).

Writes studies/output/bench_newton_stop.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_newton_stop.py [--repeats K] [--quick] [--ab-only]
(quick: one case each; ab-only: the A/B again, the stored trace kept)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_discover_cuts import _scene, compare, solve_reference  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
QUICK = "--quick" in sys.argv
TRACE_CASES = (("h", 1.2, 30), ("h", 1.2, 50), ("h", 1.2, 100), ("h", 1.6, 30), ("h", 1.6, 50), ("w", 0.5, 50))
AB_CASES = (("h", 1.2, 100), ("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50))
#: a run the rule stops is run again without it for this many times its cap: it must not converge either
LONG_CAP = 10
CANDIDATES = ((3, 1e-2), (4, 1e-2), (5, 1e-2), (6, 1e-2), (8, 1e-2), (5, 3e-2), (5, 1e-3))


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


class _Rule:
    """Every deflated_newton call with the rule on or off (stall_window), each run's record appended to ``runs``."""

    def __init__(self, on: bool, runs=None, long_check: bool = True):
        self.on, self.runs, self.long_check, self.cpu = on, runs, long_check, 0.0

    def __enter__(self):
        from eqopt.discovery import deflation, search
        from eqopt.discovery.deflation import DEFLATION_MAX_ITER, stalled
        self.saved = deflation.deflated_newton
        fn, rule = self.saved, self

        def wrapped(scene, nodes, tension, pairs, known, **kw):
            if not rule.on:
                kw["stall_window"] = 0
            c = time.process_time()
            d = fn(scene, nodes, tension, pairs, known, **kw)
            rule.cpu += time.process_time() - c
            if rule.runs is not None:
                long = None
                if rule.long_check and not rule.on and any(stalled(d.merits[:k], d.alphas[:k - 1]) for k in range(1, len(d.merits) + 1)):
                    # a run the rule stops: would it converge given LONG_CAP times the iterations?
                    kw_long = dict(kw, max_iter=LONG_CAP * kw.get("max_iter", DEFLATION_MAX_ITER))
                    long = bool(fn(scene, nodes, tension, pairs, known, **kw_long).converged)
                rule.runs.append({"converges_with_longer_cap": long,"kind": "deflation" if known else "probe", "converged": bool(d.converged),
                                  "iterations": int(d.iterations), "max_iter": int(kw.get("max_iter", 0)),
                                  "message": d.message, "merits": [float(x) for x in d.merits],
                                  "alphas": [float(x) for x in d.alphas]})
            return d
        deflation.deflated_newton = search.deflated_newton = wrapped
        return self

    def __exit__(self, *exc):
        from eqopt.discovery import deflation, search
        deflation.deflated_newton = search.deflated_newton = self.saved


def stop_at(r, window, alpha_min):
    """The iteration (1-based) at which ``stalled`` would have stopped this run, or None."""
    from eqopt.discovery.deflation import stalled
    for k in range(1, len(r["merits"]) + 1):
        if stalled(r["merits"][:k], r["alphas"][:k - 1], window, alpha_min):
            return k
    return None


def longest_short_run(alphas, alpha_min):
    """The most consecutive steps below ``alpha_min`` of Newton's in a run."""
    best = cur = 0
    for a in alphas:
        cur = cur + 1 if a < alpha_min else 0
        best = max(best, cur)
    return best


def tabulate(runs):
    conv = [r for r in runs if r["converged"]]
    capped = [r for r in runs if not r["converged"] and r["message"].startswith("iteration limit")]
    its = [r["iterations"] for r in conv]
    rows = []
    for window, alpha_min in CANDIDATES:
        stops = [(r, stop_at(r, window, alpha_min)) for r in runs]
        stopped = [(r, k) for r, k in stops if k is not None]
        saved = sum(r["iterations"] - k for r, k in stopped)
        rows.append({"window": window, "alpha_min": alpha_min, "runs_stopped": len(stopped),
                     "converge_with_10x_cap": sum(1 for r, _k in stopped if r.get("converges_with_longer_cap")),
                     "would_have_converged": sum(1 for r, _k in stopped if r["converged"]),
                     "capped_runs_stopped": sum(1 for r, _k in stopped if r in capped),
                     "iterations_saved": int(saved),
                     "longest_short_steps_of_converging": max((longest_short_run(r["alphas"], alpha_min)
                                                              for r in conv), default=0)})
    return {"runs": len(runs), "converging": len(conv), "capped": len(capped),
            "other_failures": len(runs) - len(conv) - len(capped),
            "iterations": int(sum(r["iterations"] for r in runs)),
            "iterations_in_capped": int(sum(r["iterations"] for r in capped)),
            "converged_at": {"median": float(np.median(its)) if its else None, "max": max(its, default=None),
                             "histogram": {str(k): its.count(k) for k in sorted(set(its))}},
            "candidates": rows}


def trace():
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    out = []
    for parameter, value, N in TRACE_CASES[:1] if QUICK else TRACE_CASES:
        sc = _scene(parameter, value, N)
        runs = []
        MEMO.clear()
        with _Rule(False, runs):
            found = discover(sc)
        row = {"case": f"{parameter}={value}, N={N}", "states": len(found.states), **tabulate(runs)}
        out.append((row, runs))
        c8 = next(c for c in row["candidates"] if c["window"] == 5 and c["alpha_min"] == 1e-2)
        print(f"trace {row['case']}: {row['runs']} runs ({row['converging']} converge at <= "
              f"{row['converged_at']['max']}, {row['capped']} capped, {row['iterations']} iterations, "
              f"{row['iterations_in_capped']} in capped); rule 5/1e-2 stops {c8['runs_stopped']} "
              f"(would-have-converged {c8['would_have_converged']}), saves {c8['iterations_saved']}", flush=True)
    return out


def ab(repeats):
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    rows = []
    for parameter, value, N in AB_CASES[2:3] if QUICK else AB_CASES:
        sc = _scene(parameter, value, N)
        ref = solve_reference(sc)
        keys = ("off_cold", "on_cold", "off_warm", "on_warm")
        cpu, newton = {k: [] for k in keys}, {k: [] for k in keys}
        found = {}
        for rep in range(repeats):
            for on in ((False, True) if rep % 2 == 0 else (True, False)):
                name = "on" if on else "off"
                MEMO.clear()
                for run in ("cold", "warm"):
                    runs = []
                    with _Rule(on, runs, long_check=False) as rule:
                        c = time.process_time()
                        f = discover(sc)
                        cpu[f"{name}_{run}"].append(time.process_time() - c)
                    newton[f"{name}_{run}"].append({"runs": len(runs), "iterations": sum(r["iterations"] for r in runs),
                                                    "cpu": rule.cpu,
                                                    "stopped": sum(1 for r in runs
                                                                   if r["message"].startswith("not converging"))})
                    found[f"{name}_{run}"] = f
        cmp = {run: compare(sc, [s.result.nodes for s in found[f"off_{run}"].states],
                            [s.result.nodes for s in found[f"on_{run}"].states]) for run in ("cold", "warm")}
        med = {k: float(np.median(v)) for k, v in cpu.items()}
        row = {"case": f"{parameter}={value}, N={N}", "solve_cpu": ref, "cpu": cpu, "median_cpu": med,
               "ratio_to_solve": {k: v / ref for k, v in med.items()}, "newton": newton, "states": cmp,
               "load_average": os.getloadavg()}
        rows.append(row)
        print(f"A/B {row['case']}: " + ", ".join(f"{k} {v:.2f} s ({v / ref:.0f}x)" for k, v in med.items())
              + "; Newton iterations (CPU s, median) " + ", ".join(
                  f"{k} {newton[k][0]['iterations']} ({np.median([x['cpu'] for x in newton[k]]):.2f})" for k in keys)
              + "; states " + ", ".join(f"{run} {c['before']}->{c['after']} lost {c['lost']} gained {c['gained']}"
                                        for run, c in cmp.items()), flush=True)
    return rows


def plot(trace_rows, path):
    from eqopt.discovery.deflation import STALL_ALPHA as STALL_ALPHA_DEFAULT
    from eqopt.discovery.deflation import STALL_WINDOW as STALL_WINDOW_DEFAULT
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for _row, runs in trace_rows:
        for r in runs:
            m = np.asarray(r["merits"])
            if len(m) < 2:
                continue
            ax.semilogy(np.arange(1, len(m) + 1), m / m[0], color="C0" if r["converged"] else "C3", lw=0.5, alpha=0.5)
            k = stop_at(r, STALL_WINDOW_DEFAULT, STALL_ALPHA_DEFAULT)
            if k is not None:
                ax.plot(k, m[k - 1] / m[0], "kx", ms=4)
    ax.set_xlabel("Newton iteration")
    ax.set_ylabel("merit / merit at iteration 1")
    ax.set_title("Newton runs of the traced discovers: converging (blue), not (red); x: the rule's stop",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    repeats = int(_arg("--repeats", 2))
    if "--ab-only" in sys.argv:   # re-measure the A/B, keeping the stored trace
        path = OUT / ("bench_newton_stop_quick.json" if QUICK else "bench_newton_stop.json")
        stored = json.loads(path.read_text())
        stored["ab"] = ab(repeats)
        path.write_text(json.dumps(stored, indent=1))
        return
    t = trace()
    pooled = tabulate([r for _row, runs in t for r in runs])
    print("pooled:", json.dumps({k: v for k, v in pooled.items() if k != "candidates"}))
    for c in pooled["candidates"]:
        print("  ", c)
    rows = ab(repeats)
    OUT.mkdir(parents=True, exist_ok=True)
    name = "bench_newton_stop_quick" if QUICK else "bench_newton_stop"
    (OUT / f"{name}.json").write_text(json.dumps({"trace": [row for row, _runs in t], "pooled": pooled,
                                                  "ab": rows}, indent=1))
    plot(t, OUT / f"{name}.png")


if __name__ == "__main__":
    main()
