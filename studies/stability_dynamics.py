"""Issue 20: why discover's "stable" contact states lose the beads (the coverage study's state check).

For the tent, g - h at h/g = 1.2 and 1.6 (N = 30 by default, L/x0 = 1.5; the two scenes where the coverage study's
dynamic check disagrees with the stability claims), ``discover`` (verify off, seed 1, as the coverage study) and,
for every stable state with self-contact: whether it is interlock-held (``DiscoveryResult.interlock_held``: a member
of a shift family, a stable neighbour one link along the strand), its
contact count and smallest reduced-stiffness eigenvalue, and what the beads do from it (the coverage study's state
check: 1e-3 x0 random perturbation, t <= 60): settled or not, the state their rest polishes to (index, energy, the
same family or not) and the distance they slid (x0).  Writes studies/output/stability_dynamics.json.  Run:
    OPENBLAS_NUM_THREADS=1 nice python studies/stability_dynamics.py [--segments N]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from discover_coverage import N, base, fold_x, state_run  # noqa: E402

from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import Stable, discover  # noqa: E402
from eqopt.discovery.distance import state_distance  # noqa: E402
from eqopt.discovery.polish import polish  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
#: the coverage study's scene index si of these scenes (its state-check seeds are 100 si + state index)
SCENES = [(1, "h", 1.2), (2, "h", 1.6)]


def bead_check(sc, found, s, seed):
    """The coverage study's state check, recording where the beads went."""
    run, jam = state_run(sc, s, seed)
    if run is None:
        return {"beads_settled": False, "note": jam}
    out = {"beads_settled": bool(run.settled), "rest_distance": state_distance(sc, run.nodes, s.nodes),
           "rest_fold_x": fold_x(run.nodes, sc.x0)}
    if run.settled:
        pol = polish(sc, run.nodes, [f.result for f in found.states])
        to = pol.known
        out.update(polished_to=to, polished_known_distance=pol.known_distance,
                   polished_to_energy=None if pol.equilibrium is None else pol.equilibrium.energy,
                   polished_stable=pol.stable.value,
                   slid=None if pol.equilibrium is None else state_distance(sc, pol.equilibrium.nodes, s.nodes),
                   stays=bool(to == s.index))
    return out


def main():
    rows, scenes = [], []
    for si, kind, ratio in SCENES:
        sc = scene_at(base(kind), kind, ratio)
        t0 = time.perf_counter()
        found = discover(sc, verify=False, seed=1)
        fams = found.shift_families
        held = found.interlock_held
        scenes.append({"scene": f"g-{kind} {ratio}", "states": len(found.states), "shift_families": [list(f) for f in fams],
                       "discover_seconds": time.perf_counter() - t0, "summary": found.summary()})
        print(found.summary(), flush=True)
        for s in found.states:
            if not s.contacts or s.stable is not Stable.STABLE:
                continue
            fam = next((f for f in fams if s.index in f), None)
            row = {"scene": f"g-{kind} {ratio}", "state": s.index, "label": s.label(), "source": s.source.value,
                   "contacts": len(s.contacts), "smallest_eigenvalue": s.smallest_eigenvalue, "energy": s.energy,
                   "fold_x": fold_x(s.nodes, sc.x0), "family": None if fam is None else list(fam),
                   "interlock_held": s.index in held,
                   **bead_check(sc, found, s, 100 * si + s.index)}
            to = row.get("polished_to")
            row["to_same_family"] = bool(fam is not None and to in fam)
            rows.append(row)
            print({k: v for k, v in row.items() if k != "label"}, flush=True)
        (OUT / "stability_dynamics.json").write_text(json.dumps({"scenes": scenes, "states": rows}, indent=1,
                                                                default=float))
    split = coverage_split(rows)
    print(json.dumps(split, indent=1), flush=True)
    (OUT / "stability_dynamics.json").write_text(json.dumps({"scenes": scenes, "states": rows,
                                                            "coverage_split": split}, indent=1, default=float))


def coverage_split(rows):
    """The coverage study's recorded state check (studies/output/discover_coverage.json, N = 30) with each state's
    interlock membership from these searches (the same seed: the same states, energies compared), the agreement
    counted apart for interlock-held states and others, and the others' disagreements listed."""
    path = OUT / "discover_coverage.json"
    if N != 30 or not path.exists():
        return None
    states = json.loads(path.read_text())["states"]
    mine = {(r["scene"], r["state"]): r for r in rows}
    held, others, disagree = [], [], []
    for r in states:
        m = mine.get((r["scene"], r["state"]))
        if m is not None and abs(m["energy"] - r["energy"]) > 1e-9:
            raise RuntimeError(f"{r['scene']} state {r['state']}: not the coverage study's state")
        agrees = r["eigenvalue_agrees"] and r["dynamics_agrees"]
        (held if m is not None and m["interlock_held"] else others).append(agrees)
        if not agrees and not (m is not None and m["interlock_held"]):
            disagree.append({k: r[k] for k in ("scene", "state", "label", "stable", "smallest_eigenvalue",
                                                "eigenvalue_agrees", "dynamics_agrees", "beads_stay",
                                                "rest_polished_distance")})
    return {"interlock_held": f"{sum(held)} of {len(held)}", "others": f"{sum(others)} of {len(others)}",
            "others_disagreeing": disagree}


if __name__ == "__main__":
    main()
