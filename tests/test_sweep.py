"""Continuation sweeps: agreement with cold solves, hysteresis, branch jumps, resume after SIGKILL."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Pressure, Scene, builtin_scene
from eqopt.io import read_points
from eqopt.continuation.sweeps import load_sweep, scene_at, schedule, sweep

ROOT = Path(__file__).resolve().parents[1]


def _need(method: str) -> None:
    """Every back-end ships with eqopt: a missing one is a broken install and must fail, not skip."""
    from eqopt.solvers import get_backend
    get_backend(method)


# ---------------------------------------------------------------------------
# parameter mapping and schedule
# ---------------------------------------------------------------------------
def test_scene_at_maps_ratio_against_gravity():
    tent = builtin_scene("tent")  # g = 1, h = -0.8
    s = scene_at(tent.replace(load=Gravity(2.0) - Pressure(0.3)), "h", 0.5)
    # value lambda: load = Gravity(g) - lambda g Pressure, g kept from the scene
    assert s.load.intensity("g") == 2.0 and s.load.intensity("h") == -1.0
    assert scene_at(tent, "p", 1.5).load.intensity("p") == -1.5 and scene_at(tent, "p", 1.5).load.intensity("h") == -0.8
    assert scene_at(tent, "L", 2.0).length == 2.0 * tent.x0
    assert eqopt.sweep is sweep  # exported at package level


def test_scene_at_rejects_bad_input():
    tent = builtin_scene("tent")
    with pytest.raises(ValueError, match="parameter"):
        scene_at(tent, "q", 1.0)
    with pytest.raises(ValueError, match="load.g"):
        scene_at(tent.replace(load=Pressure(1.0)), "h", 0.5)
    with pytest.raises(ValueError, match="length"):  # L/x0 below the chord: the scene names the field
        sweep(tent, "L", [0.9, 1.2], progress=False)


def test_schedule_up_down_shares_turning_point():
    plan = schedule([0.0, 0.5, 1.0], "up-down")
    assert plan == [(0.0, "up"), (0.5, "up"), (1.0, "up"), (0.5, "down"), (0.0, "down")]
    assert schedule([0.0, 1.0], "down") == [(1.0, "down"), (0.0, "down")]
    with pytest.raises(ValueError, match="directions"):
        schedule([0.0], "sideways")


@pytest.mark.parametrize("values", ([0.5, 0.4, 0.3], [0.3, 0.3, 0.4]))
def test_schedule_rejects_values_not_increasing(values):
    # decreasing values used to run with every point labelled "up"; repeated ones made up/down pairs ambiguous
    with pytest.raises(ValueError, match="strictly increasing"):
        schedule(values, "up-down")


@pytest.mark.parametrize("values", ("0.1", [[0.1, 0.2]], [0.1, "x"]))
def test_schedule_rejects_values_that_are_not_a_sequence_of_numbers(values):
    with pytest.raises(ValueError, match="1-D sequence of numbers"):
        schedule(values, "up")


def test_resume_refuses_other_solver_settings(tmp_path):
    """A sweep resumed with other solver settings would mix two kinds of points in one table."""
    scene = builtin_scene("catenary").replace(segments=20)
    sweep(scene, "L", [1.2, 1.3], directions="up", out=tmp_path, progress=False)
    for changed in ({"warm": False}, {"tol_solver": 1e-3}, {"polish": False}, {"max_refine": 0}):
        with pytest.raises(ValueError, match="differs"):
            sweep(scene, "L", [1.2, 1.3], directions="up", out=tmp_path, resume=True, progress=False, **changed)


# ---------------------------------------------------------------------------
# continuation == solve from scratch where the solution is unique
# ---------------------------------------------------------------------------
def test_length_sweep_gravity_matches_cold_solves():
    """Gravity alone: the SOCP solution is unique, so warm continuation must land on the cold answer.

    Tolerance 1e-7 x0: both runs solve the same discrete problem to SOLVER_TOL = 1e-9 followed by the
    Newton polish (residual 1e-12); the only difference is the warm start.
    """
    _need("socp")
    scene = Scene(1.2, (1.0, 0.0), Gravity(1.0), segments=40)
    values = np.linspace(1.05, 2.0, 8)
    res = sweep(scene, "L", values, directions="up", progress=False)
    assert all(p.ok for p in res.points)
    for p in res.points:
        cold = eqopt.solve(scene_at(scene, "L", p.value))
        assert cold.success
        assert np.max(np.abs(cold.nodes - p.nodes)) < 1e-7
        assert abs(cold.min_tension - p.record.min_tension) < 1e-7 * cold.max_tension


def test_pressure_sweep_below_corollary_matches_cold_solves():
    """g - h with h/g below x0/L = 2/3 (L/x0 = 1.5): a unique smooth solution (Corollary 3 range not
    entered), so continuation up and down reproduces cold solves to 1e-6 x0 (solver tol 1e-9 + polish;
    1e-6 leaves room for IPOPT's contact-free tolerance on a non-convex problem)."""
    _need("nlp")
    scene = builtin_scene("tent").replace(segments=40)
    values = np.linspace(0.1, 0.6, 6)
    res = sweep(scene, "h", values, directions="up-down", method="nlp", progress=False)
    assert len(res) == 11 and all(p.ok for p in res.points)
    assert not res.branch_jumps
    for p in res.points:
        cold = eqopt.solve(scene_at(scene, "h", p.value), method="nlp")
        assert cold.success
        assert np.max(np.abs(cold.nodes - p.nodes)) < 1e-6
    assert res.hysteresis()["loop"] is None


@pytest.mark.slow  # slow: 61 points both ways at N = 100 (the small loop; the big one is the next test's, at N = 40)
# ---------------------------------------------------------------------------
# hysteresis and branch jumps (gravity against pressure)
# ---------------------------------------------------------------------------
def test_hysteresis_loop_gravity_vs_pressure_L15():
    """The tent (L/x0 = 1.5, N = 100, self-contact) cycled h/g 0 -> 1.2 -> 0 in steps of 0.02.

    Measured (this build): up and down branches differ inside the Corollary 3 range (x0/L, 1) =
    (0.667, 1): on the way up the string carries one self-contact pair at h/g = 0.72-0.74, on the way
    down two (the contact branch persists), shapes differing by ~0.011 x0 and sags by ~0.005. The test
    asks for a difference > 3e-3 x0 (3x the branch threshold SWEEP_BRANCH_DIFF, ~10^4 x the solver
    error) located inside the Corollary range, and identical branches (< 1e-3 x0) outside it. (The large
    loop of this scene lies beyond h/g = 1.2: see the next test.)
    """
    _need("nlp")
    scene = builtin_scene("tent")
    res = sweep(scene, "h", np.linspace(0.0, 1.2, 61), directions="up-down", progress=False)
    assert all(p.ok for p in res.points)
    h = res.hysteresis()
    assert h["loop"] is not None
    assert h["max_shape_diff"] > 3e-3
    lo, hi = 1.0 / scene.length_ratio, 1.0
    assert lo < h["loop"][0] <= h["loop"][1] < hi
    outside = [d for v, d in zip(h["values"], h["shape_diff"]) if v < lo or v > hi]
    assert max(outside) < 1e-3


def test_hysteresis_loop_L15_contact_branch_persists_past_h_equal_g():
    """The big loop at L/x0 = 1.5: going up, the self-contact branch persists far beyond h/g = 1 and
    snaps to the inflated arch between 1.8 and 1.9; going down, the arch persists to 1.5 and snaps back
    between 1.5 and 1.4. Measured at N = 100 (0 -> 2.4 -> 0, steps 0.05): loop [1.5, 1.8], shapes differ by
    up to 0.76 x0, sags by 0.40. Here N = 40 without refinement (max_refine=0, so the snaps are flagged on
    the 0.1 step itself; 3 s): same loop, shapes differ by 0.755 x0 at 1.5. The test asks for shape
    differences > 0.5 x0 at 1.5-1.8 (far above any discretisation effect: N = 40 vs 100 moves them by 0.005)
    and an up jump at a higher ratio than the down jump."""
    _need("nlp")
    scene = builtin_scene("tent").replace(segments=40)
    # jumps and loops are the N-link branch's (the verdict labels points, never changes the branch followed)
    res = sweep(scene, "h", np.linspace(1.3, 2.0, 8), directions="up-down", max_refine=0, progress=False, verify=False)
    assert all(p.ok for p in res.points)
    h = res.hysteresis()
    big = {round(v, 6): d for v, d in zip(h["values"], h["shape_diff"])}
    assert all(big[v] > 0.5 for v in (1.5, 1.6, 1.7, 1.8))
    assert big[1.9] < 1e-3 and big[1.3] < 0.05  # both arch at 1.9, both contact at 1.3
    ups = [p.value for p in res.branch_jumps if p.direction == "up"]
    downs = [p.value for p in res.branch_jumps if p.direction == "down"]
    # physics: one jump each way, the loop is open (up jump above the down jump), and the arch cannot
    # survive below the fold of its smooth family, lambda* = 1.2952 (eqopt.theory, checked independently
    # in test_exact_ranges_independent.py), so the down jump is flagged at most one grid step below it
    from eqopt.theory import nonsmooth_range
    lam_star = nonsmooth_range("h", scene.length_ratio, exact=True).upper
    assert len(ups) == 1 and len(downs) == 1 and ups[0] > downs[0]
    assert downs[0] > lam_star - 0.1
    # regression (values measured on this 0.1 grid, not an independent reference): up at 1.9, down at 1.4
    assert ups == [pytest.approx(1.9)] and downs == [pytest.approx(1.4)]


@pytest.mark.slow
def test_with_land_the_tents_down_jump_lands_on_the_one_end_curled_arch():
    """Issue 20 section 3, ``sweep(land=True)``: the beads from the arch past its branch point curl one end into
    a loop - the stable one-end-curled arch (discover: smallest reduced-Hessian eigenvalue +0.09 at N = 50) -
    not the double strand the solver's continuation from the old state converges to (without land: both
    branches in contact at 1.3 within 0.05 x0; with it the down branch at 1.3 is the curled arch, ~0.2 x0 from
    the up branch's double strand).  Same scene and grid as the test above."""
    _need("nlp")
    scene = builtin_scene("tent").replace(segments=40)
    res = sweep(scene, "h", np.linspace(1.3, 2.0, 8), directions="up-down", max_refine=0, progress=False,
                land=True)
    h = res.hysteresis()
    big = {round(v, 6): d for v, d in zip(h["values"], h["shape_diff"])}
    down_landing = [la for la in res.landings if la.direction == "down" and la.changed]
    assert down_landing and "end curled" in down_landing[0].description and "stable" in down_landing[0].description
    at13 = [p for p in res.points if p.direction == "down" and abs(p.value - 1.3) < 1e-9][0]
    ends = {int(i) < 20 for i, j, _f in at13.contacts} | {int(j) < 20 for i, j, _f in at13.contacts}
    assert at13.contacts.size and len(ends) == 1 and big[1.3] > 0.1   # contacts at one end only


def test_snap_through_marked_as_branch_jump():
    """g - h with L/x0 = 1.1: the hanging tent snaps to the inflated (upward) shape on the way up and
    snaps back at a lower h/g on the way down. Measured: up jump between h/g 1.1 and 1.2 (nodes move
    ~0.27 x0 even on the finest 1/8 sub-step), down jump between 1.0 and 0.9 (~0.23 x0); the refine
    threshold is SWEEP_REFINE_SHAPE = 0.08 x0, smooth steps here move < 0.03 x0."""
    _need("nlp")
    scene = builtin_scene("tent").replace(length=1.1, segments=60)
    # the snap-throughs are jumps of the followed N-link branch, which the string's verdict never changes:
    # verify=False (the verdicts' exact h range at L/x0 = 1.1 alone cost 3 s of CPU, 4x the sweep itself)
    res = sweep(scene, "h", np.linspace(0.8, 1.4, 7), directions="up-down", progress=False, verify=False)
    jumps = res.branch_jumps
    assert {p.direction for p in jumps} == {"up", "down"}
    up = [p.value for p in jumps if p.direction == "up"]
    down = [p.value for p in jumps if p.direction == "down"]
    assert min(down) < max(up)  # the loop: snaps back at a lower ratio than it snapped up
    assert all("snap" in p.record.events and p.record.substeps > 1 for p in jumps)
    assert res.hysteresis()["max_shape_diff"] > 0.1


def test_cold_sweep_has_no_refinement():
    _need("nlp")
    scene = builtin_scene("tent").replace(segments=30)
    res = sweep(scene, "h", [0.2, 0.3, 0.4], directions="up", warm=False, progress=False)
    assert all(p.record.substeps == 1 for p in res.points)
    assert all(p.ok for p in res.points)


# ---------------------------------------------------------------------------
# fault tolerance: kill a sweep mid-run, resume, compare with an uninterrupted run
# ---------------------------------------------------------------------------
_SCRIPT = textwrap.dedent("""
    import sys, time, numpy as np
    from eqopt import builtin_scene
    from eqopt.continuation.sweeps import sweep
    import eqopt.continuation.stepper as _s   # where a sweep step calls solve
    scene = builtin_scene("tent").replace(segments=30)
    slow = float(sys.argv[2])
    if slow:  # make every point take a while so the parent can kill us mid-run
        orig = _s.solve
        def solve(*a, **k):
            time.sleep(slow)
            return orig(*a, **k)
        _s.solve = solve
    sweep(scene, "h", np.linspace(0.0, 1.0, 11), directions="up-down", method="nlp", out=sys.argv[1],
          resume=len(sys.argv) > 3, progress=False)
""")

_NUMERIC = ("value", "sag", "min_tension", "max_tension", "energy", "shape_change")
_EXACT = ("index", "parameter", "direction", "status", "regime", "kinks", "contacts", "branch_jump", "method")


def _sweep_in_process(out, resume=False):
    """What _SCRIPT runs (without the slowing sleep)."""
    sweep(builtin_scene("tent").replace(segments=30), "h", np.linspace(0.0, 1.0, 11), directions="up-down",
          method="nlp", out=out, resume=resume, progress=False)


def _run(args, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-c", _SCRIPT, *args], env=env, **kw)


def test_resume_after_sigkill(tmp_path):
    _need("nlp")
    killed, ref = tmp_path / "killed", tmp_path / "ref"
    proc = _run([str(killed), "0.15"])
    deadline = time.time() + 120
    while time.time() < deadline:
        if len(read_points(killed)) >= 5:
            break
        if proc.poll() is not None:
            pytest.fail(f"sweep subprocess ended early with code {proc.returncode}")
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = read_points(killed)
    assert 5 <= len(before) < 21, "the kill must land mid-run"
    assert [r.index for r in before] == list(range(len(before)))

    # the kill is what needs a process of its own; the resume and the uninterrupted reference run the same
    # sweep call in this process (the resume takes over the killed process's stale lock)
    _sweep_in_process(killed, resume=True)
    _sweep_in_process(ref)
    after, full = read_points(killed), read_points(ref)
    assert [r.index for r in after] == list(range(21))  # nothing lost, nothing duplicated
    assert after[:len(before)] == before  # finished points untouched by the resume
    for a, b in zip(after, full):
        for c in _EXACT:
            assert getattr(a, c) == getattr(b, c), (a.index, c)
        for c in _NUMERIC:
            # same branch, same discrete solution: agreement to the solver tolerance (1e-9, polished);
            # 1e-6 allows the warm-start data rebuilt from disk to take a slightly different IPOPT path
            assert getattr(a, c) == pytest.approx(getattr(b, c), rel=1e-6, abs=1e-6), (a.index, c)
    res = load_sweep(killed)
    assert len(res) == 21 and res.points[-1].nodes.shape == (31, 2)


def test_new_sweep_refuses_a_used_folder(tmp_path):
    _need("nlp")
    scene = builtin_scene("tent").replace(segments=20)
    sweep(scene, "h", [0.1, 0.2], directions="up", method="nlp", out=tmp_path, progress=False)
    with pytest.raises(ValueError, match="resume"):
        sweep(scene, "h", [0.1, 0.2], directions="up", method="nlp", out=tmp_path, progress=False)
    with pytest.raises(ValueError, match="differs"):
        sweep(scene, "h", [0.1, 0.3], directions="up", method="nlp", out=tmp_path, resume=True, progress=False)
    # resuming a finished sweep solves nothing and returns the stored points
    res = sweep(scene, "h", [0.1, 0.2], directions="up", method="nlp", out=tmp_path, resume=True, progress=False)
    assert [p.record.index for p in res.points] == [0, 1]


def test_failed_step_is_bisected(monkeypatch):
    """A solver that fails on any step longer than 0.06 in h/g (forced here: IPOPT limited to one
    iteration) is rescued by bisection: 0.2 -> 0.4 needs sub-steps of 0.05 (depth 2); with refinement
    disabled the failure is reported in the table and the sweep continues from the last solved point."""
    _need("nlp")
    import sys as _sys
    mod = _sys.modules["eqopt.continuation.stepper"]   # where a sweep step calls solve
    real = mod.solve

    def picky(scene, *, warm_start=None, **kw):
        h_new = -scene.load.intensity("h") / scene.load.intensity("g")
        h_old = -warm_start.scene.load.intensity("h") / warm_start.scene.load.intensity("g") if warm_start is not None else h_new
        if abs(h_new - h_old) > 0.06:
            kw = dict(kw, max_iter=1, polish=False)
        return real(scene, warm_start=warm_start, **kw)

    monkeypatch.setattr(mod, "solve", picky)
    scene = builtin_scene("tent").replace(segments=30)
    res = sweep(scene, "h", [0.2, 0.4, 0.45], directions="up", method="nlp", progress=False)
    assert [p.ok for p in res.points] == [True, True, True]
    assert res.points[1].record.substeps == 1 + 2 + 4  # direct try, then two levels of halves
    assert res.points[2].record.substeps == 1
    cold = real(scene_at(scene, "h", 0.4), method="nlp")
    assert np.max(np.abs(cold.nodes - res.points[1].nodes)) < 1e-6

    res0 = sweep(scene, "h", [0.2, 0.4, 0.45], directions="up", method="nlp", max_refine=0, progress=False)
    assert res0.points[1].record.status == "iteration_limit" and "lost:iteration_limit" in res0.points[1].record.events
    assert not res0.points[2].ok  # 0.2 -> 0.45 is still too long a step for this solver


def test_progress_bar_and_summary(capsys):
    _need("nlp")
    scene = builtin_scene("tent").replace(segments=20)
    res = sweep(scene, "h", [0.1, 0.2], directions="up-down", method="nlp", progress=True)
    err = capsys.readouterr().err
    assert "sweep h" in err  # tqdm writes to stderr
    text = res.summary()
    assert "3 points" in text and "solved 3" in text and "hysteresis: none" in text
    quiet = sweep(scene, "h", [0.1, 0.2], directions="up", method="nlp", progress=False)
    assert capsys.readouterr().err == "" and len(quiet) == 2


# slow: the tent's whole sweep at N = 100 (101 points, ~3 s of CPU); by default the splitting rule is checked on
# hand-made points (tests/test_sweep_loops.py), the big loop and its jumps at N = 40 by
# test_hysteresis_loop_L15_contact_branch_persists_past_h_equal_g, and this
# same sweep runs (with its verdicts) in the README's sweep block (tests/test_docs.py)
@pytest.mark.slow
def test_hysteresis_loops_are_split_where_a_branch_jumps():
    """Issue 19 section 4: the tent's sweep (h/g 0..2 both ways in steps of 0.04, N = 100) has the big arch/contact loop closed by
    the down jump (~1.5) and the up jump (~1.8), and below the down jump a second, small loop (the two
    self-contact states the branches reach differ by about 0.01 x0).  Touching runs must be reported as two loops,
    the big one reaching the last value before the up jump (before: one loop [0.72, 1.8])."""
    import numpy as np
    from eqopt.continuation.sweeps import sweep
    from eqopt.scene import builtin_scene
    # the branches, jumps and loops are the N-link states the sweep follows (the string's verdict labels each point
    # but never changes the branch followed): verify=False asks the same of them at half the cost (the verdicts
    # are tested on this sweep by the README's sweep block, tests/test_docs.py); land="off": the solver's own
    # branches (by default the down jump at 1.48 lands on the curl, which holds to 0.78: a third loop, [0.8, 1.48],
    # tests/test_landing_auto.py)
    res = sweep(builtin_scene("tent").replace(segments=100), "h", np.linspace(0, 2, 51), directions="up-down",
                verify=False, land="off")
    jumps = {p.direction: p.value for p in res.branch_jumps}
    loops = res.hysteresis()["loops"]
    big = [lp for lp in loops if lp[2] > 0.3]
    assert len(big) == 1, loops
    lo, hi, _ = big[0]
    # the loop lies between the jumps: from one step above the down jump to one step below the up jump
    assert np.isclose(lo, jumps["down"] + 0.04) and np.isclose(hi, jumps["up"] - 0.04), (loops, jumps)
    assert all(lp[1] < lo or lp[0] > hi or lp is big[0] for lp in loops), loops     # no loop straddles it
    assert "closed by the down jump" in res.summary()
