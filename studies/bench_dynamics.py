"""Speed ratio of the static solver against the paper's bead model at equal accuracy, in one run.

Cases (L/x0 = 1.5, 99 links = the paper's 100 beads):

* gravity: the catenary; accuracy = max node distance (in x0) from the closed-form inextensible catenary at
  the nodes' arc lengths (tests/cases.py);
* g - h, h/g = 0.9 (self-contact): no closed form; the reference is eqopt.solve at 4 x 99 links, whose every
  4th node sits at the same arc length as a 99-link node (a converged-discretisation reference: it measures
  both methods against the string, not against each other).

``eqopt.solve`` is timed cold (median of repeats).  The bead model starts from rest on the default circular
arc; a monitor records its error at every check, and "time to accuracy eps" is the wall time after which the
error stays below eps for the rest of the run.  Targets: 30, 10, 3 and 1.5 times the static solver's own error.  To keep the
machine's load out of the comparison along one run, a target's wall time is its step count times the run's
mean wall time per step.
The bead model's floor is its stretch bias (~T / EA per unit length), so the stiffness EA is varied too; the
time to settle by the paper's rule (velocity below 1e-4) is reported as the practical cost (one does not know
the error of a run).

Writes ``studies/output/bench_dynamics.md`` (table), ``.csv`` and ``.png`` (error against wall time).
Run: ``python studies/bench_dynamics.py`` (about a minute).
"""

from __future__ import annotations

import csv
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import eqopt  # noqa: E402
from eqopt import Gravity, Pressure, Scene  # noqa: E402
from eqopt.dynamics import DynamicsOptions, simulate  # noqa: E402
from eqopt.dynamics import plot as dplot  # noqa: E402

from cases import catenary, catenary_positions  # noqa: E402  (closed forms of the test suite)

OUT = ROOT / "studies" / "output"
N = 99
#: axial stiffness EA per case: the gravity floor is the stretch bias (~1/EA), so it gets a stiffer string
#: too; the g - h floor is the contact geometry at 99 links (~1e-2 x0 against 4 x 99), EA does not lower it
STIFFNESS = {"gravity": (1e3, 1e4, 1e5), "g - h (h/g = 0.9)": (1e3, 1e4)}
#: accuracy targets as multiples of the static solver's own error in the case
TARGETS = (30.0, 10.0, 3.0, 1.5)
REPEATS = 7


def _static(scene):
    ts, res = [], None
    for _ in range(REPEATS):
        t = time.perf_counter()
        res = eqopt.solve(scene)
        ts.append(time.perf_counter() - t)
    return res, float(np.median(ts))


def _error(nodes, ref):
    return float(np.max(np.linalg.norm(nodes - ref, axis=1)))


def _dynamics(scene, ref, EA, max_time):
    opts = DynamicsOptions(axial_stiffness=EA, velocity_tol=1e-4)
    log = {"t": [], "err": [], "steps": []}

    def monitor(state):
        log["t"].append(state.t)
        log["steps"].append(state.steps)
        log["err"].append(_error(state.nodes(), ref))

    # two runs: one timed to settling by the paper's rule, one to the floor (tighter rule) with the monitor
    r_settle = simulate(scene, options=opts, max_time=max_time, record=False)
    r = simulate(scene, options=opts.replace(velocity_tol=1e-7), max_time=max_time, record=False, monitor=monitor)
    log = {k: np.array(v) for k, v in log.items()}
    log["wall"] = log["steps"] * (r.wall_time / r.steps)  # mean wall time per step of this run
    return r_settle, r, log


def _time_to(log, eps):
    above = np.flatnonzero(log["err"] > eps)
    if not above.size:
        return float(log["wall"][0])
    if above[-1] == log["err"].size - 1:
        return None
    return float(log["wall"][above[-1] + 1])


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    base = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=N, name="gravity")
    cases = []
    cat = catenary(1.5)
    cases.append(("gravity", base, catenary_positions(cat, base.arc), 30.0))
    gh = base.replace(load=Gravity(1.0) - 0.9 * Pressure(1.0), name="g - 0.9 h")
    fine = eqopt.solve(gh.replace(segments=4 * N))
    assert fine.success, fine.summary()
    cases.append(("g - h (h/g = 0.9)", gh, fine.nodes[::4], 40.0))

    rows, curves = [], []
    for label, scene, ref, cap in cases:
        st, t_static = _static(scene)
        e_static = _error(st.nodes, ref)
        for EA in STIFFNESS[label]:
            rs, r, log = _dynamics(scene, ref, EA, cap)
            curves.append((label, EA, log, t_static, e_static))
            row = {"case": label, "static_ms": 1e3 * t_static, "static_error": e_static, "EA": EA,
                   "dyn_floor": float(log["err"][-1]), "dyn_settled": rs.settled,
                   "dyn_settle_s": rs.wall_time, "settle_ratio": rs.wall_time / t_static,
                   "settle_error": _error(rs.nodes, ref), "steps_to_settle": rs.steps}
            for m in TARGETS:
                tt = _time_to(log, m * e_static)
                row[f"t_{m:g}x_s"] = tt
                row[f"ratio_{m:g}x"] = tt / t_static if tt is not None else None
            rows.append(row)
            print(row, flush=True)

    with open(OUT / "bench_dynamics.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    def cell(t, ratio):
        return "not reached" if t is None else f"{t:.3g} ({ratio:.0f}x)"

    lines = ["# Static solve against the bead model at equal accuracy", "",
             f"{platform.processor() or platform.machine()}, python {platform.python_version()}, "
             f"{N} links, L/x0 = 1.5; all timings in this one run (a shared 2-core machine: absolute times "
             "vary, the ratios less).", "",
             "| case | static: ms, error / x0 | EA | bead floor / x0 | "
             + " | ".join(f"to {m:g} x static error: s (ratio)" for m in TARGETS)
             + " | settle (v < 1e-4): s (ratio), error |",
             "|---|---|---|---|" + "---|" * len(TARGETS) + "---|"]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['static_ms']:.2f}, {r['static_error']:.1e} | {r['EA']:.0e} | {r['dyn_floor']:.1e} "
            + "".join(f"| {cell(r[f't_{m:g}x_s'], r[f'ratio_{m:g}x'])} " for m in TARGETS)
            + f"| {r['dyn_settle_s']:.3g} ({r['settle_ratio']:.0f}x), {r['settle_error']:.1e} |")
    lines += ["", "Ratios are bead-model wall time / static wall time. The bead error includes the stretch bias "
              "(~1/EA) and the lumped discretisation error (the same O(1/N^2) as the static chain's); a stiffer "
              "string lowers the floor but shrinks the stable time step like 1/sqrt(EA)."]
    (OUT / "bench_dynamics.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    plt = dplot._plt()
    fig, axes = plt.subplots(1, len(cases), figsize=(11, 4))
    for ax, (label, *_rest) in zip(axes, cases):
        for lab, EA, log, t_static, e_static in curves:
            if lab != label:
                continue
            ax.loglog(log["wall"], log["err"], label=f"beads, EA = {EA:.0e}")
        ax.loglog([t_static], [e_static], "k*", ms=12, label="eqopt.solve")
        ax.axhline(e_static, color="k", ls=":", lw=0.8)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("wall time / s")
        ax.set_ylabel("max node error / x0")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "bench_dynamics.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
