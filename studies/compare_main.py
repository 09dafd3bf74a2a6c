"""The main job's answers of this tree against another revision's: what a speed change must leave unchanged.

The job is ``bench_release.py``'s "main job" (``sweep(builtin_scene('tent'), 'h', linspace(0, 2, 51),
directions='up-down')``, the default verdicts).  Both trees run it in a fresh child process (the baseline exported
with ``git archive``, as ``bench_release.py`` does); compared are the summary's point count, statuses, regimes and
jumps (value, direction, events), every labelled point's verdict (regime, confidence, agreement with the theory,
artefact, the resolutions compared, which kinks persist), and at every point the status, regime, number of kinks
and the kink nodes, the contact count, and the shape: the largest node distance in x0 directly and against the baseline's mirror image
(the tent is mirror-symmetric: where the self-contact state breaks the symmetry, which of the two mirror images a
sweep follows is picked by round-off, so a change of the numerical path may follow the other one).  Shapes count
as the same within the duplicate distance of :mod:`eqopt.discovery.distance` (0.1 link lengths).

Writes ``studies/output/compare_main.json`` and ``.md`` (no timing: this is about answers, not speed).

Run: ``python studies/compare_main.py [--baseline REV] [--land on|off|auto] [--baseline-land ...] [--set
GROUP.field=value] [--tag TAG]`` (default ``main``; ``--land on`` compares the sweeps with ``land=True``, whose landed
states must match too; ``--land default --baseline-land on`` this tree's default against the baseline's
``land=True``; ``--set`` changes a setting of :mod:`eqopt.solvers.settings` in this tree's run, to measure one change
alone)
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"
sys.path.insert(0, str(ROOT / "studies"))

CHILD = r"""
import pickle, sys, warnings
warnings.simplefilter("ignore")
import numpy as np
from eqopt.scene import builtin_scene
import eqopt.continuation.sweeps as sweeps
import ast, dataclasses
import eqopt.solvers.settings as settings
for item in sys.argv[3:]:   # --set GROUP.field=value: an algorithm setting changed in this tree's run
    name, value = item.split("=", 1)
    group, fld = name.split(".")
    setattr(settings, group, dataclasses.replace(getattr(settings, group), **{fld: ast.literal_eval(value)}))
kw = {} if sys.argv[2] == "default" else {"land": {"on": True, "off": False}.get(sys.argv[2], sys.argv[2])}
verdicts = []
_stage = sweeps.verdict_stage
def _recorded(step, options, **kw):   # each labelled point's verdict, in sweep order
    r = _stage(step, options, **kw)
    v = r.verdict
    verdicts.append(None if v is None else {
        "regime": v.regime.value, "confidence": v.confidence.value, "agrees": v.agrees_with_theory,
        "artefact": v.artefact, "levels": [lv.segments for lv in v.levels],
        "physical_kinks": [bool(k.physical) for k in v.kinks]})
    return r
sweeps.verdict_stage = _recorded
res = sweeps.sweep(builtin_scene('tent'), 'h', np.linspace(0, 2, 51), directions='up-down', progress=False, **kw)
pickle.dump({"summary": res.summary_dict(), "table": res.table(), "nodes": [p.nodes for p in res.points],
             "kinks": [p.kinks.tolist() for p in res.points], "verdicts": verdicts}, open(sys.argv[1], "wb"))
"""


def run_tree(tree: Path, dest: Path, land: str = "default", settings: tuple = ()) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    subprocess.run([sys.executable, "-c", CHILD, str(dest), land, *settings], env=env, check=True,
                   cwd=tempfile.gettempdir())
    with open(dest, "rb") as fh:
        return pickle.load(fh)


def compare(base: dict, cur: dict) -> dict:
    """Differences between two runs of the job (see the module docstring)."""
    from eqopt.discovery.distance import duplicate_distance
    from eqopt.scene import builtin_scene
    tent = builtin_scene("tent")
    segments, x0 = tent.segments, tent.x0
    sb, sc = base["summary"], cur["summary"]
    jumps = [[(j["value"], j["direction"], j["events"]) for j in s["branch_jumps"]] for s in (sb, sc)]
    out = {"summary": {k: sb[k] == sc[k] for k in ("points", "statuses", "regimes")} | {"jumps": jumps[0] == jumps[1]},
           "points": []}
    dup = out["duplicate_distance"] = duplicate_distance(tent)   # in x0
    for k, (rb, rc) in enumerate(zip(base["table"], cur["table"])):
        a, b = np.asarray(base["nodes"][k]), np.asarray(cur["nodes"][k])
        if a.shape != b.shape:
            out["points"].append({"index": k, "shape": "different sizes"})
            continue
        m = a[::-1].copy()
        m[:, 0] = x0 - m[:, 0]
        direct, mirror = (float(np.max(np.hypot(*(s - b).T))) / x0 for s in (a, m))
        mirrored = mirror < direct and direct > dup   # (a symmetric state is its own mirror image)
        kb = sorted(segments - np.asarray(base["kinks"][k], dtype=int)) if mirrored else sorted(base["kinks"][k])
        diff = {f: (rb[f], rc[f]) for f in ("status", "regime", "kinks", "contacts", "branch_jump", "events")
                if rb[f] != rc[f]}
        if kb != sorted(cur["kinks"][k]):
            diff["kink nodes"] = (kb, sorted(cur["kinks"][k]))
        if diff or min(direct, mirror) > dup or mirrored:
            out["points"].append({"index": k, "value": rb["value"], "direction": rb["direction"], "diff": diff,
                                  "distance": direct, "mirror_distance": mirror, "same_shape": min(direct, mirror) <= dup})
    # the verdicts (regime, confidence, agreement with the theory, artefact, resolutions compared, which kinks
    # persist); None where a run recorded none (an older tree's pickle)
    vb, vc = base.get("verdicts"), cur.get("verdicts")
    out["summary"]["verdicts"] = vb is None or vc is None or vb == vc
    out["verdict_differences"] = [] if vb is None or vc is None else [
        {"at": k, "base": a, "current": b} for k, (a, b) in enumerate(zip(vb, vc)) if a != b] + (
        [{"at": "count", "base": len(vb), "current": len(vc)}] if len(vb) != len(vc) else [])
    out["largest_distance"] = max((min(p.get("distance", 0.0), p.get("mirror_distance", 0.0)) for p in out["points"]),
                                  default=0.0)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", default="main", help="git revision to compare with (default main)")
    ap.add_argument("--land", choices=("default", "on", "off", "auto"), default="default",
                    help="this tree's sweep's land= (default: the tree's own default); writes "
                         "compare_main_land_<LAND>.json and .md (with --baseline-land: _vs_<BASELINE-LAND>)")
    ap.add_argument("--baseline-land", choices=("default", "on", "off", "auto"), default=None,
                    help="the baseline's land= (default: the same as --land; 'auto' needs a baseline that has it)")
    ap.add_argument("--set", action="append", default=[], metavar="GROUP.field=value",
                    help="an algorithm setting of eqopt.solvers.settings changed in this tree's run (repeatable), e.g. "
                         "NLP.keep_acceptable=False: a change measured alone")
    ap.add_argument("--tag", default="", help="suffix of the output files (compare_main_TAG.json, .md)")
    args = ap.parse_args(argv)
    base_land = args.land if args.baseline_land is None else args.baseline_land
    from bench_release import export
    with tempfile.TemporaryDirectory() as tmp:
        base = run_tree(export(args.baseline), Path(tmp) / "base.pkl", base_land)
        cur = run_tree(ROOT, Path(tmp) / "cur.pkl", args.land, tuple(args.set))
    res = compare(base, cur)
    OUT.mkdir(parents=True, exist_ok=True)
    name = "compare_main" if args.land == "default" and base_land == "default" else f"compare_main_land_{args.land}"
    if base_land != args.land:
        name += f"_vs_{base_land}"
    name += f"_{args.tag}" if args.tag else ""
    (OUT / f"{name}.json").write_text(json.dumps({"baseline": args.baseline, "land": args.land,
                                                  "baseline_land": base_land, "set": args.set, **res}, indent=2,
                                                 default=str))
    lines = [f"# The main job's answers: this tree (land={args.land}) against {args.baseline} (land={base_land})"
             + (f" (this tree with {', '.join(args.set)})" if args.set else ""), "",
             "summary: " + ", ".join(f"{k} {'same' if v else 'DIFFERENT'}" for k, v in res["summary"].items()),
             f"shapes the same within the duplicate distance {res['duplicate_distance']:.3g} x0 (directly or mirrored) "
             f"at every point: {all(p.get('same_shape', False) for p in res['points'])}; largest distance "
             f"{res['largest_distance']:.3g} x0", "",
             "| index | h/g | direction | distance x0 | mirrored x0 | differences |", "|---|---|---|---|---|---|"]
    for p in res["points"]:
        lines.append(f"| {p['index']} | {p.get('value', '')} | {p.get('direction', '')} | {p.get('distance', 0):.3g} | "
                     f"{p.get('mirror_distance', 0):.3g} | {p.get('diff', p.get('shape'))} |")
    lines += ["", f"verdicts: {len(res['verdict_differences'])} differences"] + [
        f"- {d['at']}: {d['base']} -> {d['current']}" for d in res["verdict_differences"]]
    (OUT / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:4]))
    same = all(res["summary"].values()) and all(p.get("same_shape", False) and not p.get("diff") for p in res["points"])
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
