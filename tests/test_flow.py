"""The constrained gradient flow of the landing (eqopt.solvers.proximal, eqopt.discovery.flow).

References: a proximal step's defining inequality (its minimiser is no worse than the start, a feasible point of
the same problem); the NLP's own energy minimisation (a stable equilibrium is a fixed point of the flow); the
paper's damped bead model (the flow from a saddle ends where the beads end)."""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import duplicate_distance, mirror_nodes, state_distance
from eqopt.discovery.flow import choose_side, gradient_flow
from eqopt.discovery.landing import land
from eqopt.options import SolveOptions
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.proximal import proximal_step
from eqopt.stability import assess_stability

KW = dict(verify=False, stability=False, descend=False)


def _tent(N: int = 30):
    return eqopt.builtin_scene("tent").replace(segments=N)


def _saddle(N: int = 30):
    """The tent's symmetric arch continued by Newton from h/g = 1.9 to 1.4, past its branch point (unstable)."""
    tent = _tent(N)
    s = eqopt.solve(scene_at(tent, "h", 1.9), **KW)
    for h in (1.8, 1.7, 1.6, 1.5, 1.45, 1.4):
        s = eqopt.solve(scene_at(tent, "h", h), method="equations", warm_start=s, **KW)
    return s


def test_a_proximal_step_descends_and_a_stable_equilibrium_is_its_fixed_point():
    """Tent N = 30.  (1) The arch at h/g = 1.9 (stable, the NLP's minimiser, Newton-polished to ~1e-12) is a
    fixed point of the proximal step for any tau: the step returns it to 1e-6 x0 (IPOPT's tolerance 1e-8 on the
    O(1) scaled gradient, divided by the smallest stiffness ~1e-2).  (2) From the arch of h/g = 1.4 (feasible:
    every link taut) under h/g = 1.3 (not an equilibrium there), the minimiser x1 of E/l + |x - x0|^2 / (2 tau)
    satisfies the defining inequality E(x1)/l + |x1 - x0|^2 / (2 tau) <= E(x0)/l (x0 is feasible for the same
    problem), with round-off 1e-9 of the O(1) objective, and it moved (the start is not an equilibrium)."""
    opts = SolveOptions(**KW, restart=False)
    stable = eqopt.solve(scene_at(_tent(), "h", 1.9), **KW)
    prob = DiscreteProblem.from_scene(stable.scene)
    x = stable.nodes / prob.length_unit
    for tau in (0.1, 10.0):
        st = proximal_step(prob, x, tau, [], opts)
        assert st.status.value == "solved" and float(np.max(np.abs(st.nodes - x))) < 1e-6
    start = _saddle().nodes
    prob = DiscreteProblem.from_scene(scene_at(_tent(), "h", 1.3))
    x0 = start / prob.length_unit
    for tau in (0.05, 1.0):
        st = proximal_step(prob, x0, tau, [], opts)
        f1 = prob.model.energy(st.nodes) / prob.l + float(np.sum((st.nodes - x0) ** 2)) / (2 * tau)
        assert f1 <= prob.model.energy(x0) / prob.l + 1e-9
        assert float(np.max(np.abs(st.nodes - x0))) > 1e-3


def test_choose_side_takes_the_lower_energy_and_a_fixed_convention_on_a_tie():
    """A mirror-symmetric saddle (the tent's arch past its branch point, N = 30) pushed both ways along its
    antisymmetric unstable mode: the two shapes are mirror images (equal energy to round-off), and the choice is
    the one whose left half moves up whichever order they come in (a convention, not round-off).  Of a
    shape and the same shape lowered by 0.1 x0 under gravity-dominated load, the lower-energy one is taken."""
    from dataclasses import replace
    from eqopt.discovery.starts import soft_mode_shapes
    saddle = _saddle()
    stab = assess_stability(saddle)
    assert stab.verdict == "unstable"
    shapes = [s for _w, s in soft_mode_shapes(replace(saddle, stability=stab), modes=1, negative_only=True)]
    assert len(shapes) == 2
    sc = saddle.scene
    assert state_distance(sc, shapes[0], mirror_nodes(sc, shapes[1])) < 1e-6 * sc.x0
    half = sc.segments // 2
    for order in (shapes, shapes[::-1]):
        got = choose_side(sc, saddle.nodes, order)
        assert float(np.sum((got - saddle.nodes)[1:half, 1])) > 0.0
    heavy = scene_at(_tent(), "h", 0.2)   # gravity wins: a lower shape has less energy
    low = saddle.nodes.copy()
    low[1:-1, 1] -= 0.1 * sc.x0
    assert choose_side(heavy, saddle.nodes, [saddle.nodes, low]) is low


def test_choose_side_counts_the_strain_energy_of_elastic_links():
    """With elastic links (Scene.ea) the energy of a shape is the load's plus the links' strain energy (the
    energy Equilibrium.energy reports, solvers.base.elastic_energy).  The tent's saddle (N = 30, link
    l = 0.05 x0) lowered by 0.1 x0 under a gravity-dominated load has the lower load energy (by ~0.1 x0 times
    the weight 1.5 q x0), but its two end links are stretched to ~2.2 l: with EA = 100 q their strain energy,
    0.5 EA l sum(strain^2) ~ 3.6 q x0^2, is ~20x the load's gain - the unlowered shape is the lower one, which
    the load energy alone (the choice before) gets the wrong way round."""
    saddle = _saddle()
    low = saddle.nodes.copy()
    low[1:-1, 1] -= 0.1 * saddle.scene.x0
    elastic = scene_at(_tent().replace(ea=100.0), "h", 0.2)
    prob = DiscreteProblem.from_scene(elastic)
    load_only = [float(prob.model.energy(s / prob.length_unit)) for s in (saddle.nodes, low)]
    assert load_only[1] < load_only[0]    # the load alone prefers the lowered shape
    assert choose_side(elastic, saddle.nodes, [saddle.nodes, low]) is saddle.nodes


def test_the_flow_needs_an_energy_and_land_checks_its_method():
    """The bridge scene's load is not conservative: the flow refuses it naming why, before any solve; land's
    method is checked by name."""
    bridge = eqopt.builtin_scene("bridge")
    with pytest.raises(ValueError, match="conservative"):
        gradient_flow(bridge, np.zeros((bridge.segments + 1, 2)))
    tent = _tent()
    s = eqopt.solve(scene_at(tent, "h", 1.9), **KW)
    with pytest.raises(ValueError, match="method"):
        land(s.scene, s, s, value=1.9, method="newton")


@pytest.mark.slow
def test_the_flow_lands_the_tents_down_jump_where_the_beads_land():
    """Tent N = 40, the jump of a down sweep at its branch point: the symmetric arch of h/g = 1.5 (the lost
    state, Newton-continued from 1.9) under h/g = 1.45, the NLP's continuation from it as the solver's answer.  land() by the gradient flow
    ends on a stable state (smallest reduced-Hessian eigenvalue > 0, well above the eigen-solver's round-off)
    with contacts at one end (a curled end), and land() by the damped bead run (the paper's model) from the same
    lost state ends on the same state or its mirror image (the pitchfork's two sides): both are Newton roots of
    the same equations, so one state means agreement far below the duplicate distance (0.05 link lengths).
    (Not at N = 30: there the arch's unstable eigenvalue is -0.02, the fall fast, and the beads' inertia carries
    them past the flow's right-end curl to a larger left-end one, docs/landing.md.)"""
    tent = _tent(40)
    s = eqopt.solve(scene_at(tent, "h", 1.9), **KW)
    for h in (1.8, 1.7, 1.6, 1.5):
        s = eqopt.solve(scene_at(tent, "h", h), method="equations", warm_start=s, **KW)
    target = scene_at(tent, "h", 1.45)
    solver = eqopt.solve(target, warm_start=s, **KW)
    got = {m: land(target, s, solver, value=1.45, direction="down", method=m) for m in ("flow", "beads")}
    fl = got["flow"]
    assert fl.how == "flow" and fl.state.stability.verdict == "stable", fl.why
    assert fl.state.stability.eigenvalues[0] > 1e-4
    N = tent.segments
    ends = {int(k) < N // 2 for c in fl.state.contacts for k in (c.i, c.j)}
    assert len(fl.state.contacts) > 0 and len(ends) == 1
    bd = got["beads"]
    assert bd.how == "beads" and bd.state.stability.verdict == "stable", bd.why
    assert state_distance(target, bd.state.nodes, fl.state.nodes, mirror=True) < duplicate_distance(target)


def test_the_unstable_push_at_n100_takes_the_sparse_mode_and_the_same_shapes_as_the_dense_one(monkeypatch):
    """Tent N = 100, the symmetric arch continued by Newton to h/g = 1.4, past its branch point (unstable,
    eigenvalue ~ -0.006).  :func:`flow.unstable_shapes` (the landing's push along the unstable mode) gives the
    two shapes +- 1.5 link lengths along the mode that the dense reduced stiffness gives
    (:func:`starts.soft_mode_shapes`, numpy's eigh of Z^T K Z), as a set: the sparse mode's sign is arbitrary.
    Tolerance 1e-5 link lengths per node: ARPACK's residual tolerance 1e-8 relative to the shifted inverse
    (SPARSE_EIGEN_RTOL) over the gap to the next eigenvalue (~0.02) bounds the mode's error at ~1e-6 of its unit
    size.  Then, with the dense form patched to raise (``stability._reduced``: the null-space SVD that cost
    0.3 - 0.5 s of CPU at the main job's 1.48 landing with OpenBLAS's threads spinning), the push still works:
    it does not form the dense reduced stiffness."""
    from dataclasses import replace
    import eqopt.stability as stability
    from eqopt.discovery.flow import unstable_shapes
    from eqopt.discovery.starts import soft_mode_shapes
    saddle = _saddle(100)
    stab = assess_stability(saddle)
    assert stab.verdict == "unstable"
    dense = soft_mode_shapes(replace(saddle, stability=stab), modes=1, negative_only=True)
    sparse = unstable_shapes(saddle, stab)
    assert len(dense) == len(sparse) == 2
    l = saddle.scene.link_length
    assert {w.split(" x ")[0] for w, _s in sparse} == {w.split(" x ")[0] for w, _s in dense}   # same eigenvalue
    err = min(max(float(np.max(np.abs(a - b))) for (_w, a), (_v, b) in zip(dense, order))
              for order in (sparse, sparse[::-1]))
    assert err < 1e-5 * l, err / l

    def no_dense(*_a, **_k):
        raise AssertionError("the dense reduced stiffness was formed")
    monkeypatch.setattr(stability, "_reduced", no_dense)
    again = unstable_shapes(saddle, stab)
    assert min(max(float(np.max(np.abs(a - b))) for (_w, a), (_v, b) in zip(dense, order))
               for order in (again, again[::-1])) < 1e-5 * l


def test_the_sparse_unstable_modes_sign_is_fixed_so_the_landings_words_do_not_change_between_runs(monkeypatch):
    """ARPACK starts from a random vector, so the sign of the mode :func:`stability.unstable_mode` returns changes
    between runs (the main job's 1.48 landing said "x +1" in one run of studies/landing_main.py and "x -1" in the
    next, the same shape taken).  With the mode's sign flipped, :func:`flow.unstable_shapes` returns the same two
    shapes in the same order with the same words (to round-off: the sign fix is exact)."""
    import eqopt.discovery.flow as flow_mod
    import eqopt.stability as stability
    saddle = _saddle(100)
    stab = assess_stability(saddle)
    ev, mode = stability.unstable_mode(saddle)
    for sign in (1.0, -1.0):
        monkeypatch.setattr(stability, "unstable_mode", lambda _r, s=sign: (ev, s * mode))
        got = flow_mod.unstable_shapes(saddle, stab)
        if sign > 0:
            ref = got
    assert [w for w, _s in got] == [w for w, _s in ref]
    assert max(float(np.max(np.abs(a - b))) for (_w, a), (_v, b) in zip(got, ref)) < 1e-15 * saddle.scene.x0
