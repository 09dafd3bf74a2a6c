"""Study (not a test): what ``sweep(land=True)`` costs on the main job and where its jumps land.

1. The README quick start's sweep (tent, L/x0 = 1.5, N = 100, g - h, h/g 0 -> 2 -> 0 in 51 steps, 101 points, verdict on),
   without landing, with ``land=True`` (the tent is conservative: the gradient flow, ``eqopt.discovery.flow``) and
   with the landings forced onto the bead route (``land(method="beads")``, the route before the flow), in this
   process (wall and CPU time; the CPU ratio is the one that means something on a shared machine): the ratios,
   the landings' own CPU time, and where each lands.  Each flow landing is re-landed by the beads (run up to
   t = 100, four times the landing's cap: the 1.48 arch's unstable mode takes longer than 25 to grow) from the
   same lost state: the two destinations' distance (mirror images included).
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
from eqopt.discovery import flow as _flow, landing  # noqa: F401 - imported untimed (dynamics, discovery)
from eqopt.discovery.distance import duplicate_distance, state_distance

OUT = Path(__file__).resolve().parent / "output"


def timed_sweep(scene, values, **kw):
    w, c = time.perf_counter(), time.process_time()
    res = sweep(scene, "h", values, progress=False, **kw)
    return res, time.perf_counter() - w, time.process_time() - c


class _Recorder:
    """Wraps ``landing.land`` (the sweep calls it by module attribute): records each call's inputs and CPU time,
    and forces ``method``."""

    def __init__(self, method: str):
        self.method, self.calls, self.cpu = method, [], []

    def __call__(self, scene, lost, solver_state, **kw):
        c = time.process_time()
        la = _LAND(scene, lost, solver_state, **kw, method=self.method)
        self.cpu.append(time.process_time() - c)
        self.calls.append((scene, lost, solver_state, kw))
        return la


_LAND = landing.land


def main() -> dict:
    tent = eqopt.builtin_scene("tent")
    eqopt.solve(tent)   # warm-up: imports and the first compiled structures, untimed
    values = np.linspace(0.0, 2.0, 51)   # the CLI default: --steps 51, 101 points both ways
    runs, recs = {}, {}
    for name, method in (("no_land", None), ("land", "auto"), ("land_beads", "beads")):
        rec = recs[name] = _Recorder(method or "auto")
        landing.land = rec
        try:
            res, wall, cpu = timed_sweep(tent, values, directions="up-down", land=method is not None)
        finally:
            landing.land = _LAND
        runs[name] = {
            "wall": wall, "cpu": cpu, "jumps": len(res.branch_jumps), "landing_cpu": rec.cpu,
            "landings": [la.as_dict() for la in res.landings],
            "changed_landings": sum(la.changed for la in res.landings), "summary": res.summary()}
    out = {"main_job": runs,
           "ratio_wall": runs["land"]["wall"] / runs["no_land"]["wall"],
           "ratio_cpu": runs["land"]["cpu"] / runs["no_land"]["cpu"],
           "ratio_cpu_beads": runs["land_beads"]["cpu"] / runs["no_land"]["cpu"]}
    compare = []
    for (scene, lost, solver_state, kw), la in zip(recs["land"].calls, runs["land"]["landings"]):
        if la["continued"]:
            continue
        bd = _LAND(scene, lost, solver_state, **kw, method="beads", max_time=100.0)
        fl = _LAND(scene, lost, solver_state, **kw, method="flow")
        compare.append({"value": la["value"], "direction": la["direction"], "flow": fl.description,
                        "beads": bd.description, "beads_why": bd.why,
                        "distance_mirror_included": state_distance(scene, fl.state.nodes, bd.state.nodes,
                                                                   mirror=True),
                        "duplicate_distance": duplicate_distance(scene)})
    out["flow_vs_beads"] = compare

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
    names = ["no_land", "land", "land_beads"]
    land_cpu = [sum(runs[n]["landing_cpu"]) for n in names]
    ax.bar(["no land", "land (flow)", "land (beads)"], [runs[n]["cpu"] - c for n, c in zip(names, land_cpu)],
           label="sweep")
    ax.bar(["no land", "land (flow)", "land (beads)"], land_cpu,
           bottom=[runs[n]["cpu"] - c for n, c in zip(names, land_cpu)], label="landings")
    ax.legend()
    ax.set_ylabel("CPU time (s)")
    ax.set_title(f"main job / no land (CPU): flow {out['ratio_cpu']:.2f}, beads {out['ratio_cpu_beads']:.2f}",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT / "landing_main.png", dpi=100)
    return out


if __name__ == "__main__":
    o = main()
    print(json.dumps({k: o[k] for k in ("ratio_wall", "ratio_cpu", "ratio_cpu_beads")}),
          {k: (v["wall"], v["cpu"], sum(v["landing_cpu"]), v["changed_landings"]) for k, v in o["main_job"].items()})
    print(json.dumps(o["flow_vs_beads"], indent=1, default=str))
    print(json.dumps(o["small_n"]["checks"], indent=1, default=str))
