"""The accumulation protocol (eqopt/snow): the collapse point located two ways, its convergence in N, the
indicators against closed forms, the naive estimate, bad input, and the bead dynamics around s_c."""

import numpy as np
import pytest

from eqopt import Gravity, Pressure, Scene, Snow
from eqopt.loads.snow import Drift
from eqopt.snow import (CollapseKind, accumulate, base_scene, collapse_load, indicators, naive_collapse_load,
                        post_collapse, remaining_snow)
from eqopt.snow.indicators import midspan_measures, warning_onset

#: the reference roof: L/x0 = 1.5, h/g = 2 (a tent arch well inside its stable range at s = 0)
TENT = Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(2.0), segments=30)


@pytest.fixture(scope="module")
def path():
    return accumulate(TENT)


def test_the_collapse_is_located_and_agrees_with_the_bisection(path):
    # two independent locations of the first loss of stability: the trace's bordered test function (to 1e-10)
    # and a bisection on the stability of warm-started solves (to BISECTION_TOL = 1e-5): they must agree to
    # the bisection's bracket plus the stability sign's own resolution near a zero eigenvalue (1e-5)
    c = path.collapse
    assert c.onset_kind is CollapseKind.BRANCH_POINT and c.criticality == "supercritical"
    b = collapse_load(TENT, step=0.1)
    assert b.kind is CollapseKind.BRANCH_POINT
    assert abs(b.s_c - c.onset) < 2e-5
    # supercritical: the roof leans over onto a stable asymmetric branch, which folds a little later (the
    # collapse proper); the window is positive and small (0.3 % at N = 50)
    assert c.kind is CollapseKind.FOLD and 0.0 < c.s_c - c.onset < 0.02 * c.onset
    # the naive balance of resultants, s x0 + g L = h x0, gives 0.5: above the true s_c (the arch fails first)
    assert naive_collapse_load(TENT) == pytest.approx(0.5)
    assert c.s_c < 0.5


def test_indicators_on_the_path(path):
    ind = indicators(path)
    # symmetric roof: the midspan slope is 0 by symmetry (to round-off, 1e-9 degrees)
    assert np.max(np.abs(ind.midspan_slope)) < 1e-9
    # the curvature at midspan and the slope towards the middle fall monotonically before the collapse
    assert np.all(np.diff(ind.midspan_curvature) < 0) and np.all(np.diff(ind.quarter_slope) < 0)
    # the smallest eigenvalue falls to 0 at a branch point linearly: the linear law from the last two points
    # predicts the located onset to within 1 % (the law's curvature term over the last step, ~0.1 s_c)
    assert abs(ind.s_c_branch[-1] - ind.s_c) < 0.01 * ind.s_c
    assert warning_onset(ind.ratio, ind.s_c_branch, ind.s_c, 0.1) < 0.5


def test_remaining_snow_laws_are_exact_on_their_own_laws():
    # closed forms: lam = 2 sqrt(s_c - s) (fold) and lam = 3 (s_c - s) (branch point), s_c = 0.7
    s = np.linspace(0.0, 0.65, 7)
    fold, _ = remaining_snow(s, 2.0 * np.sqrt(0.7 - s))
    _, branch = remaining_snow(s, 3.0 * (0.7 - s))
    assert np.allclose(fold[1:], 0.7, atol=1e-12) and np.allclose(branch[1:], 0.7, atol=1e-12)
    assert np.isnan(fold[0]) and np.isnan(branch[0])
    # the onset of a usable warning: the first ratio from which every later estimate is within 10 %
    est = np.array([np.nan, 0.5, 0.9, 0.75, 0.72, np.nan])
    assert warning_onset(np.linspace(0, 1, 6), est, 0.7) == pytest.approx(0.6)


def test_midspan_measures_on_a_circular_arc():
    # closed form: an arc of radius R through both supports, rising: slope 0 at midspan, curvature 1/R, the
    # slope at x0/4 is asin((x0/2 - x0/4)/R); the polygon's errors are O(l^2) (bounds for 400 chords: 1e-4)
    R, N = 0.8, 400
    th = np.arcsin(0.5 / R)
    t = np.linspace(-th, th, N + 1)
    nodes = np.column_stack([0.5 + R * np.sin(t), R * np.cos(t) - R * np.cos(th)])
    slope, quarter, kappa = midspan_measures(nodes, 1.0)
    assert abs(slope) < 1e-9
    assert kappa == pytest.approx(1.0 / R, rel=1e-4)
    assert quarter == pytest.approx(np.degrees(np.arcsin(0.25 / R)), abs=1e-2)


def test_naive_estimate_with_drift():
    # the drift's mean factor divides the estimate: mean of 0.5 .. 1.5 is 1
    sc = Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(2.0) + Snow(0.0, drift=Drift.linear(0.2, 1.0)))
    assert naive_collapse_load(sc) == pytest.approx(0.5 / 0.6, rel=1e-9)
    assert base_scene(sc).load.terms[-1].drift == Drift.linear(0.2, 1.0)


@pytest.mark.slow
def test_a_shallow_drifted_roof_inverts_gradually():
    # L/x0 = 1.05, h/g = 3.05, drift 0.5 -> 1.5: the roof stays stable while its crown sinks through the chord
    # (no fold, no branch point): both methods report the gradual inversion at the same snow, the trace's
    # linear interpolation of the rise between its points (accuracy: its step, ~0.1) against the bisection's
    # bracket 1e-4; measured 2.3949 and 2.3924 at N = 30, above the naive 2.0
    sc = Scene(1.05, (1.0, 0.0), Gravity(1) - Pressure(3.05) + Snow(0.0, drift=Drift.linear(0.5, 1.5)), segments=20)
    a = accumulate(sc, s_max=4.0).collapse
    b = collapse_load(sc, s_max=4.0, tol=1e-4)
    assert a.kind is CollapseKind.INVERTED and b.kind is CollapseKind.INVERTED
    assert abs(a.s_c - b.s_c) < 0.02 and a.s_c > naive_collapse_load(sc)


def test_a_hanging_start_is_refused():
    # at h/g = 0.5 < 1, L/x0 = 1.5 the pressure cannot hold the string up: it hangs below its chord
    with pytest.raises(ValueError, match="not a standing roof"):
        collapse_load(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(0.5), segments=30))


def test_cli_sweeps_snow(tmp_path, capsys):
    # the command line takes the snow parameter from the registry: a scene file with shed snow, swept in s
    from eqopt.cli import main
    f = tmp_path / "roof.toml"
    f.write_text('length = 1.5\nspan = [1.0, 0.0]\nsegments = 20\n[load]\ngravity = 1.0\npressure = -2.0\n'
                 'snow = {intensity = 0.1, shedding = true}\n')
    code = main(["sweep", str(f), "--param", "s", "--from", "0", "--to", "0.3", "--steps", "3", "--direction", "up",
                 "--out", str(tmp_path / "out"), "--no-plots"])
    assert code == 0 and "solved 3" in capsys.readouterr().out


def test_bad_input():
    with pytest.raises(ValueError, match="load.g must be positive"):
        accumulate(Scene(1.5, (1.0, 0.0), Pressure(-2.0) + Snow(0.1)))
    with pytest.raises(ValueError, match="s_max must be positive"):
        accumulate(TENT, s_max=-1.0)
    with pytest.raises(ValueError, match="chunk must be positive"):
        accumulate(TENT, chunk=0.0)


@pytest.mark.slow
def test_collapse_converges_in_N():
    # the onset (the branch point located by the trace's bordered test function, to 1e-10) at N = 50, 100, 200:
    # differences fall as O(1/N^2) of the lumping (measured 3.28e-4 then 8.3e-5: ratio 3.9); the bound 3
    # leaves room for the next order.  Reference: the Richardson limit of the three, 0.45450
    s = [accumulate(TENT.replace(segments=N), criticality=False).collapse.onset for N in (50, 100, 200)]
    d1, d2 = s[1] - s[0], s[2] - s[1]
    assert d1 > 0 and d2 > 0 and d2 < d1 / 3 and d2 < 2e-4


@pytest.mark.slow
def test_dynamics_just_below_and_above(path):
    # the bead model (stiff springs, a different discretisation of the same string): from the last stable
    # state nudged along the critical mode it returns to the arch at 0.95 s_c and collapses at 1.05 s_c
    out = post_collapse(path, delta=0.05, max_time=80.0)
    top = np.max(path.stable_points[-1].nodes[:, 1])
    below, above = out["below"], out["above"]
    assert below.settled and abs(np.max(below.nodes[:, 1]) - top) < 0.05
    assert np.max(above.nodes[:, 1]) < top - 0.1
