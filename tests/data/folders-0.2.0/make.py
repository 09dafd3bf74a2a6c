"""Writes tests/data/folders-0.2.0 with eqopt 0.2.0 (run with PYTHONPATH at a 0.2.0 checkout)."""
import sys
from pathlib import Path
import eqopt
from eqopt.continuation import sweep, trace
from eqopt.continuation import trace_files as tf
from eqopt.continuation.grids import grid

assert eqopt.__version__ == "0.2.0", eqopt.__file__
out = Path(sys.argv[1])
scene = eqopt.builtin_scene("catenary").replace(segments=10)
sweep(scene, "L", [1.2, 1.3, 1.4], directions="up", method="nlp", out=out / "sweep", progress=False)
grid(scene, "h", [0.0, 0.2], [1.5], method="nlp", workers=1, out=out / "grid", progress=False, exact_ranges=False)
args, kw = (scene, "h", 0.0, 0.5), dict(max_points=8, ds=0.05)
trace(*args, out=out / "trace", **kw)


class Interrupt(Exception):
    pass


calls, real = {"n": 0}, tf.TraceWriter.write


def flaky(self, *a, **k):
    calls["n"] += 1
    if calls["n"] == 5:
        raise Interrupt
    return real(self, *a, **k)


tf.TraceWriter.write = flaky
try:
    trace(*args, out=out / "trace-running", **kw)
except Interrupt:
    pass
