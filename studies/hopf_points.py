"""Hopf (flutter) points of the follower loads p and w along traced branches, with eigenvalue evidence.

For each branch (L/x0 = 1.5): the g - p arch traced down from p/g = 1.7 towards the upward wedge at 1.5; the
g - w hanging catenary traced up from w/g = 0.5 to just below its first slack link (1.0038 at N = 50); the
g - w inverted catenary traced down from w/g = 4.5 to just above its end links' slackening (2.585 at N = 50);
and, as the conservative control, the g - h arch from h/g = 2.5 through its branch point at 1.5.  On each,
``hopf_scan`` with the inextensible (constrained) linearisation and with the bead model's own (EA = 1000),
undamped and with the bead model's damping (gamma = 2).  For the bead model's damped Hopf points, direct bead
simulations at the trace points 0.015 on either side measure the growth rate of a small perturbation along
the critical mode (envelope of the deviation from the bead equilibrium) against the linear Re s.

Writes studies/output/hopf_points.png (max Re s along each branch for the four linearisations, the points
found, the spectrum's sensitivity to round-off) and studies/output/hopf_points.json (the points: value,
frequency, accuracy, uncertainty from round-off, reliable; the simulation checks; timings).

Run:  python studies/hopf_points.py [--quick]   (--quick: N = 50 only)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # dense eigensolvers: BLAS threads only contend here
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import trace  # noqa: E402
from eqopt.continuation.hopf import LinearModel, hopf_scan  # noqa: E402
from eqopt.dynamics.linear import simulated_growth  # noqa: E402
from eqopt.plot import _finish, new_figure  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
QUICK = "--quick" in sys.argv
NS = (50,) if QUICK else (50, 100)


def scene(N):
    return eqopt.builtin_scene("tent").replace(segments=N, self_contact=False, load=eqopt.Load(g=1.0))


BRANCHES = {   # name: (parameter, start, stop, step)
    "g - p arch": ("p", 1.7, 1.5, 0.005),
    "g - w hanging catenary": ("w", 0.5, 1.003, 0.005),
    "g - w inverted catenary": ("w", 4.5, 2.59, 0.02),
    "g - h arch (conservative)": ("h", 2.5, 1.3, 0.02),
}


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    results, scans = {}, {}
    for N in NS:
        for name, (par, a, b, ds) in BRANCHES.items():
            if N > 50 and not name.startswith("g - p"):
                continue
            t = time.perf_counter()
            tr = trace(scene(N), par, a, b, ds=ds, ds_max=ds, max_points=400, stability=False)
            t_trace = time.perf_counter() - t
            key = f"{name}, N = {N}"
            rows = {"trace": {"status": tr.status, "message": tr.message, "points": len(tr),
                              "special": [(s.kind, s.value) for s in tr.special], "seconds": t_trace}}
            for model in LinearModel:
                for damping in (0.0, None):
                    t = time.perf_counter()
                    sc = hopf_scan(tr, damping, model=model)
                    label = f"{model.name.lower()}, {'undamped' if damping == 0.0 else 'damped (gamma = 2)'}"
                    scans[(key, label)] = sc
                    rows[label] = {"seconds": time.perf_counter() - t, "divergences": list(sc.divergences),
                                   "max_growth_rate": float(np.nanmax(sc.growth_rate)),
                                   "points": [{"kind": p.kind.name, "value": p.value, "frequency": p.frequency,
                                               "accuracy": p.accuracy, "uncertainty": p.uncertainty,
                                               "reliable": p.reliable, "located": p.located} for p in sc.points]}
                    if model is LinearModel.BEAD and damping is None and sc.points and N == 50:
                        hp = sc.points[0]
                        checks = []
                        for side in (0.015, -0.015):
                            eq = min(tr.points, key=lambda q: abs(q.value - (hp.value + side))).equilibrium
                            pred, meas = simulated_growth(eq.scene, eq.nodes)
                            checks.append({"value": float(eq.scene.load.intensity(par) * -1), "predicted": pred,
                                           "measured": meas})
                        rows[label]["bead_simulations"] = checks
                    print(key, label, [(round(p.value, 6), round(p.frequency, 3), p.reliable) for p in sc.points],
                          flush=True)
            results[key] = rows
    (OUT / "hopf_points.json").write_text(json.dumps(results, indent=1, default=float))
    figure(scans)


def figure(scans):
    keys = sorted({k for k, _ in scans}, key=lambda k: (("N = 100" in k), k))
    fig = new_figure(12, 3.0 * len(keys))
    axes = fig.subplots(len(keys), 1, squeeze=False, gridspec_kw={"hspace": 0.6})[:, 0]
    for ax, key in zip(axes, keys):
        for (k, label), sc in scans.items():
            if k != key:
                continue
            line, = ax.plot(sc.values, sc.growth_rate, ".-", ms=2, lw=0.8, label=label)
            for p in sc.points:
                ax.plot([p.value], [0.0], "o" if p.reliable else "x", color=line.get_color(), ms=6)
            bad = sc.sensitivity > 1e-6
            if np.any(bad):
                ax.plot(sc.values[bad], sc.growth_rate[bad], "s", mfc="none", color=line.get_color(), ms=5)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(f"{key}: max Re s along the branch (o: located crossing, x: not reliable; "
                     "squares: spectrum moved > 1e-6 by round-off)", fontsize=8)
        ax.set_xlabel(key.split(",")[0][4] + "/g")
        ax.set_ylabel("max Re s")
        ax.legend(fontsize=6, loc="best")
    _finish(fig, OUT / "hopf_points.png")


if __name__ == "__main__":
    main()
