"""Benchmark (issue 20): the cheaper bead step - this code against main's, solo and batched, and what it does to
a cold discover.

1. **The step**, in one process: main's ``eqopt/dynamics`` (``git show main:...``) is loaded beside this tree's
   as the package ``eqopt._dynamics_main`` (its imports of the rest of eqopt resolve to this tree's: scene, loads
   and discrete are shared).  For N = 30, 50, 100, 200 and K = 1, 4, 8 runs of the tent g - h (L/x0 = 1.5,
   h/g = 1.2) with discover's relaxation options (``RELAX_OPTIONS``), started from discover's own contact seeds
   (the two arcs, the curled-end seeds, the V, the support curls; the K first of them, the list cycled with a
   1e-3 x0 perturbation when K is longer), each tree's :class:`BeadBatch` (K = 1: its solo path, one
   ``BeadState.step``) is rolled 1500 steps into the fall (beads touching), then timed in blocks of 200 steps,
   main and this tree interleaved, CPU time (the machine is shared); reported: the median microseconds a step
   and a run-step, the ratio, the contacts at the end, and how far the two trees' trajectories drifted apart
   (the arithmetic changed: round-off, then the fall's own sensitivity).
2. **Cold discovers**, main and this tree in interleaved child processes (``PYTHONPATH`` each tree), repeated:
   the tent g - h at h/g = 1.2 and 1.6, N = 50 and 100, and g - w at w/g = 0.5, N = 50; per case the median CPU
   time and, from the first repeat, the state sets compared mirror-aware (``studies/bench_discover.py``'s
   ``compare_states``: main's states kept / lost, this tree's gained, within the duplicate distance); and this
   tree's cold discover at N = 100, h/g = 1.2 against a first single solve of the scene (the acceptance: 50x).
   A control shows what any change of the trajectories at round-off does to the sets: main and this tree once
   more with the bead step's damping factor one ulp smaller, compared with main's states the same way.

Writes studies/output/bench_cheap_step.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_cheap_step.py [--repeats K] [--blocks B] [--main PATH]
      [--step-only | --discover-only] [--plot: only the figure, from the JSON]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import dataclasses  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
#: bead counts and batch sizes of part 1
SIZES, BATCHES = (30, 50, 100, 200), (1, 4, 8)
#: steps rolled before timing (the fall under way, beads touching) and steps per timed block
PRE_STEPS, BLOCK = 1500, 200
#: (parameter, value, N) of part 2
CASES = (("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50), ("h", 1.2, 100), ("h", 1.6, 100))


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def main_dynamics():
    """main's eqopt/dynamics as the package eqopt._dynamics_main."""
    names = subprocess.run(["git", "-C", str(HERE), "ls-tree", "--name-only", "main", "eqopt/dynamics/"],
                           check=True, capture_output=True, text=True).stdout.split()
    pkg = Path(tempfile.mkdtemp()) / "_dynamics_main"
    pkg.mkdir()
    for name in names:
        src = subprocess.run(["git", "-C", str(HERE), "show", f"main:{name}"], check=True, capture_output=True,
                             text=True).stdout
        (pkg / Path(name).name).write_text(src)
    spec = importlib.util.spec_from_file_location("eqopt._dynamics_main", pkg / "__init__.py",
                                                  submodule_search_locations=[str(pkg)])
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    importlib.import_module("eqopt._dynamics_main.batch")   # the submodule, loaded into the package
    return mod


def _starts(sc, K):
    from eqopt.discovery import starts
    seeds = [n for _name, n in starts.contact_seeds(sc)]
    rng = np.random.default_rng(0)
    out = []
    for k in range(K):
        s = seeds[k % len(seeds)].copy()
        if k >= len(seeds):
            s[1:-1] += 1e-3 * sc.x0 * rng.normal(size=s[1:-1].shape)
        out.append(s)
    return out


def _contacts(X, rc) -> int:
    """Bead pairs |i - j| >= 2 closer than the contact distance rc (non-dimensional X)."""
    from scipy.spatial import cKDTree
    pairs = cKDTree(X).query_pairs(rc, output_type="ndarray")
    return int(np.count_nonzero(np.abs(pairs[:, 0] - pairs[:, 1]) >= 2)) if pairs.size else 0


def step_timings(blocks: int) -> list[dict]:
    import eqopt
    import eqopt.dynamics as new
    import eqopt.dynamics.batch  # noqa: F401
    from eqopt.continuation.sweeps import scene_at
    from eqopt.discovery.starts import RELAX_OPTIONS
    old = main_dynamics()
    opts = {"main": old.DynamicsOptions(**{f.name: getattr(RELAX_OPTIONS, f.name)
                                           for f in dataclasses.fields(RELAX_OPTIONS)}), "this": RELAX_OPTIONS}
    mods = {"main": old, "this": new}
    rows = []
    for N in SIZES:
        sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", 1.2)
        for K in BATCHES:
            starts = _starts(sc, K)
            batches = {}
            for name, mod in mods.items():
                b = mod.batch.BeadBatch([mod.BeadState(sc, opts[name], s) for s in starts])
                for _ in range(PRE_STEPS):
                    b.step()
                batches[name] = b
            times = {name: [] for name in batches}
            for _ in range(blocks):
                for name, b in batches.items():
                    t = time.process_time()
                    for _ in range(BLOCK):
                        b.step()
                    times[name].append((time.process_time() - t) / BLOCK)
            med = {name: float(np.median(v)) for name, v in times.items()}
            this = batches["this"]
            drift = float(max(np.max(np.abs(batches["main"].X[k] - this.X[k])) for k in range(K)))
            contacts = [_contacts(this.X[k], this.s0.rc) for k in range(K)]
            rows.append({"N": N, "K": K, "main_us": 1e6 * med["main"], "this_us": 1e6 * med["this"],
                         "main_us_per_run": 1e6 * med["main"] / K, "this_us_per_run": 1e6 * med["this"] / K,
                         "speedup": med["main"] / med["this"], "steps_timed": blocks * BLOCK,
                         "contacts": contacts, "trajectory_drift_x0": drift})
            r = rows[-1]
            print(f"N = {N:3d}, K = {K}: main {r['main_us']:6.1f} us/step ({r['main_us_per_run']:5.1f} a run), this "
                  f"{r['this_us']:6.1f} us/step ({r['this_us_per_run']:5.1f} a run): {r['speedup']:.2f}x; contacts "
                  f"{contacts}; trees apart by {drift:.2g} x0 after {PRE_STEPS + blocks * BLOCK} steps", flush=True)
    return rows


def _nudge_damping():
    """The control (``BENCH_ULP`` set): every bead step's damping factor ``exp(-gamma dt / 2)`` one ulp smaller
    (solo and batched alike), a change of the trajectories at round-off like this code's, nothing else."""
    import math
    import types

    import eqopt.dynamics.batch as batch
    import eqopt.dynamics.model as model

    class _Math(types.ModuleType):
        def __getattr__(self, name):
            return getattr(math, name)

    nudged = _Math("math_nudged")
    nudged.exp = lambda x: math.nextafter(math.exp(x), 0.0)
    model.math = batch.math = nudged


def child():
    """One cold discover per case in this process (the tree on PYTHONPATH); prints one JSON line."""
    import eqopt
    import bench_discover as bd
    if os.environ.get("BENCH_ULP"):
        _nudge_damping()
    out = {"tree": str(Path(eqopt.__file__).resolve().parents[1]), "cases": []}
    for parameter, value, N in CASES:
        sc = bd._scene(parameter, value, N)
        eqopt.solve(sc)   # imports and first-call set-up out of the timing
        bd._clear_memo()
        found, wall, cpu = bd._discover_timed(sc)
        out["cases"].append({
            "case": f"{parameter}={value:g}, N={N}", "wall": wall, "cpu": cpu, "tol": found.duplicate_distance,
            "bead_steps": found.bead_steps, "exhausted": found.exhausted,
            "states": [{"label": s.label(), "stable": s.stable.value, "energy": s.energy,
                        "regime": s.result.regime.value, "nodes": s.result.nodes.tolist()} for s in found.states]})
    sc = bd._scene("h", 1.2, 100)
    out["first_solve_cpu_N100"] = bd._solve_times(sc, first=True)[1]
    print("RESULT " + json.dumps(out), flush=True)


def run_child(tree, nudge: bool = False):
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    if nudge:
        env["BENCH_ULP"] = "1"
    p = subprocess.run([sys.executable, __file__, "--child"], env=env, cwd=str(tree), capture_output=True, text=True)
    for line in p.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"child in {tree} failed:\n{p.stderr[-3000:]}")


def discover_comparison(repeats: int, main_tree: Path) -> dict:
    import bench_discover as bd
    runs = {"main": [], "this": []}
    for _ in range(repeats):
        runs["main"].append(run_child(main_tree))
        runs["this"].append(run_child(HERE))
    controls = {"main, damping 1 ulp off": run_child(main_tree, nudge=True),
                "this, damping 1 ulp off": run_child(HERE, nudge=True)}
    rows = []
    for c, (parameter, value, N) in enumerate(CASES):
        a, b = runs["main"][0]["cases"][c], runs["this"][0]["cases"][c]
        cmp = bd.compare_states(a, b, parameter, value, N)
        control = {}
        for name, run in controls.items():
            k = bd.compare_states(a, run["cases"][c], parameter, value, N)
            control[name] = {"states": k["branch_states"], "kept": k["main_states"] - len(k["missing"]),
                             "lost": len(k["missing"]), "gained": len(k["extra"])}
        cpu = {name: float(np.median([r["cases"][c]["cpu"] for r in rs])) for name, rs in runs.items()}
        rows.append({"case": a["case"], "main_cpu": cpu["main"], "this_cpu": cpu["this"],
                     "cpu_ratio": cpu["main"] / cpu["this"],
                     "main_cpus": [r["cases"][c]["cpu"] for r in runs["main"]],
                     "this_cpus": [r["cases"][c]["cpu"] for r in runs["this"]],
                     "main_bead_steps": a["bead_steps"], "this_bead_steps": b["bead_steps"],
                     "kept": cmp["main_states"] - len(cmp["missing"]), "lost": cmp["missing"],
                     "gained": cmp["extra"], "main_states": cmp["main_states"], "this_states": cmp["branch_states"],
                     "same_stability": cmp["same_stability"],
                     "same_regimes": sorted(cmp["main_regimes"]) == sorted(cmp["branch_regimes"]),
                     "controls_against_main": control})
        r = rows[-1]
        print(f"{r['case']}: CPU main {r['main_cpu']:.2f} s, this {r['this_cpu']:.2f} s ({r['cpu_ratio']:.2f}x; "
              f"repeats {r['main_cpus']} / {r['this_cpus']}); bead steps {r['main_bead_steps']} / "
              f"{r['this_bead_steps']}; states {r['main_states']} / {r['this_states']}: kept {r['kept']}, lost "
              f"{r['lost']}, gained {r['gained']}; same stability {r['same_stability']}", flush=True)
        for name, k in control.items():
            print(f"   control {name}: {k['states']} states: kept {k['kept']}, lost {k['lost']}, gained "
                  f"{k['gained']} of main's", flush=True)
    i100 = CASES.index(("h", 1.2, 100))
    disc = float(np.median([r["cases"][i100]["cpu"] for r in runs["this"]]))
    solve = float(np.median([r["first_solve_cpu_N100"] for r in runs["this"]]))
    target = {"discover_cpu": disc, "first_solve_cpu": solve, "ratio": disc / solve, "met": disc / solve <= 50.0}
    print(f"this tree: cold discover at h/g = 1.2, N = 100: {disc:.2f} s CPU = {disc / solve:.0f}x a first solve "
          f"({solve:.3f} s CPU); target 50x", flush=True)
    return {"rows": rows, "target_N100": target, "repeats": repeats}


def plot(out):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(8, 3.2)
    ax = fig.add_subplot(1, 2, 1)
    for i, K in enumerate(BATCHES):
        rows = [r for r in out.get("step", []) if r["K"] == K]
        if not rows:
            continue
        Ns = [r["N"] for r in rows]
        ax.plot(Ns, [r["main_us_per_run"] for r in rows], "--o", color=f"C{i}", ms=3, label=f"main K = {K}")
        ax.plot(Ns, [r["this_us_per_run"] for r in rows], "-o", color=f"C{i}", ms=3, label=f"this K = {K}")
    ax.set_xscale("log")
    ax.set_xticks(SIZES, [str(n) for n in SIZES])
    ax.minorticks_off()
    ax.set_xlabel("N (links)")
    ax.set_ylabel("CPU us per run-step")
    ax.legend(fontsize=6)
    ax.set_title("bead step, tent g - h 1.2, RELAX_OPTIONS", fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    rows = out.get("discover", {}).get("rows", [])
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["main_cpu"] for r in rows], 0.4, color="0.6", label="main")
    ax.bar(x + 0.2, [r["this_cpu"] for r in rows], 0.4, color="C0", label="this code")
    ax.set_xticks(x, [f"{r['case']}\n{r['cpu_ratio']:.2f}x" for r in rows], fontsize=5)
    ax.set_ylabel("cold discover, CPU s (median)")
    ax.legend(fontsize=7)
    _finish(fig, OUT / "bench_cheap_step.png")


def main():
    out = {"load_average_start": os.getloadavg()}
    path = OUT / "bench_cheap_step.json"
    if path.exists():   # a partial run keeps the other part's last results
        out = {**json.loads(path.read_text()), **out}
    if "--discover-only" not in sys.argv:
        out["step"] = step_timings(int(_arg("--blocks", "15")))
    if "--step-only" not in sys.argv:
        out["discover"] = discover_comparison(int(_arg("--repeats", "3")), Path(_arg("--main", "/work/main")))
    out["load_average_end"] = os.getloadavg()
    OUT.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1))
    plot(out)


if __name__ == "__main__":
    if "--child" in sys.argv:
        child()
    elif "--plot" in sys.argv:
        plot(json.loads((OUT / "bench_cheap_step.json").read_text()))
    else:
        main()
