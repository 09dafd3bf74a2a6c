"""The continuum g - h double strand (eqopt.theory.double_strand) and the cold self-contact start built from it
(eqopt.solvers.strand_start, tried first by eqopt.solvers.contact.solve_with_contact)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from eqopt import Gravity, Pressure, Scene
from eqopt.constraints.obstacles import Disk
from eqopt.loads import Bridge
from eqopt.options import SolveOptions
from eqopt.solvers import get_backend
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.contact import _continuation, solve_with_contact
from eqopt.solvers.strand_start import STRAND_START, double_strand_start
from eqopt.theory.double_strand import double_strand

L_OVER_X0 = 1.5


@pytest.mark.parametrize("ratio", [0.8, 1.0, 1.3])
def test_the_double_strand_solves_the_string_equations(ratio):
    # reference: an independent integration of the string's equations (T' = g sin a, T a' = g cos a - h; a the
    # slope angle, g = 1) from the junction (vertical tangent, T = g d: the strand's weight) upwards over the
    # arc's length L/2 - d; it must end at the support (0, 0).  rtol 1e-11 in the ODE solve: the end point is
    # then good to ~1e-9; the closed form's root is found to 1e-12 rad, its quadrature exact to round-off
    s = double_strand(ratio, 1.0, L_OVER_X0)
    assert s is not None and s.strand > 0.0 and s.fold > s.junction > 0.0

    def rhs(_, z):   # z = (x, y, a, T), integrated from the junction towards the left support
        x, y, a, T = z
        return [-math.cos(a), -math.sin(a), -(math.cos(a) - ratio) / T, -math.sin(a)]

    # walking back up the arc: at the junction the string heads straight down (a = -pi/2 along the string)
    z0 = [0.5, -s.junction, -0.5 * math.pi, s.strand]
    end = solve_ivp(rhs, (0.0, 0.5 * L_OVER_X0 - s.strand), z0, rtol=1e-11, atol=1e-13).y[:, -1]
    assert abs(end[0]) < 1e-8 and abs(end[1]) < 1e-8
    assert abs(-end[2] - s.beta0) < 1e-7            # the slope at the support: descending at beta0
    assert abs(end[3] - s.fold) < 1e-8               # T = g (y - y_fold) at the support


def test_the_double_strand_exists_only_inside_the_self_contact_range():
    # below x0/L the string is the smooth sag (Theorem 1): no strand; just above, the strand shrinks to nothing
    # and the slope at the supports tends to the wedge's arccos(x0/L) (the paper's limiting geometry)
    rho = 1.0 / L_OVER_X0
    assert double_strand(0.9 * rho, 1.0, L_OVER_X0) is None
    near = double_strand(rho * (1.0 + 1e-4), 1.0, L_OVER_X0)
    assert near.strand < 1e-3 and abs(near.beta0 - math.acos(rho)) < 1e-2
    lengths = [double_strand(r, 1.0, L_OVER_X0).strand for r in (0.8, 1.0, 1.2, 1.4)]
    assert all(b > a for a, b in zip(lengths, lengths[1:]))   # it lengthens with h/g (docs/regimes.md)


def _problem(ratio, n, **kw):
    return DiscreteProblem.from_scene(Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Pressure(ratio), segments=n, **kw))


@pytest.mark.parametrize("ratio", [0.9, 1.2])
def test_the_strand_start_reaches_the_ramped_state(ratio):
    # reference: the pressure ramp from the dead load (the route a cold solve took before the strand start), on
    # the same scene; the strand start's one solve must end on the same state: the same energy (both IPOPT at
    # tol 1e-9 on an O(1) energy, measured equal to 1e-14) and the same contacts or their mirror image (the
    # staggered strands make the lumped state asymmetric; the scene is symmetric)
    n = 60
    problem, backend, options = _problem(ratio, n), get_backend("nlp"), SolveOptions()
    got = solve_with_contact(backend, problem, options)
    assert got.evidence.contact_history[0]["stage"] == STRAND_START and got.warm.non_crossing
    ramped, _, clean, _ = _continuation(backend, problem, options, [])
    assert clean
    if abs(got.energy - ramped.energy) > 1e-8 * abs(ramped.energy):
        # the ramp is the fragile side: from starts perturbed by 1e-10 (the robustness check, seeds 3 and 5 of 6
        # at h/g 0.9) it ended on another state 8.4e-5 higher, while the strand start's energy was the same to
        # 1e-14 at every seed; the start must then not be the higher one
        assert got.energy < ramped.energy
        return
    pairs = {tuple(map(int, c[:2])) for c in got.contacts}
    ref = {tuple(map(int, c[:2])) for c in ramped.contacts}
    mirror = {(n - j, n - i) for i, j in ref}
    assert pairs == ref or pairs == mirror


def test_the_strand_start_applies_only_to_plain_g_h_on_level_supports():
    assert double_strand_start(_problem(1.0, 60)) is not None
    assert double_strand_start(_problem(1.0, 61)) is None             # no middle node for the fold
    assert double_strand_start(_problem(0.5, 60)) is None             # below x0/L: the smooth sag
    assert double_strand_start(_problem(1.0, 60, self_contact=False)) is None
    disk = Disk((0.5, -2.0), 0.1)
    assert double_strand_start(_problem(1.0, 60, obstacles=(disk,))) is None
    tilted = DiscreteProblem.from_scene(Scene(L_OVER_X0, (1.0, 0.2), Gravity(1) - Pressure(1.0), segments=60))
    assert double_strand_start(tilted) is None
    bridge = DiscreteProblem.from_scene(Scene(L_OVER_X0, (1.0, 0.0), Gravity(1) - Bridge(1.2), segments=60))
    assert double_strand_start(bridge) is None


def test_the_start_is_a_valid_contact_start():
    # the start's own geometry: no crossing, links within 2 % of l (each arc takes up the difference between the
    # strand's exact spacing and its own length: up to half a link spread over the ~N/3 links of an arc, 1.0 %
    # here), the strands' facing nodes a contact distance apart (the staggered packing) and constrained as pairs
    from eqopt.geometry import crossing_link_pairs
    problem = _problem(1.1, 80)
    start = double_strand_start(problem)
    nodes = start.nodes
    assert nodes.shape == (81, 2) and np.allclose(nodes[0], 0.0) and np.allclose(nodes[-1], (1.0, 0.0))
    assert crossing_link_pairs(nodes).shape[0] == 0
    links = np.hypot(*np.diff(nodes, axis=0).T) / problem.l
    assert np.all(np.abs(links - 1.0) < 0.02)
    m = 40
    assert abs(np.hypot(*(nodes[m - 1] - nodes[m + 1])) - problem.l) < 1e-9 * problem.l   # fold: 1 l apart
    pairs = {tuple(p) for p in start.contact_pairs}
    assert (m - 1, m + 1) in pairs and (m - 2, m + 1) in pairs and (m - 2, m + 2) in pairs
    assert np.all(start.tension >= 0.0) and np.all(start.contact_forces >= 0.0) and np.any(start.contact_forces > 0)


def test_a_start_that_does_not_end_clean_falls_back_to_the_ramp(monkeypatch):
    # a strand start without its pairs and with the right strand pushed through the left one (crossing) cannot end
    # clean: the loop marks its round as a fallback and solves as before (direct solve, pressure ramp), whose
    # answer must be an uncrossed SOLVED self-contact state; the verdict then does not take the strand route
    import eqopt.solvers.strand_start as strand_mod
    real = strand_mod.double_strand_start

    def crossed(problem):
        start = real(problem)
        nodes = start.nodes.copy()
        m = problem.N // 2
        nodes[m + 1:-1, 0] -= 3.0 * problem.l * (nodes[m + 1:-1, 1] < -0.1)
        return start.replace(nodes=nodes, contact_pairs=np.zeros((0, 2), dtype=int), contact_forces=None)

    monkeypatch.setattr(strand_mod, "double_strand_start", crossed)
    problem = _problem(1.0, 40)
    got = solve_with_contact(get_backend("nlp"), problem, SolveOptions())
    history = got.evidence.contact_history
    assert history[0]["stage"] == STRAND_START and any(e.get("fallback") for e in history)
    assert any(e["stage"].startswith("tau=") for e in history)
    from eqopt.geometry import crossing_link_pairs
    assert got.warm.non_crossing and crossing_link_pairs(got.nodes).shape[0] == 0 and len(got.contacts)
