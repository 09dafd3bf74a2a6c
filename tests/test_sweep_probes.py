"""The sweep step's bisection at a jump (eqopt.continuation.stepper.Stepper.advance): which probes it asks.

A scripted branch replaces the solver (no IPOPT): the state at value v is a fixed shape moved by
``RATE * v`` x0 (a continuing branch: a step of 0.04 moves it 0.004 x0, far below SWEEP_REFINE_SHAPE), which
ends at ``END``; a probe from a state at or below ``END`` to a value beyond it fails at the iteration cap (as the
tent's probes at its folds do), and the direct step lands on another branch, 0.5 x0 away (a jump).  The asserted
probe sequences follow from the bisection's rules alone (mid-points of the step 0.80 -> 0.84):

* a failed probe over a quarter of the step (SWEEP_FAILED_PROBE_DEPTH = 2) is not bisected further: the point is a
  jump with the direct step's state, as the full depth gives (tolerances.SWEEP_FAILED_PROBE_DEPTH);
* a sub-step that converges but moves the shape by more than SWEEP_REFINE_SHAPE is still bisected to
  SWEEP_MAX_REFINE (only a numerical failure stops earlier).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from eqopt import Load, Scene
from eqopt import tolerances as tol
from eqopt.continuation.stepper import Stepper
from eqopt.result import Status

SCENE = Scene(1.5, (1, 0), Load(g=1), segments=4)
BASE = np.column_stack([np.linspace(0.0, 1.0, 5), [0.0, -0.3, -0.4, -0.3, 0.0]])
RATE = 0.1          # x0 per unit of the parameter along the continuing branch
OTHER = 0.5         # x0: where the direct step lands (another branch)


@dataclass(eq=False)
class _State:
    value: float
    nodes: np.ndarray
    success: bool = True
    status: Status = Status.SOLVED
    energy: float = 0.0
    scene: Scene = SCENE
    stats: object = field(default=None)


class _Scripted(Stepper):
    def __init__(self, end: float, jumpy_from: float | None = None):
        super().__init__(SCENE, lambda v: SCENE, "nlp", {"max_iter": 3000}, tol.SWEEP_MAX_REFINE, True)
        self.end, self.jumpy_from, self.asked = end, jumpy_from, []

    def _solve(self, value, prev, probe=False):
        for start, done in self.memo.get((value, probe), ()):
            if start is prev:            # asked already (the stepper's memo): no solve
                return done
        r = self._scripted(value, prev, probe)
        self.memo.setdefault((value, probe), []).append((prev, r))
        self.asked.append((round(value, 6), probe))
        return r

    def _scripted(self, value, prev, probe):
        if not probe:
            return _State(value, BASE + [0.0, -OTHER])              # the direct step: another branch
        if prev.value <= self.end < value:
            return _State(value, BASE, success=False, status=Status.ITERATION_LIMIT)
        shift = RATE * value
        if self.jumpy_from is not None and value > self.jumpy_from:  # a branch that moves fast but continues
            shift += 2 * tol.SWEEP_REFINE_SHAPE * (value - self.jumpy_from) / 0.005
        return _State(value, BASE + [0.0, -shift])


def _run(st):
    r, jump, d = st.advance(_State(0.80, BASE + [0.0, -RATE * 0.80]), 0.80, 0.84)
    return r, jump, d, [v for v, probe in st.asked if probe]


def test_a_failed_probe_over_a_quarter_step_ends_the_branch(monkeypatch):
    r, jump, d, probes = _run(_Scripted(end=0.833))
    assert jump and r.success and np.allclose(r.nodes, BASE + [0.0, -OTHER])   # the direct step's state
    # 0.82 converges, 0.82 -> 0.84 fails (half a step: bisected), 0.83 converges, 0.83 -> 0.84 fails over a
    # quarter step: no probe at 0.835 (the eighth the full depth asked)
    assert probes == [0.82, 0.84, 0.83, 0.84]
    # the previous rule (failed probes bisected to SWEEP_MAX_REFINE) asks the eighth too, for the same answer
    monkeypatch.setattr(tol, "SWEEP_FAILED_PROBE_DEPTH", tol.SWEEP_MAX_REFINE)
    r_full, jump_full, d_full, probes_full = _run(_Scripted(end=0.833))
    assert probes_full == [0.82, 0.84, 0.83, 0.84, 0.835]
    assert (jump_full, d_full) == (jump, d) and np.array_equal(r_full.nodes, r.nodes)


def test_a_fast_moving_converging_sub_step_is_still_bisected_to_the_full_depth():
    # no probe fails (END beyond the step); from 0.83 on every sub-step moves the shape by more than
    # SWEEP_REFINE_SHAPE, so the quarter step 0.83 -> 0.84 is bisected down to the eighths (depth 3)
    r, jump, d, probes = _run(_Scripted(end=9.0, jumpy_from=0.83))
    assert 0.835 in probes          # an eighth of the step: only depth 3 asks it
    assert jump                     # (each finest sub-step still moves the shape too much)
