"""Timing helpers the discovery studies share (not a study itself: imported by the scripts beside it).

* :func:`repeated_solve_cpu` - the reference a discover is measured against: one solve of the scene, then the
  process time of ``repeats`` more (the caches warm, as a discover's own solves find them);
* :class:`OutermostClock` - process time per key of wrapped calls, each nested call counted once, in the
  outermost counted call (a probe's full solve inside a bead run counts as the bead run's), and their counts.
  Process time, not a profiler: a profiler inflates numpy-call-bound code unevenly.
"""

import time
from collections import Counter, defaultdict


def repeated_solve_cpu(scene, repeats: int = 5) -> list[float]:
    """The process times (s) of ``repeats`` default solves of ``scene`` after a first one."""
    import eqopt
    eqopt.solve(scene)
    out = []
    for _ in range(repeats):
        t = time.process_time()
        eqopt.solve(scene)
        out.append(time.process_time() - t)
    return out


class OutermostClock:
    """``seconds[key]`` and ``calls[key]`` of the outermost calls of the functions :meth:`wrap` returned."""

    def __init__(self):
        self.seconds = defaultdict(float)
        self.calls = Counter()
        self._depth = 0

    def reset(self) -> None:
        self.seconds.clear()
        self.calls.clear()

    def wrap(self, key, fn):
        def wrapper(*a, **k):
            if self._depth:
                return fn(*a, **k)
            self._depth += 1
            t = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                self.seconds[key] += time.process_time() - t
                self.calls[key] += 1
                self._depth -= 1
        return wrapper
