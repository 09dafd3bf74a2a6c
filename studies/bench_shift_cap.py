"""Benchmark: discover's shift chains capped at ``search.MAX_SHIFT`` steps against chains that run until a step
finds nothing new (a failed shift, a known state, a saddle: ``MAX_SHIFT`` = N, which no block reaches).

The tent g - h (``eqopt.builtin_scene("tent")``, L/x0 = 1.5) at h/g = 1.2 and 1.6, N = 100 (the issue's target
resolution; studies/bench_discover.py's N = 100 case is h/g = 1.2), and g - w at w/g = 1.5, N = 40 (L/x0 = 1.5,
gravity and wind alone: the kink walk over single-kink states, docs/discover_coverage.md), in this process: default ``discover`` capped and
uncapped, interleaved (capped, uncapped, capped, ...), CPU and wall time of each, the states each found (a state
of one run counts as found by the other when that one has a state within the duplicate distance, mirror image
allowed), and the steps the longest chain took.

Writes studies/output/bench_shift_cap.json and .png.
Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_shift_cap.py [--repeats K]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import re  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import discover  # noqa: E402
from eqopt.discovery import search  # noqa: E402
from eqopt.discovery.distance import scene_is_mirror_symmetric, state_distance  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
REPEATS = int(sys.argv[sys.argv.index("--repeats") + 1]) if "--repeats" in sys.argv else 1
#: (parameter, value, N)
CASES = (("h", 1.2, 100), ("h", 1.6, 100), ("w", 1.5, 40))
SHIPPED = search.MAX_SHIFT


def scene(parameter, value, N):
    if parameter == "w":   # the kink walk's scene (tests/test_discovery_kink_shift.py): gravity and wind alone
        base = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=N, self_contact=True, name="g-w")
        return scene_at(base, "w", value)
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)


def one(case, capped):
    sc = scene(*case)
    search.MAX_SHIFT = SHIPPED if capped else sc.segments
    try:
        w, c = time.perf_counter(), time.process_time()
        found = discover(sc)
        wall, cpu = time.perf_counter() - w, time.process_time() - c
    finally:
        search.MAX_SHIFT = SHIPPED
    steps = [1 + int(m.group(1)) if m else 1 for s in found.states if s.source.value == "shift"
             for m in [re.search(r"then (\d+) more", s.how)]]
    return {"case": case, "capped": capped, "wall": wall, "cpu": cpu, "states": len(found.states),
            "stable": len(found.stable), "from_shift": sum(s.source.value == "shift" for s in found.states),
            "longest_chain": max(steps, default=0), "exhausted": found.exhausted,
            "shift_seconds": sum(r.seconds for r in found.searched if r.source.value == "shift"),
            "tol": found.duplicate_distance, "nodes": [s.result.nodes for s in found.states],
            "labels": [f"{s.stable.value}: {s.label()} (E = {s.energy})" for s in found.states]}


def _missing(a, b):
    """The states of run ``a`` that run ``b`` has no state within the duplicate distance of."""
    sc = scene(*a["case"])
    mirror = scene_is_mirror_symmetric(sc)
    return [lab for X, lab in zip(a["nodes"], a["labels"])
            if min((state_distance(sc, X, Y, mirror=mirror) for Y in b["nodes"]), default=float("inf")) > a["tol"]]


def main():
    rows = []
    for _ in range(REPEATS):
        for case in CASES:
            for capped in (True, False):
                rows.append(one(case, capped))
                r = rows[-1]
                print(f"{case}: {'capped  ' if capped else 'uncapped'} {r['states']} states ({r['stable']} stable, "
                      f"{r['from_shift']} from shift, longest chain {r['longest_chain']}), {r['cpu']:.1f} s CPU, "
                      f"{r['wall']:.1f} s wall", flush=True)
    summary = {"max_shift": SHIPPED}
    for case in CASES:
        cap = [r for r in rows if r["case"] == case and r["capped"]]
        unc = [r for r in rows if r["case"] == case and not r["capped"]]
        summary["%s=%g, N=%d" % case] = {
            "cpu_capped": min(r["cpu"] for r in cap), "cpu_uncapped": min(r["cpu"] for r in unc),
            "cpu_ratio_uncapped_capped": min(r["cpu"] for r in unc) / min(r["cpu"] for r in cap),
            "states_capped": [r["states"] for r in cap], "states_uncapped": [r["states"] for r in unc],
            "longest_chain_capped": [r["longest_chain"] for r in cap],
            "longest_chain_uncapped": [r["longest_chain"] for r in unc],
            "shift_seconds_capped": [r["shift_seconds"] for r in cap],
            "shift_seconds_uncapped": [r["shift_seconds"] for r in unc],
            "only_uncapped": _missing(unc[0], cap[0]), "only_capped": _missing(cap[0], unc[0])}
    OUT.mkdir(exist_ok=True)
    for r in rows:
        r.pop("nodes")
    (OUT / "bench_shift_cap.json").write_text(json.dumps({"summary": summary, "runs": rows}, indent=1,
                                                         default=float))
    print(json.dumps(summary, indent=1, default=float))
    _plot(summary)


def _plot(summary):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(6, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    for k, case in enumerate(CASES):
        s = summary["%s=%g, N=%d" % case]
        ax.bar([3 * k, 3 * k + 1], [s["cpu_capped"], s["cpu_uncapped"]], color=["C0", "C1"])
        ax.text(3 * k + 1, s["cpu_uncapped"], f"{s['cpu_ratio_uncapped_capped']:.2f}x\n"
                f"{s['states_capped'][0]} / {s['states_uncapped'][0]} states", ha="center", va="bottom", fontsize=6)
    ax.set_xticks([3 * k + j for k in range(len(CASES)) for j in (0, 1)])
    ax.set_xticklabels(["%s=%g, N=%d: %s" % (*c, w) for c in CASES for w in ("capped", "uncapped")], fontsize=6,
                       rotation=25, ha="right")
    ax.set_ylabel("discover CPU (s)", fontsize=7)
    ax.set_ylim(0, 1.25 * ax.get_ylim()[1])
    fig.subplots_adjust(bottom=0.3, left=0.12)
    ax.set_title(f"tent: shift chains capped at MAX_SHIFT = {SHIPPED} or run to the first step with nothing new",
                 fontsize=7)
    _finish(fig, OUT / "bench_shift_cap.png")


if __name__ == "__main__":
    main()
