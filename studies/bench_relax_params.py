"""Benchmark (issue 20): the discovery's bead relaxations with other parameters of their own (EA, damping, dt_safety).

The bead runs of a search only carry a start into the basin the probe's Newton finishes (``eqopt.discovery.starts``
``PROBE_*``), so their springs, damping and time step are the search's choice (``starts.RELAX_OPTIONS``: EA =
``RELAX_EA`` 150, damping 2, dt_safety ``RELAX_DT_SAFETY`` 0.8).  The stable step grows as 1 / sqrt(EA); the
damping sets how fast the fast modes (rate gamma / 2) and the slow, overdamped ones (a curled end creeping along a
sliding family, rate ~ omega^2 / gamma) decay.  Each variant sets those three (``RELAX_EA``, ``RELAX_DT_SAFETY``,
``RELAX_OPTIONS`` in the modules that read them: the warm start's tensions use the variant's EA) and runs cold
default discovers (the bead-run memo emptied first), interleaved with main's rules (variant after variant,
``--repeats`` times; medians of CPU).  Per variant and case: bead steps (deterministic), CPU, how the runs stopped
(by source), the state set against the first variant's (kept / lost / gained, mirror-aware at the duplicate
distance, as studies/bench_probe_gate.py, whose run counters are reused) and the stability claims of the kept
states (a kept state whose claim differs is listed); with ``--check-gained`` every gained state re-solved by
IPOPT (:func:`independent`).

Cases (``--cases``, indices into bench_probe_gate.CASES): tent g - h at h/g = 1.2 and 1.6, N = 50 and 100, g - w
at w/g = 0.5, N = 50.  Variants (``--variants``, names "EA/damping/dt_safety", e.g. 50/1/0.8; "main" = 150/2/0.8).

Writes studies/output/<name>.json and .png (default bench_relax_params).
Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_relax_params.py [--repeats K] [--variants a,b] [--cases k,l]
      [--name NAME] [--check-gained]   (the default: main and the adopted variant, all cases, 3 repeats)
      python studies/bench_relax_params.py --plot [--name NAME]   (the .png again from the .json)
      python studies/bench_relax_params.py --bias   (the stretch bias against the probe distance:
      :func:`stretch_bias`, writes bench_relax_params_bias.json)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_probe_gate import CASES, OUT, _arg, _scene, stops  # noqa: E402

#: main's relaxation parameters (EA, damping, dt_safety): the starts.RELAX_* constants before this study
MAIN = (150.0, 2.0, 0.8)
#: the variant proposed for adoption (the default second variant)
DEFAULT_VARIANTS = "main,40/2/0.8"


def parse(name):
    """(EA, damping, dt_safety) of variant ``name`` ("main" or "EA/damping/dt_safety")."""
    if name == "main":
        return MAIN
    ea, damping, safety = (float(x) for x in name.split("/"))
    return ea, damping, safety


@contextmanager
def relax_params(name):
    """The discovery run with variant ``name``'s relaxation parameters, set in every module that imported them."""
    from eqopt.discovery import landing, search, starts
    ea, damping, safety = parse(name)
    opts = starts.RELAX_OPTIONS.replace(axial_stiffness=ea, damping=damping, dt_safety=safety)
    new = {"RELAX_EA": ea, "RELAX_DT_SAFETY": safety, "RELAX_OPTIONS": opts}
    where = [(m, k) for m in (starts, search, landing) for k in new if hasattr(m, k)]
    saved = [(m, k, getattr(m, k)) for m, k in where]
    for m, k in where:
        setattr(m, k, new[k])
    try:
        yield
    finally:
        for m, k, v in saved:
            setattr(m, k, v)


def cold(sc, name):
    """One default discover of ``sc`` with variant ``name``, the bead-run memo emptied first: (result, CPU s, the
    run counters of bench_probe_gate.stops)."""
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    MEMO.clear()
    with relax_params(name), stops() as seen:
        start = time.process_time()
        return discover(sc), time.process_time() - start, seen


def compare(sc, a, b):
    """Kept / lost / gained from state set ``a`` to ``b`` (mirror images allowed, bench_probe_gate's rule), and the
    kept states whose stability claim differs (a live load's states have no energy: None)."""
    from eqopt.discovery.distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
    tol, mirror = duplicate_distance(sc), scene_is_mirror_symmetric(sc)

    def nearest(x, pool):
        d = [state_distance(sc, x.result.nodes, y.result.nodes, mirror=mirror) for y in pool]
        return (min(d), pool[int(np.argmin(d))]) if d else (np.inf, None)

    def describe(x):
        return f"{x.stable.value} E = {x.result.energy}: {x.how}"
    lost, claims = [], []
    for x in a:
        d, y = nearest(x, b)
        if d > tol:
            lost.append(describe(x))
        elif y.stable != x.stable:
            claims.append(f"{describe(x)} -> {y.stable.value}")
    gained = [y for y in b if nearest(y, a)[0] > tol]
    return {"before": len(a), "after": len(b), "kept": len(a) - len(lost), "lost": lost,
            "gained": [describe(y) for y in gained], "claims_changed": claims}, gained


def independent(sc, states, pool):
    """The independent check of gained states: IPOPT on the NLP formulation (not the equations back-end that
    finished them), warm from each state's nodes and tensions (another back-end's warm start: the primal state
    only), with its own stability assessment.  Per state: IPOPT's status, its distance to the state (x0, the
    duplicate distance decides "same"; else the distance to the nearest state of ``pool``, the search's whole set:
    IPOPT may slide to a neighbour of a sliding family), and whether its stability verdict matches the state's
    undamped claim."""
    import eqopt
    from eqopt.discovery.distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
    tol, mirror = duplicate_distance(sc), scene_is_mirror_symmetric(sc)
    opts = eqopt.SolveOptions(method="nlp", stability=True, descend=False, verify=False, restart=False)
    out = []
    for x in states:
        r = eqopt.solve(sc, options=opts, warm_start=x.result)
        d = state_distance(sc, x.result.nodes, r.nodes, mirror=False) if r.nodes is not None else np.inf
        known = min(state_distance(sc, y.result.nodes, r.nodes, mirror=mirror) for y in pool) if r.nodes is not None \
            else np.inf
        verdict = r.stability.verdict.value if r.stability is not None else None
        out.append({"state": f"{x.stable.value} E = {x.result.energy}: {x.how}", "ipopt": r.status.value,
                    "distance": float(d), "same": bool(d <= tol), "nearest_known": float(known),
                    "ipopt_stability": verdict,
                    "stability_agrees": verdict == x.stable_undamped.value})
    return out


def stretch_bias(eas=(150.0, 40.0, 30.0), count=6, max_time=15.0):
    """The stretch bias at each EA: the stable states without self-contact of a cold discover (main's rules) with
    the largest link tension, each relaxed by the beads from itself (no probe) for ``max_time``; the largest node
    distance (x0) from the state to the beads' rest, against the probe's distance (starts.PROBE_DISTANCE).  (A
    contact state is left out: the beads drift along its sliding family, 2e-2 - 3e-1 x0 in 15 time units at
    EA 150 as at 40 - that is the bead model's neutral mode, not the springs' stretch.)"""
    from eqopt.discovery import discover, starts
    from eqopt.discovery.distance import state_distance
    from eqopt.discovery.replay import MEMO
    out = []
    for parameter, value, N in CASES:
        sc = _scene(parameter, value, N)
        MEMO.clear()
        with relax_params("main"):
            found = discover(sc)
        stable = sorted((x for x in found.states if x.stable.value == "stable" and not x.contacts),
                        key=lambda x: -float(np.max(x.result.tension)))[:count]
        row = {"parameter": parameter, "value": value, "N": N, "probe_distance": starts.PROBE_DISTANCE,
               "max_tension": [float(np.max(x.result.tension)) for x in stable], "bias": {}}
        for ea in eas:
            opts = starts.RELAX_OPTIONS.replace(axial_stiffness=ea)
            row["bias"][str(ea)] = [float(state_distance(sc, x.result.nodes, starts.relax(
                sc, x.result.nodes, max_time=max_time, options=opts).nodes)) for x in stable]
        print(f"{parameter}={value} N={N}: largest tensions {np.round(row['max_tension'], 3)}; bias (x0) "
              + ", ".join(f"EA {ea}: {max(b, default=np.nan):.2e}" for ea, b in row["bias"].items()), flush=True)
        out.append(row)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_relax_params_bias.json").write_text(json.dumps(out, indent=1))


def interleaved(sc, names, repeats, label):
    """``repeats`` rounds of one cold discover per variant, variant after variant: {name: [(found, cpu, seen)]}."""
    runs = {k: [] for k in names}
    for rep in range(repeats):
        for k in names:
            runs[k].append(cold(sc, k))
            found, cpu, _seen = runs[k][-1]
            print(f"{label} rep {rep} {k}: {found.bead_steps} steps, {cpu:.2f} s, {len(found.states)} states",
                  flush=True)
    return runs


def record(sc, base, rounds, check):
    """One variant's record of a case: its rounds' bead steps and CPU, the first round's states against ``base``."""
    found, _cpu, seen = rounds[0]
    summary, gained = compare(sc, base, found.states)
    split = ("bead steps CPU", "probe Newton CPU")
    return {"bead_steps": [r[0].bead_steps for r in rounds], "cpu": [r[1] for r in rounds],
            "cpu_median": statistics.median(r[1] for r in rounds), "states": len(found.states),
            "stable": sum(1 for x in found.states if x.stable.value == "stable"), "against_first": summary,
            "gained_checked": independent(sc, gained, found.states) if check else None,
            "runs": {f"{src} {why}": n for (src, why), n in sorted(seen.items()) if src != "time"},
            "cpu_split_median": {key: statistics.median(r[2][("time", key)] for r in rounds) for key in split}}


def ratios(v, ref):
    """The variant's median bead steps and CPU over the reference's (the first variant)."""
    v["steps_ratio"] = statistics.median(v["bead_steps"]) / max(statistics.median(ref["bead_steps"]), 1)
    v["cpu_ratio"] = v["cpu_median"] / ref["cpu_median"]


def plot(name):
    """studies/output/<name>.png from <name>.json: per case, each variant's bead steps and median CPU as fractions of
    the first variant's."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    data = json.loads((OUT / f"{name}.json").read_text())
    labels = [f"{c['parameter']} {c['value']:g}\nN = {c['N']}" for c in data["cases"]]
    names = list(data["variants"])
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    width = 0.8 / len(names)
    for ax, key, title in zip(axes, ("steps_ratio", "cpu_ratio"), ("bead steps", "CPU (median)")):
        for j, k in enumerate(names):
            ax.bar([i + j * width for i in range(len(labels))], [c["variants"][k][key] for c in data["cases"]],
                   width, label=k)
        ax.axhline(1 / 1.3, color="k", lw=0.6, ls="--")
        ax.set_xticks([i + 0.4 - width / 2 for i in range(len(labels))], labels, fontsize=7)
        ax.set_title(f"{title}, fraction of {names[0]}'s (dashed: 1/1.3)", fontsize=8)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / f"{name}.png", dpi=120)


def main():
    if "--bias" in sys.argv:
        return stretch_bias()
    if "--plot" in sys.argv:
        return plot(_arg("--name", "bench_relax_params"))
    repeats = int(_arg("--repeats", 3))
    names = _arg("--variants", DEFAULT_VARIANTS).split(",")
    cases = [CASES[int(k)] for k in _arg("--cases", ",".join(str(k) for k in range(len(CASES)))).split(",")]
    name = _arg("--name", "bench_relax_params")
    out = {"variants": {k: dict(zip(("EA", "damping", "dt_safety"), parse(k))) for k in names},
           "repeats": repeats, "load_average": os.getloadavg(), "cases": []}
    for parameter, value, N in cases:
        sc = _scene(parameter, value, N)
        runs = interleaved(sc, names, repeats, f"{parameter}={value} N={N}")
        base = runs[names[0]][0][0].states
        case = {"parameter": parameter, "value": value, "N": N,
                "variants": {k: record(sc, base, runs[k], "--check-gained" in sys.argv) for k in names}}
        for k, v in case["variants"].items():
            ratios(v, case["variants"][names[0]])
            print(f"  {k}: steps x{v['steps_ratio']:.3f}, CPU x{v['cpu_ratio']:.3f}, {v['states']} states, lost "
                  f"{len(v['against_first']['lost'])}, gained {len(v['against_first']['gained'])}, claims changed "
                  f"{len(v['against_first']['claims_changed'])}; bead steps CPU "
                  f"{v['cpu_split_median']['bead steps CPU']:.2f} s, probe Newton CPU "
                  f"{v['cpu_split_median']['probe Newton CPU']:.2f} s", flush=True)
        out["cases"].append(case)
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / f"{name}.json").write_text(json.dumps(out, indent=1, default=str))
    plot(name)


if __name__ == "__main__":
    main()
