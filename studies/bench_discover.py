"""Benchmark (issue 20 acceptance): eqopt.discover, against the code at main and against a single solve.

1. **this branch against main**, interleaved child processes (main, branch, main, branch ...; ``PYTHONPATH``
   set to each tree), each timing one default discover per case (wall and CPU time of the process: the machine
   is shared, CPU time is the steadier measure) and reporting the states it found (label, stability, energy,
   nodes).  Cases: the tent g - h (L/x0 = 1.5, ``eqopt.builtin_scene("tent")``) at h/g = 1.2 and 1.6 and the
   tent g - w at w/g = 0.5, N = 50, and the tent at h/g = 1.2, N = 100.  A state of main counts as kept when
   the branch found one within the duplicate distance (mirror image allowed) - the speed-up must not cost states;
2. **discover against a single default solve** of the same scene (the issue's target at N = 100: at most 50x),
   both in this process, discover at N = 100 and at N = 50, each against the solve at its own N; with the
   per-source table (starts, new states, seconds, bead steps) of each search.  Two references: a *repeated*
   solve of the scene (median of 5 after a first one: the NLP back-end's continuation cache answers the
   pressure continuation, the reference of the earlier measurements) and a *first* solve of the scene (the
   cache emptied before each of 5 solves; the compiled NLP stays warm) - what a solve of a new scene costs,
   and what discover's own first solve pays.
3. **cold and warm**: a *cold* discover is the first of its scene in the process (on this branch the bead-run
   memo, ``eqopt.discovery.replay.MEMO``, emptied before it); a *warm* one is a second discover of the same
   scene right after (this branch replays the first one's bead runs exactly: same states to the last bit, the
   JSON says whether they were).  Both trees are timed both ways in part 1, and the ratios to a solve in part 2
   are given for both: the warm discover against the repeated solve (both answered partly from what the first
   call learnt), the cold one against the first solve.

Writes studies/output/bench_discover.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_discover.py [--quick] [--main PATH] [--repeats K]
(quick: part 2 only; --main: the main tree, default /work/main; --plot: only the figure, from the JSON)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
HERE = Path(__file__).resolve().parents[1]
QUICK = "--quick" in sys.argv
#: (parameter, value, N) of the state-set comparison against main
CASES = (("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50), ("h", 1.2, 100))
TARGET_N = 100
TARGET = 50.0


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def _scene(parameter, value, N):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)


def _clear_memo():
    """Empty the bead-run memo where the tree has one (this branch: eqopt.discovery.replay; main: none)."""
    try:
        from eqopt.discovery.replay import MEMO
    except ImportError:
        return
    MEMO.clear()


def _discover_timed(sc):
    from eqopt.discovery import discover
    w, c = time.perf_counter(), time.process_time()
    found = discover(sc)
    return found, time.perf_counter() - w, time.process_time() - c


def _same_states(a, b) -> bool:
    """Whether two searches returned the same states to the last bit (nodes, stability, how found)."""
    import numpy as np
    return len(a.states) == len(b.states) and all(
        np.array_equal(x.result.nodes, y.result.nodes) and x.stable is y.stable and x.how == y.how
        for x, y in zip(a.states, b.states))


def _records(found):
    return [r.as_dict() for r in found.searched]


def child():
    """One default discover per case in this process (the tree on PYTHONPATH); prints one JSON line."""
    import eqopt
    out = {"tree": None, "cases": []}
    for parameter, value, N in CASES:
        sc = _scene(parameter, value, N)
        eqopt.solve(sc)   # imports and first-call set-up out of the timing
        out["tree"] = str(Path(eqopt.__file__).resolve().parents[1])
        try:
            _clear_memo()
            found, wall, cpu = _discover_timed(sc)
            again, wall2, cpu2 = _discover_timed(sc)   # warm: a second discover of the scene
        except Exception as exc:   # noqa: BLE001 - a crash of one tree's discover is a result to report
            out["cases"].append({"case": f"{parameter}={value:g}, N={N}", "error": f"{type(exc).__name__}: {exc}"})
            continue
        out["cases"].append({
            "case": f"{parameter}={value:g}, N={N}", "wall": wall, "cpu": cpu, "warm_wall": wall2, "warm_cpu": cpu2,
            "warm_same_states": _same_states(found, again), "exhausted": found.exhausted,
            "starts": sum(r.starts for r in found.searched), "tol": found.duplicate_distance,
            "searched": _records(found),
            "states": [{"label": s.label(), "stable": s.stable.value, "smallest_eigenvalue": s.smallest_eigenvalue,
                        "energy": s.energy, "regime": s.result.regime.value, "nodes": s.result.nodes.tolist()}
                       for s in found.states]})
    print("RESULT " + json.dumps(out), flush=True)


def run_child(tree):
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    p = subprocess.run([sys.executable, __file__, "--child"], env=env, cwd=str(tree), capture_output=True, text=True)
    for line in p.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"child in {tree} failed:\n{p.stderr[-3000:]}")


def _solve_times(sc, first: bool):
    """Median wall and CPU seconds of 5 default solves of ``sc``; ``first``: the NLP back-end's continuation
    cache emptied before each (a first solve of the scene), else repeats of a solve the cache answers."""
    import eqopt
    from eqopt.solvers import get_backend
    times, cpus = [], []
    for _ in range(5):
        if first:
            get_backend("nlp").continuation_cache.clear()
        t, c = time.perf_counter(), time.process_time()
        eqopt.solve(sc)
        times.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return sorted(times)[2], sorted(cpus)[2]


def compare_states(a, b, parameter, value, N):
    """Which of ``a``'s states (main) ``b`` (branch) also found, and ``b``'s extra ones (same scene)."""
    import numpy as np
    from eqopt.discovery.distance import scene_is_mirror_symmetric, state_distance
    sc = _scene(parameter, value, N)
    mirror = scene_is_mirror_symmetric(sc)

    def near(s, pool):
        d = [state_distance(sc, np.array(s["nodes"]), np.array(t["nodes"]), mirror=mirror) for t in pool]
        return min(d, default=np.inf)

    tol = a["tol"]
    missing = [f"{s['stable']} {s['label']} (E = {s['energy']})" for s in a["states"] if near(s, b["states"]) > tol]
    extra = [f"{s['stable']} {s['label']} (E = {s['energy']})" for s in b["states"] if near(s, a["states"]) > tol]
    same_stability = all(
        min(b["states"], key=lambda t: state_distance(sc, np.array(s["nodes"]), np.array(t["nodes"]),
                                                      mirror=mirror))["stable"] == s["stable"]
        for s in a["states"] if near(s, b["states"]) <= tol)
    return {"main_regimes": [s["regime"] for s in a["states"]], "branch_regimes": [s["regime"] for s in b["states"]],
            "main_states": len(a["states"]), "branch_states": len(b["states"]), "missing": missing,
            "extra": extra, "same_stability": same_stability}


def _strip(res):
    return {**res, "cases": [c | {"states": [{k: v for k, v in s.items() if k != "nodes"}
                                             for s in c.get("states", ())]} for c in res["cases"]]}


def main():
    main_tree = Path(_arg("--main", "/work/main"))
    repeats = int(_arg("--repeats", "1"))
    pairs = []
    if not QUICK:
        for _ in range(repeats):
            a = run_child(main_tree)
            b = run_child(HERE)
            cmp = []
            for (parameter, value, N), ca, cb in zip(CASES, a["cases"], b["cases"]):
                if "error" in ca or "error" in cb:
                    cmp.append({"case": ca["case"], "main_error": ca.get("error"), "branch_error": cb.get("error"),
                                "main_cpu": ca.get("cpu", 0.0), "branch_cpu": cb.get("cpu", 0.0),
                                "main_states": len(ca.get("states", ())), "branch_states": len(cb.get("states", ()))})
                    print(f"{ca['case']}: main {ca.get('error', 'ran')}; branch {cb.get('error', 'ran')}, "
                          f"{len(cb.get('states', ()))} states", flush=True)
                    continue
                c = compare_states(ca, cb, parameter, value, N)
                c.update(case=ca["case"], main_cpu=ca["cpu"], branch_cpu=cb["cpu"], cpu_ratio=ca["cpu"] / cb["cpu"],
                         main_warm_cpu=ca["warm_cpu"], branch_warm_cpu=cb["warm_cpu"],
                         warm_cpu_ratio=ca["warm_cpu"] / cb["warm_cpu"],
                         warm_same_states=(ca["warm_same_states"], cb["warm_same_states"]),
                         same_regimes=sorted(c["main_regimes"]) == sorted(c["branch_regimes"]))
                cmp.append(c)
                print(f"{c['case']}: main {ca['cpu']:.1f} s CPU (warm {ca['warm_cpu']:.1f}), {c['main_states']} states; "
                      f"branch {cb['cpu']:.1f} s CPU (warm {cb['warm_cpu']:.1f}), {c['branch_states']} states; ratio cold "
                      f"{c['cpu_ratio']:.2f}x, warm {c['warm_cpu_ratio']:.2f}x; missing {c['missing']}, extra "
                      f"{len(c['extra'])}; same verdicts {c['same_regimes']}, same stability {c['same_stability']}; "
                      f"warm = cold states (main, branch) {c['warm_same_states']}", flush=True)
            pairs.append({"main": _strip(a), "branch": _strip(b), "comparison": cmp})
    import eqopt
    target = {}
    for N in (TARGET_N, 50):
        sc = _scene("h", 1.2, N)
        eqopt.solve(sc)
        (t_solve, c_solve), (t_first, c_first) = _solve_times(sc, first=False), _solve_times(sc, first=True)
        _clear_memo()
        found, t_disc, c_disc = _discover_timed(_scene("h", 1.2, N))
        again, t_warm, c_warm = _discover_timed(_scene("h", 1.2, N))
        target[N] = {"solve_N": N, "solve_seconds": t_solve, "solve_cpu": c_solve, "discover_seconds": t_disc,
                     "discover_cpu": c_disc, "ratio_to_solve": t_disc / t_solve, "cpu_ratio_to_solve": c_disc / c_solve,
                     "met": t_disc / t_solve <= TARGET, "first_solve_seconds": t_first, "first_solve_cpu": c_first,
                     "ratio_to_first_solve": t_disc / t_first, "cpu_ratio_to_first_solve": c_disc / c_first,
                     "met_against_first_solve": t_disc / t_first <= TARGET,
                     "warm_discover_seconds": t_warm, "warm_discover_cpu": c_warm,
                     "warm_cpu_ratio_to_solve": c_warm / c_solve, "warm_cpu_ratio_to_first_solve": c_warm / c_first,
                     "warm_met": c_warm / c_solve <= TARGET, "warm_same_states": _same_states(found, again),
                     "warm_reason": again.reason, "warm_searched": _records(again),
                     "states": len(found.states), "stable": len(found.stable),
                     "exhausted": found.exhausted, "reason": found.reason, "bead_steps": found.bead_steps,
                     "searched": _records(found), "summary": found.summary()}
        print(f"discover at N = {N}: {t_disc:.2f} s wall ({c_disc:.2f} s CPU) = {t_disc / t_solve:.0f}x a repeated "
              f"solve ({c_disc / c_solve:.0f}x in CPU time), {t_disc / t_first:.0f}x a first solve "
              f"({c_disc / c_first:.0f}x in CPU time) at N = {N}; {len(found.states)} states", flush=True)
        print(f"   warm (a second discover of the scene): {c_warm:.2f} s CPU = {c_warm / c_solve:.0f}x a repeated solve, "
              f"{c_warm / c_first:.0f}x a first solve; same states as the cold one: {_same_states(found, again)}",
              flush=True)
        print(found.summary())
        for r in found.searched:
            print(f"   {r.source.value:13s} {r.starts:3d} starts {r.new:2d} new {r.seconds:6.2f} s  {r.note}")
    out = {"against_main": pairs, "target": TARGET, "discover_vs_solve": target,
           "machine": f"{platform.machine()}, {os.cpu_count()} cores", "load_average": os.getloadavg()}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_discover.json").write_text(json.dumps(out, indent=1))
    plot(out)


def plot(out):
    """The figure of a run's results (``out`` as written to bench_discover.json)."""
    from eqopt.plot import _finish, new_figure
    pairs = out["against_main"]
    target = {int(N): t for N, t in out["discover_vs_solve"].items()}
    fig = new_figure(7, 3.2)
    ax = fig.add_subplot(1, 2, 1)
    if pairs:
        cmp = pairs[0]["comparison"]
        x = range(len(cmp))

        def mean(field, k):   # over the repeats
            v = [p["comparison"][k].get(field, 0.0) for p in pairs]
            return sum(v) / len(v)
        for off, field, colour, label in ((-0.3, "main_cpu", "0.6", "main cold"), (-0.1, "branch_cpu", "C0", "branch cold"),
                                          (0.1, "main_warm_cpu", "0.8", "main warm"),
                                          (0.3, "branch_warm_cpu", "C2", "branch warm")):
            ax.bar([k + off for k in x], [mean(field, k) for k in x], 0.2, color=colour, label=label)
        ax.set_xticks(list(x), [f"{c['case']}\n{c['main_states']} / {c['branch_states']} states" for c in cmp],
                      fontsize=6)
        ax.set_ylabel("CPU seconds")
        ax.legend(fontsize=7)
        ax.set_title(f"discover: main against this branch\n(mean of {len(pairs)} repeats)", fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    labels, heights, colours = [], [], []
    for N, t in target.items():
        labels += [f"solve\nrepeat {N}", f"solve\nfirst {N}", f"discover\ncold {N}", f"discover\nwarm {N}"]
        heights += [t["solve_cpu"], t["first_solve_cpu"], t["discover_cpu"], t["warm_discover_cpu"]]
        colours += ["0.75", "0.45", "C0", "C2"]
    ax.bar(labels, heights, color=colours)
    ax.tick_params(axis="x", labelsize=6)
    ax.axhline(TARGET * target[TARGET_N]["solve_cpu"], color="C3", lw=0.8, ls="--",
               label=f"{TARGET:g}x a repeated solve, N = {TARGET_N}")
    ax.axhline(TARGET * target[TARGET_N]["first_solve_cpu"], color="C1", lw=0.8, ls=":",
               label=f"{TARGET:g}x a first solve, N = {TARGET_N}")
    ax.set_yscale("log")
    ax.set_ylabel("CPU seconds")
    ax.legend(fontsize=6)
    ax.set_title("\n".join(f"N = {N}: cold {t['cpu_ratio_to_first_solve']:.0f}x a first solve, warm "
                            f"{t['warm_cpu_ratio_to_solve']:.0f}x a repeated one" for N, t in target.items()), fontsize=7)
    fig.subplots_adjust(wspace=0.35, bottom=0.2)
    _finish(fig, OUT / "bench_discover.png")


if __name__ == "__main__":
    if "--plot" in sys.argv:   # the figure again from the last run's JSON
        plot(json.loads((OUT / "bench_discover.json").read_text()))
    elif "--child" in sys.argv:
        child()
    else:
        main()
