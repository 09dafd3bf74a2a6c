"""Issue 20 acceptance: the stability claims of interlock-held states, against a hard-contact dynamic and as N grows.

The coverage study's bead check agrees with 2 of the 33 interlock-held states' claims (shift-family members:
docs/discover_coverage.md).  Two questions (tent, g - h, L/x0 = 1.5):

1. **flow** - in the model the claim is made for (rigid links, hard node contact): from each state discover
   returns at h/g = 1.2 and 1.6, N = 30 (discover verify off, seed 1: the states of studies/stability_dynamics.py
   and of the coverage study), perturbed by 1e-3 x0 node by node (each interior node a normal deviate; seed
   100 si + state, the coverage study's state check) and along the tangent space (its ``tangent_move``), the
   constrained gradient flow with hard contact (eqopt.discovery.flow.gradient_flow, no known state given: it runs
   until it settles, and its end is then polished by Newton).  A state is returned to when the shape the flow
   first settles at (before the polish: :class:`_Settles`) is within PROBE_DISTANCE of it and nearer it than any
   other discovered state; the polished end is recorded too.  A stable claim agrees when the flow returns,
   an unstable one when it does not.  The beads' outcome of the same check is read from
   studies/output/discover_coverage.json (matched by scene, state and energy).
2. **scaling** - the shift families at N = 30, 60, 120, 240 (discover, seed 1, h/g = 1.2 and 1.6): each member's
   smallest reduced-stiffness eigenvalue (discover's number, and as the frequency^2 nu of the bead linearisation,
   eqopt.dynamics.linear.stiffness_to_nu: the N-independent measure), the energy step between one-link neighbours
   and the barrier between them (eqopt.discovery.interlock.interlock_barrier: the path of restrained minimisers
   with hard contact; its climb out of each member and its largest tooth), and the energy along the family
   against the contact block's position on the string (arc length / x0): the family's continuum shape.  The
   member tracked through N is the one nearest (resampled shapes) to the N = 30 family's least energy.

The coverage study's agreement with the string's claim (DiscoveryResult.string_stable: a family member other than
the least energy is "sliding", agreeing with a bead run that leaves it) from the recorded state checks is
``coverage_string`` (discover re-run for the six scenes, seed 1, energies compared to 1e-9).
Writes studies/output/interlock_claims.json and .png (studies/interlock_plot.py redraws it).  Run (800 s wall on
the loaded machine, the searches cached in the temp dir after the first run):
    OPENBLAS_NUM_THREADS=1 nice python studies/interlock_claims.py [--quick]
(quick: N = 30 and 60 only)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pickle  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from eqopt.accuracy import resampled_nodes  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import Stable, discover  # noqa: E402
from eqopt.discovery.distance import state_distance  # noqa: E402
import eqopt.discovery.flow as flow_module  # noqa: E402
from eqopt.discovery.flow import gradient_flow  # noqa: E402
from eqopt.discovery.interlock import interlock_barrier, neighbours  # noqa: E402
from eqopt.discovery.result import contact_blocks, run_agrees  # noqa: E402
from eqopt.discovery.starts import PROBE_DISTANCE  # noqa: E402
from eqopt.dynamics.linear import stiffness_to_nu  # noqa: E402

QUICK = "--quick" in sys.argv
sys.argv = sys.argv[:1]   # discover_coverage reads its own flags from argv at import
sys.path.insert(0, str(Path(__file__).resolve().parent))
from discover_coverage import SCENES as COVERAGE_SCENES, base, tangent_move  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CACHE = Path(tempfile.gettempdir()) / "eqopt_interlock_claims"
#: the coverage study's scene index si of the tent scenes (its state-check seeds are 100 si + state index)
FLOW_SCENES = [(1, 1.2), (2, 1.6)]
SEGMENTS = (30, 60) if QUICK else (30, 60, 120, 240)
#: the barrier scan's hyperplanes at N (BARRIER_STEPS at N <= 60, then in proportion: the move between
#: neighbours is one link, the path's features a fraction of one)
def barrier_steps(N):
    return 24 * max(1, N // 60)


#: a state's continuum shape for tracking it through N: resampled at this many points
TRACK_POINTS = 241


def found_at(kind, ratio, N, seed=1):
    CACHE.mkdir(exist_ok=True)
    path = CACHE / f"{kind}{ratio}_N{N}_s{seed}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    sc = scene_at(base(kind).replace(segments=N), kind, ratio)
    t0 = time.perf_counter()
    found = discover(sc, verify=False, seed=seed)
    out = (found, time.perf_counter() - t0)
    path.write_bytes(pickle.dumps(out))
    return out


def perturbation(sc, s, seed, kind):
    """The coverage study's state-check start (discover_coverage.state_run): 1e-3 x0 node by node or tangent."""
    rng = np.random.default_rng(seed)
    N = sc.segments
    move = (rng.normal(size=s.nodes.shape) * np.r_[0, np.ones(N - 1), 0][:, None] if kind == "node"
            else tangent_move(s.result, rng))
    return s.nodes + 1e-3 * sc.x0 * move


class _Settles:
    """Records the shapes the flow settles at (the arguments of each call of its polish, flow._polish): the first
    is where the hard-contact dynamic itself comes to rest, before Newton and the back-ends polish it (which, from
    a fold with its tip link collapsed, measured here, can end far away: flow._polish starts Newton with every
    link taut and falls back to the NLP)."""

    def __init__(self):
        self.shapes = []

    def __enter__(self):
        self._orig = flow_module._polish

        def polish(scene, problem, x, tension, pairs, options):
            self.shapes.append(np.asarray(x) * problem.length_unit)
            return self._orig(scene, problem, x, tension, pairs, options)
        flow_module._polish = polish
        return self

    def __exit__(self, *exc):
        flow_module._polish = self._orig
        return False


def flow_check(found, s, seed, kind):
    """The hard-contact gradient flow from ``s`` perturbed: it returns when the shape it first settles at lies
    within PROBE_DISTANCE of ``s`` and nearer ``s`` than any other discovered state; the polished end (the flow's
    own verdict) is recorded beside it."""
    sc = found.scene
    t0 = time.perf_counter()
    with _Settles() as rec:
        fl = gradient_flow(sc, perturbation(sc, s, seed, kind))
    row = {"kind": kind, "stopped": fl.stopped, "steps": fl.steps, "flow_time": fl.time, "pushes": fl.pushes,
           "end_shape_distance": state_distance(sc, fl.nodes, s.nodes), "seconds": time.perf_counter() - t0}
    back = False
    if rec.shapes:
        near, d = found.nearest(rec.shapes[0])
        row.update(settled_state=near.index, settled_distance=d,
                   settled_distance_to_state=state_distance(sc, rec.shapes[0], s.nodes))
        back = near.index == s.index and d <= PROBE_DISTANCE
    if fl.state is not None:
        near, d = found.nearest(fl.state.nodes)
        row.update(polished_state=near.index, polished_distance=d, polished_energy=fl.state.energy)
    row["returns"] = bool(back)
    row["agrees"] = run_agrees(s.stable, back)
    return row


def beads_recorded():
    path = OUT / "discover_coverage.json"
    if not path.exists():
        return {}
    return {(r["scene"], r["state"]): r for r in json.loads(path.read_text())["states"]}


def part_flow():
    beads = beads_recorded()
    rows = []
    for si, ratio in FLOW_SCENES:
        found, _ = found_at("h", ratio, 30)
        tag = f"g-h {ratio}"
        for s in found.states:
            bead = beads.get((tag, s.index))
            if bead is not None and abs(bead["energy"] - s.energy) > 1e-9:
                raise RuntimeError(f"{tag} state {s.index}: not the coverage study's state")
            row = {"scene": tag, "state": s.index, "label": s.label(), "stable": s.stable.value,
                   "string_stable": found.string_stable(s.index).value, "energy": s.energy,
                   "smallest_eigenvalue": s.smallest_eigenvalue, "interlock_held": s.index in found.interlock_held,
                   "beads_stay": None if bead is None else bead["beads_stay"],
                   "beads_stay_tangent": None if bead is None else bead["beads_stay_tangent"],
                   "flow": [flow_check(found, s, 100 * si + s.index, kind) for kind in ("node", "tangent")]}
            rows.append(row)
            print(tag, s.index, row["stable"], row["interlock_held"],
                  [(f["kind"], f["returns"], f.get("settled_state"), f.get("settled_distance_to_state"),
                    f.get("polished_state"), f["stopped"]) for f in row["flow"]],
                  "beads", row["beads_stay"], row["beads_stay_tangent"], flush=True)
    def count(rr, kind):
        got = [next(f for f in r["flow"] if f["kind"] == kind)["agrees"] for r in rr]
        return f"{sum(bool(g) for g in got)} of {len(got)}"
    groups = {"interlock_held": [r for r in rows if r["interlock_held"]],
              "others": [r for r in rows if not r["interlock_held"]]}
    summary = {f"flow_agrees_{kind}": {g: count(rr, kind) for g, rr in groups.items()} for kind in ("node", "tangent")}
    for key, name in (("beads_stay", "node"), ("beads_stay_tangent", "tangent")):   # the recorded bead checks
        summary[f"beads_agree_{name}"] = {g: f"{sum(_bead_agrees(r, key) for r in rr)} of {len(rr)}"
                                          for g, rr in groups.items()}
    return rows, summary


def _bead_agrees(r, key):
    stay = r[key]
    return stay is True if r["stable"] == "stable" else stay is False if r["stable"] == "unstable" else False


def sampled_pairs(found, tracked, length):
    """At most MAX_PAIRS of the one-link neighbour pairs, evenly over the family by position, and every pair of
    the tracked member (the scans cost ~1 - 20 s a pair at N = 240 on the loaded machine)."""
    N = found.scene.segments
    pairs = sorted(neighbours(found.states), key=lambda p: sum(_position(found.states[k], N, length) for k in p))
    keep = {int(k) for k in np.unique(np.linspace(0, len(pairs) - 1, min(len(pairs), MAX_PAIRS)).round())}
    return [p for k, p in enumerate(pairs) if k in keep or tracked in p]


#: barrier scans per family and N (sampled_pairs)
MAX_PAIRS = 10


def _position(s, N, length):
    """The contact block's centre along the string (arc length / x0; the widest block)."""
    blocks = contact_blocks(s.contacts)
    a, b = max(blocks, key=lambda ab: ab[1] - ab[0])
    return 0.5 * (a + b) / N * length


def part_scaling():
    out = []
    for ratio in (1.2, 1.6):
        ref, per_n = None, []
        for N in SEGMENTS:
            found, secs = found_at("h", ratio, N)
            sc = found.scene
            nuf = stiffness_to_nu(sc)
            held = found.interlock_held
            members = [s for s in found.states if s.index in held]
            others = [s for s in found.states if s.index not in held and s.stable is Stable.STABLE]
            least = min(members, key=lambda s: s.energy)
            if ref is None:
                ref = resampled_nodes(least.nodes, TRACK_POINTS)
            tracked = min(members, key=lambda s: float(np.max(np.hypot(*(resampled_nodes(s.nodes, TRACK_POINTS)
                                                                          - ref).T))))
            t0 = time.perf_counter()
            barriers = []
            for i, j in sampled_pairs(found, tracked.index, sc.length_ratio):
                br = interlock_barrier(found.states[i].result, found.states[j].result, steps=barrier_steps(N))
                barriers.append({"pair": [i, j], **br.as_dict(), "step": abs(br.energy_a - br.energy_b),
                                 "position": 0.5 * (_position(found.states[i], N, sc.length_ratio)
                                                    + _position(found.states[j], N, sc.length_ratio)),
                                 "climb": br.escape_a if br.energy_a >= br.energy_b else br.escape_b})
            row = {"N": N, "discover_seconds": secs, "barrier_seconds": time.perf_counter() - t0,
                   "nu_factor": nuf, "families": [list(f) for f in found.shift_families],
                   "members": [{"state": s.index, "energy": s.energy, "smallest_eigenvalue": s.smallest_eigenvalue,
                                "nu_min": s.smallest_eigenvalue * nuf, "position": _position(s, N, sc.length_ratio),
                                "string_stable": found.string_stable(s.index).value} for s in members],
                   "others": [{"state": s.index, "label": s.label(), "energy": s.energy,
                               "nu_min": s.smallest_eigenvalue * nuf} for s in others],
                   "least": least.index, "tracked": tracked.index,
                   "tracked_distance": float(np.max(np.hypot(*(resampled_nodes(tracked.nodes, TRACK_POINTS)
                                                               - ref).T))),
                   "tracked_nu_min": tracked.smallest_eigenvalue * nuf,
                   "tracked_smallest_eigenvalue": tracked.smallest_eigenvalue, "barriers": barriers}
            row["stats"] = _stats(row)
            per_n.append(row)
            print(f"h/g {ratio} N {N}: {len(members)} members, {row['stats']}", flush=True)
        out.append({"ratio": ratio, "per_N": per_n, "orders": _orders(per_n)})
    return out


#: a barrier path counts as continuous (its largest energy a barrier, not a jump between basins) when no step
#: moves a node more than this many link lengths (measured: 0.1 - 0.4 at N = 30 - 120; at N = 240 some jump
#: 1.3 - 1.7, through a lower state between two pair patterns one link apart)
MAX_JUMP = 0.5


def _median(v):
    v = [x for x in v if x is not None and np.isfinite(x)]
    return float(np.median(v)) if v else None


def _stats(row):
    """Per N: the family's nu_min (median, min, max), discover's eigenvalue (median), and over the neighbour
    pairs whose path is continuous (largest jump below half a link) the medians of the energy step, the climb
    out of the member of higher energy, the largest tooth; each also times N (O(1/N) quantities stay put)."""
    N = row["N"]
    nu = [m["nu_min"] for m in row["members"]]
    lam = [m["smallest_eigenvalue"] for m in row["members"]]
    good = [b for b in row["barriers"] if b["ok"] and b["largest_jump_links"] < MAX_JUMP]
    climb = [b["climb"] for b in good]
    return {"members": len(row["members"]), "nu_min_median": _median(nu), "nu_min_min": float(min(nu)),
            "nu_min_max": float(max(nu)), "eigenvalue_median": _median(lam),
            "pairs": len(row["barriers"]), "continuous_pairs": len(good),
            "step_median": _median([b["step"] for b in good]), "climb_median": _median(climb),
            "tooth_median": _median([b["tooth"] for b in good]),
            "step_median_times_N": None if not good else _median([b["step"] for b in good]) * N,
            "climb_median_times_N": None if not good else _median(climb) * N,
            "tooth_median_times_N": None if not good else _median([b["tooth"] for b in good]) * N}


def _orders(per_n):
    """Observed orders p (quantity ~ N^p) between successive N of the medians and the tracked member's nu."""
    keys = ("nu_min_median", "eigenvalue_median", "step_median", "climb_median", "tooth_median")
    out = {k: [] for k in keys + ("tracked_nu_min",)}
    for a, b in zip(per_n, per_n[1:]):
        r = np.log(b["N"] / a["N"])
        for k in keys:
            x, y = a["stats"][k], b["stats"][k]
            out[k].append(None if not (x and y and x > 0 and y > 0) else float(np.log(y / x) / r))
        out["tracked_nu_min"].append(float(np.log(b["tracked_nu_min"] / a["tracked_nu_min"]) / r))
    return out


def coverage_string():
    """The coverage study's recorded state checks (N = 30) counted with the string's claim: a "sliding" state agrees
    with a bead run that leaves it, the others as before (the claim and the beads); discover re-run (seed 1)."""
    path = OUT / "discover_coverage.json"
    if not path.exists():
        return None
    states = json.loads(path.read_text())["states"]
    claims = {}
    for kind, ratio in COVERAGE_SCENES:
        found, _ = found_at(kind, ratio, 30)
        for s in found.states:
            claims[(f"g-{kind} {ratio}", s.index)] = (s.energy, found.string_stable(s.index), s.index in
                                                      found.interlock_held)
    rows = []
    for r in states:
        energy, string, held = claims[(r["scene"], r["state"])]
        if energy is None:
            # a live load: no energy to match the re-run's states by (discover has changed since the recorded
            # run: its g - w states differ), and no least-energy member - the string's claim of every recorded
            # family member is "sliding" (DiscoveryResult.string_stable)
            held = r["interlock_held"]
            string = Stable.SLIDING if held else Stable(r["stable"])
        elif abs(energy - r["energy"]) > 1e-9 or held != r["interlock_held"]:
            raise RuntimeError(f"{r['scene']} state {r['state']}: not the coverage study's state")
        for kind, stay in (("node", r["beads_stay"]), ("tangent", r["beads_stay_tangent"])):
            dyn = run_agrees(string, stay)   # the recorded check's rule for every other claim (its _agrees)
            rows.append({"scene": r["scene"], "state": r["state"], "kind": kind, "string_stable": string.value,
                         "interlock_held": held, "agrees": bool(r["eigenvalue_agrees"] and dyn)})
    out = {}
    for kind in ("node", "tangent"):
        rr = [r for r in rows if r["kind"] == kind]
        out[kind] = {g: f"{sum(r['agrees'] for r in sel)} of {len(sel)}" for g, sel in
                     (("all", rr), ("interlock_held", [r for r in rr if r["interlock_held"]]),
                      ("others", [r for r in rr if not r["interlock_held"]]))}
        out[kind]["interlock_held_disagreeing"] = [(r["scene"], r["state"], r["string_stable"]) for r in rr
                                                   if r["interlock_held"] and not r["agrees"]]
    return out


def main():
    t0 = time.perf_counter()
    flow_rows, flow_summary = part_flow()
    print(json.dumps(flow_summary, indent=1), flush=True)
    cov = coverage_string()
    print(json.dumps(cov, indent=1), flush=True)
    scaling = part_scaling()
    res = {"flow_summary": flow_summary, "coverage_string": cov,
           "scaling_orders": {f"h/g {s['ratio']}": s["orders"] for s in scaling},
           "scaling_stats": {f"h/g {s['ratio']}": [{"N": r["N"], **r["stats"], "tracked_nu_min": r["tracked_nu_min"],
                                                  "tracked_distance": r["tracked_distance"]} for r in s["per_N"]]
                             for s in scaling},
           "flow": flow_rows, "scaling": scaling, "seconds": time.perf_counter() - t0, "quick": QUICK}
    name = "interlock_claims_quick" if QUICK else "interlock_claims"
    (OUT / f"{name}.json").write_text(json.dumps(res, indent=1, default=float))
    print(json.dumps({k: res[k] for k in ("scaling_orders", "scaling_stats")}, indent=1, default=float))
    from interlock_plot import plot
    plot(res, OUT / f"{name}.png")


if __name__ == "__main__":
    main()
