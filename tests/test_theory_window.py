"""The symmetric shooting's theory window (issue 24 goal 2: the g - w critical points).

Inside the g - w critical range (1 < w/g < cosh z) the continuum theory allows only the kinked V, whose sides
leave the downward kink at +-theta_w, cos theta_w = g/w (closed form, eqopt.families).  ``symmetric_search`` with
``prefer = theta_w`` first shoots a window of +-SHOOTING.symmetric_theory_halfwidth / N rad around it (the
discrete V's middle slope lies within 1.26 / N of theta_w: measured at N = 100 and 400) and bisects its sign
changes with one shared look-ahead shoot.  Before, the search shot the 720-sample grid over (-pi, pi] first; its
step (8.7e-3 rad) is coarser than the spike of the map at N = 400, so at w/g = 1.882 and 2.409 the V came only
from the zoom level after it: five shoots of up to 720 shots each, against two of at most 128 now.

Before the shooting, the cascade tries Newton from the theory's own V (SHOOTING.theory_v_first) and takes it only
when it is the V: one active-set round, mirror-symmetric, kinked at the middle node alone.  The shooting's tests
below switch it off; the last two compare the solve with it against the solve without it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from eqopt.loads import Gravity, Wind
from eqopt.scene import Scene
from eqopt.solvers import settings as cfg
from eqopt.solvers import symmetric_shooting as ss
from eqopt.solvers.base import DiscreteProblem


def _problem(w, n):
    return DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(w), segments=n))


def _count_shoots(m) -> list:
    """Patch ``ss.shoot`` (through the monkeypatch ``m``) to record each shoot's number of shots."""
    calls = []
    shoot = ss.shoot

    def counted(*a, **k):
        calls.append(np.size(a[2]))
        return shoot(*a, **k)

    m.setattr(ss, "shoot", counted)
    return calls


def _search(problem, monkeypatch, prefer, window=True, accept=None):
    with monkeypatch.context() as m:
        calls = _count_shoots(m)
        if not window:
            m.setattr(cfg, "SHOOTING", dataclasses.replace(cfg.SHOOTING, symmetric_theory_samples=0))
        rep = ss.symmetric_search(problem, accept=accept, prefer=prefer)
    return rep, calls


def _middle_slope(problem, nodes):
    k = problem.N // 2
    d = nodes[k + 1] - nodes[k]
    return float(np.arctan2(d[1], d[0]))


@pytest.mark.parametrize("w", [1.882, 2.409])
def test_the_window_gives_the_kinked_v_in_two_small_shoots_at_n_400(w, monkeypatch):
    """The first start is the theory's V: its middle slope within 3 / N of theta_w (the window's half-width; the
    discrete offset is at most 1.26 / N, measured), the tip below the supports, the half chain spanning x0/2
    (the search's closing threshold: 0.25 link lengths).  Found in two shoots (the window, one look-ahead) of at
    most SHOOTING.symmetric_theory_lookahead midpoints, where the search without the window needs the grid of
    720, a zoom level and its bisection."""
    n = 400
    problem, theta = _problem(w, n), float(np.arccos(1.0 / w))
    rep, calls = _search(problem, monkeypatch, theta, accept=lambda r, T: True)
    assert len(rep.roots) == 1
    nodes, T = rep.roots[0]
    assert abs(_middle_slope(problem, nodes) - theta) <= 3.0 / n
    assert nodes[n // 2, 1] < 0.0 and np.all(T > 0.0)
    assert len(calls) == 2 and max(calls) <= cfg.SHOOTING.symmetric_theory_lookahead, calls
    _, plain = _search(problem, monkeypatch, theta, window=False, accept=lambda r, T: True)
    assert len(plain) > 2 and max(plain) == cfg.SHOOTING.symmetric_samples, plain


def test_a_window_without_a_root_falls_back_to_the_search_without_it(monkeypatch):
    """A preferred slope 0.3 rad off theta_w: the window holds no root, and the grid and zoom levels then run as
    without the window - the same starts (to round-off: the shots of another array length may round differently
    in the last bit, <= 2e-14 measured in tests/test_symmetric_lookahead.py; hence 1e-10, far below the 0.25-link
    closing threshold) and the same sign-change count past the window's."""
    problem = _problem(1.355, 100)
    wrong = float(np.arccos(1.0 / 1.355)) + 0.3
    rep, calls = _search(problem, monkeypatch, wrong)
    plain, plain_calls = _search(problem, monkeypatch, wrong, window=False)
    assert calls[0] == cfg.SHOOTING.symmetric_theory_samples and calls[1:] == plain_calls
    assert len(rep.roots) == len(plain.roots) >= 1
    for (r1, t1), (r2, t2) in zip(rep.roots, plain.roots):
        np.testing.assert_allclose(r1, r2, rtol=0, atol=1e-10)
        np.testing.assert_allclose(t1, t2, rtol=1e-10, atol=1e-10)
    assert rep.samples == plain.samples + cfg.SHOOTING.symmetric_theory_samples


def test_the_solve_takes_the_window_s_v_inside_the_critical_range(monkeypatch):
    """The whole solve (default options) at w/g = 2.409, N = 400: kinked at the middle node, its start the first
    shooting root, and the shooting's shoots are the window's two (the look-ahead prefill of the window's brackets
    replays every halving)."""
    from eqopt.result import Regime
    from eqopt.solve import solve

    calls = _count_shoots(monkeypatch)
    # the shooting itself (the theory's own V, tried before it, answers this point: see below)
    monkeypatch.setattr(cfg, "SHOOTING", dataclasses.replace(cfg.SHOOTING, theory_v_first=False))
    n = 400
    res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(2.409), segments=n))
    assert res.regime is Regime.KINKED and n // 2 in list(res.kinks)
    assert res.evidence.start == "Newton from shooting root 1", res.evidence.start
    assert len(calls) == 2, calls


def _solve(w, n, monkeypatch, theory_v=True):
    from eqopt.solve import solve

    with monkeypatch.context() as m:
        calls = _count_shoots(m)
        m.setattr(cfg, "SHOOTING", dataclasses.replace(cfg.SHOOTING, theory_v_first=theory_v))
        res = solve(Scene(1.5, (1.0, 0.0), Gravity(1) - Wind(w), segments=n))
    return res, calls


@pytest.mark.parametrize("w, n", [(1.355, 400), (2.409, 400), (1.091, 100)])
def test_newton_from_the_theory_s_v_gives_the_shooting_s_state_without_a_shoot(w, n, monkeypatch):
    """Inside the critical range the theory's own kinked V (eqopt.families: two bent legs ending at +-theta_w) is a
    Newton start; where it converges in one active-set round to a mirror-symmetric state kinked at the middle node
    alone, that is the answer, and the shooting does not run.  Reference: the same solve with the theory's V off
    (the symmetric shooting's V, as before): the same nodes to 1e-9 (both Newton solves converge to
    EQUATIONS.newton_tol; measured differences 1e-16 ... 5e-13), the same answers (regime, the verdict and its
    confidence, the string's kinks)."""
    res, calls = _solve(w, n, monkeypatch)
    ref, ref_calls = _solve(w, n, monkeypatch, theory_v=False)
    assert res.evidence.start == "Newton from the theory's V of two bent legs ending at theta_w"
    assert calls == [] and len(ref_calls) >= 2
    assert ref.evidence.start.startswith("Newton from shooting root")
    np.testing.assert_allclose(res.nodes, ref.nodes, rtol=0, atol=1e-9)
    assert (res.regime, res.verdict.regime, res.verdict.confidence) == (ref.regime, ref.verdict.regime,
                                                                        ref.verdict.confidence)
    assert list(res.kinks) == list(ref.kinks) == [n // 2]


def test_a_theory_v_state_with_other_kinks_is_not_taken(monkeypatch):
    """w/g = 1.05, N = 200: Newton from the theory's V converges (one round, mirror-symmetric) to a state kinked at
    nodes 79, 100 and 121 - not the theory's V, and not the shooting's (kinked at 100 alone).  It is not taken:
    the shooting runs and gives the V, as without the theory's start."""
    res, calls = _solve(1.05, 200, monkeypatch)
    ref, _ = _solve(1.05, 200, monkeypatch, theory_v=False)
    assert any("not taken" in a for a in res.evidence.attempts), res.evidence.attempts
    assert res.evidence.start.startswith("Newton from shooting root") and calls
    assert list(res.kinks) == list(ref.kinks) == [100]
    np.testing.assert_allclose(res.nodes, ref.nodes, rtol=0, atol=1e-9)
