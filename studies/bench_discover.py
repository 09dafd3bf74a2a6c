"""Benchmark (issue 20 acceptance): eqopt.discover at one parameter against a single solve of the same scene.

Both in one process, the tent g - h at h/g = 1.2, L/x0 = 1.5, N = 100: a single ``eqopt.solve`` (defaults,
median of 3) and one ``discover`` (defaults).  Target: the ratio at most 50.  Writes
studies/output/bench_discover.json.  (The full tent diagram against the main job's sweep - the second ratio of
the acceptance - needs studies/tent_complete.py, not written yet.)

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_discover.py [--quick]   (quick: N = 50)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import discover  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
N = 50 if "--quick" in sys.argv else 100
TARGET = 50.0


def main():
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", 1.2)
    times = []
    for _ in range(3):
        t = time.perf_counter()
        eqopt.solve(sc)
        times.append(time.perf_counter() - t)
    t_solve = sorted(times)[1]
    t = time.perf_counter()
    found = discover(sc)
    t_disc = time.perf_counter() - t
    out = {"N": N, "solve_seconds": t_solve, "discover_seconds": t_disc, "ratio": t_disc / t_solve,
           "target": TARGET, "met": t_disc / t_solve <= TARGET, "states": len(found.states),
           "stable": len(found.stable), "exhausted": found.exhausted, "reason": found.reason,
           "starts": sum(r.starts for r in found.searched), "machine": f"{platform.machine()}, {os.cpu_count()} cores",
           "load_average": os.getloadavg()}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_discover.json").write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
