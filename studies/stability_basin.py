"""Issue 20: is a stability claim the beads do not confirm wrong, or is the dynamic test?  (N = 30 by default)

The coverage study's state check perturbs each discovered state by 1e-3 x0 (random, node by node) and runs the
beads to t = 60.  For the claims it did not confirm (tent g - h at h/g = 1.2: the state with both ends curled,
lambda_min 3.4e-4; g - w at w/g = 1.5: the states claimed stable by the damped linearisation that the beads left),
this study asks what the beads do from smaller and differently shaped perturbations, how that compares with the
linear time scales, and how the bead model's own linearisation depends on its springs and contact:

1. the bead model's linearisation (eqopt.dynamics.linear.bead_linearisation: its own forces, at its own equilibrium
   near the state) at EA = 1e3, 1e4 and repulsion 0.01, 0.1: max Re s against the rigid-link, hard-contact
   linearisation's (the damped claim's growth rate);
2. a perturbation sweep from the bead equilibrium: amplitudes 1e-5 .. 1e-2 x0 (largest bead move), directions
   node-random (the state check's kind: stretches the springs), tangent-random (in the tangent space of the rigid
   model's active constraints: first-order inextensible and contact-keeping) and the rigid model's softest mode
   (both signs); for each: whether the beads stay (their rest within COVERAGE_TOL of the state), the time they
   left (first t with a bead more than LEAVE x0 from the bead equilibrium) and the spring energy the start holds
   above the bead equilibrium (q x0^2; the states' energy gaps are ~0.03);
3. for the tent state: the same state at N = 60, 120 and 240 (discover, seed 1: the stable symmetric state with a
   curl at each support), its lambda_min and nu_min = lambda_min * stiffness_to_nu (the N-convergent measure).

Writes studies/output/stability_basin.json.  Run:
    OPENBLAS_NUM_THREADS=1 nice python studies/stability_basin.py [--segments N] [--quick]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from discover_coverage import N, base  # noqa: E402

from eqopt.continuation.hopf import linearise  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import Stable, discover  # noqa: E402
from eqopt.discovery.distance import state_distance  # noqa: E402
from eqopt.discovery.polish import COVERAGE_TOL  # noqa: E402
from eqopt.discovery.shifts import contact_blocks  # noqa: E402
from eqopt.dynamics import DynamicsOptions, simulate  # noqa: E402
from eqopt.dynamics.linear import bead_linearisation, stiffness_to_nu  # noqa: E402
from eqopt.dynamics.model import BeadState  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
QUICK = "--quick" in sys.argv
#: a bead farther than this (x0) from the bead equilibrium has left it (the coverage study's distance)
LEAVE = COVERAGE_TOL
AMPLITUDES = (1e-5, 1e-4, 1e-3, 3e-3, 1e-2)
RUN_TIME = 60.0   # the state check's
MODELS = {"default (EA 1e3, repulsion 0.01)": DynamicsOptions(),
          "stiff springs (EA 1e4)": DynamicsOptions(axial_stiffness=1e4),
          "stiff contact (repulsion 0.1)": DynamicsOptions(repulsion=0.1)}


def curled_both_ends(found):
    """The stable symmetric state with a contact block at each support and no other (the tent's both-ends curl)."""
    M = found.scene.segments
    for s in found.states:
        blocks = contact_blocks(s.contacts) if s.contacts else []
        if (s.stable is Stable.STABLE and len(blocks) == 2 and blocks[0][0] == 0 and blocks[1][1] == M):
            return s
    return None


def spring_energy(sc, opt, X):
    st = BeadState(sc, opt, X)
    r = np.hypot(*np.diff(st.X, axis=0).T)
    return float(np.sum(0.5 * st._2k * (r - st.l) ** 2))


def directions(res, n_random):
    lin = linearise(res)
    M = res.scene.segments
    out = {}
    for seed in range(1, n_random + 1):
        r = np.random.default_rng(seed).normal(size=(M - 1, 2))
        out[f"node-random {seed}"] = r / np.abs(r).max()
        t = (lin.basis @ np.random.default_rng(100 + seed).normal(size=lin.basis.shape[1])).reshape(-1, 2)
        out[f"tangent-random {seed}"] = t / np.abs(t).max()
    ev, vec = np.linalg.eig(lin.stiffness / lin.mass)
    soft = (lin.basis @ vec[:, int(np.argmin(ev.real))].real).reshape(-1, 2)
    out["softest mode +"] = soft / np.abs(soft).max()
    out["softest mode -"] = -out["softest mode +"]
    return out


def sweep(sc, s, opt, amps, n_random):
    lin, Xb = bead_linearisation(sc, s.nodes, opt)
    e0 = spring_energy(sc, opt, Xb)
    rows = []
    for amp in amps:
        for name, d in directions(s.result, n_random).items():
            X0 = Xb.copy()
            X0[1:-1] += amp * sc.x0 * d
            left = [None]

            def mon(st, left=left):
                if left[0] is None and state_distance(sc, st.X * st.x0, Xb) > LEAVE * sc.x0:
                    left[0] = st.t
            t0 = time.perf_counter()
            try:
                run = simulate(sc, initial=X0, options=opt, max_time=RUN_TIME, record=False, monitor=mon)
                stays = bool(run.settled and state_distance(sc, run.nodes, Xb) < LEAVE * sc.x0)
                row = {"settled": bool(run.settled), "stays": stays, "left_at": left[0], "t_end": run.time,
                       "end_distance": state_distance(sc, run.nodes, s.nodes)}
            except (FloatingPointError, ValueError) as exc:
                row = {"settled": False, "stays": False, "note": str(exc)}
            rows.append({"amplitude": amp, "direction": name, "spring_energy": spring_energy(sc, opt, X0) - e0,
                         **row, "seconds": time.perf_counter() - t0})
            print(f"    {amp:.0e} {name:16s} {'STAYS' if row['stays'] else 'leaves'} (left at {row.get('left_at')}, "
                  f"spring energy {rows[-1]['spring_energy']:.2e})", flush=True)
    return {"bead_growth_rate": lin.growth_rate(), "bead_nu_min": float(lin.nu[0].real),
            "bead_equilibrium_distance": state_distance(sc, Xb, s.nodes), "runs": rows}


def model_table(sc, s):
    out = []
    for ea in (1e3, 1e4):
        for rep in (0.01, 0.1):
            opt = DynamicsOptions(axial_stiffness=ea, repulsion=rep)
            try:
                lin, Xb = bead_linearisation(sc, s.nodes, opt)
                out.append({"axial_stiffness": ea, "repulsion": rep, "growth_rate": lin.growth_rate(),
                            "nu_min": float(lin.nu[0].real), "distance": state_distance(sc, Xb, s.nodes)})
            except RuntimeError as exc:   # Newton's force floor at stiff settings (residual ~1e-8)
                out.append({"axial_stiffness": ea, "repulsion": rep, "note": str(exc)})
            print(f"  {out[-1]}", flush=True)
    return out


def target_row(sc, s):
    lin = linearise(s.result)
    nu = lin.nu
    soft = nu[0]
    return {"state": s.index, "label": s.label(), "stable": s.stable.value, "stable_undamped": s.stable_undamped.value,
            "smallest_eigenvalue": s.smallest_eigenvalue, "growth_rate": s.growth_rate,
            "nu_min": [float(soft.real), float(soft.imag)],
            # the soft mode's time scales: its damped decay time 1 / |Re s| and its undamped period 2 pi / sqrt(nu)
            "decay_time": None if not s.growth_rate else 1.0 / abs(s.growth_rate),
            "soft_period": float(2 * np.pi / np.sqrt(soft.real)) if soft.real > 0 else None}


def n_convergence():
    """lambda_min of the both-ends curl at N = 30 .. 240, and nu_min = lambda_min * stiffness_to_nu (of K / m: the
    reduced stiffness carries a factor l - nodal loads and masses are per link - so a converged mode's lambda
    falls as 1/N and its nu converges; beside it the same numbers of the lowest stable state, the double strand)."""
    rows = []
    for M in (30, 60, 120, 240):
        sc = scene_at(base("h").replace(segments=M), "h", 1.2)
        t0 = time.perf_counter()
        found = discover(sc, verify=False, seed=1)
        s = curled_both_ends(found)
        k = stiffness_to_nu(sc)
        low = found.states[0]
        rows.append({"N": M, "found": s is not None, "discover_seconds": time.perf_counter() - t0,
                     "lowest_state": low.label(), "lowest_smallest_eigenvalue": low.smallest_eigenvalue,
                     "lowest_nu_min": low.smallest_eigenvalue * k,
                     **({} if s is None else {"state": s.index, "smallest_eigenvalue": s.smallest_eigenvalue,
                                              "nu_min": s.smallest_eigenvalue * k,
                                              "energy": s.energy, "contacts": [list(p) for p in s.contacts],
                                              "sag": s.result.sag, "rise": s.result.rise})})
        print(f"  N = {M}: {rows[-1]}", flush=True)
    return rows


def main():
    out = {"N": N, "leave": LEAVE, "run_time": RUN_TIME, "targets": []}
    amps = (1e-4, 1e-3, 1e-2) if QUICK else AMPLITUDES
    for kind, ratio in (("h", 1.2), ("w", 1.5)):
        sc = scene_at(base(kind), kind, ratio)
        found = discover(sc, verify=False, seed=1)
        if kind == "h":
            chosen = [curled_both_ends(found)]
        else:   # the states the damped claim calls stable and the undamped one unstable
            chosen = [s for s in found.states if s.stable is Stable.STABLE and s.stable_undamped is Stable.UNSTABLE]
        for s in chosen:
            print(f"g-{kind} {ratio} state {s.index}: {s.label()}", flush=True)
            row = {"scene": f"g-{kind} {ratio}", **target_row(sc, s), "models": model_table(sc, s) if kind == "h" else None,
                   "sweeps": {}}
            for name, opt in MODELS.items():
                if kind == "w" and name != next(iter(MODELS)):
                    continue   # the wind states: the default beads only
                heavy = name != next(iter(MODELS))
                a = (1e-3, 1e-2) if heavy else (amps if kind == "h" else (1e-4, 1e-3, 1e-2))
                print(f"  {name}", flush=True)
                row["sweeps"][name] = sweep(sc, s, opt, a, 1 if (heavy or kind == "w") else 3)
            out["targets"].append(row)
            (OUT / "stability_basin.json").write_text(json.dumps(out, indent=1, default=float))
    out["n_convergence"] = n_convergence()
    (OUT / "stability_basin.json").write_text(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
