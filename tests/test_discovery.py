"""eqopt.discover: distinct equilibria at one parameter (eqopt/discovery/).

References: the hanging catenary is the unique equilibrium of a string under gravity alone (a dead load: the
energy is linear and the constraints convex, so the minimum is global and unique), so discover must return
exactly it, stable and symmetric.  Deflation is checked against its definition (Farrell et al. 2015, eq. 3.7:
the deflated Newton step is the undeflated step times tau = 1 / (1 - grad(log M) . d)) by finite differences,
and by what it must do: a start next to a known root does not lead back to it.  The tent's one-end-curled
state (slow test) is the stable equilibrium that neither the sweep nor the trace reaches; its reference is the
bead model, an independent integrator of the same physics.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import eqopt
from eqopt import Disk, Gravity, Scene
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import Source, Stable, Symmetry, discover
from eqopt.discovery.deflation import deflated_newton
from eqopt.discovery.distance import (duplicate_distance, mirror_nodes, scene_is_mirror_symmetric,
                                      state_distance)


def test_bad_input_is_named_before_any_solve():
    tent = eqopt.builtin_scene("tent").replace(segments=20)
    with pytest.raises(ValueError, match="parameter: must be one of"):
        discover(tent, parameter="q", value=1.0)
    with pytest.raises(ValueError, match="parameter and value go together"):
        discover(tent, parameter="h")
    with pytest.raises(ValueError, match="scene must be an eqopt.Scene"):
        discover("tent")
    with pytest.raises(ValueError, match="max_rounds"):
        discover(tent, max_rounds=-1)
    with pytest.raises(ValueError, match="time_budget"):
        discover(tent, time_budget=0)
    # a load ratio against gravity on a scene without gravity: scene_at's message
    nograv = Scene(1.5, (1.0, 0.0), eqopt.Pressure(1.0), segments=20)
    with pytest.raises(ValueError, match="needs gravity"):
        discover(nograv, parameter="h", value=1.0)


def test_an_infeasible_scene_gives_a_clear_empty_result():
    """The string 1 + 1e-6 long cannot pass a disk on the chord (tests/test_ground.py: decided by geometry)."""
    disk = Disk((0.5, -0.005134760001647276), 0.15257602117318358)
    sc = Scene(1.000001, (1.0, 0.0), Gravity(1), segments=40, obstacles=(disk,))
    res = discover(sc)
    assert res.empty and res.exhausted
    assert "no admissible state" in res.reason and "infeasible" in res.reason
    assert "0 distinct equilibria" in res.summary()


def test_distance_is_resolution_aware_and_mirror_is_an_involution():
    tent = eqopt.builtin_scene("tent")
    assert scene_is_mirror_symmetric(tent)
    assert not scene_is_mirror_symmetric(tent.replace(span=(1.0, 0.2)))
    # a fraction of the link length: halves when N doubles
    a, b = duplicate_distance(tent.replace(segments=50)), duplicate_distance(tent.replace(segments=100))
    assert a == pytest.approx(2 * b, rel=1e-12)
    rng = np.random.default_rng(1)
    X = rng.normal(size=(101, 2))
    # x0 - (x0 - x) is x to round-off (|x| <= ~4 here: a few ulps)
    assert np.max(np.abs(mirror_nodes(tent, mirror_nodes(tent, X)) - X)) <= 1e-14
    assert state_distance(tent, X, mirror_nodes(tent, X), mirror=True) <= 1e-14


def test_the_catenary_is_the_only_state_and_the_search_says_it_is_exhausted():
    sc = Scene(1.5, (1.0, 0.0), Gravity(1), segments=16)
    res = discover(sc, max_rounds=2, bead_runs=1, verify=False)
    ref = eqopt.solve(sc)
    assert len(res.states) == 1, res.summary()
    s = res.states[0]
    assert s.stable is Stable.STABLE and s.smallest_eigenvalue > 0
    assert s.symmetry is Symmetry.SYMMETRIC and s.source is Source.SOLVE
    # the same state as eqopt.solve's, to the solver's accuracy (both pass the independent check at 1e-8)
    assert state_distance(sc, s.nodes, ref.nodes) < 1e-8
    assert res.exhausted and "found no new state" in res.reason
    assert sum(r.starts for r in res.searched) >= 6   # seeds, soft modes and bead runs were tried
    json.dumps(res.as_dict())   # plain data


def _tent_state(h=1.2, N=30):
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)
    return sc, eqopt.solve(sc, descend=False, verify=False)


def test_deflated_step_is_the_newton_step_scaled_by_tau():
    """grad(log M) by central differences of log M (the quantity whose gradient tau uses)."""
    from eqopt.discovery import deflation as D
    rng = np.random.default_rng(3)
    u, r = rng.normal(size=10), rng.normal(size=10)
    scale = 1.0 / 5

    def logm(v):
        d2 = float((v - r) @ (v - r)) * scale
        return np.log(d2 ** (-0.5 * D.DEFLATION_POWER) + D.DEFLATION_SHIFT)

    d2 = float((u - r) @ (u - r)) * scale
    inv = d2 ** (-0.5 * D.DEFLATION_POWER)
    analytic = (-D.DEFLATION_POWER * inv / d2 * scale) * (u - r) / (inv + D.DEFLATION_SHIFT)
    h = 1e-6
    fd = np.array([(logm(u + h * e) - logm(u - h * e)) / (2 * h) for e in np.eye(10)])
    assert np.max(np.abs(fd - analytic)) < 1e-7 * max(1.0, np.max(np.abs(analytic)))


def test_deflation_without_known_states_is_newton_and_with_one_leaves_it():
    sc, res = _tent_state()
    assert res.success
    pairs = np.array([[c.i, c.j] for c in res.contacts]).reshape(-1, 2)
    start = res.nodes.copy()
    start[1:-1] += 0.05 * sc.link_length * np.sin(np.linspace(0, np.pi, sc.segments - 1))[:, None]
    taut = res.tension > 1e-9 * res.max_tension   # the state's own active set (its slack tip links stay slack)
    plain = deflated_newton(sc, start, res.tension, pairs, [], taut=taut)
    assert plain.converged and state_distance(sc, plain.nodes, res.nodes) < 1e-7   # Newton returns to it
    defl = deflated_newton(sc, start, res.tension, pairs, [res.nodes], taut=taut)
    # the known root is removed: the run does not end on it (it converges elsewhere or not at all)
    assert not (defl.converged and state_distance(sc, defl.nodes, res.nodes) < duplicate_distance(sc))


def test_cli_discover_json_and_bad_param(capsys):
    from eqopt.cli import main
    code = main(["discover", "catenary", "--segments", "12", "--rounds", "1", "--bead-runs", "0", "--no-verify",
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and len(out["states"]) == 1 and out["states"][0]["stable"] == "stable"
    assert main(["discover", "--param", "q", "--value", "1"]) == 2
    assert "--param" in capsys.readouterr().err
    assert main(["discover", "--param", "h"]) == 2


def _ends(s, N):
    """Where a state's self-contacts sit: 'left' / 'right' (a loop inside that half: the end curled), 'mid'
    (strands of both halves touch: a double strand)."""
    return {("left" if max(i, j) < N // 2 else "right" if min(i, j) > N // 2 else "mid") for i, j in s.contacts}


@pytest.mark.slow   # a full default search at N = 50 (~8 s CPU) and a bead run (~1.5 s CPU)
def test_tent_one_end_curled_state_is_found_stable_and_the_beads_agree():
    """g - h at h/g = 1.2, L/x0 = 1.5, N = 50: the arch with one end curled into a loop at a support is a
    stable equilibrium (smallest reduced-Hessian eigenvalue ~ +0.09) that the sweep and the trace never reach;
    discover finds it (the code at main missed it at this seed), with the states around it: the double strand
    (stable, strands of both halves in contact) and the arch with both ends curled (a symmetric saddle at
    N = 50).  Every claim is the sign of the smallest reduced-Hessian eigenvalue; the curled arch's is checked
    independently: the bead model started from it perturbed by 0.01 x0 settles within 2e-2 x0 of it (the
    beads' stretch bias and contact softness are ~1e-3 x0 here)."""
    from eqopt.discovery.starts import perturbed_clear as perturbed
    from eqopt.dynamics import simulate
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=50), "h", 1.2)
    res = discover(sc, verify=False)
    N = sc.segments
    for s in res.states:
        assert s.result.residuals.ok
        assert (s.smallest_eigenvalue > 0) == (s.stable is Stable.STABLE), res.summary()
    # an arch (a part above the chord, by more than a link: 0.03 x0) with one end curled
    curled = [s for s in res.states if s.contacts and len(_ends(s, N)) == 1 and "mid" not in _ends(s, N)
              and s.result.rise > sc.link_length]
    assert curled, res.summary()
    s = curled[0]
    assert s.stable is Stable.STABLE and s.smallest_eigenvalue > 0 and s.symmetry is Symmetry.ASYMMETRIC
    strands = [t for t in res.states if "mid" in _ends(t, N) and t.result.rise == 0.0]
    assert any(t.stable is Stable.STABLE for t in strands), res.summary()
    both = [t for t in res.states if _ends(t, N) == {"left", "right"} and t.result.rise > sc.link_length]
    assert both and all(t.stable is Stable.UNSTABLE and t.symmetry is Symmetry.SYMMETRIC for t in both), \
        res.summary()
    # a smooth perturbation (sine modes; independent node noise of 0.01 x0 against 0.03 x0 links pushes beads
    # into each other's repulsion core, and the step shrinks until the run takes minutes)
    bead = simulate(sc, initial=perturbed(sc, s.nodes, np.random.default_rng(0), 0.01), max_time=60, record=False)
    assert bead.settled
    assert state_distance(sc, bead.nodes, s.nodes) < 2e-2   # measured 4e-4 x0


class _Jammed(Exception):
    pass


def _jam_guard(st):
    """Beads pressed into each other's repulsion core shrink the step to ~1e-6 (a run then takes hours): cut a
    run whose bead time lags 5 % of its stable steps after 2000 steps (eqopt.discovery.starts' jam rule)."""
    if st.steps >= 2000 and st.t < 0.05 * st.steps * st.dt_stable:
        raise _Jammed


def _bead_rests(sc, found, runs, seed):
    """``runs`` default bead runs (t <= 80) from the discovered states, round-robin, perturbed by smooth random
    displacements of 0.05 - 0.15 x0 (the coverage study's runs); the settled ones with their polish."""
    from eqopt.discovery.polish import polish
    from eqopt.discovery.starts import perturbed_clear as perturbed
    from eqopt.dynamics import simulate
    rng = np.random.default_rng(seed)
    out = []
    for k in range(runs):
        s = found.states[k % len(found.states)]
        start = perturbed(sc, s.nodes, rng, 0.05 + 0.1 * rng.random())
        try:
            run = simulate(sc, initial=start, max_time=80, record=False, monitor=_jam_guard)
        except _Jammed:
            continue
        if run.settled:
            out.append((k, run, polish(sc, run.nodes, [f.result for f in found.states])))
    return out


def _discovered(sc, seed):
    found = discover(sc, verify=False, seed=seed)
    assert found.states
    for s in found.states:
        assert s.result.success and s.result.residuals.ok
        assert (s.smallest_eigenvalue > 0) == (s.stable is Stable.STABLE)
    return found


@pytest.mark.slow   # 215 s on the loaded shared machine (~60 s alone): two searches (N = 30) and 10 bead runs
def test_bead_rests_polish_onto_static_states_and_the_smooth_ones_are_discovered():
    """Coverage (issue 20 acceptance, the slow-test share of studies/discover_coverage.py, N = 30), measured
    after polishing each bead rest to the static state nearest it (eqopt.discovery.polish).

    g - w at w/g = 0.5 (one smooth state): 4 runs; each rest lies on the discovered state within the beads'
    stretch bias (T / EA ~ 5e-4 x0: measured 3.5e-4 x0 at N = 30) and polishes onto it (the same root to the
    solver's tolerance: both pass the independent check at 1e-8; measured 5e-10 x0).

    g - h at h/g = 1.2 (contact states): 6 runs; a rest that polishes lies within a link of its static state
    (the beads' soft contact staggers a bead into the groove between two of the other strand, about half a
    link, plus the stretch bias: measured 0.44 - 0.54 l here, at most 0.82 l over the coverage study's 72
    polished rests, h/g = 0.5 - 1.6, docs/discover_coverage.md), and that state passed the independent check and
    is stable (the beads rest on it); a polish onto a discovered state is that root to the solver's tolerance.
    Whether every polished rest is a discovered state is the gap the long test below records."""
    from eqopt.discovery.polish import PolishRoute
    for sc, seed, runs in ((scene_at(Scene(1.5, (1.0, 0.0), Gravity(1), segments=30, self_contact=True,
                                           name="g-w"), "w", 0.5), 1, 4),
                           (scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.2), 2, 6)):
        found = _discovered(sc, seed)
        rests = _bead_rests(sc, found, runs, 5)
        assert len(rests) >= runs - 1, f"{sc.name}: {len(rests)} of {runs} bead runs settled"
        smooth = len(found.states) == 1 and not found.states[0].contacts
        for k, run, p in rests:
            if smooth:
                assert found.nearest(run.nodes)[1] < 2 * run.max_strain * sc.length / sc.x0
                assert p.known == 0, f"run {k}: the smooth rest polishes {p.known_distance:.3g} x0 from it"
            if p.route is PolishRoute.NONE:
                continue
            assert p.rest_to_static < sc.link_length / sc.x0, f"run {k}: rest -> static {p.rest_to_static:.3g}"
            assert p.equilibrium.residuals.ok and p.stable is Stable.STABLE, f"run {k}: {p.stable}"
            if p.known is not None:
                assert p.known_distance < 1e-6


@pytest.mark.slow   # ~100 s under load: a search at N = 30 (with the SHIFT source) and 10 bead runs
def test_bead_runs_from_random_perturbations_end_on_discovered_states():
    """The issue 20 acceptance for the contact states: every settled bead run's rest (10 runs of the tent at
    h/g = 1.2, N = 30, as above) polishes onto a state discover returned, within 2e-2 x0 (a polished rest is
    either that root, ~1e-9 x0, or another contact state, >= ~l/2 = 0.025 x0 away) - or is a bead-only rest:
    no back-end reaches a static state from it (nor within 1.5 l of it) and its balance as it stands needs
    links in compression (a bead spring pushes; a string cannot), which is the bead model's equilibrium, not a
    state discover missed (docs/discover_coverage.md: -0.04 to -0.05 of the largest tension at h/g = 1.2).
    Before the SHIFT source (eqopt.discovery.shifts) run 2 polished onto a stable double strand shifted by one
    link that discover had not returned (this test was a strict xfail)."""
    from eqopt.discovery.polish import Coverage, classify_rest, static_imbalance
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=30), "h", 1.2)
    found = _discovered(sc, 2)
    rests = _bead_rests(sc, found, 10, 5)
    assert len(rests) >= 8
    on = 0
    for k, run, p in rests:
        verdict = classify_rest(True, p)
        assert verdict is not Coverage.MISSED, f"run {k} polishes {p.known_distance:.3g} x0 from the nearest"
        if verdict is Coverage.NO_STATIC:
            # compression: the fit with link forces of either sign needs a push well beyond its 1e-14 round-off
            assert static_imbalance(sc, run.nodes).min_tension < -1e-3, f"run {k}: no static state near"
        else:
            on += 1
            assert p.known_distance < 2e-2
    # not vacuous: rests that polish onto a state (the study, docs/discover_coverage.md: 11 of the 20 settled
    # runs at h/g = 1.2, the other 9 bead-only rests)
    assert on >= 3, f"{on} of {len(rests)} rests on a discovered state"
