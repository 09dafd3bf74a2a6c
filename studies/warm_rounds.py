"""Study (not a test): the self-contact loop's capped warm rounds and the kept acceptable answer (docs/jobcost.md,
round 6).

(a) Which capped warm runs enter IPOPT's feasibility restoration.  Five sweeps (the main job, the tent at
L/x0 = 1.2 and 2 with h/g 0 -> 2.4 -> 0, the main job's sweep at N = 60 and 200) run with
``CONTACT.stop_at_restoration`` off; every IPOPT run of a capped round (``solve_with_contact``'s direct and
look-ahead rounds from a warm start, at ``CONTACT.warm_round_iter``) is recorded with IPOPT's per-iteration log.
Reported: the converged runs (how many, most iterations, how many entered the restoration: the stop must never
touch them) and the runs that reached the cap (how many entered the restoration, and where).

(b) h/g = 0.80 -> 0.84 up on the main job: the sweep up to 0.88 with ``NLP.keep_acceptable`` on and off (the
0.80 state's warm solve ends Solved_To_Acceptable_Level and its cold retry at its cap); the states at 0.76 - 0.88
(energy, contact pairs, stability) and where the structure goes from the 0.80 state under the 0.84 load
(``discovery.landing.land``: the constrained gradient flow and the damped bead run, each from the continued
branch moved along its unstable mode).

(c) ``--job K``: the main job (with its verdicts) in K fresh processes per variant (main's settings, the restoration
stop alone, both), interleaved: its IPOPT runs, iterations and CPU (iterations do not depend on the machine's load).

Writes ``studies/output/warm_rounds.json``, ``.md`` and ``.png`` (``--job``: ``warm_rounds_job.json``, ``.md``).
Run: ``python studies/warm_rounds.py [--sweeps main L1.2 L2.0 N60 N200] [--job K]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import traceback
import warnings
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "output"
SWEEPS = ("main", "L1.2", "L2.0", "N60", "N200")


def _sweep_cases():
    from eqopt.scene import builtin_scene
    tent = builtin_scene("tent")
    return {"main": (tent, np.linspace(0, 2, 51), {}),
            "L1.2": (tent.replace(length=1.2), np.linspace(0, 2.4, 61), {"verify": False}),
            "L2.0": (tent.replace(length=2.0), np.linspace(0, 2.4, 61), {"verify": False}),
            "N60": (tent.replace(segments=60), np.linspace(0, 2, 51), {"verify": False}),
            "N200": (tent.replace(segments=200), np.linspace(0, 2, 51), {"verify": False})}


def _restoration_at(log) -> int | None:
    """The restoration's first iteration in IPOPT's log: the barrier parameter jumps up (the restoration starts its
    own barrier at max(mu, ||c||)); None if the run never entered it."""
    mu = log["mu"]
    return next((k for k in range(1, len(mu)) if mu[k] > 10.0 * mu[k - 1]), None)


def _first(flags, k: int) -> int | None:
    """The first iteration ending k consecutive True flags."""
    run = 0
    for i, f in enumerate(flags):
        run = run + 1 if f else 0
        if run >= k:
            return i
    return None


def _no_halving(log, k: int) -> int | None:
    """The first iteration k iterations after the last halving of the best max(inf_pr, inf_du)."""
    best, last = np.inf, 0
    for i, e in enumerate(np.maximum(log["inf_pr"], log["inf_du"])):
        if e < 0.5 * best:
            best, last = e, i
        if i - last >= k:
            return i
    return None


#: progress tests on IPOPT's per-iteration log, measured beside the restoration (the iteration count each would stop
#: the run at; the restoration stop ends a run one iteration after the restoration's first, as max_resto_iter 0 does)
CRITERIA = {
    "restoration entered (this round)": lambda log: None if _restoration_at(log) is None else _restoration_at(log) + 1,
    "KKT error not halved in 15 iterations": lambda log: _no_halving(log, 15),
    "KKT error not halved in 25 iterations": lambda log: _no_halving(log, 25),
    "inf_pr >= 1 for 10 iterations": lambda log: _first(np.asarray(log["inf_pr"]) >= 1.0, 10),
    "inf_pr >= 0.1 for 20 iterations": lambda log: _first(np.asarray(log["inf_pr"]) >= 0.1, 20),
    "alpha_pr < 0.5 for 8 iterations": lambda log: _first(np.asarray(log["alpha_pr"][1:]) < 0.5, 8),
    "alpha_pr < 0.1 for 5 iterations": lambda log: _first(np.asarray(log["alpha_pr"][1:]) < 0.1, 5),
}


def capped_runs(names) -> dict:
    """(a): every warm IPOPT run of a capped round, with the restoration stop off."""
    import eqopt.solvers.nlp as nlp
    import eqopt.solvers.settings as settings
    from eqopt.continuation.sweeps import sweep
    runs, case = [], [None]
    real = nlp.NLPBackend._run

    def rec(comp, options, which, x0, lam0, p, lbg, ubg, resto=False):
        out, native, iters = real(comp, options, which, x0, lam0, p, lbg, ubg, resto)
        stack = {f.name for f in traceback.extract_stack()}
        if which == "warm" and options.max_iter == settings.CONTACT.warm_round_iter and "solve_with_contact" in stack \
                and not stack & {"_continuation", "_strand_start"}:
            log = comp.solver(which, options, resto).stats()["iterations"]
            runs.append({"sweep": case[0], "native": native, "iterations": iters,
                         "restoration_at": _restoration_at(log), "stops": {n: f(log) for n, f in CRITERIA.items()}})
        return out, native, iters
    saved = settings.CONTACT
    nlp.NLPBackend._run = staticmethod(rec)
    settings.CONTACT = dataclasses.replace(saved, stop_at_restoration=False)
    try:
        cases = _sweep_cases()
        for name in names:
            scene, values, kw = cases[name]
            case[0] = name
            sweep(scene, "h", values, directions="up-down", progress=False, **kw)
    finally:
        nlp.NLPBackend._run, settings.CONTACT = staticmethod(real), saved
    conv = [r for r in runs if r["native"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
    cap = [r for r in runs if r["native"] == "Maximum_Iterations_Exceeded"]
    return {"sweeps": list(names), "runs": len(runs), "converged": len(conv),
            "converged_most_iterations": max((r["iterations"] for r in conv), default=0),
            "converged_entering_restoration": sum(r["restoration_at"] is not None for r in conv),
            "capped": len(cap), "capped_entering_restoration": sum(r["restoration_at"] is not None for r in cap),
            "capped_restoration_at": sorted(r["restoration_at"] for r in cap if r["restoration_at"] is not None),
            "iterations_capped": sum(r["iterations"] for r in cap),
            "iterations_saved": sum(r["iterations"] - r["restoration_at"] - 1 for r in cap
                                    if r["restoration_at"] is not None),
            "by_sweep": {n: {"capped": sum(r["sweep"] == n for r in cap),
                             "entering": sum(r["sweep"] == n and r["restoration_at"] is not None for r in cap)}
                         for n in names}, "other": len(runs) - len(conv) - len(cap),
            "criteria": {n: {"stops_converged": sum(r["stops"][n] is not None and r["stops"][n] < r["iterations"]
                                                    for r in conv),
                             "stops_capped": sum(r["stops"][n] is not None for r in cap),
                             "iterations_saved": sum(r["iterations"] - r["stops"][n] for r in cap
                                                     if r["stops"][n] is not None)} for n in CRITERIA}}


def acceptable_084() -> dict:
    """(b): the states at 0.76 - 0.88 up with the acceptable answer kept or not, and the landings from 0.80."""
    import eqopt.continuation.stepper as stepper
    import eqopt.solvers.settings as settings
    from eqopt.continuation.sweeps import sweep
    from eqopt.discovery.distance import mirror_nodes, state_distance
    from eqopt.discovery.landing import land
    from eqopt.scene import builtin_scene
    from eqopt.stability import assess_stability

    def states(keep: bool) -> dict:
        solved, real = [], stepper.solve

        def rec(sc, **kw):
            r = real(sc, **kw)
            solved.append(r)
            return r
        saved = settings.NLP
        settings.NLP, stepper.solve = dataclasses.replace(saved, keep_acceptable=keep), rec
        try:
            res = sweep(builtin_scene("tent"), "h", np.linspace(0, 2, 51)[:23], directions="up", progress=False,
                        verify=False)
        finally:
            settings.NLP, stepper.solve = saved, real
        return {round(p.value, 2): next(r for r in reversed(solved) if r.nodes.shape == p.nodes.shape
                                        and np.array_equal(r.nodes, p.nodes))
                for p in res.points if round(p.value, 2) in (0.76, 0.8, 0.84, 0.88)}

    kept, main = states(True), states(False)
    sc = kept[0.84].scene

    def dist(a, b):   # the tent is mirror-symmetric: a state and its mirror image are the same state
        return float(min(state_distance(sc, a, b), state_distance(sc, a, mirror_nodes(sc, b))))
    table = []
    for v in (0.76, 0.8, 0.84, 0.88):
        row = {"h": v}
        for name, st in (("kept", kept[v]), ("retry's (main)", main[v])):
            row[name] = {"energy": float(st.energy), "pairs": sorted((c.i, c.j) for c in st.contacts),
                         "stability": assess_stability(st).verdict}
        row["distance"] = dist(kept[v].nodes, main[v].nodes)
        table.append(row)
    landings = []
    for method in ("flow", "beads"):
        for name, solver_state in (("retry's (main)", main[0.84]), ("kept", kept[0.84])):
            L = land(sc, main[0.8], solver_state, value=0.84, direction="up", method=method)
            landings.append({"method": method, "solver_state": name, "state": L.description,
                             "energy": float(L.state.energy), "to_kept": dist(L.state.nodes, kept[0.84].nodes),
                             "to_main": dist(L.state.nodes, main[0.84].nodes), "why": L.why})
    return {"states": table, "landings": landings,
            "nodes_084": {"kept": kept[0.84].nodes.tolist(), "main": main[0.84].nodes.tolist()}}


#: (c): the main job's variants, each in fresh processes: (CONTACT.stop_at_restoration, NLP.keep_acceptable)
VARIANTS = {"main (5f0353e)": (False, False), "restoration stop": (True, False), "both (this tree)": (True, True)}
JOB_CHILD = r"""
import dataclasses, json, sys, time, warnings
warnings.simplefilter("ignore")
import numpy as np
import eqopt.solvers.nlp as nlp
import eqopt.solvers.settings as settings
from eqopt.continuation.sweeps import sweep
from eqopt.scene import builtin_scene
settings.CONTACT = dataclasses.replace(settings.CONTACT, stop_at_restoration=sys.argv[1] == "1")
settings.NLP = dataclasses.replace(settings.NLP, keep_acceptable=sys.argv[2] == "1")
tot = {"runs": 0, "iterations": 0, "cpu": 0.0, "failed_runs": 0, "failed_iterations": 0, "failed_cpu": 0.0}
real = nlp.NLPBackend._run
def rec(*a):
    c = time.process_time()
    out, native, iters = real(*a)
    dt = time.process_time() - c
    failed = native.startswith("Maximum_Iter") or native.startswith("Restoration")
    for k, v in (("runs", 1), ("iterations", iters), ("cpu", dt)):
        tot[k] += v
        if failed:
            tot["failed_" + k] += v
    return out, native, iters
nlp.NLPBackend._run = staticmethod(rec)
c0 = time.process_time()
sweep(builtin_scene("tent"), "h", np.linspace(0, 2, 51), directions="up-down", progress=False)
tot["job_cpu"] = time.process_time() - c0
print(json.dumps(tot))
"""


def job_variants(repeat: int) -> dict:
    """(c): the main job's IPOPT runs, iterations and CPU per variant (fresh processes, interleaved, fastest job)."""
    import os
    import subprocess
    import sys
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]), MPLBACKEND="Agg")
    out: dict = {name: [] for name in VARIANTS}
    for _ in range(repeat):
        for name, (resto, keep) in VARIANTS.items():
            p = subprocess.run([sys.executable, "-c", JOB_CHILD, str(int(resto)), str(int(keep))], env=env,
                               capture_output=True, text=True, check=True)
            out[name].append(json.loads(p.stdout.strip().splitlines()[-1]))
    return {name: min(runs, key=lambda r: r["job_cpu"]) | {"job_cpu_all": [r["job_cpu"] for r in runs]}
            for name, runs in out.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweeps", nargs="+", default=list(SWEEPS), choices=SWEEPS)
    ap.add_argument("--job", type=int, default=0, metavar="K",
                    help="only (c): the main job's variants, K fresh processes each (warm_rounds_job.json, .md)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    if args.job:
        c = job_variants(args.job)
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "warm_rounds_job.json").write_text(json.dumps(c, indent=1))
        lines = ["# The main job's IPOPT runs per variant (studies/warm_rounds.py --job)", "",
                 "| variant | IPOPT runs | iterations | IPOPT CPU s | of them at the cap / restoration stop: runs, "
                 "iterations, CPU s | job CPU s (fastest; all) |", "|---|---|---|---|---|---|"]
        for name, r in c.items():
            lines.append(f"| {name} | {r['runs']} | {r['iterations']} | {r['cpu']:.3f} | {r['failed_runs']}, "
                         f"{r['failed_iterations']}, {r['failed_cpu']:.3f} | {r['job_cpu']:.2f}; "
                         f"{', '.join(f'{x:.2f}' for x in r['job_cpu_all'])} |")
        (OUT / "warm_rounds_job.md").write_text("\n".join(lines) + "\n")
        print("\n".join(lines))
        return 0
    a = capped_runs(args.sweeps)
    b = acceptable_084()
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "warm_rounds.json").write_text(json.dumps({"capped_rounds": a, "acceptable_084": b}, indent=1))
    lines = ["# The capped warm rounds and the kept acceptable answer (studies/warm_rounds.py)", "",
             f"(a) sweeps {', '.join(a['sweeps'])}: {a['runs']} warm runs of capped rounds; {a['converged']} converged "
             f"(at most {a['converged_most_iterations']} iterations), {a['converged_entering_restoration']} of them "
             f"entered the restoration; {a['capped']} reached the cap, {a['capped_entering_restoration']} of them "
             f"entered it at iterations {a['capped_restoration_at']} (stopping there saves {a['iterations_saved']} of "
             f"their {a['iterations_capped']} iterations); per sweep {a['by_sweep']}", "",
             "| progress test | converged runs it would stop | capped runs it stops | iterations saved |",
             "|---|---|---|---|"] + [f"| {n} | {c['stops_converged']} | {c['stops_capped']} | {c['iterations_saved']} |"
                                     for n, c in a["criteria"].items()] + ["",
             "(b) h/g 0.76 - 0.88 up, the acceptable warm answer at 0.80 kept or replaced by the retry's output:", "",
             "| h/g | kept: E, pairs, stability | retry's: E, pairs, stability | distance x0 (mirror-reduced) |",
             "|---|---|---|---|"]
    for r in b["states"]:
        k, m = r["kept"], r["retry's (main)"]
        lines.append(f"| {r['h']} | {k['energy']:.6f}, {len(k['pairs'])}, {k['stability']} | {m['energy']:.6f}, "
                     f"{len(m['pairs'])}, {m['stability']} | {r['distance']:.3g} |")
    lines += ["", "Landings at 0.84 from the 0.80 state:", ""] + [
        f"- {x['method']} (solver state {x['solver_state']}): {x['state']}, E {x['energy']:.8f}; to the kept state "
        f"{x['to_kept']:.3g} x0, to the retry's {x['to_main']:.3g} x0" for x in b["landings"]]
    (OUT / "warm_rounds.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.hist(a["capped_restoration_at"], bins=range(0, 62, 3), color="C1")
    ax1.axvline(60, color="k", ls="--", label="the cap (CONTACT.warm_round_iter)")
    ax1.set(xlabel="iteration where IPOPT entered its restoration", ylabel="capped warm runs",
            title=f"{a['capped_entering_restoration']} of {a['capped']} capped runs; 0 of {a['converged']} converged")
    ax1.legend(fontsize=8)
    for name, c in (("kept", "C0"), ("main", "C3")):
        X = np.asarray(b["nodes_084"][name])
        ax2.plot(X[:, 0], X[:, 1], "-", color=c, lw=1, label=f"h/g 0.84 up: {name}")
    ax2.set(aspect="equal", title="0.84 up: kept (stable) vs the retry's path (saddle)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "warm_rounds.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
