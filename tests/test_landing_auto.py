"""``sweep(land="auto")``, the default: a jump's landing runs only where a rigorous test rejects the solver's state
(:func:`eqopt.discovery.landing.screen`; issue 20 item 3, docs/landing.md "land='auto'")."""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at, sweep
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.discovery.landing import REJECT_ENERGY_RTOL, energy_of, land, screen

KW = dict(verify=False, stability=False, descend=False)


def _ends(contacts, N: int) -> set:
    """Which halves of the string (True: the left) the self-contacts' nodes lie in."""
    return {int(k) < N // 2 for c in contacts for k in (c.i, c.j)}


@pytest.fixture(scope="module")
def main_job_148():
    """The main job's scene (tent, L/x0 = 1.5, N = 100) at its down jump: the symmetric arch at h/g = 1.52
    (Newton continuation along it from the cold solve at 2; stable there) and the solver's answer at 1.48, the
    NLP's: the 18-pair double strand the main job's sweep without landing continues on (docs/landing.md)."""
    tent = eqopt.builtin_scene("tent")
    arch = eqopt.solve(scene_at(tent, "h", 2.0), **KW)
    for h in (1.9, 1.8, 1.7, 1.6, 1.56, 1.52):
        arch = eqopt.solve(scene_at(tent, "h", h), method="equations", warm_start=arch, **KW)
    assert arch.success and not arch.contacts
    target = scene_at(tent, "h", 1.48)
    strand = eqopt.solve(target, **KW)
    assert strand.success and len(strand.contacts) > 10 and "double strand" in \
        eqopt.discovery.landing.describe(strand)
    return target, arch, strand


def test_the_main_jobs_double_strand_at_148_is_rejected_and_the_jump_lands_on_the_curl(main_job_148):
    """Issue 20 item 3 on the main job's down jump: the solver's double strand at h/g 1.48 lies *above* the energy
    of the arch continued to 1.48 (unstable, past its branch point), so no descending motion from the arch can end
    there: ``screen`` rejects it (energy margin positive, far above REJECT_ENERGY_RTOL: +1.8e-3 q L x0 measured),
    and ``land(screen_first=True)`` runs the flow, which lands on the stable right-end curl at a support
    (docs/landing.md's table: the flow's destination, 1 contact pair; the reference).  It is the flow
    ``land=True`` runs: the same state to 1e-12 x0 (both are the same deterministic steps; round-off ~1e-16)."""
    target, arch, strand = main_job_148
    auto = land(target, arch, strand, value=1.48, direction="down", screen_first=True)
    assert auto.how == "flow" and auto.changed and "run because the solver's state is not below the energy" in auto.why
    st = auto.state
    N = target.segments
    assert st.stability.verdict == "stable" and 0 < len(st.contacts) <= 2
    assert _ends(st.contacts, N) in ({True}, {False}) and all(N in (c.i, c.j) or 0 in (c.i, c.j)
                                                               for c in st.contacts)
    assert "end curled" in auto.description
    # the landed curl is below the double strand in energy (the flow descended past it)
    assert energy_of(target, st.nodes) < energy_of(target, strand.nodes)
    on = land(target, arch, strand, value=1.48, direction="down")
    assert on.how == "flow" and state_distance(target, on.state.nodes, auto.state.nodes) <= 1e-12


def test_screen_rejects_an_unstable_solver_state(main_job_148):
    """Test (ii): Newton (the equations back-end) continues the arch from 1.52 to 1.48, now unstable (past its
    branch point: a negative reduced-Hessian eigenvalue).  A flow ends on a stable state only, so ``screen``
    rejects it by stability, before any energy comparison (energy_margin None).  (Newton, a stationary-point
    solver, stays on the unstable arch whatever the start's round-off; the NLP, a minimiser, left it for a double
    strand under some 1e-10 start perturbations of the robustness check.)"""
    target, arch, _strand = main_job_148
    stay = eqopt.solve(target, method="equations", warm_start=arch, **KW)
    assert stay.success and not stay.contacts and state_distance(target, stay.nodes, arch.nodes) < 0.08
    sc = screen(target, arch, stay, arch.nodes)
    assert sc.rejected and sc.energy_margin is None and "unstable by the reduced Hessian" in sc.why
    assert sc.stability.eigenvalues[0] < 0


def test_a_fold_jump_whose_solver_state_passes_the_tests_is_kept_without_a_flow():
    """Tent, N = 40, h/g 1.7 -> 1.9 in steps of 0.05 (up; the cold start at 1.7 a double strand): the double strand unravels at its fold near 1.85 and the
    solver continues on the smooth symmetric arch, stable and 0.05 q L x0 below the lost state's energy at the new
    load.  ``land="auto"`` (the default) keeps it without a flow (``how`` "kept", the summary says it was not
    confirmed); ``land=True`` runs the flow and lands on the same state (the reference: the flow's destination,
    within the duplicate distance; measured 0 x0: the flow's known-state stop ends on the solver's state)."""
    tent = eqopt.builtin_scene("tent").replace(segments=40)
    vals = np.linspace(1.7, 1.9, 5)
    auto = sweep(tent, "h", vals, directions="up", progress=False, verify=False)
    assert len(auto.landings) == 1, [la.as_dict() for la in auto.landings]
    la = auto.landings[0]
    assert la.how == "kept" and not la.changed and la.state.regime.value == "smooth"
    assert "not contradicted by the energy and stability tests" in la.why and "land=True confirms" in la.why
    assert "lands   : up at h = " in auto.summary() and "kept the solver's continuation" in auto.summary()
    on = sweep(tent, "h", vals, directions="up", progress=False, verify=False, land=True)
    assert [x.how for x in on.landings] == ["flow"] and not on.landings[0].changed
    assert state_distance(tent, on.landings[0].state.nodes, la.state.nodes) <= duplicate_distance(tent)
    assert all(state_distance(tent, p.nodes, q.nodes) <= 1e-12 for p, q in zip(auto.points, on.points))


def test_screen_under_a_live_load_tests_the_damped_claim_only():
    """A live load (g - p, the bridge load: no energy) has only the stability test, with the damped linearisation
    of the landing's beads (damping 2, ``discovery.result.stability_claim``).  Tent, N = 30: the smooth arch at
    p/g = 1 is stable (max Re s = -1, the damping's -gamma/2: every mode oscillates and decays) and is kept; the
    two-curl state at p/g = 0.5 grows (max Re s +0.86 measured) and is rejected.  No energy test either way."""
    tent = eqopt.builtin_scene("tent").replace(segments=30)
    stable = eqopt.solve(scene_at(tent, "p", 1.0), **KW)
    growing = eqopt.solve(scene_at(tent, "p", 0.5), **KW)
    assert stable.success and growing.success
    kept = screen(stable.scene, stable, stable, stable.nodes)
    assert not kept.rejected and kept.energy_margin is None
    assert "damped linearisation" in kept.why and "no energy" in kept.why and "bead run" in kept.why
    gone = screen(growing.scene, growing, growing, growing.nodes)
    assert gone.rejected and gone.energy_margin is None and "unstable by the damped linearisation" in gone.why


def test_the_energy_tolerance_is_on_the_side_of_running_the_flow(main_job_148):
    """A solver state at the start's energy cannot be told from one just above it by the energies' accuracy
    (~1e-10 q L x0, docs/landing.md): REJECT_ENERGY_RTOL makes ``screen`` reject it (the flow then runs: the safe side).  The
    stable arch at 1.52 offered as its own 'solver state' from itself as the lost state (a fold start: the
    reference is the lost state's energy) has margin exactly 0 and is rejected by the energy test."""
    _target, arch, _strand = main_job_148
    assert 0 < REJECT_ENERGY_RTOL < 1e-3
    same = screen(arch.scene, arch, arch, arch.nodes)
    assert same.stability.verdict == "stable"
    assert same.rejected and same.energy_margin == 0.0 and "not below the energy of the lost state" in same.why


def test_sweep_land_accepts_auto_on_off_and_the_booleans_and_names_a_bad_value():
    tent = eqopt.builtin_scene("tent").replace(segments=8)
    with pytest.raises(ValueError, match=r"land must be 'auto', 'on', 'off', True or False, got 'yes'"):
        sweep(tent, "h", [0.1, 0.2], land="yes", progress=False)
    with pytest.raises(ValueError, match="land must be"):
        sweep(tent, "h", [0.1, 0.2], land=1, progress=False)


def test_cli_land_flag():
    """``--land`` alone is ``on`` (the flag before ``auto``), the default ``auto``."""
    import argparse
    from eqopt.cli import sweep_cmd
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers()
    sweep_cmd.register(sub)
    assert ap.parse_args(["sweep"]).land == "auto"
    assert ap.parse_args(["sweep", "--land"]).land == "on"
    assert ap.parse_args(["sweep", "--land", "off"]).land == "off"
    assert ap.parse_args(["sweep", "tent", "--land"]).land == "on"
    with pytest.raises(SystemExit):
        ap.parse_args(["sweep", "--land", "maybe"])


@pytest.mark.slow
def test_the_main_job_by_default_lands_on_the_curl_at_148_and_keeps_the_other_jumps():
    """The README's main job (tent, N = 100, h/g 0 -> 2 -> 0 in 51 steps) with the default ``land="auto"``: three
    jumps as with ``land=True`` (docs/landing.md: up 1.84 onto the arch, down 1.48 onto the right-end curl, down
    0.76 onto a double strand).  At 1.48 the flow runs (the double strand rejected by the energy test) and lands on
    the stable curl; the other two keep the solver's state, which is where ``land=True``'s flow ends (0 x0 in the
    docs' runs and studies/landing_auto.py)."""
    tent = eqopt.builtin_scene("tent")
    res = sweep(tent, "h", np.linspace(0.0, 2.0, 51), directions="up-down", progress=False)
    got = [(la.direction, round(la.value, 6), la.how) for la in res.landings]
    assert got == [("up", 1.84, "kept"), ("down", 1.48, "flow"), ("down", 0.76, "kept")], got
    curl = res.landings[1]
    assert curl.changed and curl.state.stability.verdict == "stable" and "end curled" in curl.description
    assert len(curl.state.contacts) <= 2
    down = [p for p in res.points if p.record.direction == "down" and 0.78 <= p.value <= 1.44]
    assert down and all(p.record.regime == "self_contact" for p in down)
    # the hysteresis: the arch/contact loop [1.52, 1.8] and, below it, the curl against the up branch's double
    # strand, [0.8, 1.48], closed by the curl's own end at 0.76 (both > 0.3 x0: different states, not N effects)
    big = [lp for lp in res.hysteresis()["loops"] if lp[2] > 0.3]
    assert [(round(a, 6), round(b, 6)) for a, b, _ in big] == [(0.8, 1.48), (1.52, 1.8)], big


@pytest.mark.slow
def test_a_live_load_sweep_lands_only_where_the_damped_claim_rejects():
    """Tent, N = 30, g - p, p/g 0.5 -> 1.1 -> 0.5: the up jump at 1.1 lands on a stable arch the bead run of
    ``land=True`` confirms (1.6e-13 x0 measured) - kept by ``auto`` without beads; at the down jump to 0.5 the
    solver's state grows under the damped linearisation and the beads run, as with ``land=True`` (same state to
    1e-12 x0: the same bead run)."""
    tent = eqopt.builtin_scene("tent").replace(segments=30)
    vals = np.array([0.5, 0.7, 0.9, 1.1])
    auto = sweep(tent, "p", vals, directions="up-down", progress=False, verify=False)
    on = sweep(tent, "p", vals, directions="up-down", progress=False, verify=False, land="on")
    assert [la.how for la in auto.landings] == ["kept", "beads"]
    assert [la.how for la in on.landings] == ["beads", "beads"]
    for a, b in zip(auto.landings, on.landings):
        assert a.value == b.value and state_distance(tent, a.state.nodes, b.state.nodes) <= duplicate_distance(tent)
    assert state_distance(tent, auto.landings[1].state.nodes, on.landings[1].state.nodes) <= 1e-12
