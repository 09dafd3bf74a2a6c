"""Study (not a test): what ``sweep(land=True)`` costs on the main job and where its jumps land.

1. The README quick start's sweep (tent, L/x0 = 1.5, N = 100, g - h, h/g 0 -> 2 -> 0 in 51 steps, 101 points, verdict on),
   once without and once with ``land=True``, in this process (wall and CPU time; the CPU ratio is the one that
   means something on a shared machine): the ratio, the number of landings, and where each lands.
2. The landing check of issue 20 section 3 at small N: the tent's down sweep at N = 40 (h/g 2 -> 1.3, step
   0.05, ``land=True``); each landing that changed the state is compared with ``eqopt.discover`` at its load
   (the found state nearest to it, mirror images included, and that state's stability).

Writes ``studies/output/landing_main.json`` and ``landing_main.png``.
Run: ``python studies/landing_main.py``
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import eqopt
from eqopt.continuation.sweeps import sweep
from eqopt.discovery.distance import duplicate_distance

OUT = Path(__file__).resolve().parent / "output"


def timed_sweep(scene, values, **kw):
    w, c = time.perf_counter(), time.process_time()
    res = sweep(scene, "h", values, progress=False, **kw)
    return res, time.perf_counter() - w, time.process_time() - c


def main() -> dict:
    tent = eqopt.builtin_scene("tent")
    eqopt.solve(tent)   # warm-up: imports and the first compiled structures, untimed
    values = np.linspace(0.0, 2.0, 51)   # the CLI default: --steps 51, 101 points both ways
    runs = {}
    for land in (False, True):
        res, wall, cpu = timed_sweep(tent, values, directions="up-down", land=land)
        runs["land" if land else "no_land"] = {
            "wall": wall, "cpu": cpu, "jumps": len(res.branch_jumps),
            "landings": [la.as_dict() for la in res.landings],
            "changed_landings": sum(la.changed for la in res.landings), "summary": res.summary()}
    out = {"main_job": runs,
           "ratio_wall": runs["land"]["wall"] / runs["no_land"]["wall"],
           "ratio_cpu": runs["land"]["cpu"] / runs["no_land"]["cpu"]}

    small = tent.replace(segments=40)
    res, wall, cpu = timed_sweep(small, np.linspace(1.3, 2.0, 15), directions="down", land=True, verify=False)
    checks = []
    for la in res.landings:
        if not la.changed:
            continue
        found = eqopt.discover(small, parameter="h", value=la.value, verify=False, time_budget=120)
        match, dist = found.nearest(la.state.nodes)
        checks.append({"value": la.value, "landed": la.description, "why": la.why,
                       "landed_smallest_eigenvalue": float(la.state.stability.eigenvalues[0]),
                       "discover_states": len(found.states), "nearest_distance": dist,
                       "duplicate_distance": duplicate_distance(small),
                       "nearest": None if match is None else
                       f"{match.stable.value}, smallest eigenvalue {match.smallest_eigenvalue:.3g}, "
                       f"{match.result.regime.value}, {len(match.contacts)} contact pairs, {match.symmetry.value}"})
    out["small_n"] = {"wall": wall, "cpu": cpu, "checks": checks,
                      "landings": [la.as_dict() for la in res.landings]}
    OUT.mkdir(exist_ok=True)
    (OUT / "landing_main.json").write_text(json.dumps(out, indent=1, default=str))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.bar(["no land", "land"], [runs["no_land"]["cpu"], runs["land"]["cpu"]])
    ax.set_ylabel("CPU time (s)")
    ax.set_title(f"main job: land / no land = {out['ratio_cpu']:.2f} (CPU)")
    fig.tight_layout()
    fig.savefig(OUT / "landing_main.png", dpi=100)
    return out


if __name__ == "__main__":
    o = main()
    print(json.dumps({k: o[k] for k in ("ratio_wall", "ratio_cpu")}),
          {k: (v["wall"], v["cpu"], v["changed_landings"]) for k, v in o["main_job"].items()})
    print(json.dumps(o["small_n"]["checks"], indent=1, default=str))
