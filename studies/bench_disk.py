"""Obstacle (disk) contact against the same string suspended, before and after, in one run (not a test).

Run:  python studies/bench_disk.py --baseline DIR [--tree NAME=DIR ...] [--repeat K] [--quick] [--orders-only]
      python studies/bench_disk.py --profile

``DIR`` is a source tree of the previous code (e.g. ``git archive main | tar -x -C /tmp/base``); without it
only this tree is measured.  The cases are those of ``studies/bench_scaling.py`` (its child script, one fresh
process per (tree, case, N), the CPU time of one default ``solve()`` after a warm-up at N = 100): "obstacle",
the catenary L = 1.5 on Disk((0.35, -0.45), 0.15), against "g", the same string without the disk, at
N = 10^3 ... 10^5.  Trees, cases and repeats are interleaved (every sample of one N sees the same minutes of
the shared machine); the median CPU time of the K repeats is kept.  Written: the ratio obstacle / g per N and
tree, and whether the answers agree (contact nodes, touchdowns, reactions, stability verdict).

The reactions' convergence with N: the discrete reactions (this tree, N = 1000 ... 64000) against the
continuum draped catenary (:func:`eqopt.solvers.drape.drape`: catenary - arc - catenary solved to 1e-12),
the error's log-log slope (2 expected: O(1/N^2)), and the touchdowns' error likewise.

Writes ``studies/output/bench_disk.md``, ``.json`` and ``.png`` (ratios against N; reaction error against N).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"
sys.path.insert(0, str(ROOT / "studies"))
from bench_scaling import _median_sample as median, run_case, slope  # noqa: E402  (one fresh process per case)

CASES = ("g", "obstacle")
DISK = ((0.35, -0.45), 0.15)


def agree(a: dict, b: dict) -> str:
    """How two trees' answers of one (case, N) compare: the largest differences of reactions and touchdowns."""
    if a.get("status") != "solved" or b.get("status") != "solved":
        return "-"
    dr = float(np.max(np.abs(np.array(a["reactions"]) - np.array(b["reactions"]))))
    dt = float(np.max(np.abs(np.array(a["touchdown_s"]) - np.array(b["touchdown_s"])), initial=0.0)) \
        if len(a["touchdown_s"]) == len(b["touchdown_s"]) else float("inf")
    same = a["contact_nodes"] == b["contact_nodes"] and a["stability"] == b["stability"]
    ea, eb = a.get("smallest_eigenvalue"), b.get("smallest_eigenvalue")
    ev = f"; smallest eigenvalue {ea:.6g} against {eb:.6g} ({abs(ea - eb) / abs(eb):.1e} of it)" \
        if ea is not None and eb is not None else ""
    return f"{'same' if same else 'DIFFERENT'} contact nodes / verdict; reactions {dr:.1e}, touchdowns {dt:.1e}" + ev


def orders(Ns=(1000, 2000, 4000, 8000, 16000, 32000, 64000)) -> dict:
    """Reaction and touchdown errors of this tree's discrete answers against the continuum drape."""
    sys.path.insert(0, str(ROOT))
    import eqopt
    from eqopt import Disk, Gravity, Scene
    from eqopt.solvers.drape import drape
    ref = drape(1.0, 1.5, (1.0, 0.0), *DISK)
    (hl, vl), (hr, vr) = ref.reactions()
    rows = []
    for N in Ns:
        r = eqopt.solve(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=N, obstacles=[Disk(*DISK)]))
        err = np.abs(np.array([*r.reactions.left, *r.reactions.right]) - np.array([hl, vl, hr, vr]))
        td = np.abs(np.array([t.s for t in r.touchdowns]) - np.array(ref.touchdowns))
        rows.append(dict(N=N, reaction_errors=err.tolist(), touchdown_errors=td.tolist(), method=r.message[:80]))
    out = dict(reference=dict(reactions=[[hl, vl], [hr, vr]], touchdowns=list(ref.touchdowns)), rows=rows)
    out["slopes"] = [slope(Ns, [row["reaction_errors"][k] for row in rows]) for k in range(4)]
    out["touchdown_slope"] = slope(Ns, [max(row["touchdown_errors"]) for row in rows])
    return out


PROFILE_CHILD = r"""
import cProfile, io, pstats, sys, time
sys.path.insert(0, {root!r})
import eqopt
from eqopt import Disk, Gravity, Scene
scene = lambda N: Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=N,
                        obstacles=[Disk((0.35, -0.45), 0.15)] if {case!r} == "obstacle" else [])
eqopt.solve(scene(100))
s = scene({N})
pr = cProfile.Profile(time.process_time)
pr.enable()
r = eqopt.solve(s)
pr.disable()
out = io.StringIO()
pstats.Stats(pr, stream=out).sort_stats("cumulative").print_stats(40)
print("stability", r.stability.verdict, "-", r.stability.method, "; route:", r.message[:100])
print(out.getvalue())
"""


def profile(runs=(("obstacle", 10000), ("obstacle", 100000), ("g", 100000))) -> str:
    """cProfile (process time) of one default solve of this tree per (case, N): a fresh process after a warm-up at
    N = 100; the suspended "g" at 10^5 shows what the disk's solve adds."""
    import subprocess
    text = []
    for case, N in runs:
        run = subprocess.run([sys.executable, "-c", PROFILE_CHILD.format(root=str(ROOT), case=case, N=N)],
                             capture_output=True, text=True, timeout=600)
        text.append(f"=== {case} N={N}: one default solve after a warm-up at N = 100 (cProfile with process "
                    f"time; sorted by cumulative)\n" + run.stdout + run.stderr[-2000:])
    return "\n".join(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, default=None, help="source tree of the previous code")
    ap.add_argument("--tree", action="append", default=[], metavar="NAME=DIR",
                    help="a further source tree measured alongside (e.g. a variant of this one)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="N up to 10^4")
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--orders-only", action="store_true", help="only the reactions' convergence")
    ap.add_argument("--profile", action="store_true",
                    help="only profiles of this tree (disk at N = 1e4, 1e5; suspended at 1e5): bench_disk_profile.txt")
    args = ap.parse_args(argv)
    if args.profile:
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / "bench_disk_profile.txt").write_text(profile())
        return
    Ns = [1000, 3000, 10000] + ([] if args.quick else [30000, 100000])
    trees = {"after": ROOT} | {name: Path(d).resolve() for name, d in (t.split("=", 1) for t in args.tree)} \
        | ({"before": args.baseline.resolve()} if args.baseline else {})
    OUT.mkdir(parents=True, exist_ok=True)
    res = {}
    if not args.orders_only:
        for N in Ns:
            samples = {(t, c): [] for t in trees for c in CASES}
            for _ in range(max(args.repeat, 1)):
                for t, root in trees.items():
                    for c in CASES:
                        samples[t, c].append(run_case(c, N, args.timeout, root))
            for key, s in samples.items():
                res[f"{key[0]}|{key[1]}|{N}"] = median(s)
                r = res[f"{key[0]}|{key[1]}|{N}"]
                print(f"{key[0]:6s} {key[1]:8s} N={N:6d} cpu {r.get('cpu', float('nan')):.3f} s {r['status']} "
                      f"{r.get('message', '')[:70]}", flush=True)
    conv = orders()
    (OUT / "bench_disk.json").write_text(json.dumps(dict(runs=res, orders=conv), indent=1))

    def cpu(t, c, N):
        r = res.get(f"{t}|{c}|{N}", {})
        return r["cpu"] if r.get("status") == "solved" else None
    lines = ["# Disk contact against the same string suspended: before and after", "",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores (shared); `python studies/bench_disk.py"
             f"{' --baseline DIR' if args.baseline else ''}{''.join(' --tree ' + t for t in args.tree)} "
             f"--repeat {args.repeat}`; CPU seconds of one default "
             "`solve()` in a fresh process after a warm-up at N = 100, median of the repeats, trees interleaved.", ""]
    if res:
        lines += ["| obstacle / g (CPU) | " + " | ".join(f"N = {N}" for N in Ns) + " |", "|---|" + "---|" * len(Ns)]
        for t in trees:
            lines.append(f"| {t} | " + " | ".join(f"{cpu(t, 'obstacle', N) / cpu(t, 'g', N):.2f}"
                                                 if cpu(t, 'obstacle', N) and cpu(t, 'g', N) else "-" for N in Ns)
                         + " |")
        lines += ["", "| tree | case | " + " | ".join(f"N = {N}" for N in Ns) + " |", "|---|---|" + "---|" * len(Ns)]
        for t in trees:
            for c in CASES:
                lines.append(f"| {t} | {c} | " + " | ".join(f"{cpu(t, c, N):.3g} s" if cpu(t, c, N) else "-"
                                                           for N in Ns) + " |")
        if "before" in trees:
            lines += ["", "Answers, after against before (obstacle):", ""]
            lines += [f"- N = {N}: " + agree(res[f"after|obstacle|{N}"], res[f"before|obstacle|{N}"]) for N in Ns]
            lines += [f"- N = {N}: route after: {res[f'after|obstacle|{N}'].get('message', '')[:110]}" for N in Ns]
    lines += ["", "Reactions against the continuum drape (catenary - arc - catenary; reference left "
              f"{conv['reference']['reactions'][0]}, right {conv['reference']['reactions'][1]}):", "",
              "| N | error H_left | V_left | H_right | V_right | largest / l^2 | touchdowns | touchdowns / l |",
              "|---|---|---|---|---|---|---|---|"]
    for row in conv["rows"]:
        l = 1.5 / row["N"]
        lines.append(f"| {row['N']} | " + " | ".join(f"{e:.2e}" for e in row["reaction_errors"])
                     + f" | {max(row['reaction_errors']) / l ** 2:.3f} | {max(row['touchdown_errors']):.2e} | "
                     f"{max(row['touchdown_errors']) / l:.3f} |")
    lines.append("| log-log slope | " + " | ".join(f"{s:.2f}" for s in conv["slopes"])
                 + f" | | {conv['touchdown_slope']:.2f} | |")
    lines += ["", "(l = L / N.  The reaction errors are O(l^2) with a coefficient that moves with where the "
              "touchdowns fall between two nodes, so the slope of a least-squares fit scatters about 2; the "
              "touchdowns are read to a fraction of a link.)"]
    (OUT / "bench_disk.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for t in trees:
        xs = [N for N in Ns if cpu(t, "obstacle", N) and cpu(t, "g", N)]
        ax1.semilogx(xs, [cpu(t, "obstacle", N) / cpu(t, "g", N) for N in xs], "o-", label=t)
    ax1.axhline(1.5, color="k", ls=":", label="goal 1.5")
    ax1.set_xlabel("N (links)")
    ax1.set_ylabel("CPU obstacle / suspended")
    ax1.legend()
    Nc = [row["N"] for row in conv["rows"]]
    for k, name in enumerate(("H left", "V left", "H right", "V right")):
        ax2.loglog(Nc, [row["reaction_errors"][k] for row in conv["rows"]], "o-", label=name)
    ax2.loglog(Nc, [max(row["touchdown_errors"]) for row in conv["rows"]], "s--", label="touchdowns")
    ax2.loglog(Nc, [1e-1 * (Nc[0] / N) ** 2 for N in Nc], "k:", label="1/N^2")
    ax2.set_xlabel("N (links)")
    ax2.set_ylabel("error against the continuum drape")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "bench_disk.png", dpi=110)


if __name__ == "__main__":
    main()
