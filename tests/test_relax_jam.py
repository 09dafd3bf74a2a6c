"""The discovery relaxation's jam test on a collapsed step (``eqopt.discovery.starts.JAM_DT_FRACTION``).

Reference: the same bead run under main's jam test alone (the clock after ``JAM_STEPS``), in the same process.  The
jam is an explosion (the beads' velocity 1e3 - 1e5 after 100 steps at the stable step, the step then 1e-4 of it),
free falls keep their step >= 0.3 of it: the tests sit orders of magnitude from the threshold on either side, not
on round-off.  The numbers are measured in the constant's comment and ``studies/bench_probe_gate.py``.
"""

import numpy as np

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import starts
from eqopt.discovery.relaxation import relax_many
from eqopt.dynamics import initial_arc


def _tent(N, h=1.2):
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)


def _jamming_start(sc):
    """The arc below the chord perturbed by 0.15 x0 (seed 0): at N = 30 its first 100 steps at the stable step blow
    the beads' velocity up (measured: the step then shrinks to ~1e-4 of the stable one, t = 0.294 at step 100 and
    still 0.297 at step 1000)."""
    return starts.perturbed(sc, initial_arc(sc, -1.0), np.random.default_rng(0), 0.15)


def test_a_run_whose_step_collapsed_is_cut_as_jammed_at_its_first_step_adjustment(monkeypatch):
    sc = _tent(30)
    X = _jamming_start(sc)
    opts = starts.RELAX_OPTIONS
    cut = starts.relax(sc, X, options=opts)
    # the step is adjusted every dt_adjust_every steps and checked every check_every: the cut comes at the first
    # check after the first adjustment
    assert cut.stopped.startswith("jammed") and cut.steps <= opts.dt_adjust_every + opts.check_every
    # the batched run takes the same decision at the same step (relax_many applies relax's rules)
    [many] = relax_many(sc, [X], options=opts)
    assert many.stopped == cut.stopped and many.steps == cut.steps and np.array_equal(many.nodes, cut.nodes)
    # main's jam test alone (the clock after JAM_STEPS) runs the same start to step 1000: the rule is what cuts it
    monkeypatch.setattr(starts, "JAM_DT_FRACTION", 0.0)
    old = starts.relax(sc, X, options=opts)
    assert old.stopped.startswith("jammed") and old.steps == starts.JAM_STEPS


def test_free_relaxations_are_not_cut_by_the_collapsed_step_test():
    """Perturbations of the arc by 0.1 x0 that fall freely (measured: they settle after 5400 - 8600 steps at
    N = 30, their step while falling >= 0.3 of the stable one, 30x above JAM_DT_FRACTION)."""
    sc = _tent(30)
    arc = initial_arc(sc, -1.0)
    for seed in range(3):
        r = starts.relax(sc, starts.perturbed(sc, arc, np.random.default_rng(seed), 0.1), options=starts.RELAX_OPTIONS)
        assert r.settled and not r.stopped
