"""What the discovery's probe would see along a relaxation (issue 20, docs/discovery.md "Speed": the probe gate).

Each contact seed of the tent (g - h, L/x0 = 1.5) is relaxed by the discovery's bead runs (``RELAX_OPTIONS``) to
t = 25 without a probe; every 0.5 time units from t = 2 on, whatever the beads' speed, the search's probe
(``_Search.newton`` within ``PROBE_DISTANCE``, the full solve of a new root) is run from their shape and recorded:
the largest bead velocity, the root's stability, its distance to the shape, to the probe's root before and to the
run's final rest.  Main's rule stops a run at the first probe with velocity below ``PROBE_VELOCITY`` that reaches a
stable root; the table shows where a looser gate, or two successive probes agreeing, would have stopped it.

Writes studies/output/probe_along_relaxation.json.   Run:  OPENBLAS_NUM_THREADS=1 python
studies/probe_along_relaxation.py [--segments N] [--h H]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
EVERY = 0.5
START = 2.0


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def main():
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    from eqopt.discovery import search
    from eqopt.discovery.distance import state_distance
    from eqopt.discovery.result import Stable
    from eqopt.discovery.starts import PROBE_DISTANCE, RELAX_EA, RELAX_OPTIONS, RELAX_TIME, contact_seeds
    from eqopt.dynamics import BeadState
    from eqopt.dynamics.model import load_scale
    from eqopt.options import SolveOptions
    N, h = int(_arg("--segments", 100)), float(_arg("--h", 1.2))
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)
    S = search._Search(sc, SolveOptions(stability=True, descend=False, verify=False, restart=False), None)
    S.begin(search.Source.CONTACT_SEED)
    q = load_scale(sc) * sc.x0
    out = {"N": N, "h": h, "every": EVERY, "seeds": []}
    for name, X0 in contact_seeds(sc, symmetric=S.symmetric):
        st = BeadState(sc, RELAX_OPTIONS, X0)
        rows, last = [], [START - EVERY]

        def monitor(s):
            if s.t - last[0] < EVERY:
                return
            last[0] = s.t
            X = s.nodes()
            T = np.maximum(RELAX_EA * (np.hypot(*np.diff(X, axis=0).T) / sc.link_length - 1.0), 0.0) * q
            res = S.newton(X, T, name, near=PROBE_DISTANCE)
            rows.append({"t": s.t, "steps": s.steps, "vmax": s.max_velocity(),
                         "root": None if res is None else Stable.of(res).value,
                         "to_shape": None if res is None else state_distance(sc, res.nodes, X) / sc.x0,
                         "nodes": None if res is None else res.nodes})
        end = st.run(RELAX_TIME, record=False, monitor=monitor)
        rest = st.nodes()
        prev = None
        for r in rows:
            R = r.pop("nodes")
            r["to_rest"] = None if R is None else state_distance(sc, R, rest) / sc.x0
            r["to_root_before"] = None if R is None or prev is None else float(np.max(np.abs(R - prev))) / sc.x0
            prev = R if R is not None else prev
        out["seeds"].append({"seed": name, "end_t": st.t, "end_steps": st.steps, "settled": bool(end["settled"]),
                             "probes": rows})
        print(f"{name}: t {st.t:.2f}, {st.steps} steps, settled {bool(end['settled'])}")
        for r in rows:
            print(f"  t {r['t']:5.2f} steps {r['steps']:6d} v {r['vmax']:.3g} {r['root']} "
                  f"shape {r['to_shape'] if r['to_shape'] is None else round(r['to_shape'], 4)} "
                  f"rest {r['to_rest'] if r['to_rest'] is None else round(r['to_rest'], 4)}", flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "probe_along_relaxation.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
