"""Why the tent's contact branches converge at first order in N: the self-contact distance (issue 20 item 2).

The self-contact model keeps two nodes at least two links apart at a distance >= c l (c =
eqopt.tolerances.CONTACT_DISTANCE = 1, l = L/N): the discrete problem is a string of thickness d = c l, which
shrinks with N.  The zipper branches (the string's two halves in contact as a double strand) depend on d, so at
c = 1 their special points move with d = L/N: first order.  Held at a fixed thickness d (c = d N / L, so
c grows with N), a special point converges at the discretisation's own rate.  The model has no scene field
for c: each (N, c) runs in its own process with the module constant set (c is read whenever a constraint
set or a compiled problem is built, so one process per value keeps compiled caches consistent).  c is kept
in [1, 1.4]: below 1 two strands can interleave between nodes (the half-link offset of the offset zipper
then costs no separation at c = 1/2, a different contact geometry); from c ~ 1.6 the (i, i + 2) pairs
limit the angle between consecutive links (2 l cos(theta / 2) >= c l, theta <= 75 deg at c = 1.6), a
bending stiffness the string does not have.

Measured per (N, c): the symmetric trace from h/g = 0 (sagging string -> symmetric zipper: first contact,
branch point, fold) and the offset zipper switched onto at the branch point (its fold: the up-jump).
Families: c = 1 at N = 50, 100, 200 (the tent_complete table), and fixed d = 0.03, 0.025, 0.01875, 0.015 each
at c = 1, 1.2, 1.4.  Orders from three N (not doubling: the order p solves (f1 - f2) / (f2 - f3) =
(N1^-p - N2^-p) / (N2^-p - N3^-p)), continuum estimates by Richardson extrapolation with the measured order,
error bars by Roache's grid convergence index (factor 1.25 on the last correction).

Writes studies/output/tent_thickness.json and .png; caches each worker's result under
studies/output/tent_thickness/ (one JSON file per (N, c); delete to recompute).

Run:  python studies/tent_thickness.py            (~15 min on the shared machine, uncached)
      python studies/tent_thickness.py --worker N c   (one measurement, JSON on stdout)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CACHE = OUT / "tent_thickness"
L_RATIO = 1.5
C_FIXED_D = (1.0, 1.2, 1.4)
#: N = 1.5 c / d is even for c = 1, 1.2, 1.4 (odd N has no middle node: another symmetric structure, whose
#: first contact and branch point differ, e.g. N = 75: branch point 0.660 below its first contact 0.712)
THICKNESSES = (0.03, 0.025, 0.01875, 0.015)
STRING_NS = (50, 100, 200)
#: Roache's safety factor of the grid convergence index with three grids and a measured order
GCI_FACTOR = 1.25
#: at fixed N the thickness varied by c: the special points' slope in d at one resolution
FIXED_N = {100: (1.0, 1.2, 1.4)}
KEYS = ("offset zipper fold", "symmetric zipper fold", "symmetric zipper branch point", "first contact")


def measure(N, c):
    """The special points at N links and contact distance c l (this process's CONTACT_DISTANCE set to c)."""
    import eqopt
    from eqopt import tolerances as tol
    from eqopt.continuation import trace
    tol.CONTACT_DISTANCE = float(c)
    sc = eqopt.builtin_scene("tent").replace(segments=N, length=L_RATIO)
    t0 = time.perf_counter()
    sym = trace(sc, "h", 0.0, 2.0, ds=0.05, ds_max=0.15, max_points=600, max_folds=1, stability=False)
    first = next((e.value for e in sym.events if "self-contact" in e.detail), None)
    bps = [b for b in sym.branch_points if first is not None and b.value > first]
    off = trace(sc, "h", 0.0, 2.0, ds=0.02, ds_max=0.1, max_points=600, branch_from=bps[0], sense=1,
                max_folds=1, stability=False) if bps else None
    return {"N": N, "c": c, "d": c * L_RATIO / N, "first contact": first,
            "symmetric zipper branch point": bps[0].value if bps else None,
            "symmetric zipper fold": sym.folds[0].value if sym.folds else None,
            "offset zipper fold": off.folds[0].value if off is not None and off.folds else None,
            "symmetric trace end": f"{sym.status}: {sym.message}",
            "offset trace end": f"{off.status}: {off.message}" if off is not None else None,
            "seconds": time.perf_counter() - t0}


def run(N, c):
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"N{N}_c{c:g}.json"
    if path.exists():
        return json.loads(path.read_text())
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    out = subprocess.run([sys.executable, __file__, "--worker", str(N), repr(float(c))], capture_output=True,
                         text=True, env=env, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    path.write_text(json.dumps(row))
    return row


def order(ns, f):
    """(order p, Richardson estimate, GCI error bar) from three values at increasing N (any ratios)."""
    (n1, n2, n3), (f1, f2, f3) = ns, f
    if None in f:
        return None
    d1, d2 = f1 - f2, f2 - f3
    if d1 == 0 or d2 == 0 or d1 * d2 < 0:
        return dict(order=None, estimate=None, error_bar=None, note="not monotone in N")
    q = d1 / d2

    def gap(p):
        return (n1 ** -p - n2 ** -p) / (n2 ** -p - n3 ** -p) - q
    try:
        p = brentq(gap, 0.05, 12.0)
    except ValueError:
        return dict(order=None, estimate=None, error_bar=None, note=f"no order in [0.05, 12] (ratio {q:.3g})")
    corr = (f3 - f2) / ((n3 / n2) ** p - 1.0)   # f(n3) - f(inf) = -corr for f = f_inf + A n^-p
    return dict(order=p, estimate=f3 + corr, error_bar=GCI_FACTOR * abs(corr))


def analyse(rows):
    by = {(r["N"], r["c"]): r for r in rows}
    fam = {"c = 1 (d = L/N)": [(N, 1.0) for N in STRING_NS]}
    for d in THICKNESSES:
        fam[f"d = {d:g}"] = [(int(round(c * L_RATIO / d)), c) for c in C_FIXED_D]
    out = {}
    for name, pts in fam.items():
        ns = [n for n, _c in pts]
        out[name] = {k: dict(values=[by[p][k] for p in pts], N=ns, c=[c for _n, c in pts],
                             **(order(ns, [by[p][k] for p in pts]) or {})) for k in KEYS}
    # the fixed-d continuum estimates against d: a line through them, its value at d = 0
    lines = {}
    for k in KEYS:
        pts = [(d, out[f"d = {d:g}"][k].get("estimate")) for d in THICKNESSES]
        pts = [(d, v) for d, v in pts if v is not None]
        if len(pts) >= 3:
            A = np.column_stack([np.ones(len(pts)), [d for d, _v in pts]])
            y = np.array([v for _d, v in pts])
            coef, res, *_ = np.linalg.lstsq(A, y, rcond=None)
            resid = y - A @ coef
            lines[k] = dict(d=[d for d, _v in pts], estimates=list(y), intercept=float(coef[0]),
                            slope=float(coef[1]), max_residual=float(np.max(np.abs(resid))))
    at_n = {}
    for N, cs in FIXED_N.items():
        for k in KEYS:
            pts = [(c * L_RATIO / N, by[(N, c)][k]) for c in cs if by[(N, c)][k] is not None]
            if len(pts) == 3:
                (d1, f1), (d2, f2), (d3, f3) = pts
                slope = (f3 - f1) / (d3 - d1)
                curv = 2 * ((f3 - f2) / (d3 - d2) - (f2 - f1) / (d2 - d1)) / (d3 - d1)
                at_n[f"N = {N}: {k}"] = dict(d=[d for d, _f in pts], values=[f for _d, f in pts], slope=slope,
                                            second_derivative=curv,
                                            linear_misfit=float(f2 - (f1 + slope * (d2 - d1))))
    # the c = 1 string's change from N = 100 to 200 against what the thickness alone (N = 100's slope) predicts
    split = {}
    for k in KEYS:
        key = f"N = 100: {k}"
        if key in at_n and by[(100, 1.0)][k] is not None and by[(200, 1.0)][k] is not None:
            seen = by[(200, 1.0)][k] - by[(100, 1.0)][k]
            split[k] = dict(change_c1_N100_to_200=seen,
                            thickness_part=at_n[key]["slope"] * (by[(200, 1.0)]["d"] - by[(100, 1.0)]["d"]))
    return fam, out, lines, at_n, split


def figure(rows, out, lines, path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from eqopt.plot import _finish, new_figure
    fig = new_figure(13, 4.4)
    axes = fig.subplots(1, 3)
    ns = sorted({r["N"] for r in rows})
    from matplotlib import colormaps
    cmap = {N: colormaps["viridis"](k / max(len(ns) - 1, 1)) for k, N in enumerate(ns)}
    for ax, k in zip(axes, ("offset zipper fold", "symmetric zipper branch point", "first contact")):
        c1 = sorted((r["d"], r[k]) for r in rows if r["c"] == 1.0 and r["N"] in STRING_NS and r[k] is not None)
        if c1:
            ax.plot(*zip(*c1), "k-", lw=0.8, label="c = 1 (d = L/N): N = 200, 100, 50")
        for d in THICKNESSES:
            r = out[f"d = {d:g}"][k]
            pts = [(d, v) for v in r["values"] if v is not None]
            if pts:
                ax.plot(*zip(*pts), ":", color="0.6", lw=0.8)
            if r.get("estimate") is not None:
                ax.errorbar([d], [r["estimate"]], yerr=[r["error_bar"]], fmt="k*", ms=7, capsize=3,
                            label="fixed d: Richardson estimate" if d == THICKNESSES[0] else None)
        for N in ns:
            pts = [(r["d"], r[k]) for r in rows if r["N"] == N and r[k] is not None]
            ax.plot(*zip(*pts), "o", ms=4, color=cmap[N], label=f"N = {N}") if pts else None
        title = k
        if k in lines:
            dd = np.linspace(0.0, max(THICKNESSES), 20)
            ax.plot(dd, lines[k]["intercept"] + lines[k]["slope"] * dd, "r--", lw=0.8,
                    label="line through the fixed-d estimates")
            title += f"\nline at d = 0: {lines[k]['intercept']:.4f}"
        r1 = out["c = 1 (d = L/N)"][k]
        if r1.get("estimate") is not None:
            ax.errorbar([0.0], [r1["estimate"]], yerr=[r1["error_bar"]], fmt="rs", ms=5, capsize=3,
                        label="c = 1: Richardson estimate (d -> 0)")
            title += f"; c = 1 Richardson: {r1['estimate']:.4f} +- {r1['error_bar']:.2g}"
        ax.set_xlabel("contact distance d = c l (x0)")
        ax.set_title(title, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("h/g")
    axes[0].legend(fontsize=5.5, ncol=2, loc="upper right")
    fig.suptitle("tent g - h, L/x0 = 1.5: special points against the self-contact distance d (c = d N / L in [1, 1.4])",
                 fontsize=10)
    fig.tight_layout()
    _finish(fig, path)


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--worker":
        print(json.dumps(measure(int(sys.argv[2]), float(sys.argv[3]))), flush=True)
        return
    jobs = [(N, 1.0) for N in STRING_NS] + [(int(round(c * L_RATIO / d)), c) for d in THICKNESSES
                                             for c in C_FIXED_D] + [(N, c) for N, cs in FIXED_N.items() for c in cs]
    rows = []
    for N, c in dict.fromkeys(jobs):
        rows.append(run(N, c))
        print(json.dumps(rows[-1]), flush=True)
    fam, out, lines, at_n, split = analyse(rows)
    doc = dict(L_over_x0=L_RATIO, contact_distance_model="nodes >= 2 links apart keep >= c l", runs=rows,
               families={k: [list(p) for p in v] for k, v in fam.items()}, convergence=out,
               fixed_d_estimates_vs_d=lines, fixed_n_vs_d=at_n, c1_change_split=split, gci_factor=GCI_FACTOR)
    (OUT / "tent_thickness.json").write_text(json.dumps(doc, indent=1))
    figure(rows, out, lines, OUT / "tent_thickness.png")
    for name, res in out.items():
        for k, r in res.items():
            print(name, k, r)
    print(json.dumps(dict(lines=lines, at_n=at_n, split=split), indent=1))


if __name__ == "__main__":
    main()
