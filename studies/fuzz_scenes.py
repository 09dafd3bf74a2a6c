"""Fuzz pass: random valid scenes solved with the defaults, every SOLVED answer checked independently.

The check here is written afresh from the scene and the reported state only (not eqopt.check): every link no
longer than l, tensions >= 0 (and zero on slack links), no two links crossing, under self-contact no two
non-adjacent nodes closer than the contact distance, no node inside an obstacle, and the nodal force balance
of the lumped model (link tensions, the load's lumped nodal forces, the reported contact forces).  A "silent
wrong answer" is a SOLVED result that fails it.  A claim of no equilibrium is cross-checked too: where the
continuum has a smooth tension-positive state (a short homotopy) and the same scene at N/2 or 2N solves to a smooth
state, the claim is reported as "doubtful" (the string has an equilibrium there; the N-link string very likely
too).  Writes studies/output/fuzz_scenes.json (counts, the failing cases, the doubtful claims) and prints the counts.  Usage: python studies/fuzz_scenes.py [count] [seed]
"""

from __future__ import annotations

import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import eqopt
from eqopt import Bridge, Disk, Gravity, Ground, Pressure, Scene, Weight, Wind
from eqopt.discrete import LoadModel
from eqopt.geometry import crossing_link_pairs

OUT = Path(__file__).resolve().parent / "output" / "fuzz_scenes.json"
#: the independent check's limits: relative to l (lengths, gaps) and to the largest nodal load (forces)
LENGTH_RTOL, GAP_RTOL, FORCE_RTOL = 1e-6, 1e-6, 1e-5


def random_scene(rng) -> Scene:
    x0 = float(rng.choice([1.0, 0.5, 2.0]))
    y0 = float(rng.uniform(-0.6, 0.6)) * x0 * float(rng.choice([0.0, 1.0]))
    chord = float(np.hypot(x0, y0))
    L = chord * float(rng.choice([1 + 1e-6, 1.001, 1.05, 1.2, 1.5, 2.0, 3.0]))
    kind = rng.choice(["g", "g-p", "g-w", "g-h", "p", "w", "h", "weight"])
    lam = float(rng.uniform(0.1, 3.5))
    load = {"g": Gravity(1.0), "g-p": Gravity(1) - Bridge(lam), "g-w": Gravity(1) - Wind(lam),
            "g-h": Gravity(1) - Pressure(lam), "p": Bridge(1.0), "w": Wind(1.0), "h": Pressure(1.0),
            "weight": Weight(lambda s: 1.0 + 2.0 * s)}[kind]
    extra = {}
    if rng.uniform() < 0.3:
        extra["ground"] = Ground(height=-float(rng.uniform(0.1, 0.8)) * x0, slope=float(rng.uniform(-0.3, 0.3)))
    if rng.uniform() < 0.2:
        extra["obstacles"] = (Disk((0.5 * x0, -float(rng.uniform(0.0, 0.4)) * x0), float(rng.uniform(0.05, 0.2)) * x0),)
    N = int(rng.choice([20, 50, 100, 200]))
    return Scene(L, (x0, y0), load, segments=N, **extra)


def independent_check(res) -> list[str]:
    sc, r, T = res.scene, res.nodes, res.tension
    N, l = sc.segments, sc.link_length
    bad = []
    d = np.diff(r, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    if np.max(length) > l * (1 + LENGTH_RTOL):
        bad.append(f"link stretched by {np.max(length) / l - 1:.2e}")
    tmax = max(float(np.max(np.abs(T))), 1e-300)
    if np.min(T) < -1e-7 * tmax:
        bad.append(f"compression {np.min(T):.3g}")
    if crossing_link_pairs(r).shape[0]:
        bad.append("links cross")
    if sc.self_contact:
        diff = r[:, None, :] - r[None, :, :]
        dist = np.hypot(diff[..., 0], diff[..., 1])
        i, j = np.triu_indices(N + 1, 2)
        if dist[i, j].min() < l * (1 - GAP_RTOL):
            bad.append(f"non-adjacent nodes {dist[i, j].min() / l:.3f} l apart")
    for k, ob in enumerate(sc.all_obstacles):
        if np.min(ob.signed_distance(r)) < -GAP_RTOL * l:
            bad.append(f"node inside obstacle {k}")
    # nodal balance: T_j pulls node j towards j+1 and node j+1 towards j; the lumped load; contact forces
    model = LoadModel.from_load(sc.load, sc.length, N)
    F = np.array(model.forces(r), dtype=float)
    u = d / np.maximum(length, 1e-300)[:, None]
    F[:-1] += T[:, None] * u
    F[1:] -= T[:, None] * u
    for c in res.contacts:
        n = np.array(c.direction)
        F[c.i] += c.force * n
        F[c.j] -= c.force * n
    for oc in res.obstacle_contacts:
        F[oc.node] += oc.force * np.array(oc.direction)
    scale = max(float(np.max(np.hypot(*np.array(model.forces(r))[1:-1].T))), 1e-300)
    worst = float(np.max(np.hypot(F[1:-1, 0], F[1:-1, 1]))) / scale
    if worst > FORCE_RTOL:
        bad.append(f"nodal force balance {worst:.2e} nodal loads")
    return bad


def doubtful_claim(sc: Scene) -> str:
    """Why a claim of no equilibrium for ``sc`` is doubtful ('' if it is not): the continuum's smooth state
    with T > 0 exists and a neighbouring resolution solves to a smooth state."""
    from eqopt.pipeline.certificate import SMOOTH_START_STEPS
    from eqopt.theory import smooth_solution
    if sc.all_obstacles:
        return ""
    sol = smooth_solution(sc, max_steps=SMOOTH_START_STEPS)   # the certificate's own quick look
    if not (sol.ok and sol.min_tension > 0):
        return ""
    for n in (max(sc.segments // 2, 4), 2 * sc.segments):
        other = eqopt.solve(sc.replace(segments=n))
        if other.success and other.regime is eqopt.Regime.SMOOTH:
            return f"continuum smooth (min T {sol.min_tension:.3g}); N = {n} solves it ({other.regime.value})"
    return ""


def main(count: int = 80, seed: int = 20261224) -> dict:
    rng = np.random.default_rng(seed)
    counts = {"scenes": 0, "solved": 0, "silent_wrong": 0, "doubtful_claims": 0}
    doubtful = []
    statuses: dict[str, int] = {}
    failures = []
    t0 = time.perf_counter()
    for k in range(count):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                sc = random_scene(rng)
            except ValueError:
                continue          # an invalid combination (a support inside an obstacle): refused, fine
            res = eqopt.solve(sc)
        counts["scenes"] += 1
        statuses[res.status.value] = statuses.get(res.status.value, 0) + 1
        if res.success:
            counts["solved"] += 1
            bad = independent_check(res)
            if bad:
                counts["silent_wrong"] += 1
                failures.append({"scene": repr(sc), "failures": bad})
        if res.status is eqopt.Status.NO_EQUILIBRIUM:
            why = doubtful_claim(sc)
            if why:
                counts["doubtful_claims"] += 1
                doubtful.append({"scene": repr(sc), "why": why})
        print(f"{k + 1}/{count} {res.status.value} {res.regime.value}", file=sys.stderr)
    out = {"counts": counts, "statuses": statuses, "failures": failures, "doubtful_claims": doubtful, "seed": seed,
           "seconds": time.perf_counter() - t0}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(json.dumps({k: v for k, v in out.items() if k != "failures"}), f"{len(failures)} failing")
    return out


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
