"""Where the quick start's main job spends its CPU (issue 24 goal 5): a stage table, not a test.

The job is ``bench_release.py``'s "main job": ``sweep(builtin_scene('tent'), 'h', linspace(0, 2, 51),
directions='up-down')`` (101 points, N = 100), with the default verdicts (``verify=True``) and without them.  Each
configuration runs ``--repeat`` times in a fresh child process (first-call costs included, as the bench has them);
the run with the smallest total CPU is kept.  Stages are measured by wrapping functions with
``time.process_time`` (no profiler overhead); they are inclusive and overlap, so they do not add up:

* ``IPOPT runs`` (``NLPBackend._run``), split by caller: the sweep's steps (``Stepper``), the verdict's coarse
  level continued along the sweep (``CoarseShadow._continued``) and the verdict's own solves (``verify``); the
  runs that end at the iteration cap or the restoration stop (the failed warm rounds and probes at the two jumps)
  separately;
* ``nlpsol builds`` (``casadi.nlpsol``: IPOPT instances, most of them a new contact-pair set) and the symbolic
  build (``nlp._build``);
* ``Newton polish``, ``assemble`` (units, the independent check, kinks, regime), ``contact checks`` (the
  crossing and near-pair queries of the self-contact loop);
* ``theory: g - h exact range`` (``families._h_upper``: the arch family followed to its end, once a process; only
  where a ratio lies near the end) and its bracket (``theory.arch.pressure_arch_bracket``: the family followed to
  its fold, which decides every other ratio);
* ``verdict`` (``verdict_stage``) and ``verdict: coarse shadow`` (``CoarseShadow.follow``), of it the Newton
  steps on the previous coarse state (``stepper.newton_continued``, the NLP only where they are refused).

Writes ``studies/output/profile_main.json``, ``.md`` and ``.png``.

Run: ``python studies/profile_main.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"


def _child(verify: bool) -> dict:
    import functools
    import time
    import traceback

    import casadi
    import numpy as np

    import eqopt.continuation.stepper as stepper
    import eqopt.families as families
    import eqopt.pipeline.core as core
    import eqopt.solvers.contact as contact
    import eqopt.solvers.nlp as nlp
    from eqopt.continuation import sweeps
    from eqopt.scene import builtin_scene
    import eqopt.solvers.newton as newton   # the pipeline imports its polish from the package, on use

    T: dict = {}

    def add(label, dt):
        d = T.setdefault(label, [0, 0.0])
        d[0] += 1
        d[1] += dt

    def wrap(owner, name, label, classify=None):
        f = getattr(owner, name)
        static = isinstance(vars(owner).get(name), staticmethod) if isinstance(owner, type) else False

        @functools.wraps(f)
        def g(*a, **k):
            c = time.process_time()
            try:
                out = f(*a, **k)
            finally:
                dt = time.process_time() - c
            add(label if classify is None else classify(out), dt)
            return out
        setattr(owner, name, staticmethod(g) if static else g)

    def caller() -> str:
        names = {fr.name for fr in traceback.extract_stack()}
        return "coarse shadow" if "_continued" in names else "verdict" if "verify" in names else "steps"

    def run_kind(out):
        capped = out[1].startswith("Maximum_Iter") or out[1] == "Restoration_Entered_From_Warm_Start"
        return f"IPOPT runs: {caller()}" + (" (ended at the iteration cap or the restoration stop)" if capped else "")

    wrap(nlp.NLPBackend, "_run", "", run_kind)
    wrap(casadi, "nlpsol", "", lambda out: f"nlpsol builds: {caller()}")
    wrap(nlp, "_build", "NLP symbolic build")
    wrap(newton, "polish", "Newton polish")
    wrap(core, "assemble", "assemble (check, kinks, regime)")
    wrap(contact, "contact_violations", "contact checks")
    wrap(families, "_h_upper", "theory: g - h exact range (once)")
    import eqopt.theory.arch as arch   # the bracket the verdict's theory statement decides from (once a process)
    wrap(arch, "pressure_arch_bracket", "theory: g - h exact range's bracket (once)")
    wrap(sweeps, "verdict_stage", "verdict (verdict_stage)")
    wrap(stepper.CoarseShadow, "follow", "verdict: coarse shadow (follow)")
    wrap(stepper, "newton_continued", "verdict: coarse shadow by Newton (newton_continued)")
    c0 = time.process_time()
    res = sweeps.sweep(builtin_scene("tent"), "h", np.linspace(0, 2, 51), directions="up-down", progress=False,
                       verify=verify)
    total = time.process_time() - c0
    s = res.summary_dict()
    return {"verify": verify, "total": total, "solves": s["substeps"], "regimes": s["regimes"],
            "jumps": [(j["value"], j["direction"]) for j in s["branch_jumps"]],
            "stages": {k: {"calls": n, "cpu": t} for k, (n, t) in sorted(T.items())}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--child", choices=("0", "1"), default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child is not None:
        print(json.dumps(_child(args.child == "1")))
        return 0
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    best = {}
    for k in range(args.repeat):
        for v in ("1", "0"):
            proc = subprocess.run([sys.executable, __file__, "--child", v], env=env, capture_output=True, text=True,
                                  check=True)
            got = json.loads(proc.stdout.strip().splitlines()[-1])
            print(f"[{k + 1}/{args.repeat}] verify={v}: {got['total']:.3f} s CPU", file=sys.stderr)
            if v not in best or got["total"] < best[v]["total"]:
                best[v] = got
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "profile_main.json").write_text(json.dumps({"repeat": args.repeat, "runs": best}, indent=2))
    on, off = best["1"], best["0"]
    labels = sorted(set(on["stages"]) | set(off["stages"]))
    lines = [f"# Main job CPU by stage (fastest of {args.repeat} fresh processes each; inclusive, overlapping)", "",
             f"verify=True: {on['total']:.3f} s CPU, {on['solves']} step solves; verify=False: {off['total']:.3f} s; "
             f"jumps {on['jumps']}", "",
             "| stage | calls (verify) | CPU s (verify) | share | calls (no verify) | CPU s (no verify) |",
             "|---|---|---|---|---|---|"]
    for lab in labels:
        a, b = on["stages"].get(lab, {"calls": 0, "cpu": 0.0}), off["stages"].get(lab, {"calls": 0, "cpu": 0.0})
        lines.append(f"| {lab} | {a['calls']} | {a['cpu']:.3f} | {100 * a['cpu'] / on['total']:.0f} % | "
                     f"{b['calls']} | {b['cpu']:.3f} |")
    (OUT / "profile_main.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    from eqopt.plot import new_figure
    fig = new_figure(8.0, 0.35 * len(labels) + 1.5)
    ax = fig.add_subplot(1, 1, 1)
    ax.barh(labels, [on["stages"].get(lab, {"cpu": 0.0})["cpu"] for lab in labels], color="tab:blue",
            label=f"verify=True (total {on['total']:.2f} s)")
    ax.barh(labels, [off["stages"].get(lab, {"cpu": 0.0})["cpu"] for lab in labels], height=0.35, color="tab:orange",
            label=f"verify=False (total {off['total']:.2f} s)")
    ax.set_xlabel("CPU s (inclusive)")
    ax.tick_params(axis="y", labelsize=7)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "profile_main.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
