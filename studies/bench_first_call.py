"""The first call of a process and a steady call, eqopt's continuum routes against MoorPy's ``catenary()``.

Issue 24 goal 4: the continuum route at least as fast as MoorPy 1.3's ``moorpy.Catenary.catenary``, the first
call included, and the first call's setup under 10x a steady call.  Every (route, case) runs in fresh
interpreters (``--runs`` of them in each order, eqopt first and MoorPy first), each of which times, in CPU
seconds of the process (``time.process_time``: on the shared machine the wall clock mostly measures the other
jobs):

* **import**: ``import eqopt`` plus the route's own module (``eqopt.mooring``; nothing more for ``solve``),
  and ``from moorpy.Catenary import catenary`` (which imports matplotlib.pyplot and scipy);
* **first call**: the first solve of the process after that import (the lazy imports of the route, the
  first use of every numpy function it touches);
* **steady**: the median per call over blocks of 10 calls, the blocks of the two libraries interleaved
  (``--repeats`` calls each).

Interpreter start is excluded (the clock starts in the child's first line).  Bytecode is cached as after an
install (``PYTHONPYCACHEPREFIX`` in a temporary folder, written by a warm-up child; this machine sets
PYTHONDONTWRITEBYTECODE, which would charge every eqopt module's compilation to its first import).  The
first-call numbers of each library come from the children where it went first (so it pays for numpy's
import too); steady numbers from all children.

Routes: ``solve`` is ``eqopt.solve(scene, method="continuum")`` (an inextensible Scene, the closed form
with its independent check; MoorPy with EA = 1e14 W L, so that its stretch is below 1e-13);
``engine`` is ``eqopt.theory.continuum.continuum_equilibrium(scene)`` (the closed form sampled at the
101 nodes, what MoorPy's call computes plus the shape); ``mooring`` is ``eqopt.mooring.catenary`` with
MoorPy's own arguments (elastic, MoorPy's EA).  Cases: MoorPy's own test lines (tests/test_mooring_catenary.py
INDATA): a suspended line (case 4, seabed 372.7 m below the anchor), its symmetric U line (both ends 20 m
above the seabed, the middle resting on it) and a line with the anchor on the seabed (case 1, frictionless).
MoorPy runs at Tol = 1e-9 m (its forces then agree with eqopt's closed forms to ~1e-12).

Also ``python -X importtime`` of the first ``solve(method="continuum")`` of each case (every module it imports
with its self time, min over runs; whether scipy.optimize is among them), and the steady call of ``solve`` taken
apart stage by stage in one process (the discrete problem's scaling, the back-end's scope test, the closed-form
engine, the independent continuum check, the result's assembly around it, the stability stage; medians of
blocks, µs, with MoorPy's call).

``--compare NAME=DIR`` (repeatable) runs every child of the tree DIR too (e.g. ``git archive <commit> | tar -x -C
DIR``), interleaved with this tree's children in the same run: the before/after table of the markdown output.

Writes ``studies/output/bench_first_call.json``, ``.md`` and ``.png``.  Run: ``python studies/bench_first_call.py``
(``--quick``: 1 run per order, 100 repeats; about a minute per tree).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"

#: (name, XF, ZF, L, W, CB, EA as MoorPy's test) from MoorPy's tests (tests/test_mooring_catenary.py INDATA 4
#: and 1, and its symmetricU test)
CASES = {
    "suspended (MoorPy case 4)": (89.9, 59.2, 130.0, 881.05, -372.7, 751000000.0),
    "U line (MoorPy symmetricU)": (100.0, 0.0, 130.0, 100.0, -20.0, 1e12),
    "anchor on the seabed (MoorPy case 1)": (400.0, 200.0, 500.0, 800.0, 0.0, 7510000000000.0),
}
ROUTES = ("solve", "engine", "mooring")
#: MoorPy's tolerance [m] (its tests use 1e-4; at 1e-9 its forces are converged)
MOORPY_TOL = 1e-9
#: MoorPy's EA for the inextensible routes, per unit W L: its stretch is then below 1e-13 relative
INEXTENSIBLE_EA = 1e14

CHILD = r'''
import time, sys, json
pt = time.process_time
route, case, first, repeats = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], int(sys.argv[4])
XF, ZF, L, W, CB, EA = case
out = {}

def load_eqopt():
    t0 = pt()
    import eqopt
    if route == "mooring":
        from eqopt.mooring import catenary
        call = lambda: catenary(XF, ZF, L, EA, W, CB=CB)
    else:
        from eqopt import Scene, Gravity, Ground
        scene = Scene(L, (XF, ZF), Gravity(W), segments=100, ground=Ground(CB) if CB < 0 else Ground(0.0))
        if route == "solve":
            call = lambda: eqopt.solve(scene, method="continuum")
        else:
            from eqopt.theory.continuum import continuum_equilibrium
            call = lambda: continuum_equilibrium(scene)
    t1 = pt()
    before = set(sys.modules)
    r = call()
    t2 = pt()
    out.update(eqopt_import=t1 - t0, eqopt_first=t2 - t1, eqopt_first_modules=len(set(sys.modules) - before),
               scipy_optimize_after_first="scipy.optimize" in sys.modules)
    if route == "mooring":
        out["eqopt_forces"] = [float(v) for v in r[:4]]
    elif route == "solve":
        out["eqopt_forces"] = [float(v) for v in (*r.reactions.left, *r.reactions.right)]
        out["status"] = r.status.value
    else:   # the line's forces on its ends from the end states: T t at A, -T t at B (MoorPy's signs)
        import math
        (a0, an), (t0, tn) = (r.node_state[0][[0, -1]], r.node_state[1][[0, -1]])
        out["eqopt_forces"] = [t0 * math.cos(a0), t0 * math.sin(a0), -tn * math.cos(an), -tn * math.sin(an)]
        out["status"] = r.status.value
    return call

def load_moorpy():
    t0 = pt()
    from moorpy.Catenary import catenary as mcat
    t1 = pt()
    ea = EA if route == "mooring" else 1e14 * abs(W) * L
    call = lambda: mcat(XF, ZF, L, ea, W, CB=CB, Tol=TOL, MaxIter=100)
    r = call()
    t2 = pt()
    out.update(moorpy_import=t1 - t0, moorpy_first=t2 - t1, moorpy_forces=[float(v) for v in r[:4]])
    return call

fns = [load_eqopt(), load_moorpy()] if first == "eqopt" else [load_moorpy(), load_eqopt()][::-1]
import gc, contextlib, io
gc.collect(); gc.disable()
ts = [[], []]
with contextlib.redirect_stdout(io.StringIO()):
    for _ in range(max(1, repeats // 10)):
        for f, t in zip(fns, ts):
            t0 = pt()
            for _ in range(10):
                f()
            t.append((pt() - t0) / 10)
gc.enable()
out["eqopt_steady"] = sorted(ts[0])[len(ts[0]) // 2]
out["moorpy_steady"] = sorted(ts[1])[len(ts[1]) // 2]
print("RESULT " + json.dumps(out))
'''.replace("TOL", repr(MOORPY_TOL))

IMPORTTIME = r'''
import sys, json
route, case = sys.argv[1], json.loads(sys.argv[2])
XF, ZF, L, W, CB, EA = case
import eqopt
from eqopt import Scene, Gravity, Ground
if route == "mooring":
    from eqopt.mooring import catenary
scene = Scene(L, (XF, ZF), Gravity(W), segments=100, ground=Ground(CB))
print("----FIRST", file=sys.stderr, flush=True)
if route == "mooring":
    catenary(XF, ZF, L, EA, W, CB=CB)
else:
    eqopt.solve(scene, method="continuum")
'''

#: the CPU time of every module the first solve(method="continuum") of a case loads, its own (the modules it loads
#: in turn excluded): importlib's loader wrapped (a private hook, fine for a benchmark; -X importtime is wall time,
#: which the shared machine's other jobs inflate)
IMPORT_CPU = r'''
import sys, time, json, importlib
XF, ZF, L, W, CB, EA = json.loads(sys.argv[1])
import eqopt
from eqopt import Scene, Gravity, Ground
scene = Scene(L, (XF, ZF), Gravity(W), segments=100, ground=Ground(CB))
load, own, stack = importlib._bootstrap._load_unlocked, {}, []
def timed(spec):
    t0 = time.process_time()
    stack.append(0.0)
    try:
        return load(spec)
    finally:
        dt, inner = time.process_time() - t0, stack.pop()
        own[spec.name] = dt - inner
        if stack:
            stack[-1] += dt
importlib._bootstrap._load_unlocked = timed
eqopt.solve(scene, method="continuum")
print("RESULT " + json.dumps(own))
'''

#: the steady solve(method="continuum") stage by stage (this tree's functions; per call, median of blocks)
STAGES = r'''
import sys, json, time, contextlib, io
XF, ZF, L, W, CB, EA = json.loads(sys.argv[1])
repeats = int(sys.argv[2])
import eqopt
from eqopt import Scene, Gravity, Ground
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.continuum import ContinuumBackend, check_continuum
from eqopt.theory.continuum import continuum_equilibrium
from eqopt.pipeline import core, stages
from moorpy.Catenary import catenary as mcat
scene = Scene(L, (XF, ZF), Gravity(W), segments=100, ground=Ground(CB))
opts = eqopt.SolveOptions(method="continuum").replace(verify=False, throw=False)
backend, problem = ContinuumBackend(), DiscreteProblem.from_scene(scene)
raw = backend.solve(problem, opts)
nodes, tension = raw.nodes * problem.length_unit, raw.tension * problem.tension_unit
result = core.solve_discrete(scene, opts)
pieces = {
    "solve()": lambda: eqopt.solve(scene, method="continuum"),
    "problem (DiscreteProblem.from_scene)": lambda: DiscreteProblem.from_scene(scene),
    "scope (backend.applicable)": lambda: backend.applicable(problem),
    "engine (continuum_equilibrium)": lambda: continuum_equilibrium(scene),
    "back-end (engine + RawSolution)": lambda: backend.solve(problem, opts),
    "check (check_continuum)": lambda: check_continuum(scene, nodes, tension, raw.evidence.continuum_state),
    "assembly (check + regime + result)": lambda: core.assemble(problem, raw, "continuum", "requested", 0.0),
    "stability stage": lambda: stages.stability_stage(result, opts),
    "MoorPy catenary()": lambda: mcat(XF, ZF, L, 1e14 * abs(W) * L, W, CB=CB, Tol=1e-9, MaxIter=100),
}
pt = time.process_time
out = {}
with contextlib.redirect_stdout(io.StringIO()):
    for name, f in pieces.items():
        f()
        blocks = []
        for _ in range(max(3, repeats // 10)):
            t0 = pt()
            for _ in range(10):
                f()
            blocks.append((pt() - t0) / 10)
        out[name] = 1e6 * sorted(blocks)[len(blocks) // 2]
print("RESULT " + json.dumps(out))
'''


def _env(cache: str, root: Path = ROOT) -> dict:
    """The children's environment for the tree ``root`` (they also run in it: ``python -c`` puts the working
    folder first on sys.path)."""
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONPYCACHEPREFIX=cache)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def child(route, case, first, repeats, env):
    out = subprocess.run([sys.executable, "-c", CHILD, route, json.dumps(case), first, str(repeats)], env=env,
                         capture_output=True, text=True, check=True, cwd=env["PYTHONPATH"]).stdout
    return json.loads(next(line for line in out.splitlines() if line.startswith("RESULT "))[7:])


def importtime(route, case, env, runs=3):
    """Every module the route's first call of ``case`` imports with its self time (ms, min over runs), their sum,
    and whether scipy.optimize is one of them (eqopt.mooring is imported before: the mooring route's first call
    imports nothing)."""
    best, heavy = {}, False
    for _ in range(runs):
        err = subprocess.run([sys.executable, "-X", "importtime", "-c", IMPORTTIME, route, json.dumps(case)],
                             env=env, capture_output=True, text=True, check=True, cwd=env["PYTHONPATH"]).stderr
        for line in err.split("----FIRST", 1)[1].splitlines():
            if line.startswith("import time:"):
                self_us, _, name = line[len("import time:"):].split("|")
                name = name.strip()
                heavy = heavy or name.startswith("scipy.optimize")
                best[name] = min(best.get(name, 1e18), int(self_us))
    return {"modules": len(best), "self_ms": 1e-3 * sum(best.values()), "scipy_optimize": heavy,
            "self_ms_per_module": dict(sorted(((n, 1e-3 * v) for n, v in best.items()), key=lambda kv: -kv[1]))}


def import_times(envs, n=10):
    """CPU seconds of ``import eqopt`` in fresh interpreters, ``n`` per tree, the trees interleaved: the medians."""
    code = "import time\nt0 = time.process_time()\nimport eqopt\nprint('RESULT', time.process_time() - t0)\n"
    got = {name: [] for name in envs}
    for _ in range(n):
        for name, env in envs.items():
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                                 cwd=env["PYTHONPATH"]).stdout
            got[name].append(float(out.split("RESULT", 1)[1]))
    return {name: statistics.median(v) for name, v in got.items()}


def import_cpu_of(case, envs, runs=7):
    """Per tree: the CPU ms of every module the first continuum solve of ``case`` loads (its own, min over ``runs``
    fresh interpreters, the trees interleaved)."""
    best = {name: {} for name in envs}
    for _ in range(runs):
        for name, env in envs.items():
            out = subprocess.run([sys.executable, "-c", IMPORT_CPU, json.dumps(case)], env=env, capture_output=True,
                                 text=True, check=True, cwd=env["PYTHONPATH"]).stdout
            for module, cpu in json.loads(out.split("RESULT ", 1)[1]).items():
                best[name][module] = min(best[name].get(module, 1e18), 1e3 * cpu)
    return {name: dict(sorted(b.items(), key=lambda kv: -kv[1])) for name, b in best.items()}


def stages_of(case, repeats, env):
    """The steady solve(method="continuum") of ``case`` stage by stage (µs per call, this tree only)."""
    out = subprocess.run([sys.executable, "-c", STAGES, json.dumps(case), str(repeats)], env=env,
                         capture_output=True, text=True, check=True, cwd=env["PYTHONPATH"]).stdout
    return json.loads(next(line for line in out.splitlines() if line.startswith("RESULT "))[7:])


def summarise(runs, route):
    eq_first = [r for r in runs if r["order"] == "eqopt"]
    mp_first = [r for r in runs if r["order"] == "moorpy"]
    med = statistics.median
    row = {k: med(r[k] for r in eq_first) for k in ("eqopt_import", "eqopt_first")}
    row.update({k: med(r[k] for r in mp_first) for k in ("moorpy_import", "moorpy_first")})
    row.update({k: med(r[k] for r in runs) for k in ("eqopt_steady", "moorpy_steady")})
    row["first_over_steady"] = row["eqopt_first"] / row["eqopt_steady"]
    row["setup_over_steady"] = (row["eqopt_first"] - row["eqopt_steady"]) / row["eqopt_steady"]
    row["moorpy_first_over_steady"] = row["moorpy_first"] / row["moorpy_steady"]
    row["steady_ratio"] = row["eqopt_steady"] / row["moorpy_steady"]
    row["first_ratio"] = row["eqopt_first"] / row["moorpy_first"]
    row["import_and_first_ratio"] = ((row["eqopt_import"] + row["eqopt_first"])
                                     / (row["moorpy_import"] + row["moorpy_first"]))
    row["scipy_optimize_after_first"] = any(r["scipy_optimize_after_first"] for r in eq_first)
    row["first_call_modules"] = max(r["eqopt_first_modules"] for r in eq_first)
    r0 = runs[0]
    if "eqopt_forces" in r0:
        got, ref = r0["eqopt_forces"], r0["moorpy_forces"]
        if route == "solve":   # eqopt: the supports' forces on the line; MoorPy: the line's on its ends
            ref = [-v for v in ref]
        row["force_rdiff"] = max(abs(a - b) for a, b in zip(got, ref)) / max(abs(v) for v in ref)
    if "status" in r0:
        row["status"] = r0["status"]
    return row


def write_markdown(path, doc):
    """A summary table (for docs/benchmarks.md and studies/bench_all.py's headline), the before/after table of the
    compared trees, the first call's imports and the steady call's stages."""
    rows = doc["rows"]
    lines = ["# First call and steady call: eqopt's continuum routes against MoorPy's catenary()", "",
             f"Fresh processes ({doc['runs_per_order']} per order), CPU ms, MoorPy {doc['moorpy']} at Tol "
             f"{doc['moorpy_tol']:g} m; load average {doc['load_average'][0]:.1f} ({doc['cores']} cores, shared).  "
             "Generated by `studies/bench_first_call.py`.", ""]
    worst = {route: max(r["first_over_steady"] for r in rows if r["route"] == route) for route in ROUTES}
    steady = {route: max(r["steady_ratio"] for r in rows if r["route"] == route) for route in ROUTES}
    total = max(r["import_and_first_ratio"] for r in rows)
    lines += [f"- first call / steady call (target 10x): " + ", ".join(f"{k} {v:.1f}x" for k, v in worst.items())
              + " (worst case of each route)",
              f"- steady call / MoorPy's (target 1x): " + ", ".join(f"{k} {v:.2f}x" for k, v in steady.items()),
              f"- import + first call / MoorPy's: at most {total:.2f}x", ""]
    lines += ["| route | case | eqopt import | first | steady | first / steady | MoorPy import | first | steady "
              "| steady ratio | import + first ratio | forces rel. diff |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['route']} | {r['case']} | {1e3 * r['eqopt_import']:.0f} | {1e3 * r['eqopt_first']:.2f} | "
                     f"{1e3 * r['eqopt_steady']:.3f} | {r['first_over_steady']:.1f} | {1e3 * r['moorpy_import']:.0f} | "
                     f"{1e3 * r['moorpy_first']:.2f} | {1e3 * r['moorpy_steady']:.3f} | {r['steady_ratio']:.2f} | "
                     f"{r['import_and_first_ratio']:.3f} | "
                     + (f"{r['force_rdiff']:.1e}" if "force_rdiff" in r else "-") + " |")
    if doc["compared"]:
        lines += ["", "Before / after, the same run (children of every tree interleaved): first call / steady call, "
                  "steady / MoorPy's, eqopt's import (ms)", "",
                  "| route | case | " + " | ".join(f"{v}: first / steady, steady / MoorPy, import"
                                                   for v in doc["versions"]) + " |",
                  "|---|---|" + "---|" * len(doc["versions"])]
        for r in rows:
            cells = [r] + [c for c in doc["compared_rows"] if c["route"] == r["route"] and c["case"] == r["case"]]
            lines.append(f"| {r['route']} | {r['case']} | " + " | ".join(
                f"{c['first_over_steady']:.1f}, {c['steady_ratio']:.2f}, {1e3 * c['eqopt_import']:.0f}"
                for c in cells) + " |")
    lines += ["", "`import eqopt` alone, fresh interpreters interleaved (CPU ms, median): " + ", ".join(
        f"{name} {1e3 * v:.0f}" for name, v in doc["import_eqopt_cpu"].items())]
    lines += ["", "CPU of the modules the first `solve(method=\"continuum\")` imports (each module's own, ms, min over "
              "fresh interpreters):", "", "| case | " + " | ".join(doc["versions"]) + " |",
              "|---|" + "---|" * len(doc["versions"])]
    for case, per in doc["first_call_module_cpu"].items():
        lines.append(f"| {case} | " + " | ".join(
            f"{len(per[v])} modules, {sum(per[v].values()):.1f} ms" + (" (" + ", ".join(
                f"{m.replace('eqopt.', '')} {t:.2f}" for m, t in per[v].items()) + ")" if per[v] else "")
            for v in doc["versions"]) + " |")
    lines += ["", "`-X importtime` of the first `solve(method=\"continuum\")` (self wall time, ms, min over runs):", ""]
    for version, imports in doc["first_call_imports"].items():
        for case, imp in imports.items():
            mods = ", ".join(f"{n} {v:.2f}" for n, v in imp["self_ms_per_module"].items()) or "none"
            lines.append(f"- {version}, {case}: {imp['modules']} modules, {imp['self_ms']:.1f} ms, scipy.optimize "
                         f"{'imported' if imp['scipy_optimize'] else 'not imported'} ({mods})")
    lines += ["", "The steady `solve(method=\"continuum\")` stage by stage (µs per call, this tree; the stages "
              "overlap: the back-end holds the engine, the assembly the check):", "",
              "| stage | " + " | ".join(doc["stages"]) + " |", "|---|" + "---|" * len(doc["stages"])]
    for stage in next(iter(doc["stages"].values())):
        lines.append(f"| {stage} | " + " | ".join(f"{v[stage]:.0f}" for v in doc["stages"].values()) + " |")
    path.write_text("\n".join(lines) + "\n")


def plot(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.6))
    labels = [f"{r['route']}: {r['case']}" for r in rows]
    y = np.arange(len(rows))
    a1.barh(y - 0.2, [r["first_over_steady"] for r in rows], height=0.4, label="eqopt first call / steady call")
    a1.barh(y + 0.2, [r["moorpy_first_over_steady"] for r in rows], height=0.4, color="tab:gray",
            label="MoorPy first call / steady call")
    a1.axvline(10.0, color="tab:red", ls="--", lw=0.8, label="target 10x")
    a1.set_xscale("log")
    a1.set_yticks(y, labels, fontsize=7)
    a1.set_xlabel("first call of a process / steady call (CPU)")
    a1.legend(fontsize=7)
    a2.barh(y - 0.27, [r["steady_ratio"] for r in rows], height=0.27, label="steady call")
    a2.barh(y, [r["first_ratio"] for r in rows], height=0.27, label="first call after the import")
    a2.barh(y + 0.27, [r["import_and_first_ratio"] for r in rows], height=0.27, label="import + first call")
    a2.axvline(1.0, color="tab:red", ls="--", lw=0.8, label="MoorPy's time")
    a2.set_xscale("log")
    a2.set_yticks(y, [""] * len(rows))
    a2.set_xlabel("eqopt time / MoorPy catenary() time (same children, CPU)")
    a2.legend(fontsize=7)
    fig.suptitle("issue 24 goal 4: eqopt's continuum routes against MoorPy 1.3 catenary(), fresh processes",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3, help="fresh processes per order (default 3)")
    ap.add_argument("--repeats", type=int, default=300, help="steady calls per library and process")
    ap.add_argument("--quick", action="store_true", help="1 run per order, 100 repeats")
    ap.add_argument("--compare", action="append", default=[], metavar="NAME=DIR",
                    help="also run the children of the tree DIR (labelled NAME), interleaved with this tree's")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    runs, repeats = (1, 100) if args.quick else (args.runs, args.repeats)
    try:
        import moorpy  # noqa: F401
    except ImportError:
        print("MoorPy is not installed (pip install moorpy, or the eqopt[bench] extra): nothing to compare")
        return 1
    trees = [("this tree", ROOT)]
    for item in args.compare:
        name, sep, folder = item.partition("=")
        if not sep or not (Path(folder) / "eqopt" / "__init__.py").is_file():
            ap.error(f"--compare wants NAME=DIR with an eqopt tree in DIR, got {item!r}")
        trees.append((name, Path(folder).resolve()))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    load0 = os.getloadavg()[0]
    found = {name: [] for name, _ in trees}
    with tempfile.TemporaryDirectory() as cache:
        envs = {name: _env(cache, root) for name, root in trees}   # one bytecode cache: the prefix keeps the paths
        for env in envs.values():
            child("solve", CASES["anchor on the seabed (MoorPy case 1)"], "eqopt", 10, env)   # writes the bytecode
            child("mooring", CASES["anchor on the seabed (MoorPy case 1)"], "eqopt", 10, env)
        imports = {name: {case: importtime("solve", CASES[case], env) for case in CASES} for name, env in envs.items()}
        import_cpu = import_times(envs, 5 if args.quick else 15)
        module_cpu = {case: import_cpu_of(CASES[case], envs, 3 if args.quick else 7) for case in CASES}
        stage_times = {case.split(" (")[0]: stages_of(CASES[case], repeats, envs["this tree"]) for case in CASES}
        for route in ROUTES:
            for case_name, case in CASES.items():
                got = {name: [] for name in envs}
                for _ in range(runs):
                    for order in ("eqopt", "moorpy"):
                        for name, env in envs.items():
                            got[name].append(dict(child(route, case, order, repeats, env), order=order))
                for name in envs:
                    row = dict(route=route, case=case_name, version=name, **summarise(got[name], route))
                    found[name].append(row)
                    print(f"{name:10s} {route:8s} {case_name:38s} eqopt import {1e3 * row['eqopt_import']:6.1f} ms, "
                          f"first {1e3 * row['eqopt_first']:7.3f} ms, steady {1e3 * row['eqopt_steady']:7.3f} ms "
                          f"(first/steady {row['first_over_steady']:6.1f}) | MoorPy first "
                          f"{1e3 * row['moorpy_first']:7.3f} ms, steady {1e3 * row['moorpy_steady']:7.3f} ms | steady "
                          f"ratio {row['steady_ratio']:5.2f}, import+first ratio {row['import_and_first_ratio']:5.3f}, "
                          f"forces {row.get('force_rdiff', float('nan')):.1e}", flush=True)
    from importlib.metadata import version
    rows = found.pop("this tree")
    doc = {"moorpy": version("moorpy"), "runs_per_order": runs, "repeats": repeats, "moorpy_tol": MOORPY_TOL,
           "load_average": [load0, os.getloadavg()[0]], "cores": os.cpu_count(), "first_call_imports": imports,
           "versions": [name for name, _ in trees], "compared": {name: str(root) for name, root in trees[1:]},
           "stages": stage_times, "import_eqopt_cpu": import_cpu, "first_call_module_cpu": module_cpu,
           "rows": rows, "compared_rows": [r for name in found for r in found[name]]}
    (out / "bench_first_call.json").write_text(json.dumps(doc, indent=1) + "\n")
    write_markdown(out / "bench_first_call.md", doc)
    plot(out / "bench_first_call.png", rows)
    print(f"stages (µs): {stage_times}")
    print(f"import eqopt (CPU s, median): {import_cpu}")
    print(f"wrote {out / 'bench_first_call.json'}, .md and .png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
