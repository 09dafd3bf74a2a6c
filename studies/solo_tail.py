"""Benchmark (issue 20): a bead run left alone in its batch, stepped alone (main) or suspended and stepped on with
the search's next batch (the branch: ``eqopt.discovery.search.SOLO_TAIL`` = 0, .relaxation.relax_jobs ``tail``).

Each case is a cold default discover (the bead-run memo emptied first), main's rule (``SOLO_TAIL = None``: the
same code with no suspension, which is main's algorithm: 41 states and 57 780 bead steps at tent h/g = 1.2, N = 100,
as main) and the branch's interleaved, ``--repeats`` times (CPU time is noisy on the shared machine: medians).
Per variant and case: the batch steps (``BeadBatch.step`` calls: numpy call sequences), the run-steps (the
search's ``bead_steps``), the CPU time of the bead steps and of the whole discover, the rounds, ``exhausted``,
and the state set against main's (kept / lost / gained, mirror-aware within the duplicate distance).  Cases: the
tent g - h at h/g = 1.2 and 1.6, N = 50 and 100, and g - w at w/g = 0.5, N = 50; the timing case (h/g = 1.2,
N = 100) with ``--timing-repeats`` (default 3) repeats, the others with ``--repeats`` (default 1); ``--cases
h1.2N100,...`` a subset.  After each cold search a warm one (the memo it filled) checks the replay: its batch
steps (0: every bead run replayed, suspensions included) and its state set against the cold one's.

Writes studies/output/solo_tail.json and .png.   Run:  OPENBLAS_NUM_THREADS=1 python studies/solo_tail.py
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CASES = (("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50), ("h", 1.2, 100), ("h", 1.6, 100))
TIMING = ("h", 1.2, 100)
VARIANTS = {"main": None, "branch": 0, "tail 1000": 1000}   # SOLO_TAIL (1000: an alternative measured)


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def _scene(parameter, value, N):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)


def compare(sc, A, B, tol):
    from eqopt.discovery.distance import state_distance
    kept = sum(any(state_distance(sc, a, b, mirror=True) <= tol for b in B) for a in A)
    gained = sum(not any(state_distance(sc, b, a, mirror=True) <= tol for a in A) for b in B)
    return {"kept": kept, "lost": len(A) - kept, "gained": gained}


def one(sc, tail):
    """A cold discover with SOLO_TAIL = tail (its counts and clocks), then a warm one (the memo the cold one
    filled: replayed, the same states?)."""
    import re
    from eqopt.discovery import search
    from eqopt.discovery.replay import MEMO
    from eqopt.dynamics.batch import BeadBatch
    clock = {"batch_steps": 0, "bead_cpu": 0.0}
    step = BeadBatch.step

    def counted(self):
        t = time.process_time()
        step(self)
        clock["bead_cpu"] += time.process_time() - t
        clock["batch_steps"] += 1
    saved = search.SOLO_TAIL
    search.SOLO_TAIL, BeadBatch.step = tail, counted
    MEMO.clear()
    try:
        t = time.process_time()
        found = search.discover(sc)
        cpu = time.process_time() - t
        batch_steps = clock["batch_steps"]
        stale = MEMO.stale
        warm = search.discover(sc)
        warm_batch_steps = clock["batch_steps"] - batch_steps
    finally:
        search.SOLO_TAIL, BeadBatch.step = saved, step
    carried = [r.note for r in found.searched if "suspended at bead step" in r.note]
    recorded = sum(int(m) for r in found.searched for m in re.findall(r"(\d+) bead steps", r.note))
    tol = found.duplicate_distance
    return found, {"cpu": cpu, "batch_steps": batch_steps, "bead_cpu": clock["bead_cpu"],
                   "run_steps": found.bead_steps, "records_bead_steps": recorded, "states": len(found.states),
                   "exhausted": found.exhausted, "records": len(found.searched), "carried": carried,
                   "rounds": sum(r.source.value == "soft_mode" and r.note.startswith("round") for r in found.searched),
                   "warm": {"batch_steps": warm_batch_steps, "stale": MEMO.stale - stale, "exhausted": warm.exhausted,
                            **compare(sc, [s.result.nodes for s in found.states],
                                      [s.result.nodes for s in warm.states], tol)}}


def main():
    from _timing import repeated_solve_cpu
    repeats, timing_repeats = int(_arg("--repeats", 1)), int(_arg("--timing-repeats", 3))
    out = {"cases": {}, "load_average": os.getloadavg()}
    cases = [c for c in CASES if _arg("--cases", None) is None or f"{c[0]}{c[1]}N{c[2]}" in _arg("--cases", "")]
    for case in cases:
        sc = _scene(*case)
        res = {"solve_cpu": statistics.median(repeated_solve_cpu(sc)), "runs": {v: [] for v in VARIANTS}}
        sets = {}
        for rep in range(timing_repeats if case == TIMING else repeats):
            for name, tail in VARIANTS.items():
                found, row = one(sc, tail)
                res["runs"][name].append(row)
                sets.setdefault(name, [s.result.nodes for s in found.states])
                tol = found.duplicate_distance
                print(f"{case} {name} #{rep}: {row['states']} states, {row['batch_steps']} batch steps, "
                      f"{row['run_steps']} run-steps, bead CPU {row['bead_cpu']:.2f} s, CPU {row['cpu']:.2f} s "
                      f"({row['cpu'] / res['solve_cpu']:.0f}x a solve), exhausted {row['exhausted']}; "
                      f"warm {row['warm']}", flush=True)
        res["states"] = {v: compare(sc, sets["main"], sets[v], tol) for v in VARIANTS if v != "main"}
        res["median"] = {v: {k: statistics.median(r[k] for r in rows) for k in ("cpu", "bead_cpu", "batch_steps",
                                                                                 "run_steps")}
                         for v, rows in res["runs"].items()}
        for v in VARIANTS:
            res["median"][v]["ratio_to_solve"] = res["median"][v]["cpu"] / res["solve_cpu"]
        print(f"{case}: branch vs main {res['states']}; medians {res['median']}", flush=True)
        out["cases"][f"{case[0]} {case[1]} N={case[2]}"] = res
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "solo_tail.json").write_text(json.dumps(out, indent=1))
    plot(out)


def plot(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(out["cases"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for ax, key, title in zip(axes, ("batch_steps", "bead_cpu", "cpu"),
                              ("batch steps (numpy call sequences)", "bead-step CPU (s)", "cold discover CPU (s)")):
        for i, v in enumerate(VARIANTS):
            ax.bar([j + 0.27 * i for j in range(len(names))], [out["cases"][n]["median"][v][key] for n in names],
                   0.27, label=v)
        ax.set_xticks([j + 0.27 for j in range(len(names))], names, rotation=20, fontsize=8)
        ax.set_title(title + ", median", fontsize=10)
        ax.legend()
    for j, n in enumerate(names):
        s = out["cases"][n]["states"]["branch"]
        axes[0].annotate(f"branch:\nlost {s['lost']}\ngained {s['gained']}", (j + 0.2, 0), xytext=(0, 4),
                         textcoords="offset points", ha="center", fontsize=7)
    fig.suptitle("a bead run alone in its batch: stepped alone (main) or carried on with the next batch (branch)")
    fig.tight_layout()
    fig.savefig(OUT / "solo_tail.png", dpi=110)


if __name__ == "__main__":
    main()
