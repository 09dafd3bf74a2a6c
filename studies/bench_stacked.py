"""Stacked strands on a sloping ground (issue 19): the default solve's time against a level-seabed solve of the
same line (ratio, same process), its energy, stability and regime, and the continuum energies of the two
candidate states of the anchor-on-the-slope scenes (heap at the anchor, doubled strand past it).

Run: ``PYTHONPATH=. python studies/bench_stacked.py`` -> studies/output/bench_stacked.json and .png
"""

import json
import time
from pathlib import Path

import numpy as np

import eqopt
from eqopt import Gravity, Ground, Scene
from eqopt.pipeline.stacked import continuum_states

SCENES = {"anchor on slope, fairlead (1, 0.6)": (1.4, (1.0, 0.6), (0.0, 0.2)),
          "anchor on slope, fairlead (1, 0.3)": (1.4, (1.0, 0.3), (0.0, 0.2)),
          "issue 19 section 6: anchor 0.3 above the slope": (2.0, (1.0, 0.3), (-0.3, 0.3))}
OUT = Path(__file__).parent / "output"


def timed(scene):
    t = time.perf_counter()
    r = eqopt.solve(scene)
    return r, time.perf_counter() - t


def main():
    rows = []
    for name, (L, span, (h, m)) in SCENES.items():
        cont = continuum_states(L, span, h, m)
        for N in (50, 100, 200):
            _, t_level = timed(Scene(L, span, Gravity(1), ground=Ground(h, 0.0), segments=N))
            r, t = timed(Scene(L, span, Gravity(1), ground=Ground(h, m), segments=N))
            rows.append(dict(scene=name, N=N, status=r.status.value, method=r.method, seconds=t,
                             level_seconds=t_level, ratio=t / t_level, energy=r.energy,
                             stability=r.stability.verdict if r.stability else None, regime=r.regime.value,
                             start=r.evidence.start, min_x=float(r.nodes[:, 0].min()),
                             continuum={k: v._asdict() for k, v in cont.items()}))
            print(rows[-1]["scene"], N, r.status.value, f"{t:.2f} s = {t / t_level:.0f} x level", r.energy,
                  rows[-1]["stability"], r.regime.value, flush=True)
    OUT.mkdir(exist_ok=True)
    (OUT / "bench_stacked.json").write_text(json.dumps(rows, indent=1))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, name in enumerate(SCENES):
        sel = [r for r in rows if r["scene"] == name]
        ax.plot([r["N"] for r in sel], [r["seconds"] for r in sel], "o-", label=name)
    ax.set_xlabel("segments N")
    ax.set_ylabel("default solve time [s]")
    ax.set_yscale("log")
    ax.set_title("Stacked strands on a sloping ground: default solve (verdict included)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "bench_stacked.png", dpi=120)


if __name__ == "__main__":
    main()
