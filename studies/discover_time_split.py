"""Where a discover's CPU time goes (issue 20 benchmark, docs/discovery.md "Speed"): one cold and one warm default
discover of the tent (g - h, L/x0 = 1.5, h/g = 1.2) at N = 100, with process-time counters (no profiler: it
inflates numpy-call-bound code unevenly) around the bead steps (``BeadBatch.step``), the Newton probes and
deflations (``deflation.deflated_newton``), the full solves (``eqopt.solve`` as the discovery modules call it)
and the reports (``report.report_states``).  Nested calls are counted once, in the outermost counter (a probe's
full solve inside a bead run counts as a solve, not as bead time).

Writes studies/output/discover_time_split.json.   Run:  OPENBLAS_NUM_THREADS=1 python studies/discover_time_split.py
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"


def main(N=100):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    from eqopt.discovery import deflation, report, search, shifts
    from eqopt.discovery.replay import MEMO
    from eqopt.dynamics.batch import BeadBatch
    from _timing import OutermostClock, repeated_solve_cpu
    keys = ("bead steps", "Newton probes and deflations", "full solves", "reports")
    clock = OutermostClock()
    BeadBatch.step = clock.wrap("bead steps", BeadBatch.step)
    deflation.deflated_newton = clock.wrap("Newton probes and deflations", deflation.deflated_newton)
    search.deflated_newton = deflation.deflated_newton
    for mod in (search, shifts):
        mod.solve = clock.wrap("full solves", mod.solve)
    search.report_states = clock.wrap("reports", report.report_states)
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", 1.2)
    ref = sorted(repeated_solve_cpu(sc))[2]
    out = {"N": N, "solve_cpu": ref, "load_average": os.getloadavg()}
    MEMO.clear()
    for run in ("cold", "warm"):
        clock.reset()
        t = time.process_time()
        found = search.discover(sc)
        total = time.process_time() - t
        split, calls = {k: clock.seconds[k] for k in keys}, {k: clock.calls[k] for k in keys}
        out[run] = {"cpu": total, "ratio_to_solve": total / ref, "states": len(found.states),
                    "bead_steps": found.bead_steps, "split": split, "calls": calls,
                    "other": total - sum(split.values())}
        print(f"{run}: {total:.2f} s CPU = {total / ref:.0f}x a solve ({ref * 1000:.1f} ms), {len(found.states)} states; "
              + ", ".join(f"{k} {v:.2f} s ({calls[k]} calls)" for k, v in split.items())
              + f", other {out[run]['other']:.2f} s", flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "discover_time_split.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
