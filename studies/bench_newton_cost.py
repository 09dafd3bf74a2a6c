"""Benchmark (issue 20): the cost of one Newton iteration of discover's probes and deflations, main against this tree.

Every probe (``starts.probe_newton``) and deflation (``search._deflate_from``) of a search is a
``discovery.deflation.deflated_newton`` run on an active-set system (``solvers.newton.system.ActiveSystem``,
solved by ``solvers.newton.linalg.NewtonMatrix``).  This tree makes an iteration cheaper without changing
where the runs go; measured here:

1. **the same roots**: every ``deflated_newton`` call of cold default discovers (the bead-run memo emptied) of the
   tent g - h (L/x0 = 1.5, ``eqopt.builtin_scene("tent")``) at h/g = 1.2 and 1.6, N = 50 and 100, and of g - w at
   w/g = 0.5, N = 50, recorded in a child process on the main tree (``git archive`` of ``--main``, default
   ``main``), replayed here on this tree's ``deflated_newton``: converged flag, iteration count and the largest
   node difference (units x0) of every run; and replayed on main's own Newton modules loaded in this process
   (:class:`MainNewton`), which must give the record exactly (it shows the in-process "main" is main);
2. **the same states**: the states of those discovers (main's, from the child) against this tree's cold discovers
   here, mirror-aware, within the duplicate distance (``bench_discover_cuts.compare``);
3. **CPU**: the recorded calls of N = 100 (h/g 1.2, 1.6) and g - w (N = 50) replayed on main's modules and on this
   tree's, interleaved, median of ``--repeats`` (>= 3) per kind (probes: nothing deflated; deflations), per
   call and per Newton iteration; then cold and warm discovers (warm: a second one right after, its bead runs
   replayed) with main's Newton modules swapped in (:class:`MainNewton`) and with this tree's, interleaved, in
   this process, median CPU, each against the median of 5 repeated default solves of the scene (the issue's
   target: discover within 50x a single solve at N = 100).

Writes studies/output/bench_newton_cost.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_newton_cost.py [--repeats K] [--main REV] [--quick] [--plot]
(quick: N = 100, h/g = 1.2 only; plot: only the figure, from the JSON)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import importlib  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import pickle  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_discover_cuts import _scene, compare, solve_reference  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
QUICK = "--quick" in sys.argv
CASES = (("h", 1.2, 100),) if QUICK else (("h", 1.2, 50), ("h", 1.6, 50), ("h", 1.2, 100), ("h", 1.6, 100),
                                          ("w", 0.5, 50))
TIMING = (("h", 1.2, 100),) if QUICK else (("h", 1.2, 100), ("h", 1.6, 100), ("w", 0.5, 50))

#: the recorder, run in a child on the main tree: every deflated_newton call of a cold discover per case
RECORDER = r"""
import os, pickle, sys
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import numpy as np, eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import deflation, search, discover
from eqopt.discovery.replay import MEMO
calls, fn = [], deflation.deflated_newton
def wrapped(scene, nodes, tension, pairs, known, **kw):
    d = fn(scene, nodes, tension, pairs, known, **kw)
    calls.append(dict(scene=scene, nodes=np.array(nodes), tension=np.array(tension), pairs=np.array(pairs),
                      known=[np.array(k) for k in known], kw=kw, converged=bool(d.converged),
                      iterations=int(d.iterations), out=np.array(d.nodes)))
    return d
deflation.deflated_newton = search.deflated_newton = wrapped
cases = {}
for p, v, N in eval(sys.argv[2]):
    MEMO.clear()
    n0 = len(calls)
    found = discover(scene_at(eqopt.builtin_scene("tent").replace(segments=N), p, v))
    cases[(p, v, N)] = dict(span=(n0, len(calls)), states=[s.result.nodes for s in found.states])
pickle.dump(dict(calls=calls, cases=cases), open(sys.argv[1], "wb"))
"""


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def record(tree: Path, dest: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    subprocess.run([sys.executable, "-c", RECORDER, str(dest), repr(CASES)], env=env, check=True,
                   cwd=tempfile.gettempdir())
    with open(dest, "rb") as fh:
        return pickle.load(fh)


def _load(tree: Path, name: str, rel: str):
    """The main tree's module file ``rel`` as module ``name`` (a sibling of this tree's: its relative imports
    resolve to this tree's modules, which main's Newton files share unchanged)."""
    spec = importlib.util.spec_from_file_location(name, tree / rel)
    mod = importlib.util.module_from_spec(spec)
    mod.__package__ = name.rsplit(".", 1)[0]
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


class MainNewton:
    """Main's Newton modules (``solvers/newton/linalg.py``, ``system.py``, ``discovery/deflation.py`` of the main
    tree) in this process: as a context, every module of this tree that holds their ActiveSystem, kkt_system,
    NewtonMatrix or deflated_newton holds main's instead (every solve's equations back-end included)."""

    SWAPS = {"ActiveSystem": ("eqopt.solvers.newton", "eqopt.solvers.newton.active_set",
                              "eqopt.continuation.fold_system", "eqopt.continuation.bordered",
                              "eqopt.solvers.fb_certificate", "eqopt.solvers.proximal_newton"),
             "kkt_system": ("eqopt.solvers.newton", "eqopt.solvers.degeneracy", "eqopt.solvers.equations"),
             "NewtonMatrix": ("eqopt.solvers.newton.iteration",),
             "deflated_newton": ("eqopt.discovery.deflation", "eqopt.discovery.search")}

    def __init__(self, tree: Path):
        lin = _load(tree, "eqopt.solvers.newton._main_linalg", "eqopt/solvers/newton/linalg.py")
        system = _load(tree, "eqopt.solvers.newton._main_system", "eqopt/solvers/newton/system.py")
        system.NewtonMatrix = lin.NewtonMatrix
        dfl = _load(tree, "eqopt.discovery._main_deflation", "eqopt/discovery/deflation.py")
        dfl.ActiveSystem, dfl.NewtonMatrix, dfl.norm = system.ActiveSystem, lin.NewtonMatrix, lin.norm
        self.deflated_newton = dfl.deflated_newton
        self.main = {"ActiveSystem": system.ActiveSystem, "kkt_system": system.kkt_system,
                     "NewtonMatrix": lin.NewtonMatrix, "deflated_newton": dfl.deflated_newton}

    def __enter__(self):
        self.saved = []
        for name, modules in self.SWAPS.items():
            for m in modules:
                mod = importlib.import_module(m)
                self.saved.append((mod, name, getattr(mod, name)))
                setattr(mod, name, self.main[name])
        return self

    def __exit__(self, *exc):
        for mod, name, value in self.saved:
            setattr(mod, name, value)


def _run(fn, c):
    return fn(c["scene"], c["nodes"], c["tension"], c["pairs"], c["known"], **c["kw"])


def replay(rec, fn) -> dict:
    """Every recorded call on ``fn``: how many differ in the converged flag / the iteration count, and the largest
    node difference (x0) of the runs both converged."""
    rows = {}
    for case, info in rec["cases"].items():
        a, b = info["span"]
        flag = its = 0
        worst = 0.0
        for c in rec["calls"][a:b]:
            d = _run(fn, c)
            flag += d.converged != c["converged"]
            its += d.iterations != c["iterations"]
            if d.converged and c["converged"]:
                worst = max(worst, float(np.max(np.abs(d.nodes - c["out"]))) / c["scene"].x0)
        rows[_name(case)] = {"calls": b - a, "probes": sum(1 for c in rec["calls"][a:b] if not c["known"]),
                             "converged": sum(1 for c in rec["calls"][a:b] if c["converged"]),
                             "converged_differs": flag, "iterations_differ": its, "max_node_difference_x0": worst}
    return rows


def _name(case):
    p, v, N = case
    return f"{p}={v:g}, N={N}"


def states(rec) -> dict:
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    rows = {}
    for case, info in rec["cases"].items():
        MEMO.clear()
        sc = _scene(*case)
        found = discover(sc)
        rows[_name(case)] = compare(sc, info["states"], [s.result.nodes for s in found.states])
        print(f"states {_name(case)}: {rows[_name(case)]}", flush=True)
    return rows


def call_cpu(rec, main: MainNewton, repeats: int) -> dict:
    """CPU per call and per iteration of the recorded calls of each timing case, probes and deflations apart."""
    from eqopt.discovery.deflation import deflated_newton
    rows = {}
    for case in TIMING:
        a, b = rec["cases"][case]["span"]
        calls = rec["calls"][a:b]
        row = {}
        kinds = (("probe", [c for c in calls if not c["known"]]), ("deflation", [c for c in calls if c["known"]]))
        for kind, sel in kinds:
            if not sel:
                continue
            cpu = {"main": [], "branch": []}
            for k in range(repeats):
                order = (("main", main.deflated_newton), ("branch", deflated_newton))
                for tag, fn in order if k % 2 == 0 else order[::-1]:
                    t = time.process_time()
                    for c in sel:
                        _run(fn, c)
                    cpu[tag].append(time.process_time() - t)
            its = sum(c["iterations"] for c in sel)
            m, br = float(np.median(cpu["main"])), float(np.median(cpu["branch"]))
            row[kind] = {"calls": len(sel), "iterations": its, "main_cpu": cpu["main"], "branch_cpu": cpu["branch"],
                         "main_ms_per_call": 1e3 * m / len(sel), "branch_ms_per_call": 1e3 * br / len(sel),
                         "main_ms_per_iteration": 1e3 * m / its, "branch_ms_per_iteration": 1e3 * br / its,
                         "ratio": br / m}
            print(f"calls {_name(case)} {kind}: {len(sel)} calls, {its} iterations, main {1e3 * m / len(sel):.2f} "
                  f"ms/call, branch {1e3 * br / len(sel):.2f} ms/call, ratio {br / m:.2f}", flush=True)
        rows[_name(case)] = row
    return rows


def discover_cpu(main: MainNewton, repeats: int) -> dict:
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    rows = {}
    for case in TIMING:
        sc = _scene(*case)
        solve = solve_reference(sc)
        cpu = {k: [] for k in ("main_cold", "main_warm", "branch_cold", "branch_warm")}
        sets = {}
        for k in range(repeats):
            for tag in ("main", "branch") if k % 2 == 0 else ("branch", "main"):
                if tag == "main":
                    main.__enter__()
                try:
                    MEMO.clear()
                    for phase in ("cold", "warm"):
                        t = time.process_time()
                        found = discover(sc)
                        cpu[f"{tag}_{phase}"].append(time.process_time() - t)
                    sets[tag] = [s.result.nodes for s in found.states]
                finally:
                    if tag == "main":
                        main.__exit__()
        med = {k: float(np.median(v)) for k, v in cpu.items()}
        rows[_name(case)] = {"solve_cpu": solve, **{f"{k}_cpu": v for k, v in cpu.items()},
                             **{f"{k}_median": v for k, v in med.items()},
                             "cold_ratio": med["branch_cold"] / med["main_cold"],
                             "warm_ratio": med["branch_warm"] / med["main_warm"],
                             **{f"{k}_over_solve": v / solve for k, v in med.items()},
                             "states_main_vs_branch": compare(sc, sets["main"], sets["branch"])}
        r = rows[_name(case)]
        print(f"discover {_name(case)}: solve {solve:.3f} s; cold main {med['main_cold']:.2f} branch "
              f"{med['branch_cold']:.2f} s ({r['cold_ratio']:.2f}); warm main {med['main_warm']:.2f} branch "
              f"{med['branch_warm']:.2f} s ({r['warm_ratio']:.2f}); x solve cold {r['branch_cold_over_solve']:.0f} "
              f"warm {r['branch_warm_over_solve']:.0f}", flush=True)
    return rows


def plot(res):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    names, m, b = [], [], []
    for case, row in res["call_cpu"].items():
        for kind, r in row.items():
            names.append(f"{case}\n{kind}")
            m.append(r["main_ms_per_iteration"])
            b.append(r["branch_ms_per_iteration"])
    x = np.arange(len(names))
    ax1.bar(x - 0.2, m, 0.4, label="main")
    ax1.bar(x + 0.2, b, 0.4, label="this tree")
    ax1.set_xticks(x, names, fontsize=7)
    ax1.set_ylabel("CPU ms per Newton iteration")
    ax1.set_title("deflated_newton runs of cold discovers (replayed)")
    ax1.legend()
    names, vals = [], {k: [] for k in ("main_cold", "branch_cold", "main_warm", "branch_warm")}
    for case, r in res["discover_cpu"].items():
        names.append(case)
        for k in vals:
            vals[k].append(r[f"{k}_over_solve"])
    x = np.arange(len(names))
    for j, (k, v) in enumerate(vals.items()):
        ax2.bar(x + (j - 1.5) * 0.2, v, 0.2, label=k.replace("branch", "this tree").replace("_", " "))
    ax2.axhline(50, color="k", lw=0.8, ls="--")
    ax2.set_xticks(x, names, fontsize=8)
    ax2.set_ylabel("discover CPU / one solve")
    ax2.set_title("discover against a single solve (target 50x at N = 100)")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "bench_newton_cost.png", dpi=120)


def main():
    if "--plot" in sys.argv:
        plot(json.loads((OUT / "bench_newton_cost.json").read_text()))
        return
    from bench_release import export
    repeats = max(3, int(_arg("--repeats", 3)))
    rev = _arg("--main", "main")
    tree = export(rev)
    with tempfile.TemporaryDirectory() as tmp:
        rec = record(tree, Path(tmp) / "calls.pkl")
    main_newton = MainNewton(tree)
    res = {"main": rev, "main_tree": str(tree), "cases": [_name(c) for c in CASES], "repeats": repeats,
           "replay_branch": replay(rec, __import__("eqopt.discovery.deflation", fromlist=["x"]).deflated_newton),
           "replay_main_in_process": replay(rec, main_newton.deflated_newton)}
    for case, r in res["replay_branch"].items():
        print(f"replay {case}: this tree {r}; main in process {res['replay_main_in_process'][case]}", flush=True)
    res["states_main_tree_vs_branch"] = states(rec)
    res["call_cpu"] = call_cpu(rec, main_newton, repeats)
    res["discover_cpu"] = discover_cpu(main_newton, repeats)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_newton_cost.json").write_text(json.dumps(res, indent=1))
    plot(res)


if __name__ == "__main__":
    main()
