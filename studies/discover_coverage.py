"""Coverage of eqopt.discover (issue 20, acceptance): bead runs from random perturbations end on discovered states.

For each scene (g - h and g - w at several load ratios, L/x0 = 1.5, N = 30 by default):

1. ``discover`` (verify off: the check here is the dynamics);
2. ``RUNS`` (21) bead runs (the paper's model, default options, t <= 80) from the discovered states,
   round-robin, each perturbed by a smooth random displacement of 0.05 - 0.2 x0
   (eqopt.discovery.starts.perturbed_clear); jammed or diverged runs are cut and reported as not settled;
3. each settled run's rest polished to the static state nearest it (eqopt.discovery.polish: Newton on the
   active set the rest holds, then the equations back-end, then the NLP, warm from the rest) and classified
   (eqopt.discovery.polish.Coverage): on a discovered state (polished state within 2e-2 x0 of one) / a static
   state discover missed (its stability, energy, contact pairs, the nearest discovered state) / no static state
   within reach (the rest's contact pairs and the failed back-end's force residual) / not settled (the motion
   character).  The raw distance rest -> nearest discovered state and rest -> polished state are both kept;
4. every discovered state: its stability claim against the sign of its smallest reduced-Hessian eigenvalue (under a
   live load: of the damped linearisation's growth rate, the claim's number), against a perturbed dynamic run
   (1e-3 x0 random: a stable state must keep the beads, an unstable one must not) and against the bead model's own
   linearisation; the same for the undamped claim (discover's before issue 20 item 4), counted apart.

Every discover result and every run is cached (studies/output/discover_coverage_cache/, ``--fresh`` clears it);
progress is printed per run.  Writes studies/output/discover_coverage.json and .png.  Run:
    OPENBLAS_NUM_THREADS=1 nice python studies/discover_coverage.py [--quick] [--fresh] [--segments N]
(quick: 2 scenes, 6 runs; N = 30 by default, another N writes discover_coverage_N<N>.json)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pickle  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation.hopf import linearise  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import Stable, discover  # noqa: E402
from eqopt.discovery.distance import duplicate_distance, scene_is_mirror_symmetric, state_distance  # noqa: E402
from eqopt.discovery.result import run_agrees  # noqa: E402
from eqopt.discovery.polish import (COVERAGE_TOL, Coverage, classify_rest, coverage_of, polish,  # noqa: E402
                                   static_imbalance)
from eqopt.discovery.starts import contact_pairs_of  # noqa: E402
from eqopt.discovery.starts import perturbed_clear as perturbed  # noqa: E402
from eqopt.dynamics import simulate  # noqa: E402
from eqopt.dynamics.linear import bead_linearisation  # noqa: E402
from eqopt.dynamics.protocol import motion_character  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CACHE = OUT / "discover_coverage_cache"
QUICK = "--quick" in sys.argv
N = int(sys.argv[sys.argv.index("--segments") + 1]) if "--segments" in sys.argv else 30
#: the discover version the cache keys carry (3: with the SHIFT source, eqopt.discovery.shifts; 4: its Newton with the
#: slack links carried and the pairs within reach; the runs start
#: from the states a search returns, so they are keyed by it too; 5: the state check records interlock_held; 6: a
#: live load's claim is the damped linearisation's, the state check records both claims and the bead linearisation)
VERSION = 6
#: a rest that no back-end turns into a static state and whose balance as it stands needs a link force below
#: minus this fraction of the largest tension is a bead-only rest held by link compression (a spring that
#: pushes; docs/discover_coverage.md: -0.04 to -0.06 measured, the balance fit is exact to 1e-14)
COMPRESSION = 1e-3
TOL = COVERAGE_TOL
SCENES = [("h", 0.5), ("h", 1.2), ("h", 1.6), ("w", 0.5), ("w", 1.5), ("w", 3.0)]
RUNS = 21
#: discover's seeds, tried in turn when a search raises (recorded in the output)
DISCOVER_SEEDS = (1, 2)
#: bead time of a run (units sqrt(rho x0 / g)): measured tent N = 30 - 50 runs settle at t = 15 - 60
RUN_TIME = 80.0
#: a run is cut after this many bead steps (a free run to t = 80 takes ~20 000 - 120 000 at N = 30) ...
STEP_CAP = 300_000
#: ... or when, after JAM_STEPS steps, bead time advances slower than JAM_FRACTION of the stable step: beads
#: pressed into each other's repulsion core shrink the step to ~1e-6 (eqopt.discovery.starts' jam rule)
JAM_STEPS, JAM_FRACTION = 2000, 0.05
#: a scene's seeds (state checks 100 si + state, runs 1000 si + run, amplitudes 20261224 + si) come from its place in
#: the full list, so that --quick draws the same as the full study (the cache is keyed by scene, state and run)
SEED_INDEX = {sc: si for si, sc in enumerate(SCENES)}
if QUICK:
    SCENES, RUNS = [("h", 1.2), ("w", 0.5)], 6
NAME = ("discover_coverage_quick" if QUICK else "discover_coverage") + ("" if N == 30 else f"_N{N}")


def base(kind):
    if kind == "h":
        return eqopt.builtin_scene("tent").replace(segments=N)
    return eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=N, self_contact=True, name="g-w")


def cached(key, fn):
    path = CACHE / f"{key}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    out = fn()
    path.write_bytes(pickle.dumps(out))
    return out


def fold_x(nodes, x0):
    """Where the lowest node sits along the chord (x / x0): a double strand's position."""
    return float(nodes[int(np.argmin(nodes[:, 1])), 0] / x0)


def describe_rest(sc, nodes):
    """A bead rest's contact: the non-adjacent pairs within reach and their distances (link lengths)."""
    P = contact_pairs_of(sc, nodes)
    d = [float(np.hypot(*(nodes[i] - nodes[j]))) / sc.link_length for i, j in P]
    return {"pairs": P.tolist(), "pair_distance_over_l": d, "fold_x": fold_x(nodes, sc.x0),
            "max_strain": float(np.max(np.hypot(*np.diff(nodes, axis=0).T)) / sc.link_length - 1.0)}


class Jammed(Exception):
    pass


def guard(st):
    if st.steps > STEP_CAP:
        raise Jammed(f"step cap: t = {st.t:.3g} after {st.steps} steps")
    if st.steps >= JAM_STEPS and st.t < JAM_FRACTION * st.steps * st.dt_stable:
        raise Jammed(f"jammed: t = {st.t:.3g} after {st.steps} steps")


def _balance(sc, nodes):
    b = static_imbalance(sc, nodes)
    return {"rest_imbalance_string": b.string, "rest_imbalance_springs": b.springs,
            "rest_min_tension": b.min_tension}


def one_run(sc, found, s, amp, seed):
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    row = {"from": s.index, "from_label": s.label(), "amplitude": amp}
    try:
        run = simulate(sc, initial=perturbed(sc, s.nodes, rng, amp), max_time=RUN_TIME, record=False,
                       monitor=guard)
    except (Jammed, FloatingPointError, ValueError) as exc:   # jammed, or the bead integrator diverged (NaN
        # or overflowing positions: numpy raises FloatingPointError, the k-d tree of the repulsion ValueError)
        row.update(settled=False, character=str(exc), coverage=Coverage.NOT_SETTLED.value,
                   seconds=time.perf_counter() - t0)
        return row
    row.update(settled=bool(run.settled), settle_time=run.settle_time, max_strain=run.max_strain)
    pol = None
    if run.settled:
        near, d = found.nearest(run.nodes)
        row.update(nearest=near.index, distance=d, **_balance(sc, run.nodes),
                   rest=describe_rest(sc, run.nodes), rest_nodes=run.nodes.tolist())
        pol = polish(sc, run.nodes, [f.result for f in found.states])
        row.update(route=pol.route.value, rest_to_static=pol.rest_to_static, polished_distance=pol.known_distance,
                   polished_known=pol.known, polished_stable=pol.stable.value, residual_force=pol.residual_force,
                   message=pol.message)
        if pol.equilibrium is not None:
            e = pol.equilibrium
            ev = e.stability.eigenvalues if e.stability is not None else np.zeros(0)
            row.update(polished_energy=e.energy, polished_contacts=[[c.i, c.j] for c in e.contacts],
                       polished_smallest_eigenvalue=float(np.min(np.real(ev))) if np.size(ev) else None,
                       polished_fold_x=fold_x(e.nodes, sc.x0), polished_nodes=e.nodes.tolist())
    else:
        row.update(rest_growth=run.rest_growth,
                   character=motion_character(run.history_time, run.kinetic_energy, run.depth_history)["kind"])
    row["coverage"] = classify_rest(run.settled, pol).value
    row["seconds"] = time.perf_counter() - t0
    return row


def tangent_move(res, rng):
    """A random move in the tangent space of ``res``'s active constraints (eqopt.stability's basis Z: taut links,
    contacts with force), largest node move 1: inextensible and contact-keeping to first order."""
    Z = linearise(res).basis
    t = (Z @ rng.normal(size=Z.shape[1])).reshape(-1, 2)
    return np.vstack([[0.0, 0.0], t / np.abs(t).max(), [0.0, 0.0]])


def state_run(sc, s, seed, kind="node"):
    """The state check's bead run: ``s`` perturbed by 1e-3 x0 at random, t <= 60; (run, '') or (None, why cut).
    ``kind`` "node": each interior node by a normal deviate of 1e-3 x0 (the check so far: it stretches the springs,
    spring energy 0.04 - 0.14 q x0^2 at N = 30, above the 0.03 between neighbouring states; studies/stability_basin.py);
    "tangent": a tangent-space move of largest node move 1e-3 x0 (:func:`tangent_move`; spring energy ~5e-5)."""
    rng = np.random.default_rng(seed)
    move = (rng.normal(size=s.nodes.shape) * np.r_[0, np.ones(N - 1), 0][:, None] if kind == "node"
            else tangent_move(s.result, rng))
    start = s.nodes + 1e-3 * sc.x0 * move
    try:
        return simulate(sc, initial=start, max_time=60, record=False, monitor=guard), ""
    except (Jammed, FloatingPointError, ValueError) as exc:
        return None, str(exc)


def _agrees(claim, number, stays):
    """(the claim agrees with the sign of its linearisation's number (> 0: stable), with the beads: a stable claim
    keeps them, an unstable one does not; a neutral or unknown claim is not tested by them: run_agrees)."""
    return bool((number > 0) == (claim is Stable.STABLE)), run_agrees(claim, stays)


def string_check(found, s, row):
    """The state check (``row``, state_check's) read with the string's claim (DiscoveryResult.string_stable): a
    sliding claim - a shift-family member other than the least energy - agrees with a bead run that leaves the
    state (the beads' soft contact, like a continuous string, does not hold the N-link interlock); its sign test
    stays the N-link claim's.  Not cached: it reads the search, not the runs."""
    claim = found.string_stable(s.index)
    return {"string_stable": claim.value, "string_dynamics_agrees": run_agrees(claim, row["beads_stay"]),
            "string_tangent_dynamics_agrees": run_agrees(claim, row["beads_stay_tangent"])}


def bead_growth(sc, s):
    """max Re s of the bead model's own linearisation at its equilibrium near ``s`` (None: Newton finds none)."""
    try:
        return bead_linearisation(sc, s.nodes)[0].growth_rate()
    except RuntimeError:
        return None


def _stays(sc, s, run):
    """(the beads stay: their rest polishes back onto ``s``, the polish) - a raw distance would count the soft
    contact's half-link stagger as leaving it."""
    back = polish(sc, run.nodes, [s.result]) if run is not None and run.settled else None
    return back is not None and back.known_distance < TOL, back


def state_check(sc, found, s, seed):
    run, jam = state_run(sc, s, seed)
    stays, back = _stays(sc, s, run)
    stays_t, _ = _stays(sc, s, state_run(sc, s, seed, "tangent")[0])
    raw = state_distance(sc, run.nodes, s.nodes) if run is not None else None
    # the claim's number: the smallest reduced-Hessian eigenvalue (conservative), minus the damped linearisation's
    # growth rate (a live load: the claim is the damped one); the undamped claim is checked as before (its
    # smallest eigenvalue's sign), for the comparison
    number = s.smallest_eigenvalue if sc.load.is_conservative else -s.growth_rate
    eig, dyn = _agrees(s.stable, number, stays)
    eig0, dyn0 = _agrees(s.stable_undamped, s.smallest_eigenvalue, stays)
    dyn_t = _agrees(s.stable, number, stays_t)[1]
    bead = bead_growth(sc, s)
    return {"state": s.index, "label": s.label(), "stable": s.stable.value, "energy": s.energy,
            "smallest_eigenvalue": s.smallest_eigenvalue, "source": s.source.value,
            "stable_undamped": s.stable_undamped.value, "growth_rate": s.growth_rate,
            "linearisation": s.claim.linearisation.value, "eigenvalue_agrees": eig, "dynamics_agrees": dyn,
            "undamped_eigenvalue_agrees": eig0, "undamped_dynamics_agrees": dyn0, "bead_growth_rate": bead,
            "beads_stay_tangent": bool(stays_t), "tangent_dynamics_agrees": dyn_t,
            "bead_linearisation_agrees": None if bead is None else bool((bead < 0) == (s.stable is Stable.STABLE)),
            "beads_settled": bool(run is not None and run.settled), "beads_stay": bool(stays), "jammed": jam,
            "rest_distance": raw, "rest_polished_distance": None if back is None else back.known_distance,
            "fold_x": fold_x(s.nodes, sc.x0), "interlock_held": s.index in found.interlock_held,
            "contacts": len(s.contacts), "polished_to": None if back is None else back.known}


def missed_states(sc, rows):
    """The distinct static states the polish reached that discover did not return (mirror images merged)."""
    out = []
    mirror = scene_is_mirror_symmetric(sc)
    for r in rows:
        if r["coverage"] != Coverage.MISSED.value:
            continue
        X = np.asarray(r["polished_nodes"])
        for m in out:
            if state_distance(sc, np.asarray(m["nodes"]), X, mirror=mirror) <= duplicate_distance(sc):
                m["runs"].append(r["run"])
                break
        else:
            out.append({"runs": [r["run"]], "stable": r["polished_stable"], "energy": r["polished_energy"],
                        "smallest_eigenvalue": r["polished_smallest_eigenvalue"],
                        "contacts": r["polished_contacts"], "fold_x": r["polished_fold_x"],
                        "distance_to_nearest_discovered": r["polished_distance"], "nodes": r["polished_nodes"]})
    return out


def main():
    if "--fresh" in sys.argv and CACHE.exists():
        shutil.rmtree(CACHE)
    CACHE.mkdir(parents=True, exist_ok=True)
    rows, states_rows, scenes_done = [], [], []
    t_all = time.perf_counter()
    for kind, ratio in SCENES:
        si = SEED_INDEX[(kind, ratio)]
        sc = scene_at(base(kind), kind, ratio)
        tag = f"g-{kind} {ratio}"
        key = f"v{VERSION}_N{N}_{kind}{ratio}"

        def run_discover():
            errors = []
            for seed in DISCOVER_SEEDS:   # a search that raises is recorded, and tried with the next seed
                t0 = time.perf_counter()
                try:
                    return discover(sc, verify=False, seed=seed), time.perf_counter() - t0, errors
                except Exception as exc:   # noqa: BLE001 - the study reports discover's failures, it does not hide them
                    errors.append(f"seed {seed}: {type(exc).__name__}: {exc}")
                    print(f"{tag}: discover raised with seed {seed}: {errors[-1]}", flush=True)
            return None, None, errors

        found, t_disc, errors = cached(f"{key}_discover", run_discover)
        if found is None:
            print(f"{tag}: discover raised with every seed: {errors}", flush=True)
            scenes_done.append({"scene": tag, "discover_errors": errors})
            rows.append({"scene": tag, "run": None, "note": "discover raised: " + "; ".join(errors)})
            continue
        print(f"{tag}: {len(found.states)} states in {t_disc:.1f} s, exhausted {found.exhausted}", flush=True)
        for s in found.states:
            row = {"scene": tag, **cached(f"{key}_state{s.index}",
                                          lambda s=s: state_check(sc, found, s, 100 * si + s.index))}
            states_rows.append({**row, **string_check(found, s, row)})
        if not found.states:
            rows.append({"scene": tag, "run": None, "note": "no state discovered: " + found.reason})
            continue
        amp_rng = np.random.default_rng(20261224 + si)
        scene_rows = []
        for k in range(RUNS):
            s = found.states[k % len(found.states)]
            amp = 0.05 + 0.15 * amp_rng.random()
            row = {"scene": tag, "run": k, **cached(f"{key}_run{k}",
                                                      lambda s=s, amp=amp, k=k: one_run(sc, found, s, amp,
                                                                                        1000 * si + k))}
            if row["settled"]:   # the verdict again from the stored numbers (a cached run keeps the current rule)
                static = row.get("route") not in (None, "none")
                row["coverage"] = coverage_of(True, row["rest_to_static"] if static else None,
                                              row.get("polished_distance"), sc.link_length / sc.x0).value
            scene_rows.append(row)
            print(f"  run {k:2d} from {row['from']} ({row['amplitude']:.3f} x0): {row['coverage']}"
                  + (f", raw {row['distance']:.3g}, rest->static {row['rest_to_static']:.3g}, static->nearest "
                     f"{row['polished_distance']:.3g} ({row['polished_stable']})" if row.get("route") not in
                     (None, "none") else "") + f"  [{row['seconds']:.1f} s]", flush=True)
        rows += scene_rows
        missed = missed_states(sc, scene_rows)
        counts = {c.value: sum(r["coverage"] == c.value for r in scene_rows) for c in Coverage}
        counts["no_static_held_by_compression"] = sum(r["coverage"] == Coverage.NO_STATIC.value
                                                      and r.get("rest_min_tension", 0.0) < -COMPRESSION
                                                      for r in scene_rows)
        print(f"  {counts}; {len(missed)} distinct missed state(s)", flush=True)
        scenes_done.append({"scene": tag, "discover_seconds": t_disc, "discover_errors": errors,
                            "states": len(found.states),
                            "stable_states": len(found.stable), "exhausted": found.exhausted,
                            "coverage": counts, "missed_states": missed,
                            "searched": [r.as_dict() for r in found.searched],
                            "discovered": [{"index": s.index, "label": s.label(), "stable": s.stable.value,
                                            "source": s.source.value,
                                            "energy": s.energy, "fold_x": fold_x(s.nodes, sc.x0)}
                                           for s in found.states]})
        _write(rows, states_rows, scenes_done, partial=True)
    _write(rows, states_rows, scenes_done, partial=False, t_all=t_all)


#: (summary key, eigenvalue-sign key, dynamics key) of the state check's agreement counts
AGREEMENTS = (("stability_agrees", "eigenvalue_agrees", "dynamics_agrees"),
              ("stability_agrees_undamped", "undamped_eigenvalue_agrees", "undamped_dynamics_agrees"),
              ("stability_agrees_tangent", "eigenvalue_agrees", "tangent_dynamics_agrees"),
              # the string's claim (sliding for the shift families' members but the least energy) against the beads
              ("stability_agrees_string", "eigenvalue_agrees", "string_dynamics_agrees"),
              ("stability_agrees_string_tangent", "eigenvalue_agrees", "string_tangent_dynamics_agrees"))


def _agreement(rows, eig, dyn):
    def count(rr):
        return f"{sum(bool(r[eig] and r[dyn]) for r in rr)} of {len(rr)}"
    return {"all": count(rows), "interlock_held": count([r for r in rows if r.get("interlock_held")]),
            "others": count([r for r in rows if not r.get("interlock_held")])}


def _stat(vals, fn):
    vals = [v for v in vals if v is not None and np.isfinite(v)]
    return float(fn(vals)) if vals else None


def _write(rows, states_rows, scenes_done, *, partial, t_all=None):
    runs = [r for r in rows if r.get("run") is not None]
    settled = [r for r in runs if r["settled"]]
    polished = [r for r in settled if r.get("route") not in (None, "none")]
    on = [r for r in settled if r["coverage"] == Coverage.ON_DISCOVERED.value]
    summary = {"runs": len(runs), "settled": len(settled),
               "coverage": {c.value: sum(r["coverage"] == c.value for r in runs) for c in Coverage},
               "raw_within": sum(r["distance"] < TOL for r in settled),
               "raw_distance_max": _stat([r["distance"] for r in settled], max),
               "raw_distance_median": _stat([r["distance"] for r in settled], np.median),
               "on_discovered_raw_distance_max": _stat([r["distance"] for r in on], max),
               "on_discovered_polished_distance_max": _stat([r["polished_distance"] for r in on], max),
               "rest_to_static_max": _stat([r["rest_to_static"] for r in polished], max),
               "rest_to_static_median": _stat([r["rest_to_static"] for r in polished], np.median),
               "no_static_held_by_compression": sum(r["coverage"] == Coverage.NO_STATIC.value
                                                    and r.get("rest_min_tension", 0.0) < -COMPRESSION for r in runs),
               "acceptance": f"{len(on)} of {len(settled) - sum(r['coverage'] == Coverage.NO_STATIC.value for r in settled)}"
                             " settled runs with a static state near end on a discovered state",
               "missed_states": sum(len(s.get("missed_states", ())) for s in scenes_done),
               "missed_stable": sum(m["stable"] == "stable" for s in scenes_done for m in s.get("missed_states", ())),
               "states": len(states_rows),
               # the claims against the eigenvalue sign and the beads (1e-3 x0 node by node), with discover's claims
               # before issue 20 item 4 (the undamped linearisation under a live load), and against a tangent-space
               # 1e-3 x0 run; the interlock-held states (shift families: stable as N links with hard contact, the
               # beads' soft contact slides) apart from the others
               **{name: _agreement(states_rows, eig, dyn) for name, eig, dyn in AGREEMENTS},
               "bead_linearisation_agrees": f"{sum(r['bead_linearisation_agrees'] is True for r in states_rows)} of "
                                            f"{sum(r['bead_linearisation_agrees'] is not None for r in states_rows)}",
               "seconds": None if t_all is None else time.perf_counter() - t_all, "N": N, "tolerance": TOL,
               "quick": QUICK, "partial": partial, "scenes": scenes_done}
    (OUT / f"{NAME}.json").write_text(json.dumps({"summary": summary, "runs": rows, "states": states_rows},
                                                 indent=1, default=float))
    if partial:
        return
    _plot(runs, summary)
    print(json.dumps({k: v for k, v in summary.items() if k != "scenes"}, indent=1, default=float))


def _plot(runs, summary):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(10, 4)
    axes = [fig.add_subplot(1, 2, k) for k in (1, 2)]
    marks = {Coverage.ON_DISCOVERED.value: ("o", "C0"), Coverage.MISSED.value: ("s", "C3"),
             Coverage.NO_STATIC.value: ("x", "k"), Coverage.NOT_SETTLED.value: ("^", "C1")}
    scenes = sorted({r["scene"] for r in runs}, key=lambda t: [r["scene"] for r in runs].index(t))
    for cov, (m, c) in marks.items():
        rr = [r for r in runs if r["coverage"] == cov and r["settled"]]
        y = [scenes.index(r["scene"]) + 0.6 * (np.random.default_rng(r["run"]).random() - 0.5) for r in rr]
        axes[0].scatter([max(r["distance"], 1e-8) for r in rr], y, marker=m, color=c, s=14, label=cov)
        rp = [r for r in rr if r.get("route") not in (None, "none")]
        yp = [scenes.index(r["scene"]) + 0.6 * (np.random.default_rng(r["run"]).random() - 0.5) for r in rp]
        axes[1].scatter([max(r["polished_distance"], 1e-12) for r in rp], yp, marker=m, color=c, s=14, label=cov)
    for ax, what in zip(axes, ("bead rest", "polished rest (static state nearest it)")):
        ax.set_xscale("log")
        ax.axvline(TOL, color="k", ls="--", lw=0.8)
        ax.set_yticks(range(len(scenes)))
        ax.set_yticklabels(scenes, fontsize=7)
        ax.set_xlabel(f"distance of the {what} to the nearest discovered state / x0", fontsize=7)
    axes[0].legend(fontsize=6, loc="lower left")
    c = summary["coverage"]
    fig.suptitle(f"discover coverage, N = {summary['N']}: {summary['runs']} bead runs, {summary['settled']} settled; "
                 f"after polish {c['on_discovered']} on a discovered state, {c['missed']} on a missed state, "
                 f"{c['no_static']} with no static state near, {c['not_settled']} not settled", fontsize=8)
    fig.subplots_adjust(bottom=0.15, left=0.08, right=0.98, wspace=0.25)
    _finish(fig, OUT / f"{NAME}.png")


if __name__ == "__main__":
    main()
