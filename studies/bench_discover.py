"""Benchmark (issue 20 acceptance): eqopt.discover, against the code at main and against a single solve.

Two ratios, the tent g - h at h/g = 1.2, L/x0 = 1.5 (``eqopt.builtin_scene("tent")``), default ``discover``:

1. **this branch against main** at N = 50: interleaved child processes (main, branch, main, branch ...;
   ``PYTHONPATH`` set to each tree), each timing one default discover (wall and CPU time of the process: the
   machine is shared, CPU time is the steadier measure) and reporting the states it found (label, stability,
   smallest eigenvalue) - the speed-up must not cost states;
2. **discover against a single solve** at N = 100 (the issue's target: at most 50x), both in this process.

Writes studies/output/bench_discover.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_discover.py [--quick] [--main PATH] [--repeats K]
(quick: ratio 2 at N = 50, one repeat; --main: the main tree, default /work/main)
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
N_COMPARE = 50
N_TARGET = 50 if QUICK else 100
TARGET = 50.0


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def _scene(N):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", 1.2)


def child(N):
    """One default discover in this process (the tree on PYTHONPATH); prints one JSON line."""
    import eqopt
    from eqopt.discovery import discover
    sc = _scene(N)
    eqopt.solve(sc)   # imports and first-call set-up out of the timing
    w, c = time.perf_counter(), time.process_time()
    found = discover(sc)
    out = {"tree": str(Path(eqopt.__file__).resolve().parents[1]), "N": N, "wall": time.perf_counter() - w,
           "cpu": time.process_time() - c, "exhausted": found.exhausted, "reason": found.reason,
           "starts": sum(r.starts for r in found.searched),
           "states": [{"label": s.label(), "stable": s.stable.value, "smallest_eigenvalue": s.smallest_eigenvalue,
                       "energy": s.energy, "sag": s.result.sag, "rise": s.result.rise} for s in found.states]}
    print("RESULT " + json.dumps(out), flush=True)


def run_child(tree, N):
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    p = subprocess.run([sys.executable, __file__, "--child", str(N)], env=env, cwd=str(tree), capture_output=True,
                       text=True)
    for line in p.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"child in {tree} failed:\n{p.stderr[-3000:]}")


def main():
    main_tree = Path(_arg("--main", "/work/main"))
    repeats = int(_arg("--repeats", "1"))
    pairs = []
    if not QUICK:
        for k in range(repeats):
            a = run_child(main_tree, N_COMPARE)
            print(f"main   : {a['wall']:.1f} s wall, {a['cpu']:.1f} s CPU, {len(a['states'])} states", flush=True)
            b = run_child(HERE, N_COMPARE)
            print(f"branch : {b['wall']:.1f} s wall, {b['cpu']:.1f} s CPU, {len(b['states'])} states", flush=True)
            pairs.append({"main": a, "branch": b, "cpu_ratio": a["cpu"] / b["cpu"],
                          "wall_ratio": a["wall"] / b["wall"]})
    import eqopt
    from eqopt.discovery import discover
    sc = _scene(N_TARGET)
    eqopt.solve(sc)
    times = []
    for _ in range(3):
        t = time.perf_counter()
        eqopt.solve(sc)
        times.append(time.perf_counter() - t)
    t_solve = sorted(times)[1]
    t = time.perf_counter()
    found = discover(sc)
    t_disc = time.perf_counter() - t
    out = {"compare_N": N_COMPARE, "against_main": pairs,
           "speedup_cpu": [p["cpu_ratio"] for p in pairs], "speedup_wall": [p["wall_ratio"] for p in pairs],
           "target_N": N_TARGET, "solve_seconds": t_solve, "discover_seconds": t_disc,
           "ratio_to_solve": t_disc / t_solve, "target": TARGET, "met": t_disc / t_solve <= TARGET,
           "states": len(found.states), "stable": len(found.stable), "exhausted": found.exhausted,
           "reason": found.reason, "summary": found.summary(),
           "machine": f"{platform.machine()}, {os.cpu_count()} cores", "load_average": os.getloadavg()}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_discover.json").write_text(json.dumps(out, indent=1))
    print(json.dumps({k: v for k, v in out.items() if k not in ("against_main", "summary")}, indent=1))
    print(found.summary())
    from eqopt.plot import _finish, new_figure
    fig = new_figure(6, 3.2)
    ax = fig.add_subplot(1, 2, 1)
    if pairs:
        ax.bar(["main", "branch"], [pairs[0]["main"]["cpu"], pairs[0]["branch"]["cpu"]], color=["0.6", "C0"])
        ax.set_ylabel("CPU seconds")
        ax.set_title(f"discover, tent N = {N_COMPARE}: {pairs[0]['cpu_ratio']:.1f}x less CPU", fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    ax.bar(["solve", "discover"], [t_solve, t_disc], color=["0.6", "C0"])
    ax.set_yscale("log")
    ax.set_ylabel("wall seconds")
    ax.set_title(f"N = {N_TARGET}: discover = {t_disc / t_solve:.0f}x a solve (target {TARGET:g})", fontsize=8)
    fig.subplots_adjust(wspace=0.45, bottom=0.12)
    _finish(fig, OUT / "bench_discover.png")


if __name__ == "__main__":
    if "--child" in sys.argv:
        child(int(_arg("--child", "50")))
    else:
        main()
