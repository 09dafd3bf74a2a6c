"""Would Newton on the previous state's active set do the main job's ordinary sweep steps? A measurement, not a test.

Issue 24 goal 5 (docs/jobcost.md): the idea is to solve each ordinary continuation step by Newton on the previous
step's KKT system (the polish's active-set rounds from the previous state, ``continuation.stepper.newton_continued``
at the fine N = 100, accepted only converged, sign-checked and clean by the contact loop's test), with IPOPT only
where that fails.  The claim to test: a step whose sign conditions all hold is the KKT point IPOPT would find.

The job (``sweep(builtin_scene('tent'), 'h', linspace(0, 2, 51), 'up-down')``, verify off) runs as main runs it; at
every ordinary step (not the bisection's probes) the Newton step from the previous state is computed beside it and
compared with the IPOPT step's answer: accepted or not, the largest node distance (x0), the kinks and contact
pairs, the stability of the Newton state (``eqopt.stability.assess_stability``: the reduced Hessian on the active
set), and the CPU of each (``time.process_time``; the IPOPT step with its polish, check and contact rounds).

Writes ``studies/output/step_newton.json``, ``.md`` and ``.png``.

Run: ``python studies/step_newton.py``
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "studies" / "output"


def measure() -> list[dict]:
    import eqopt.continuation.stepper as st
    from eqopt.continuation import sweeps
    from eqopt.scene import builtin_scene
    from eqopt.stability import assess_stability

    rows: list[dict] = []
    direction = {"now": "up", "last": -1.0}
    orig = st.Stepper._solve

    def solve(self, value, prev, probe=False):
        c = time.process_time()
        r = orig(self, value, prev, probe)
        t_step = time.process_time() - c
        if prev is None or not prev.success or probe:
            return r
        if value < direction["last"]:
            direction["now"] = "down"
        direction["last"] = value
        c = time.process_time()
        n = st.newton_continued(self.scene_of(value), prev)
        t_newton = time.process_time() - c
        row = {"value": float(value), "direction": direction["now"], "ipopt_ok": bool(r.success),
               "accepted": n is not None, "cpu_step": t_step, "cpu_newton": t_newton}
        if n is not None:
            c = time.process_time()
            row["stability"] = str(assess_stability(n).verdict)
            row["cpu_stability"] = time.process_time() - c
            if r.success:
                x0 = r.scene.x0
                row["distance"] = float(np.max(np.hypot(*(n.nodes - r.nodes).T))) / x0
                row["same_kinks"] = list(map(int, n.kinks)) == list(map(int, r.kinks))
                row["kinks"] = [list(map(int, n.kinks)), list(map(int, r.kinks))]
                row["same_pairs"] = sorted((c.i, c.j) for c in n.contacts) == sorted((c.i, c.j) for c in r.contacts)
                row["pairs"] = [len(n.contacts), len(r.contacts)]
                row["max_tension_difference"] = float(np.max(np.abs(n.tension - r.tension)) / np.max(r.tension))
        rows.append(row)
        return r

    st.Stepper._solve = solve
    try:
        sweeps.sweep(builtin_scene("tent"), "h", np.linspace(0, 2, 51), directions="up-down", progress=False,
                     verify=False)
    finally:
        st.Stepper._solve = orig
    return rows


def summary(rows: list[dict]) -> dict:
    acc = [r for r in rows if r["accepted"] and "distance" in r]
    stable = [r for r in acc if r["stability"] == "stable"]
    same = [r for r in stable if r["distance"] <= 1e-8 and r["same_kinks"] and r["same_pairs"]]
    return {"steps": len(rows), "accepted": len([r for r in rows if r["accepted"]]),
            "accepted_unstable": [(r["value"], r["direction"], r["distance"]) for r in acc if r["stability"] != "stable"],
            "accepted_stable": len(stable), "stable_same_state": len(same),
            "stable_other_kinks": [(r["value"], r["direction"], r["kinks"], r["distance"], r["max_tension_difference"])
                                   for r in stable if not r["same_kinks"]],
            "stable_farther_than_1e-8": [(r["value"], r["direction"], r["distance"]) for r in stable
                                         if r["distance"] > 1e-8],
            "cpu_ipopt_steps_replaced": sum(r["cpu_step"] for r in stable),
            "cpu_newton_and_stability_there": sum(r["cpu_newton"] + r["cpu_stability"] for r in stable),
            "cpu_newton_refused": sum(r["cpu_newton"] for r in rows if not r["accepted"]),
            "cpu_all_steps": sum(r["cpu_step"] for r in rows)}


def main() -> int:
    rows = measure()
    s = summary(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "step_newton.json").write_text(json.dumps({"summary": s, "rows": rows}, indent=2))
    net = s["cpu_ipopt_steps_replaced"] - s["cpu_newton_and_stability_there"] - s["cpu_newton_refused"]
    lines = ["# The main job's ordinary steps by Newton on the previous state's active set (measured beside IPOPT)", "",
             f"* ordinary steps: {s['steps']}; Newton accepted (converged, signs, clean): {s['accepted']}",
             f"* accepted but unstable (a saddle IPOPT leaves): {s['accepted_unstable']}",
             f"* accepted and stable: {s['accepted_stable']}, of them the IPOPT step's state (<= 1e-8 x0, same kinks "
             f"and pairs): {s['stable_same_state']}",
             f"* stable, same shape, other kinks (value, direction, [Newton, IPOPT], distance x0, largest tension "
             f"difference / T_max): {s['stable_other_kinks']}",
             f"* CPU: the IPOPT steps Newton would replace {s['cpu_ipopt_steps_replaced']:.3f} s, Newton and the "
             f"stability test there {s['cpu_newton_and_stability_there']:.3f} s, Newton refused elsewhere "
             f"{s['cpu_newton_refused']:.3f} s: net {net:.3f} s of the steps' {s['cpu_all_steps']:.3f} s", ""]
    (OUT / "step_newton.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    from eqopt.plot import new_figure
    fig = new_figure(8.0, 5.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    k = np.arange(len(rows))
    ax1.plot(k, [1e3 * r["cpu_step"] for r in rows], ".-", label="IPOPT step (with polish, check, contact rounds)")
    ax1.plot(k, [1e3 * (r["cpu_newton"] + r.get("cpu_stability", 0.0)) for r in rows], ".-",
             label="Newton step + stability test")
    ax1.set_yscale("log")
    ax1.set_ylabel("CPU ms")
    ax1.legend(fontsize=7)
    for want, colour, label in (("stable", "tab:green", "accepted, stable"),
                                ("unstable", "tab:red", "accepted, unstable")):
        pts = [(i, max(r["distance"], 1e-17)) for i, r in enumerate(rows) if r.get("stability") == want and "distance" in r]
        if pts:
            ax2.semilogy(*zip(*pts), "o", ms=3, color=colour, label=label)
    refused = [i for i, r in enumerate(rows) if not r["accepted"]]
    ax2.semilogy(refused, np.full(len(refused), 1e-17), "x", color="k", ms=4, label="refused (IPOPT)")
    ax2.set_ylabel("Newton - IPOPT, largest node distance / x0")
    ax2.set_xlabel("ordinary step of the main job (up 0 -> 2, then down)")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "step_newton.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
