"""Is discover's state set a property of the scene, or of the round-off path?  Shift chains capped and uncapped.

The shift pass (:mod:`eqopt.discovery.shifts`) walks each stable state's contact blocks link by link; with a
cap of 8 steps (``search.MAX_SHIFT`` = 8, the default before) a long family is cut where the pass entered it,
and where it enters is decided by where the search's bead runs and Newton probes land first - a path that
round-off picks.  This study runs, each in its own process (a cold search), default ``discover`` (verify off:
the states, not their verdicts) of the tent (``eqopt.builtin_scene("tent")``, L/x0 = 1.5) at h/g 1.2 and 1.6,
N = 50 and 100, with

* the cap 8 and no cap (``MAX_SHIFT`` = None, the default now), and
* three round-off paths: as it is, and every Newton probe's start (``starts.probe_newton``: the bead shapes,
  the shifted and soft-mode starts) multiplied by (1 + 1e-15 z), z standard normal from seeds 1 and 2 - a
  change of the numerical path of the size a BLAS kernel or a rewritten expression makes.

For each case and cap the perturbed sets are compared with the unperturbed one (mirror-aware, within the
duplicate distance: kept / lost / gained), and the CPU time of the unperturbed search is recorded.

Writes studies/output/shift_chain_robustness.json and .png.
Run:  OPENBLAS_NUM_THREADS=1 python studies/shift_chain_robustness.py
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import pickle  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CASES = (("h", 1.2, 50), ("h", 1.6, 50), ("h", 1.2, 100), ("h", 1.6, 100))
CAPS = (8, None)
SEEDS = (None, 1, 2)
#: the relative size of the start perturbation (a few ulp)
PERTURB = 1e-15


def child(parameter, value, N, cap, seed, path):
    import time

    import numpy as np

    import eqopt
    from eqopt.continuation.sweeps import scene_at
    from eqopt.discovery import search, starts
    search.MAX_SHIFT = cap
    if seed is not None:
        rng = np.random.default_rng(seed)
        probe = starts.probe_newton

        def perturbed_probe(scene, nodes, tension, pairs=None, taut=None):
            X = np.asarray(nodes, dtype=float)
            X = X * (1.0 + PERTURB * rng.standard_normal(X.shape))
            X[[0, -1]] = np.asarray(nodes, dtype=float)[[0, -1]]
            return probe(scene, X, tension, pairs=pairs, taut=taut)
        for mod in (starts, search):
            if hasattr(mod, "probe_newton"):
                mod.probe_newton = perturbed_probe
        from eqopt.discovery import shifts
        shifts.probe_newton = perturbed_probe
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)
    eqopt.solve(sc)
    t = time.process_time()
    r = eqopt.discover(sc, verify=False)
    cpu = time.process_time() - t
    with open(path, "wb") as f:
        pickle.dump({"nodes": [s.result.nodes for s in r.states], "stable": [s.stable.value for s in r.states],
                     "cpu": cpu}, f)


def compare(sc, A, B):
    from eqopt.discovery.distance import duplicate_distance, state_distance
    tol = duplicate_distance(sc)
    kept = sum(any(state_distance(sc, a, b, mirror=True) <= tol for b in B) for a in A)
    gained = sum(not any(state_distance(sc, b, a, mirror=True) <= tol for a in A) for b in B)
    return {"kept": kept, "lost": len(A) - kept, "gained": gained}


def main():
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    import tempfile
    tmp = Path(tempfile.mkdtemp(prefix="shift_chain_robustness_"))   # the children's state sets (pickles)
    rows = []
    for parameter, value, N in CASES:
        sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)
        for cap in CAPS:
            got = {}
            for seed in SEEDS:
                path = tmp / f"{parameter}{value}_N{N}_cap{cap}_seed{seed}.pkl"
                subprocess.run([sys.executable, __file__, "--child", parameter, str(value), str(N), str(cap),
                                str(seed), str(path)], check=True, stderr=subprocess.DEVNULL)
                with open(path, "rb") as f:
                    got[seed] = pickle.load(f)
            base = got[None]
            row = {"case": f"g-{parameter} {value}, N = {N}", "cap": cap, "states": len(base["nodes"]),
                   "stable": base["stable"].count("stable"), "cpu": base["cpu"],
                   "perturbed": {str(s): {"states": len(got[s]["nodes"]), **compare(sc, base["nodes"], got[s]["nodes"])}
                                 for s in SEEDS if s is not None}}
            rows.append(row)
            print(row, flush=True)
    out = {"cases": rows, "perturbation": PERTURB, "load_average": os.getloadavg()}
    OUT.mkdir(exist_ok=True)
    (OUT / "shift_chain_robustness.json").write_text(json.dumps(out, indent=1))
    plot(out)


def plot(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = out["cases"]
    cases = sorted({r["case"] for r in rows}, key=[r["case"] for r in rows].index)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for k, cap in enumerate(CAPS):
        sub = [next(r for r in rows if r["case"] == c and r["cap"] == cap) for c in cases]
        x = range(len(cases))
        changed = [max(p["lost"] + p["gained"] for p in r["perturbed"].values()) for r in sub]
        axes[0].bar([i + 0.4 * k for i in x], changed, 0.4, label=f"cap {cap}")
        axes[1].bar([i + 0.4 * k for i in x], [r["states"] for r in sub], 0.4, label=f"cap {cap}")
    for ax, title in zip(axes, ("states lost + gained under a 1e-15 start perturbation (worst of 2 seeds)",
                                "states found (unperturbed)")):
        ax.set_xticks([i + 0.2 for i in range(len(cases))])
        ax.set_xticklabels(cases, rotation=20, fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "shift_chain_robustness.png", dpi=110)


if __name__ == "__main__":
    if "--child" in sys.argv:
        i = sys.argv.index("--child")
        p, v, n, cap, seed, path = sys.argv[i + 1:i + 7]
        child(p, float(v), int(n), None if cap == "None" else int(cap), None if seed == "None" else int(seed),
              path)
    elif "--plot" in sys.argv:
        plot(json.loads((OUT / "shift_chain_robustness.json").read_text()))
    else:
        main()
