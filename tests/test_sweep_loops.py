"""How a sweep's hysteresis loops are split where a branch jumps (issue 19 section 4), on a sweep built by hand.

The tent's real sweep (h/g 0..2 both ways, N = 100: a small loop of two self-contact states just below the
down jump, touching the big arch/contact loop above it) is the slow test
``test_sweep.py::test_hysteresis_loops_are_split_where_a_branch_jumps``; the README's sweep block
(tests/test_docs.py, in the slow set too) runs that sweep.  Here the same rule - a loop is a maximal run of
consecutive values where the branches differ by more than SWEEP_BRANCH_DIFF, closed at the value where the
down branch jumps and before the value where the up branch jumps - is checked on hand-made points whose
differences are set exactly (straight strings offset at one node), so the expected loops follow from the
rule alone, far from the threshold (the smallest set difference, 1e-2 x0, is 10x SWEEP_BRANCH_DIFF).
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt import builtin_scene
from eqopt import tolerances as tol
from eqopt.continuation.sweeps import SweepPoint, SweepResult, schedule
from eqopt.io import PointRecord

VALUES = [round(0.1 * k, 10) for k in range(11)]
#: up - down node distance (in x0) set at each value: a small loop 0.3-0.4 that touches the big loop 0.5-0.7
#: at the down branch's jump (0.4), and a difference at the up branch's jump itself (0.8)
DIFF = {0.3: 1e-2, 0.4: 1e-2, 0.5: 0.5, 0.6: 0.6, 0.7: 0.5, 0.8: 2e-2}
DOWN_JUMP, UP_JUMP = 0.4, 0.8


def _point(index, value, direction, offset, jump):
    nodes = np.column_stack([np.linspace(0.0, 1.0, 5), np.zeros(5)])
    nodes[2, 1] -= offset
    rec = PointRecord(index=index, parameter="h", value=value, direction=direction, status="solved",
                      regime="smooth", sag=float(offset), rise=0.0, min_tension=1.0, max_tension=1.0, kinks=0,
                      contacts=0, obstacle_contacts=0, energy=0.0, solve_time=0.0, iterations=1, substeps=1,
                      branch_jump=jump, events="snap" if jump else "", shape_change=0.0, method="nlp")
    return SweepPoint(rec, nodes, np.ones(4))


def _sweep():
    scene = builtin_scene("tent")
    assert scene.x0 == pytest.approx(1.0)     # the set differences are in x0
    pts = []
    for k, (v, d) in enumerate(schedule(VALUES, "up-down")):
        down_offset = DIFF.get(v, 0.0) if d == "down" else 0.0
        jump = (d == "down" and v == DOWN_JUMP) or (d == "up" and v == UP_JUMP)
        pts.append(_point(k, v, d, down_offset, jump))
    return SweepResult(scene, "h", tuple(VALUES), "up-down", "nlp", tuple(pts))


def test_touching_loops_are_split_at_the_jumps():
    res = _sweep()
    assert min(DIFF.values()) >= 10 * tol.SWEEP_BRANCH_DIFF
    h = res.hysteresis()
    # the turning point (the last value) is solved once, on the way up: the pairs are the values below it
    assert h["values"] == VALUES[:-1]
    assert h["shape_diff"] == pytest.approx([DIFF.get(v, 0.0) for v in VALUES[:-1]], abs=1e-15)
    assert [(lo, hi) for lo, hi, _ in h["loops"]] == [(0.3, 0.4), (0.5, 0.7), (0.8, 0.8)], h["loops"]
    assert [d for _, _, d in h["loops"]] == pytest.approx([1e-2, 0.6, 2e-2], abs=1e-15)
    assert h["loop"] == (0.3, 0.8) and h["at"] == 0.6      # the envelope and the largest difference stay
    text = res.summary()
    assert "[0.5, 0.7] (up to 0.6 x0; closed by the down jump at 0.4 and the up jump at 0.8)" in text, text


def test_without_jumps_one_run_is_one_loop():
    """The control: the same differences with no branch jump flagged are one run, one loop."""
    res = _sweep()
    plain = [SweepPoint(PointRecord(**{**p.record.as_dict(), "branch_jump": False, "events": ""}), p.nodes,
                        p.tension) for p in res.points]
    h = SweepResult(res.scene, "h", res.values, "up-down", "nlp", tuple(plain)).hysteresis()
    assert [(lo, hi) for lo, hi, _ in h["loops"]] == [(0.3, 0.8)], h["loops"]
    assert "closed by" not in SweepResult(res.scene, "h", res.values, "up-down", "nlp", tuple(plain)).summary()


def test_branch_and_column_by_direction():
    """The README's and docs/sweeps.md's read-outs on the hand-made sweep (their blocks are in the slow set):
    branch() is one direction's points in sweep order with the shared turning point (solved once, on the way
    up) first on the way down unless include_turn=False; column(name, direction) reads that branch."""
    res = _sweep()
    up, down = res.branch("up"), res.branch("down")
    assert [p.value for p in up] == VALUES and [p.value for p in down] == VALUES[::-1]
    assert down[0] is up[-1] and down[0].direction == "up"
    assert [p.value for p in res.branch("down", include_turn=False)] == VALUES[-2::-1]
    assert list(res.column("sag", "up")) == [0.0] * len(VALUES)
    assert list(res.column("sag", "down")) == pytest.approx([DIFF.get(v, 0.0) for v in VALUES[::-1]], abs=1e-15)
    assert list(res.column("index")) == list(range(len(res.points)))
    assert [(p.direction, p.value) for p in res.branch_jumps] == [("up", UP_JUMP), ("down", DOWN_JUMP)]
