"""Study (not a test): the main job's landings alone, replayed in one process, for A/B runs of the flow's settings.

The README quick start's sweep (tent, N = 100, h/g 0 -> 2 -> 0, 51 steps, ``land=True``) runs once, recording each
``landing.land`` call's inputs; then the three landings are replayed (the proximal cache emptied before each
variant, as in a fresh sweep) for each variant of ``eqopt.discovery.flow``'s module settings, ``REPS`` times in
turn (the CPU time of one replay varies by +-25 % on the shared machine: compare the best of the repetitions).
Per variant: CPU time, proximal steps and compiled proximal structures per landing, and each destination's
distance to the baseline's (an unchanged destination is within round-off, far below duplicate_distance).
The variants are settings that exist; the mechanisms measured with this harness and reverted (a superset of
pair rows switched by bounds, longer steps on aligned paths; pairs added ahead of the motion, distant pairs
dropped, a grown step Newton cannot make redone smaller: commit 4264191, whose json is the stored one) are in
docs/landing.md.

Writes ``studies/output/landing_replay.json`` and ``landing_replay.png``.  Run: ``python studies/landing_replay.py``
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import eqopt
import eqopt.solvers.proximal as proximal
from eqopt.continuation.sweeps import sweep
from eqopt.discovery import flow, landing
from eqopt.discovery.distance import duplicate_distance, state_distance

OUT = Path(__file__).resolve().parent / "output"
REPS = 3
#: variants of flow's settings (name -> {setting: value}); "base" is the module's values
VARIANTS = {"base": {}, "TARGET_MOVE=3": {"TARGET_MOVE": 3.0},
            "TARGET_MOVE=4,MAX_MOVE=12": {"TARGET_MOVE": 4.0, "MAX_MOVE": 12.0},
            "STEP_MAX_ITER=20": {"STEP_MAX_ITER": 20}, "NEWTON_COOLDOWN=1": {"NEWTON_COOLDOWN": 1},
            "NEWTON_COOLDOWN=0": {"NEWTON_COOLDOWN": 0}}


def record(scene) -> list:
    calls, real = [], landing.land

    def rec(sc, lost, solver_state, **kw):
        calls.append((sc, lost, solver_state, kw))
        return real(sc, lost, solver_state, **kw)
    landing.land = rec
    try:
        sweep(scene, "h", np.linspace(0.0, 2.0, 51), progress=False, directions="up-down", land=True)
    finally:
        landing.land = real
    return calls


def replay(calls: list, settings: dict) -> dict:
    saved = {k: getattr(flow, k) for k in settings}
    builds, real_build = [0], proximal._build

    def counting(*a):
        builds[0] += 1
        return real_build(*a)
    proximal._build = counting
    proximal._CACHE.clear()   # every replay compiles its own (counted)
    for k, v in settings.items():
        setattr(flow, k, v)
    try:
        rows = []
        for sc, lost, solver_state, kw in calls:
            c, b = time.process_time(), builds[0]
            la = landing.land(sc, lost, solver_state, **kw)
            rows.append({"value": la.value, "cpu": time.process_time() - c, "compiled": builds[0] - b,
                         "why": la.why, "nodes": la.state.nodes})
    finally:
        proximal._build = real_build
        for k, v in saved.items():
            setattr(flow, k, v)
    return {"cpu": sum(r["cpu"] for r in rows), "landings": rows}


def main() -> dict:
    tent = eqopt.builtin_scene("tent")
    eqopt.solve(tent)   # warm-up, untimed
    calls = record(tent)
    runs = {name: [] for name in VARIANTS}
    for _ in range(REPS):
        for name, settings in VARIANTS.items():
            runs[name].append(replay(calls, settings))
    ref = runs["base"][0]["landings"]
    out = {"duplicate_distance": duplicate_distance(tent), "variants": {}}
    for name, reps in runs.items():
        first = reps[0]["landings"]
        out["variants"][name] = {
            "cpu_best": min(r["cpu"] for r in reps), "cpu_all": [r["cpu"] for r in reps],
            "landings": [{"value": r["value"], "cpu": r["cpu"], "compiled": r["compiled"], "why": r["why"],
                          "distance_to_base": state_distance(tent, r["nodes"], r0["nodes"])}
                         for r, r0 in zip(first, ref)]}
    OUT.mkdir(exist_ok=True)
    (OUT / "landing_replay.json").write_text(json.dumps(out, indent=1, default=str))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 3))
    names = list(out["variants"])
    ax.bar(names, [out["variants"][n]["cpu_best"] for n in names])
    ax.set_ylabel(f"CPU of the 3 landings (s, best of {REPS})")
    ax.tick_params(axis="x", labelsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "landing_replay.png", dpi=100)
    return out


if __name__ == "__main__":
    o = main()
    for n, v in o["variants"].items():
        print(n, round(v["cpu_best"], 2), [(la["value"], round(la["cpu"], 2), la["compiled"],
                                             f"{la['distance_to_base']:.1g}") for la in v["landings"]])
