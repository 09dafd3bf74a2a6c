"""Coverage of eqopt.discover (issue 20, acceptance): bead runs from random perturbations end on discovered states.

For each scene (g - h and g - w at several load ratios, L/x0 = 1.5, N = 40 by default):

1. ``discover`` (verify off: the check here is the dynamics);
2. ``RUNS`` bead runs (the paper's model, default options) from the discovered states, round-robin, each
   perturbed by a smooth random displacement of 0.05 - 0.2 x0 (eqopt.discovery.starts.perturbed_clear); a settled
   run's end state is compared with the discovered set: the distance (largest node distance / x0, mirror images
   included) to the nearest discovered state must be below 2e-2 x0 (the beads' stretch bias T/EA and their
   contact softness are ~1e-3 x0 here: measured distances are reported);
3. every discovered state: its stability claim against the sign of its smallest reduced-Hessian eigenvalue, and
   against a perturbed dynamic run (1e-3 x0 random): a stable state must be where the beads settle (within
   2e-2 x0), an unstable one may be left.  Runs that do not settle are reported with their motion character.

Writes studies/output/discover_coverage.json and .png (the distances).  Run:
    OPENBLAS_NUM_THREADS=1 python studies/discover_coverage.py [--quick]   (quick: 2 scenes, 6 runs each)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import Stable, discover  # noqa: E402
from eqopt.discovery.starts import perturbed_clear as perturbed  # noqa: E402
from eqopt.dynamics import simulate  # noqa: E402
from eqopt.dynamics.protocol import motion_character  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
QUICK = "--quick" in sys.argv
N = 40
TOL = 2e-2
SCENES = [("h", 0.5), ("h", 1.2), ("h", 1.6), ("w", 0.5), ("w", 1.5), ("w", 3.0)]
RUNS = 18
if QUICK:
    SCENES, RUNS = [("h", 1.2), ("w", 0.5)], 6


def base(kind):
    if kind == "h":
        return eqopt.builtin_scene("tent").replace(segments=N)
    return eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=N, self_contact=True, name="g-w")


def main():
    rng = np.random.default_rng(20261224)
    rows, states_rows, scenes_done = [], [], []
    t_all = time.perf_counter()
    for kind, ratio in SCENES:
        sc = scene_at(base(kind), kind, ratio)
        t0 = time.perf_counter()
        found = discover(sc, verify=False, seed=1)
        t_disc = time.perf_counter() - t0
        print(f"g-{kind} {ratio}: {len(found.states)} states in {t_disc:.1f} s, exhausted {found.exhausted}", flush=True)
        for s in found.states:
            # the stability claim against a perturbed dynamic run from the state itself
            start = s.nodes + 1e-3 * sc.x0 * rng.normal(size=s.nodes.shape) * np.r_[0, np.ones(N - 1), 0][:, None]
            run = simulate(sc, initial=start, max_time=60, record=False)
            d_self = found.nearest(run.nodes)[1] if run.settled else None
            stays = run.settled and float(np.max(np.hypot(*(run.nodes - s.nodes).T))) / sc.x0 < TOL
            states_rows.append({"scene": f"g-{kind} {ratio}", "state": s.index, "label": s.label(),
                                "stable": s.stable.value, "smallest_eigenvalue": s.smallest_eigenvalue,
                                "eigenvalue_agrees": (s.smallest_eigenvalue > 0) == (s.stable is Stable.STABLE),
                                "beads_settled": run.settled, "beads_stay": bool(stays),
                                "dynamics_agrees": bool(stays) if s.stable is Stable.STABLE else True,
                                "beads_end_nearest": d_self})
        if not found.states:
            rows.append({"scene": f"g-{kind} {ratio}", "run": None, "note": "no state discovered: " + found.reason})
            continue
        for k in range(RUNS):
            s = found.states[k % len(found.states)]
            amp = 0.05 + 0.15 * rng.random()
            run = simulate(sc, initial=perturbed(sc, s.nodes, rng, amp), max_time=80, record=False)
            row = {"scene": f"g-{kind} {ratio}", "run": k, "from": s.index, "amplitude": amp,
                   "settled": run.settled, "max_strain": run.max_strain}
            if run.settled:
                near, d = found.nearest(run.nodes)
                row.update(nearest=near.index, distance=d, within=d < TOL)
            else:
                row.update(character=motion_character(run.history_time, run.kinetic_energy,
                                                      run.depth_history)["kind"])
            rows.append(row)
        done = [r for r in rows if r.get("scene") == f"g-{kind} {ratio}" and r.get("settled")]
        print(f"  {len(done)} settled, worst distance {max((r['distance'] for r in done), default=float('nan')):.3g}",
              flush=True)
        scenes_done.append({"scene": f"g-{kind} {ratio}", "discover_seconds": t_disc, "states": len(found.states),
                            "exhausted": found.exhausted})
        _write(rows, states_rows, scenes_done, partial=True)
    _write(rows, states_rows, scenes_done, partial=False, t_all=t_all)


def _write(rows, states_rows, scenes_done, *, partial, t_all=None):
    settled = [r for r in rows if r.get("settled")]
    summary = {"runs": sum(1 for r in rows if r.get("run") is not None), "settled": len(settled),
               "within": sum(1 for r in settled if r["within"]),
               "max_distance": max((r["distance"] for r in settled), default=None),
               "median_distance": float(np.median([r["distance"] for r in settled])) if settled else None,
               "states": len(states_rows),
               "stability_agrees": sum(1 for r in states_rows if r["eigenvalue_agrees"] and r["dynamics_agrees"]),
               "seconds": None if t_all is None else time.perf_counter() - t_all, "N": N, "tolerance": TOL,
               "quick": QUICK, "partial": partial, "scenes": scenes_done}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "discover_coverage.json").write_text(json.dumps({"summary": summary, "runs": rows,
                                                             "states": states_rows}, indent=1, default=float))
    if partial:
        return
    from eqopt.plot import _finish, new_figure
    fig = new_figure(6, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    d = np.array([r["distance"] for r in settled]) if settled else np.zeros(0)
    if d.size:
        ax.hist(np.log10(np.maximum(d, 1e-8)), bins=30)
    ax.axvline(np.log10(TOL), color="k", ls="--", label=f"tolerance {TOL:g} x0")
    ax.set_xlabel("log10(distance of a settled bead run to the nearest discovered state / x0)")
    ax.set_ylabel("runs")
    ax.legend(fontsize=7)
    ax.set_title(f"{summary['within']}/{summary['settled']} settled runs on a discovered state "
                 f"({summary['runs']} runs, N = {N})", fontsize=8)
    fig.subplots_adjust(bottom=0.16)
    _finish(fig, OUT / "discover_coverage.png")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
