"""Benchmark: the support-hairpin source of ``eqopt.discover`` (eqopt/discovery/hairpins.py), its cost and its states.

In one process, for each case, ``discover`` (seed 0, ``verify=False``) with the source and without it
(``eqopt.discovery.search.offer_support_hairpins`` replaced by a no-op), interleaved (off, on, off, on ...), the
bead-run memo emptied before each (every search cold): CPU time of each search, the source's own CPU time (its
Newton runs and back-end solves), the states found, and the states only one of the two returned (by the
duplicate distance, mirror images allowed).  Cases: the tent (L/x0 = 1.5, g - h) at h/g = 1.45, N = 30, 40, 60,
100, and studies/bench_discover.py's cases (h/g 1.2 and 1.6 at N = 50, w/g = 0.5 at N = 50, h/g 1.2 at N = 100).

Writes studies/output/bench_hairpins.json and .png.  Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_hairpins.py
[--repeats K] (default 2)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CASES = (("h", 1.45, 30), ("h", 1.45, 40), ("h", 1.45, 60), ("h", 1.45, 100),
         ("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50), ("h", 1.2, 100))
REPEATS = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 2


def _scene(parameter, value, N):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)


def _run(sc, on: bool):
    import eqopt.discovery.search as search
    from eqopt.discovery import hairpins
    from eqopt.discovery.replay import MEMO
    MEMO.clear()
    spent = [0.0]

    def timed(S):
        t = time.process_time()
        hairpins.offer_support_hairpins(S)
        spent[0] += time.process_time() - t

    search.offer_support_hairpins = timed if on else (lambda S: None)
    try:
        t = time.process_time()
        r = search.discover(sc, verify=False, seed=0)
        return r, time.process_time() - t, spent[0]
    finally:
        search.offer_support_hairpins = hairpins.offer_support_hairpins


def _only(sc, a, b):
    from eqopt.discovery.distance import state_distance
    return [s for s in a.states if not any(state_distance(sc, s.result.nodes, t.result.nodes, mirror=True)
                                           <= a.duplicate_distance for t in b.states)]


def _describe(s):
    return {"index": s.index, "stable": s.stable.value, "energy": s.energy, "smallest_eigenvalue":
            s.smallest_eigenvalue, "contacts": [list(c) for c in s.contacts], "how": s.how}


def main():
    rows = []
    for parameter, value, N in CASES:
        sc = _scene(parameter, value, N)
        off, on = [], []
        for _ in range(REPEATS):
            off.append(_run(sc, False))
            on.append(_run(sc, True))
        r0, r1 = off[0][0], on[0][0]
        row = {"case": f"{parameter}/g = {value}, N = {N}", "cpu_off": [c for _r, c, _s in off],
               "cpu_on": [c for _r, c, _s in on], "source_cpu": [s for _r, _c, s in on],
               "states_off": len(r0.states), "states_on": len(r1.states),
               "bead_steps_off": r0.bead_steps, "bead_steps_on": r1.bead_steps,
               "only_on": [_describe(s) for s in _only(sc, r1, r0)],
               "only_off": [_describe(s) for s in _only(sc, r0, r1)]}
        row["ratio_median"] = sorted(row["cpu_on"])[REPEATS // 2] / sorted(row["cpu_off"])[REPEATS // 2]
        rows.append(row)
        print(f"{row['case']}: CPU off {row['cpu_off']}, on {row['cpu_on']} (source {row['source_cpu']}); "
              f"states {row['states_off']} -> {row['states_on']}; bead steps {row['bead_steps_off']} -> "
              f"{row['bead_steps_on']}; only on: {[(s['energy'], s['contacts'][:2]) for s in row['only_on']]}; "
              f"only off: {[(s['energy'], s['contacts'][:2]) for s in row['only_off']]}", flush=True)
    OUT.mkdir(exist_ok=True)
    (OUT / "bench_hairpins.json").write_text(json.dumps({"repeats": REPEATS, "cases": rows}, indent=1))
    _plot(rows)


def _plot(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 3.5))
    x = range(len(rows))
    ax.bar([i - 0.2 for i in x], [min(r["cpu_off"]) for r in rows], 0.4, label="without the hairpin source")
    ax.bar([i + 0.2 for i in x], [min(r["cpu_on"]) for r in rows], 0.4, label="with it")
    ax.plot(list(x), [max(r["source_cpu"]) for r in rows], "k_", ms=14, label="the source's own CPU")
    ax.set_xticks(list(x), [r["case"] for r in rows], rotation=30, ha="right", fontsize=7)
    ax.set_ylabel("discover CPU (s), fastest of the repeats")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "bench_hairpins.png", dpi=120)


if __name__ == "__main__":
    main()
