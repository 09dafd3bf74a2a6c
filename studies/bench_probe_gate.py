"""Benchmark (issue 20): the relaxation's probe gate and the random bead runs' starts, measured in one process.

Variants of the rules that stop a discovery's bead runs (``eqopt.discovery.starts``: the probe's velocity gate
``PROBE_VELOCITY``, the jam test on a collapsed step ``JAM_DT_FRACTION``) and of the random bead runs' starts (``starts.perturbed``, main's, which puts beads of a contact state inside each other's repulsion core,
against ``starts.perturbed_clear``), each a cold default
discover (the bead-run memo emptied first), interleaved (variant after variant, ``--repeats`` times; CPU time is
noisy on the shared machine, medians are reported).  Per variant and case: bead steps, CPU seconds, how the bead
runs stopped (probe, settled, jammed, ...; by source), and the state set against main's rules (kept / lost /
gained, mirror-aware duplicate distance).  Cases: the tent g - h at h/g = 1.2 and 1.6, N = 50 and 100, and g - w at
w/g = 0.5, N = 50.

Writes studies/output/<name>.json (default bench_probe_gate).  The stop-only gate measured first (a stable root
found below 3e-2 stops the run, saddles kept below 1e-2 alone; not adopted: docs/discovery.md) ran on commit
08719bb: studies/output/bench_probe_gate_stop_band.json.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_probe_gate.py [--repeats K] [--variants a,b] [--cases k,l]
      [--name NAME]   (the default: main and branch, all cases, 3 repeats)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CASES = (("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50), ("h", 1.2, 100), ("h", 1.6, 100))
#: name: the rules (module constants of eqopt.discovery.starts, set in the modules that read them; "start": the
#: random bead runs' start function).  PROBE_VELOCITY: the gate below which the probe runs (a stable root stops the
#: run, a saddle met is kept); JAM_DT_FRACTION 0: main's jam test alone (the clock after JAM_STEPS)
MAIN = {"PROBE_VELOCITY": 1e-2, "JAM_DT_FRACTION": 0.0, "start": "perturbed"}
VARIANTS = {
    "main": MAIN,
    "branch": {**MAIN, "JAM_DT_FRACTION": 1e-2},
    "gate 3e-2": {**MAIN, "PROBE_VELOCITY": 3e-2},
    "gate 5e-2": {**MAIN, "PROBE_VELOCITY": 5e-2},
    "clear starts": {**MAIN, "start": "perturbed_clear"},
}


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def _scene(parameter, value, N):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)


@contextmanager
def rules(name):
    """The discovery run with variant ``name``'s rules (module constants and the bead runs' start set)."""
    from eqopt.discovery import relaxation, search, starts
    rule = VARIANTS[name]
    where = [(m, k) for k in rule if k != "start" for m in (starts, relaxation) if hasattr(m, k)]
    saved = [(m, k, getattr(m, k)) for m, k in where], search.perturbed
    for m, k in where:
        setattr(m, k, rule[k])
    search.perturbed = getattr(starts, rule["start"])
    try:
        yield
    finally:
        for m, k, v in saved[0]:
            setattr(m, k, v)
        search.perturbed = saved[1]


@contextmanager
def stops():
    """How each bead run of the discover stopped, by source: a Counter of (source, reason)."""
    from eqopt.discovery import search
    seen = Counter()
    saved = search.relax_jobs   # (relax_many's form with suspended runs: a carried run counted where it ends)

    made, perturb = set(), search.perturbed

    def marked(*a, **k):   # the random bead runs' starts, told apart from the soft-mode moves they run with
        X = perturb(*a, **k)
        made.add(id(X))
        return X

    def counted(scene, starts, **k):
        out = saved(scene, starts, **k)
        src = counted.search._open[0].value if counted.search is not None and counted.search._open else "?"
        for x, r in zip(starts, out):
            if not hasattr(r, "stopped"):   # suspended (relaxation.Suspended): counted where it ends
                continue
            where = "random beads" if id(x) in made else src
            reason = r.stopped.split(":")[0] if r.stopped else ("settled" if r.settled else "time")
            seen[(where, reason)] += 1
            seen[(where, "steps")] += r.steps
        return out
    counted.search = None
    init = search._Search.__init__

    def init_hook(S, *a, **k):
        init(S, *a, **k)
        counted.search = S
    from eqopt.discovery import deflation
    from eqopt.dynamics import BeadState
    from eqopt.dynamics.batch import BeadBatch
    clocked = [(BeadBatch, "step", "bead steps CPU"), (BeadState, "step", "bead steps CPU"),
               (deflation, "deflated_newton", "probe Newton CPU")]
    kept = [getattr(owner, name) for owner, name, _k in clocked]
    from _timing import OutermostClock
    clock = OutermostClock()   # process time of the outermost call (a probe's full solve inside a bead run is not Newton's)
    for (owner, name, key), fn in zip(clocked, kept):
        setattr(owner, name, clock.wrap(key, fn))
    search.relax_jobs, search._Search.__init__, search.perturbed = counted, init_hook, marked
    try:
        yield seen
    finally:
        search.relax_jobs, search._Search.__init__, search.perturbed = saved, init, perturb
        for (owner, name, _k), fn in zip(clocked, kept):
            setattr(owner, name, fn)
        for key, seconds in clock.seconds.items():
            seen[("time", key)] += seconds


def cold(sc, name):
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    MEMO.clear()
    with rules(name), stops() as seen:
        c = time.process_time()
        found = discover(sc)
        cpu = time.process_time() - c
    return found, cpu, seen


def compare(sc, a, b):
    """Kept / lost / gained from state set ``a`` to ``b`` (DiscoveredState lists), mirror images allowed."""
    from eqopt.discovery.distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
    tol, mirror = duplicate_distance(sc), scene_is_mirror_symmetric(sc)

    def near(x, pool):
        return min((state_distance(sc, x.result.nodes, y.result.nodes, mirror=mirror) for y in pool), default=np.inf)
    lost = [x for x in a if near(x, b) > tol]
    gained = [x for x in b if near(x, a) > tol]

    def describe(xs):
        return [f"{x.stable.value} E = {x.result.energy:.6g}: {x.how}" for x in xs]
    return {"before": len(a), "after": len(b), "kept": len(a) - len(lost), "lost": describe(lost),
            "gained": describe(gained)}


def main():
    repeats = int(_arg("--repeats", 3))
    names = _arg("--variants", "main,branch").split(",")
    cases = [CASES[int(k)] for k in _arg("--cases", ",".join(str(k) for k in range(len(CASES)))).split(",")]
    out = {"variants": {k: VARIANTS[k] for k in names}, "repeats": repeats, "load_average": os.getloadavg(),
           "cases": []}
    for parameter, value, N in cases:
        sc = _scene(parameter, value, N)
        runs = {k: [] for k in names}
        for rep in range(repeats):
            for k in names:
                found, cpu, seen = cold(sc, k)
                runs[k].append((found, cpu, seen))
                print(f"{parameter}={value} N={N} rep {rep} {k}: {found.bead_steps} steps, {cpu:.2f} s, "
                      f"{len(found.states)} states", flush=True)
        base = runs[names[0]][0][0]
        case = {"parameter": parameter, "value": value, "N": N, "variants": {}}
        for k in names:
            found, _cpu, seen = runs[k][0]
            cpus = [c for _f, c, _s in runs[k]]
            steps = [f.bead_steps for f, _c, _s in runs[k]]
            case["variants"][k] = {
                "bead_steps": steps, "cpu": cpus, "cpu_median": statistics.median(cpus),
                "states": len(found.states), "stable": sum(1 for s in found.states if s.stable.value == "stable"),
                "against_first": compare(sc, base.states, found.states),
                "runs": {f"{src} {why}": n for (src, why), n in sorted(seen.items()) if src != "time"},
                "cpu_split_median": {key: statistics.median(s[("time", key)] for _f, _c, s in runs[k])
                                     for key in ("bead steps CPU", "probe Newton CPU")}}
        ref = case["variants"][names[0]]
        for k in names:
            v = case["variants"][k]
            v["steps_ratio"] = statistics.median(v["bead_steps"]) / max(statistics.median(ref["bead_steps"]), 1)
            v["cpu_ratio"] = v["cpu_median"] / ref["cpu_median"]
            print(f"  {k}: steps x{v['steps_ratio']:.3f}, CPU x{v['cpu_ratio']:.3f}, {v['states']} states, "
                  f"lost {len(v['against_first']['lost'])}, gained {len(v['against_first']['gained'])}; "
                  + ", ".join(f"{key} {t:.2f} s" for key, t in v["cpu_split_median"].items()), flush=True)
        out["cases"].append(case)
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / f"{_arg('--name', 'bench_probe_gate')}.json").write_text(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
