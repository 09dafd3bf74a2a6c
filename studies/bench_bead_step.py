"""Benchmark (issue 20): one bead step of eqopt.dynamics, this code against main's, in one process.

Main's ``eqopt/dynamics/model.py`` (``git show main:...``, or ``--old FILE``) is loaded as a second module
beside this tree's (its imports resolve to this tree's eqopt: the loads, scene and options are shared).  Both
step the same contact-rich state of the tent g - h (L/x0 = 1.5, h/g = 1.2: the double strand forming as the
beads fall from the default arc) at N = 50 and 100, with the default options and discover's relaxation
options (``RELAX_OPTIONS``: EA 150, a 1.5-link skin), interleaved in blocks of steps; reported per N: the median
time per step of each and their ratio, the contacts, and the largest difference of the two trajectories after
the timed steps (0 when the floating-point operations are the same).

Writes studies/output/bench_bead_step.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_bead_step.py [--old FILE] [--blocks K]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import importlib.util  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
HERE = Path(__file__).resolve().parents[1]
#: (N, options): the default bead model and discover's relaxation (eqopt.discovery.starts.RELAX_OPTIONS)
CASES = ((50, "default"), (100, "default"), (50, "relax"), (100, "relax"))
#: steps from the arc to the contact-rich state, and steps per timed block
SETTLE_STEPS, BLOCK = 20000, 500


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def old_module():
    path = _arg("--old", None)
    if path is None:
        src = subprocess.run(["git", "-C", str(HERE), "show", "main:eqopt/dynamics/model.py"], check=True,
                             capture_output=True, text=True).stdout
        path = Path(tempfile.mkdtemp()) / "model_main.py"
        path.write_text(src)
    spec = importlib.util.spec_from_file_location("eqopt.dynamics._model_main", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def main():
    import eqopt
    import eqopt.dynamics.model as new
    from eqopt.continuation.sweeps import scene_at
    from eqopt.dynamics.options import DynamicsOptions
    old = old_module()
    blocks = int(_arg("--blocks", "15"))
    rows = []
    from eqopt.discovery.starts import RELAX_OPTIONS
    for N, kind in CASES:
        opts = DynamicsOptions() if kind == "default" else RELAX_OPTIONS
        sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", 1.2)
        start = new.BeadState(sc, opts)
        for _ in range(SETTLE_STEPS):
            start.step()
        states = {}
        for name, mod in (("main", old), ("this", new)):
            st = mod.BeadState(sc, opts, start.nodes())
            st.V = start.V.copy()
            st.A = st._accel(st.X)
            states[name] = st
        times = {name: [] for name in states}
        for _ in range(blocks):
            for name, st in states.items():
                t = time.process_time()
                for _ in range(BLOCK):
                    st.step()
                times[name].append((time.process_time() - t) / BLOCK)
        med = {name: float(np.median(v)) for name, v in times.items()}
        diff = float(np.max(np.abs(states["main"].X - states["this"].X)))
        rows.append({"N": N, "options": kind, "main_us": 1e6 * med["main"], "this_us": 1e6 * med["this"],
                     "ratio": med["this"] / med["main"], "contacts": states["this"].n_contacts,
                     "pairs_listed": int(len(states["this"]._rep.pairs)), "steps": blocks * BLOCK,
                     "max_trajectory_difference": diff})
        r = rows[-1]
        print(f"N = {N}, {kind} options: main {r['main_us']:.1f} us/step, this {r['this_us']:.1f} us/step (CPU), ratio "
              f"{r['ratio']:.3f}; {r['contacts']} contacts; trajectories differ by {diff:.3g} after {r['steps']} "
              "steps", flush=True)
    out = {"rows": rows, "load_average": os.getloadavg()}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_bead_step.json").write_text(json.dumps(out, indent=1))
    from eqopt.plot import _finish, new_figure
    fig = new_figure(4, 3)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["main_us"] for r in rows], 0.4, color="0.6", label="main")
    ax.bar(x + 0.2, [r["this_us"] for r in rows], 0.4, color="C0", label="this code")
    ax.set_xticks(x, [f"N = {r['N']} {r['options']}\n{r['ratio']:.2f}x" for r in rows], fontsize=6)
    ax.set_ylabel("CPU microseconds per bead step")
    ax.legend(fontsize=7)
    ax.set_title("bead step, tent g - h contact state", fontsize=8)
    _finish(fig, OUT / "bench_bead_step.png")


if __name__ == "__main__":
    main()
