"""Benchmark (not a test): eqopt.mooring.catenary against MoorPy's catenary on MoorPy's own test cases.

Run:  python studies/bench_mooring.py [--repeats N]

Needs MoorPy (the optional ``bench`` extra, ``pip install moorpy``); without it the script says so and stops.
Both codes run in this one process on the same inputs, in interleaved blocks of 10 calls: MoorPy's 10
``test_catenary_solutions`` cases, its ``symmetricU`` U line and its sloped-seabed line.  Per case: the median
wall time of one call (eqopt with ``nNodes=0`` against MoorPy with ``plots=0``, neither computing nodes,
MoorPy at the Tol of its tests, 1e-4 m, and at 1e-9 m; and both with their 20 profile nodes), the time ratio
MoorPy / eqopt, and the largest difference of the four end forces from eqopt's (which solves to round-off;
tests/test_mooring_catenary.py checks it against Irvine's closed form to 1e-10), relative to the largest
force.  Then a random sweep of 2000 lines as in the tests (heavy, buoyant, taut, slack, friction, raised ends)
counts where the two codes agree to 1e-6, and where they
do not, whether MoorPy's answer balances at all (horizontal forces without friction, vertical forces against
the suspended weight, an anchor on the seabed never pulled down).

Multi-segment lines and a system (``--multi-only`` runs just these): eqopt's ``multisegment`` (one Newton on
the fairlead tension) and ``solve_system`` (Newton on the free points) against MoorPy's ``System`` with one
``Line`` per segment and a free ``Point`` (mass or volume) at every joint (``solveEquilibrium`` from the same
starting positions every call, at its default position tolerance 0.05 m and at 1e-6 m), timed the same way;
force difference of the fairlead/anchor forces relative to the largest force, and of the joints' positions.
Written to ``studies/output/bench_mooring_multi.csv`` and ``.png``.

Writes ``studies/output/bench_mooring.csv`` and ``studies/output/bench_mooring.png``.
"""

from __future__ import annotations

import argparse
from collections import Counter
import contextlib
import csv
import gc
import io
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from eqopt.mooring import catenary  # noqa: E402
from eqopt.mooring.multiline import multisegment  # noqa: E402
from eqopt.mooring.system import make_system, solve_system  # noqa: E402
from test_mooring_catenary import INDATA  # noqa: E402  (MoorPy's cases, with their citation)

OUT = ROOT / "studies" / "output"

CASES = [(f"moorpy{i}", tuple(c[:5]), dict(CB=c[5], HF0=c[6], VF0=c[7])) for i, c in enumerate(INDATA)]
CASES += [("symmetricU", (100, 0, 130, 1e12, 100.0), dict(CB=-20)),
          ("sloped", (60, 40, 80, 1e12, 100.0), dict(CB=0, alpha=10))]


def timed(fs, repeats, block=10):
    """Median wall time per call of each function of ``fs``: blocks of ``block`` calls of one function, the
    blocks interleaved (f0 x10, f1 x10, ..., f0 x10, ...) so that the load of the shared machine falls on all
    alike while each block runs warm (as repeated calls in a mooring-system solve do), with the garbage
    collector off as in ``timeit``; returns the medians over the blocks and the last outputs."""
    ts = [[] for _ in fs]
    outs = [None] * len(fs)
    gc.collect()
    gc.disable()
    try:
        with contextlib.redirect_stdout(io.StringIO()):     # MoorPy prints on its retries
            for _ in range(max(1, repeats // block)):
                for i, f in enumerate(fs):
                    t = time.perf_counter()
                    for _ in range(block):
                        outs[i] = f()
                    ts[i].append((time.perf_counter() - t) / block)
    finally:
        gc.enable()
    return [float(np.median(t)) for t in ts], outs


def sweep(mcat, n=2000, seed=1):
    rng = np.random.default_rng(seed)
    agree = differ = moorpy_failed = 0
    why = Counter()
    for _ in range(n):
        L = rng.uniform(50, 1000)
        ang = rng.uniform(0.02, 1.55)
        chord = L * rng.uniform(0.5, 1.02)
        XF, ZF = chord * math.cos(ang), chord * math.sin(ang)
        EA = 10 ** rng.uniform(6, 11)
        W = 10 ** rng.uniform(0, 3.5) * (1 if rng.random() < 0.8 else -1)
        r = rng.random()
        CB = -1e4 if W < 0 else (0.0 if r < 0.4 else (rng.uniform(0, 2) if r < 0.7 else -rng.uniform(0, 300)))
        a = np.array(catenary(XF, ZF, L, EA, W, CB=CB)[:4])
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                res = mcat(XF, ZF, L, EA, W, CB=CB, Tol=1e-9, MaxIter=200)
            m, m_lbot = np.array(res[:4]), res[4]["LBot"]
        except Exception:
            moorpy_failed += 1
            continue
        if np.max(np.abs(a - m)) <= 1e-6 * np.max(np.abs(a)):
            agree += 1
            continue
        differ += 1
        # is MoorPy's answer an equilibrium at all?
        scale = np.max(np.abs(m[:4]))
        if CB <= 0 and abs(m[0] + m[2]) > 1e-6 * scale:
            why["horizontal imbalance (no friction)"] += 1
        elif abs(m[1] + m[3] + W * (L - m_lbot)) > 1e-6 * scale:
            why["vertical imbalance"] += 1
        elif CB >= 0 and m[1] < -1e-6 * scale:
            why["anchor on the seabed pulled down (line below the seabed)"] += 1
        else:
            why["other"] += 1
    return dict(n=n, agree=agree, differ=differ, moorpy_failed=moorpy_failed, moorpy_not_equilibrium=dict(why))


# ---- multi-segment lines and a system against MoorPy's System ----------------------------------------
_CWC = [(150.0, 800.0, 7.5e8), (200.0, 150.0, 2e8), (100.0, 1200.0, 5e8)]
_CB = [dict(joint=1, weight=40000.0), dict(joint=2, buoyancy=30000.0)]
#: (name, segments, point loads, XF, ZF, height of the anchor above the seabed, friction).  No friction case:
#: MoorPy 1.3's System resets a line's cb to 0 when its end A lies on the seabed (Line.staticSolve sets
#: ``self.cb = -depthA - self.rA[2]``), so friction is compared through its catenary() only (above).
MULTI = [("chain-wire-chain, clump+buoy", _CWC, _CB, 425.0, 120.0, 0.0, 0.0),
         ("suspended, raised anchor", _CWC, _CB, 400.0, 160.0, 20.0, 0.0),
         ("lazy wave (buoyant middle)", [(200.0, 1000.0, 8e8), (150.0, -300.0, 1e8), (150.0, 400.0, 3e8)], [],
          380.0, 150.0, 0.0, 0.0),
         ("5 segments, 2 clumps", [(100.0, 900.0, 7e8)] * 2 + [(150.0, 100.0, 1e8)] + [(100.0, 900.0, 7e8)] * 2,
          [dict(joint=2, weight=20000.0), dict(joint=4, weight=15000.0)], 480.0, 140.0, 0.0, 0.0),
         ("slack, clump in the hanging part", [(250.0, 800.0, 6e8), (40.0, 300.0, 1e8)], [dict(joint=1, weight=5e3)],
          150.0, 60.0, 0.0, 0.0)]
DEPTH = 200.0


def floats_system():
    """The system of eqopt/examples/mooring/system.toml (two anchors, two floats, three lines)."""
    from eqopt.mooring.files import read_mooring
    return read_mooring(ROOT / "eqopt" / "examples" / "mooring" / "system.toml").system


def line_system(segs, pts, XF, ZF, hA, CB):
    points = [dict(name="A", position=[0.0, -DEPTH + hA]), dict(name="B", position=[XF, -DEPTH + hA + ZF])]
    lines = [dict(name="line", start="A", end="B", segments=[dict(length=a, weight=b, EA=c) for a, b, c in segs],
                  points=pts)]
    return make_system(points, lines, depth=DEPTH, friction=CB)


def moorpy_system(system):
    """MoorPy's System for an eqopt system: one Line per segment, a free Point (mass or volume) at each joint,
    started on the chord; free eqopt points free in x and z."""
    import moorpy as mp
    ms = mp.System(depth=system.depth)
    g, rho = ms.g, ms.rho
    ids = {}
    for p in system.points:
        net = p.weight - p.buoyancy
        ms.addPoint(1 if p.fixed else 0, [p.position[0], 0.0, p.position[1]], m=max(net, 0.0) / g,
                    v=max(-net, 0.0) / (rho * g), DOFs=[0, 2])
        ids[p.name] = len(ms.pointList)
    joints = []
    for ln in system.lines:
        rA, rB = np.array(system.point(ln.start).position), np.array(system.point(ln.end).position)
        chain = [ids[ln.start]]
        s, L = 0.0, ln.spec.length
        for j, seg in enumerate(ln.spec.segments[:-1]):
            s += seg.length
            net = ln.spec.P[j]
            r = rA + (rB - rA) * s / L
            ms.addPoint(0, [r[0], 0.0, r[1] - 0.05 * L], m=max(net, 0.0) / g, v=max(-net, 0.0) / (rho * g),
                        DOFs=[0, 2])
            chain.append(len(ms.pointList))
            joints.append((ln.name, j + 1, len(ms.pointList)))
        chain.append(ids[ln.end])
        for k, seg in enumerate(ln.spec.segments):
            name = f"{ln.name}-{k}"
            ms.lineTypes[name] = dict(name=name, m=seg.weight / g, d_vol=0.0, w=seg.weight, EA=seg.EA, MBL=1e12,
                                      cost=0.0, material="x", input_d=0.0, d_nom=0.0)
            ms.addLine(seg.length, name, pointA=chain[k], pointB=chain[k + 1], cb=system.friction)
    ms.initialize()
    X0 = ms.getPositions(DOFtype="free").copy()

    def solve(tol):
        ms.setPositions(X0, DOFtype="free")
        for line in ms.lineList:
            line.HF = line.VF = 0.0
        ms.solveEquilibrium(tol=tol, maxIter=2000)
        return ms
    return ms, ids, joints, solve


def multi_rows(repeats):
    rows = []
    cases = [(name, line_system(*c), c) for name, *c in MULTI] + [("system: 2 anchors, 2 floats, 3 lines",
                                                                    floats_system(), None)]
    for name, system, c in cases:
        ms, ids, joints, mp_solve = moorpy_system(system)
        if c is not None:
            segs, pts, XF, ZF, hA, CB = c
            eq = (lambda: multisegment(XF, ZF, segs, pts, CB=CB if hA == 0.0 else -hA, nNodes=0))
        else:
            eq = (lambda: solve_system(system))
        (t_eq, t_mp, t_mp6), outs = timed([eq, lambda: mp_solve(0.05), lambda: mp_solve(1e-6)],
                                          max(10, repeats // 10), block=2)
        res = solve_system(system)           # eqopt's forces on the fixed points, and joint positions
        F = np.concatenate([res.point_forces[p.name] for p in system.points if p.fixed])

        def diff(tol):
            mp_solve(tol)
            G = np.concatenate([ms.pointList[ids[p.name] - 1].getForces(lines_only=True, xyz=True)[[0, 2]]
                                for p in system.points if p.fixed])
            dF = float(np.max(np.abs(G - F)) / np.max(np.abs(F)))
            dX = 0.0
            for lname, j, pid in joints:
                st = res.lines[lname]
                jt = st.info["joints"][j - 1] if "joints" in st.info else None
                if jt is not None and not st.reversed:
                    r = ms.pointList[pid - 1].r
                    dX = max(dX, abs(r[0] - (st.origin[0] + st.sign * jt["x"])), abs(r[2] - (st.origin[1] + jt["z"])))
            for p in system.points:
                if not p.fixed:
                    r = ms.pointList[ids[p.name] - 1].r
                    dX = max(dX, abs(r[0] - res.positions[p.name][0]), abs(r[2] - res.positions[p.name][1]))
            return dF, dX
        (dF5, dX5), (dF6, dX6) = diff(0.05), diff(1e-6)
        row = dict(case=name, eqopt_ms=1e3 * t_eq, moorpy_ms=1e3 * t_mp, ratio=t_mp / t_eq, force_diff=dF5,
                   position_diff_m=dX5, moorpy_1e6_ms=1e3 * t_mp6, ratio_1e6=t_mp6 / t_eq, force_diff_1e6=dF6,
                   position_diff_1e6_m=dX6)
        rows.append(row)
        print(f"{name:38s} eqopt {row['eqopt_ms']:7.3f} ms | MoorPy tol 0.05 m {row['moorpy_ms']:8.2f} ms "
              f"x{row['ratio']:6.1f} dF {dF5:.1e} dX {dX5:.1e} m | tol 1e-6 m {row['moorpy_1e6_ms']:8.2f} ms "
              f"x{row['ratio_1e6']:6.1f} dF {dF6:.1e} dX {dX6:.1e} m")
    return rows


def multi_figure(rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4.2))
    xs = np.arange(len(rows))
    ax.bar(xs - 0.2, [r["ratio"] for r in rows], 0.4, label="MoorPy System at its default tol 0.05 m")
    ax.bar(xs + 0.2, [r["ratio_1e6"] for r in rows], 0.4, label="MoorPy System at tol 1e-6 m")
    for x, r in zip(xs, rows):
        ax.annotate(f"dF {r['force_diff_1e6']:.0e}", (x + 0.2, r["ratio_1e6"]), ha="center", va="bottom",
                    fontsize=7)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(xs, [r["case"] for r in rows], rotation=20, ha="right", fontsize=8)
    ax.set_ylabel("time MoorPy / time eqopt")
    ax.set_title("multi-segment lines and a system: eqopt vs MoorPy System, one process (higher: eqopt faster)",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "bench_mooring_multi.png", dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--sweep", type=int, default=2000)
    ap.add_argument("--multi-only", action="store_true", help="only the multi-segment lines and the system")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore")
    try:
        from moorpy.Catenary import catenary as mcat
    except ImportError:
        print("MoorPy is not installed (pip install moorpy, or the eqopt[bench] extra): nothing to compare")
        return 1
    OUT.mkdir(parents=True, exist_ok=True)
    load0 = os.getloadavg()[0]
    mrows = multi_rows(args.repeats)
    with open(OUT / "bench_mooring_multi.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(mrows[0]))
        w.writeheader()
        w.writerows(mrows)
        f.write(f"# load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end "
                f"({os.cpu_count()} cores)\n")
    multi_figure(mrows)
    if args.multi_only:
        return 0
    rows = []
    for name, a, kw in CASES:
        fs = [lambda: catenary(*a, **kw, nNodes=0),                       # eqopt, no nodal output
              lambda: catenary(*a, **kw),                                 # eqopt, 20 nodes
              lambda: mcat(*a, **kw, Tol=1e-4, MaxIter=50),               # MoorPy as in its tests
              lambda: mcat(*a, **kw, Tol=1e-9, MaxIter=50),               # MoorPy converged
              lambda: mcat(*a, **kw, Tol=1e-4, MaxIter=50, plots=1)]      # MoorPy with its 20 nodes
        (t_eq, t_eqn, t_mp4, t_mp9, t_mpn), outs = timed(fs, args.repeats)
        F = np.array(outs[0][:4])

        def diff(r):
            return float(np.max(np.abs(np.array(r[:4]) - F)) / np.max(np.abs(F)))

        row = dict(case=name, profile=outs[0][4]["ProfileType"], eqopt_iterations=outs[0][4]["iterations"],
                   eqopt_us=1e6 * t_eq, eqopt_nodes_us=1e6 * t_eqn,
                   moorpy_tol4_us=1e6 * t_mp4, ratio_tol4=t_mp4 / t_eq, force_diff_tol4=diff(outs[2]),
                   moorpy_tol9_us=1e6 * t_mp9, ratio_tol9=t_mp9 / t_eq, force_diff_tol9=diff(outs[3]),
                   moorpy_nodes_us=1e6 * t_mpn, ratio_nodes=t_mpn / t_eqn)
        rows.append(row)
        print(f"{name:11s} eqopt {row['eqopt_us']:6.1f} us ({row['eqopt_nodes_us']:6.1f} with nodes) | MoorPy "
              f"Tol 1e-4 {row['moorpy_tol4_us']:7.1f} us x{row['ratio_tol4']:5.1f} diff "
              f"{row['force_diff_tol4']:.1e} | Tol 1e-9 {row['moorpy_tol9_us']:7.1f} us "
              f"x{row['ratio_tol9']:5.1f} diff {row['force_diff_tol9']:.1e} | nodes "
              f"{row['moorpy_nodes_us']:7.1f} us x{row['ratio_nodes']:5.1f}")
    sw = sweep(mcat, args.sweep)
    from importlib.metadata import version
    print(f"random sweep: {sw}  (MoorPy {version('moorpy')}, numpy {np.__version__})")
    with open(OUT / "bench_mooring.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        f.write(f"# MoorPy {version('moorpy')}; random sweep of {sw['n']} lines: agree to 1e-6 {sw['agree']}, "
                f"differ {sw['differ']}, MoorPy raised {sw['moorpy_failed']}; "
                f"MoorPy's differing answers: {sw['moorpy_not_equilibrium']}; "
                f"load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end "
                f"({os.cpu_count()} cores)\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 4))
    xs = np.arange(len(rows))
    ax.bar(xs - 0.27, [r["ratio_tol4"] for r in rows], 0.27, label="no nodes, MoorPy Tol 1e-4 m")
    ax.bar(xs, [r["ratio_tol9"] for r in rows], 0.27, label="no nodes, MoorPy Tol 1e-9 m")
    ax.bar(xs + 0.27, [r["ratio_nodes"] for r in rows], 0.27, label="20 nodes, MoorPy Tol 1e-4 m")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_yscale("log")
    ax.set_xticks(xs, [r["case"] for r in rows], rotation=45, ha="right")
    ax.set_ylabel("time MoorPy / time eqopt")
    ax.set_title("eqopt.mooring.catenary vs MoorPy catenary, one process (higher: eqopt faster)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "bench_mooring.png", dpi=120)
    print(f"wrote {OUT / 'bench_mooring.csv'} and {OUT / 'bench_mooring.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
