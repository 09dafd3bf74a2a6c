"""Witness tests of the bead model (eqopt.dynamics, the paper's Section 4 method).

Reference values:
* the elastic catenary (Irvine, *Cable Structures*, 1981, eqs. 2.28-2.29): the closed form of a string with
  axial stiffness EA under its own weight per unstretched length; written out below, solved with fsolve for
  the two unknowns (horizontal tension H, arc length s* of the lowest point), independent of eqopt;
* the inextensible catenary is its EA -> infinity limit;
* the paper (Section 4): for g - p inside the critical range no equilibrium is reached; for g - h the string
  settles into self-contact;
* eqopt.solve's verdicts at the same ratios (the thing witnessed).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import fsolve

import eqopt
from eqopt import Bridge, Gravity, Pressure, Scene
from eqopt.dynamics import DynamicsError, DynamicsOptions, load_cycle, motion_character, simulate
from eqopt.dynamics.linear import bead_linearisation
from eqopt.dynamics.model import REST_GROWTH_TOL


def elastic_catenary(length, x0, y0, w, EA, s):
    """Positions at unstretched arc lengths ``s`` of an elastic catenary hung from (0, 0) to (x0, y0)."""
    def xy(H, ss, s):
        x = H * s / EA + (H / w) * (np.arcsinh(w * (s - ss) / H) + np.arcsinh(w * ss / H))
        y = w * (s ** 2 / 2 - ss * s) / EA + (np.sqrt(H ** 2 + w ** 2 * (s - ss) ** 2)
                                              - np.sqrt(H ** 2 + w ** 2 * ss ** 2)) / w
        return x, y

    def res(p):
        x, y = xy(math.exp(p[0]), p[1], length)
        return [x - x0, y - y0]

    p = fsolve(res, [0.0, length / 2], xtol=1e-14)
    assert max(abs(v) for v in res(p)) < 1e-12
    H, ss = math.exp(p[0]), p[1]
    x, y = xy(H, ss, np.asarray(s, dtype=float))
    tension = np.sqrt(H ** 2 + (w * (np.asarray(s) - ss)) ** 2)
    return np.stack([x, y], axis=1), tension


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_catenary_matches_elastic_closed_form_within_stretch_bias():
    L, EA, N = 1.5, 1000.0, 100
    scene = Scene(L, (1.0, 0.0), Gravity(1.0), segments=N)
    opts = DynamicsOptions(axial_stiffness=EA, velocity_tol=1e-5)
    r = simulate(scene, options=opts, record=False)
    assert r.settled
    elastic, _ = elastic_catenary(L, 1.0, 0.0, 1.0, EA, scene.arc)
    rigid, tension = elastic_catenary(L, 1.0, 0.0, 1.0, 1e15, scene.arc)
    # Tolerance: the lumped chain's discretisation error, O(l^2): measured 1.3e-4 at N = 50 and 3.2e-5 at
    # N = 100 for this catenary (the same error as the inextensible discrete chain against its continuum),
    # doubled; the settling error v_tol * gamma / omega_1^2 ~ 1e-5 * 2 / 4 is below it.
    tol = 6.5e-5
    assert np.max(np.abs(r.nodes - elastic)) < tol
    # The stretch bias, derived from k and the tension: to first order the string is longer by
    # dL = int T ds / EA (T of the inextensible catenary), so its sag grows by dsag/dL * dL.
    dL = float(np.trapezoid(tension, scene.arc)) / EA
    h = 1e-4
    sag = [float(-np.min(elastic_catenary(L + d, 1.0, 0.0, 1.0, 1e15, np.linspace(0, L + d, 201))[0][:, 1]))
           for d in (-h, h)]
    predicted = (sag[1] - sag[0]) / (2 * h) * dL
    measured = r.sag - float(-np.min(rigid[:, 1]))
    assert predicted > 5 * tol  # the bias is resolved: the test could see it missing
    assert measured == pytest.approx(predicted, rel=0.1, abs=tol)
    # and the beads sit measurably off the inextensible string by about that bias
    assert np.max(np.abs(r.nodes - rigid)) > 0.5 * predicted


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_gp_critical_range_never_settles():
    # L/x0 = 1.5 > p/g = 1.25 > 1: Corollary 1, no smooth equilibrium; at N = 50 the discrete model has only
    # the zero-tension family (strands + a V of T = 0 links with slack links, eqopt.solvers.zero_tension):
    # degenerate, a continuum of equilibria with no tension to restore a perturbed state
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0) - 1.25 * Bridge(1.0), segments=50)
    static = eqopt.solve(scene)
    assert static.regime is eqopt.Regime.DEGENERATE and static.regime_evidence["family_dimension"] >= 1
    r = simulate(scene, max_time=20.0, record=False)
    assert not r.settled
    tail = r.history_time > 10.0
    # the motion is sustained: the velocity never comes near the settling threshold in the second half
    # (a damped transient would have decayed by e^-(gamma t) = e^-20 by then)
    assert np.min(r.max_velocity[tail]) > 10 * r.options.velocity_tol
    ch = motion_character(r.history_time, r.kinetic_energy, r.depth_history)
    assert not ch["ke_decaying"] and ch["kind"] in ("periodic", "aperiodic")


def _gh_scene():
    return Scene(1.5, (1.0, 0.0), Gravity(1.0) - 0.9 * Pressure(1.0), segments=50)


@pytest.fixture(scope="module")
def gh_settled():
    """The beads of g - h at h/g = 0.9 run to rest once (deterministic); two tests read the final state."""
    return simulate(_gh_scene(), max_time=60.0, record=False)


def _mirror(nodes, x0=1.0):
    return np.column_stack([x0 - nodes[::-1, 0], nodes[::-1, 1]])


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_gh_beads_leave_the_symmetric_saddle_for_the_stable_self_contact_state(gh_settled, monkeypatch):
    """h/g = 0.9 inside x0/L < h/g < 1 (Corollary 3) at L/x0 = 1.5: the paper's self-contact regime.

    The beads start on a symmetric arc and stay symmetric to round-off, so they first come to rest (t ~ 10)
    on the symmetric double strand - a saddle of the bead model (its linearisation grows like e^(1.03 t)
    there; eqopt's reduced Hessian of the same strand has an eigenvalue -0.093).  The settling rule must not
    accept it: the run is kicked off along the growing mode and comes to rest at the stable, asymmetric strand
    that eqopt's default solve (which descends from saddles) returns, or its mirror image.  The saddle is the
    pressure ramp's (CONTACT.strand_start off: the continuum double strand's start lands on the stable one)."""
    from dataclasses import replace as dc_replace
    from eqopt.solvers import settings
    scene = _gh_scene()
    stable = eqopt.solve(scene)
    monkeypatch.setattr(settings, "CONTACT", dc_replace(settings.CONTACT, strand_start=False))
    saddle = eqopt.solve(scene, descend=False)
    assert saddle.regime is eqopt.Regime.SELF_CONTACT and saddle.stability.verdict == "unstable"
    assert stable.regime is eqopt.Regime.SELF_CONTACT and stable.stability.verdict == "stable"
    r = gh_settled
    assert r.settled and r.contacts > 0
    assert len(r.escapes) >= 1 and r.escapes[0][1] > 10 * REST_GROWTH_TOL  # it did rest on the saddle first
    assert r.rest_growth is not None and r.rest_growth < -REST_GROWTH_TOL  # and the final rest is stable
    # Tolerance: half a link.  Which beads touch is decided to within one bead (the repulsion lets touching
    # beads come slightly closer than the static model's distance l, and the stretch bias moves the shape by
    # ~5e-4 x0), so the contact zone and the kink can sit up to about half a link apart.
    l = scene.link_length
    near = min(np.max(np.linalg.norm(r.nodes - m, axis=1)) for m in (stable.nodes, _mirror(stable.nodes)))
    assert near < 0.5 * l
    # measured 0.13 l: the beads' soft repulsion lets the touching strands come closer than the static
    # model's distance l, which moves the double strand's lowest point by a fraction of a link
    assert r.sag == pytest.approx(stable.sag, abs=0.25 * l)


def test_a_symmetric_rest_on_a_saddle_is_not_settled(monkeypatch):
    """The settling rule's stability test, cheaply: the beads placed at rest exactly on the bead model's own
    symmetric double strand of g - h (h/g = 0.9, N = 50) stay there to round-off, so the velocity rule alone
    would call it settled.  With the rest check off that is what it says; with it on, the rest is found
    unstable (growth > 0, a real saddle of the bead forces) and, with no escapes allowed, reported as not
    settled, naming the growth rate.  The symmetric strand is the pressure ramp's (CONTACT.strand_start off: the
    continuum double strand's start lands on the stable staggered one)."""
    from dataclasses import replace as dc_replace
    from eqopt.solvers import settings
    monkeypatch.setattr(settings, "CONTACT", dc_replace(settings.CONTACT, strand_start=False))
    scene = _gh_scene()
    strand = eqopt.solve(scene, descend=False)
    assert strand.stability.verdict == "unstable"   # eqopt's reduced Hessian: an independent judgement
    lin, rest = bead_linearisation(scene, strand.nodes)
    # measured 1.03 at N = 50 (at N = 30 the bead strand is a slow saddle, 0.0076: too close to the threshold)
    assert lin.growth_rate() > 100 * REST_GROWTH_TOL
    quick = DynamicsOptions(min_time=0.2, settle_window=0.2)
    blind = simulate(scene, initial=rest, options=quick.replace(rest_check=False), max_time=2.0, record=False)
    assert blind.settled and blind.rest_growth is None
    held = simulate(scene, initial=rest, options=quick.replace(max_escapes=0), max_time=2.0, record=False)
    assert not held.settled and held.rest_growth > 10 * REST_GROWTH_TOL
    assert "unstable equilibrium" in held.summary()


def test_a_stable_rest_passes_the_rest_check():
    """A catenary (gravity only, N = 30) started on eqopt's solution settles with every small motion decaying:
    the damped modes of a stable state have max Re s = -gamma/2 = -1 (underdamped) or below 0 (overdamped)."""
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=30)
    r = simulate(scene, initial=eqopt.solve(scene).nodes, max_time=10.0, record=False)
    assert r.settled and not r.escapes and r.rest_growth < -REST_GROWTH_TOL


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_stable_equilibrium_perturbed_returns():
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=50)
    static = eqopt.solve(scene, stability=True)
    assert static.stability.verdict == "stable"
    s = scene.arc / scene.length
    bump = 0.03 * np.stack([np.sin(2 * np.pi * s), np.sin(np.pi * s)], axis=1)  # zero at the supports
    opts = DynamicsOptions(velocity_tol=1e-5)
    base = simulate(scene, initial=static.nodes, options=opts, record=False)
    kicked = simulate(scene, initial=static.nodes + bump, options=opts, record=False)
    assert base.settled and kicked.settled
    # both end in the bead model's (stretch-biased) equilibrium; the settling rule leaves v_tol * gamma /
    # omega_1^2 ~ 1e-5 of each, so 1e-4 is generous yet 300 times smaller than the kick
    assert np.max(np.abs(kicked.nodes - base.nodes)) < 1e-4
    assert np.max(np.abs(kicked.trajectory[0] - base.nodes)) > 0.02


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_saddle_perturbed_leaves_it_for_the_stable_state(monkeypatch):
    """g - h at h/g = 0.85, L/x0 = 1.5 (the tent), N = 50: eqopt's stability check calls the symmetric double
    strand a saddle (one negative reduced-Hessian eigenvalue) and descend=True finds the stable, asymmetric
    state below it.  Beads started on the saddle plus an antisymmetric kick of 1e-3 x0 must run away from it
    (measured: 1.2e-2 x0) and come to rest near the stable state (measured 4.5e-3 x0 = 0.15 l).  The saddle is
    the pressure ramp's (CONTACT.strand_start off: the continuum double strand's start lands on the stable one)."""
    from dataclasses import replace as dc_replace
    from eqopt.solvers import settings
    monkeypatch.setattr(settings, "CONTACT", dc_replace(settings.CONTACT, strand_start=False))
    scene = eqopt.builtin_scene("tent").replace(load=Gravity(1.0) - 0.85 * Pressure(1.0), segments=50)
    saddle = eqopt.solve(scene, stability=True, descend=False)
    low = eqopt.solve(scene, stability=True, descend=True)
    assert saddle.stability.verdict == "unstable" and low.stability.verdict == "stable"
    s = scene.arc / scene.length
    kick = 1e-3
    start = saddle.nodes + kick * np.stack([0.0 * s, np.sin(2 * np.pi * s)], axis=1)
    r = simulate(scene, initial=start, max_time=60.0, record=False)
    assert r.settled
    away = np.max(np.abs(r.nodes - saddle.nodes))
    mirror = np.column_stack([scene.x0 - low.nodes[::-1, 0], low.nodes[::-1, 1]])
    near = min(np.max(np.abs(r.nodes - low.nodes)), np.max(np.abs(r.nodes - mirror)))
    assert away > 5 * kick  # the kick grew: the state was not stable for the beads either
    # the stable state, to the self-contact tolerance (half a link) and closer than the saddle
    assert near < 0.5 * scene.link_length and near < 0.5 * away


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_string_on_a_ground_settles_onto_the_static_contact_state():
    # L/x0 = 1.5 hangs 0.5 below its supports; a ground at y = -0.3 catches its middle (eqopt: ground contact)
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=40, ground=eqopt.Ground(-0.3))
    static = eqopt.solve(scene)
    assert static.success and static.regime is eqopt.Regime.GROUND_CONTACT
    r = simulate(scene, max_time=40.0, record=False)  # the default start (an arc) is moved out of the ground
    assert r.settled
    l = scene.link_length
    # a bead lying on the ground carries its nodal weight g l (= l here) on the penalty kappa, so it sinks
    # l / kappa (measured: exactly that); the bound allows 10 nodal weights for the touchdown beads, where
    # the tension turns
    kappa = r.options.obstacle_stiffness * r.options.axial_stiffness / l
    assert 0.0 < r.penetration < 10 * l / kappa
    # shape: the stretch bias (~5e-4 x0 for the free catenary, less here: shorter free spans), doubled
    assert np.max(np.linalg.norm(r.nodes - static.nodes, axis=1)) < 1e-3


@pytest.mark.slow  # slow: a bead simulation run to rest (a long reference case; the slow set runs it, as .ci/run does)
def test_repulsion_pairs_found_by_kd_tree_match_brute_force(gh_settled):
    from eqopt.dynamics import BeadState
    scene = _gh_scene()
    r = gh_settled
    st = BeadState(scene, DynamicsOptions(), r.nodes)
    X = st.X
    i, j = np.triu_indices(X.shape[0], 2)
    brute = int(np.sum(np.linalg.norm(X[i] - X[j], axis=1) < st.rc))
    assert st.n_contacts == brute > 0


@pytest.mark.parametrize("field,value", [("axial_stiffness", -1.0), ("damping", float("nan")),
                                         ("check_every", 0), ("dt_safety", 2.0), ("velocity_tol", "x")])
def test_bad_options_name_the_field(field, value):
    with pytest.raises(DynamicsError, match=field):
        DynamicsOptions(**{field: value})


def test_bad_input_names_the_field():
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=10)
    with pytest.raises(DynamicsError, match="initial"):
        simulate(scene, initial=np.zeros((5, 2)))
    with pytest.raises(DynamicsError, match="max_time"):
        simulate(scene, max_time=-1.0)
    with pytest.raises(DynamicsError, match="parameter"):
        load_cycle(scene, "L", [0.0, 1.0])
    with pytest.raises(DynamicsError, match="values"):
        load_cycle(scene, "h", [1.0, 0.0])


def test_cli_simulate_bad_input_exit_code_2(capsys):
    from eqopt.cli import main
    assert main(["simulate", "--param", "x"]) == 2
    assert "--param" in capsys.readouterr().err
    assert main(["simulate", "--param", "h", "--steps", "1"]) == 2
    assert "--steps" in capsys.readouterr().err


def test_cli_simulate_cycle_writes_table_and_figures(tmp_path, capsys):
    from eqopt.cli import main
    out = tmp_path / "run"
    code = main(["simulate", "--param", "h", "--from", "0", "--to", "0.5", "--steps", "2", "--segments", "16",
                 "--max-time", "1", "--out", str(out), "--json"])
    assert code == 0
    import json
    data = json.loads(capsys.readouterr().out)
    assert [lv["value"] for lv in data["levels"]] == [0.0, 0.5, 0.0]
    for name in ("levels.csv", "shapes.npz", "cycle.png", "history.png"):
        assert (out / name).stat().st_size > 0


def test_animation_writes_a_gif(tmp_path):
    from PIL import Image
    from eqopt.dynamics import plot as dplot
    r = simulate(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=10), max_time=0.3)
    path = dplot.animate(r.times, r.trajectory, tmp_path / "m.gif", max_frames=4)
    assert Image.open(path).n_frames == min(4, len(r.times))


@pytest.mark.slow
def test_load_cycles_reproduce_the_paper():
    """The paper's protocol at N = 50: g - h settles at every level (self-contact inside the critical range),
    g - p does not settle inside 1 < p/g < L/x0 and settles outside it."""
    base = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=50)
    gh = load_cycle(base, "h", np.linspace(0.0, 1.2, 7), hold_time=40.0, progress=False)
    for lv in gh.levels:
        assert lv.settled, lv.as_dict()
        if 1.0 / 1.5 < lv.value < 1.0:
            assert lv.contacts > 0
    gp = load_cycle(base, "p", np.linspace(0.0, 2.0, 9), directions="up", hold_time=20.0, progress=False)
    for lv in gp.levels:
        if 1.0 < lv.value < 1.5:
            assert not lv.settled and not lv.character["ke_decaying"]
        elif lv.value < 1.0 or lv.value > 1.6:
            assert lv.settled
