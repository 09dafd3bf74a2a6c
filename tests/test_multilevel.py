"""The coarse-to-fine route of large N (eqopt.solvers.multilevel), exercised at moderate N.

The route solves the scene at a coarse N, resamples and runs the active-set Newton at the fine N; what it
returns must be the fine problem's own discrete equilibrium.  References: (1) the back-end's ordinary answer at
the same N (IPOPT / Clarabel + polish; both are KKT points of the same discrete problem, and the SOCP's is
unique, being convex), so the two agree to the Newton round-off, 1e-9 x0 here (the round-off floor is
64 eps T / l^2 nodal loads, ~1e-10 in positions at N <= 2000); (2) closed forms: the circular arc of pure
pressure and the grounded catenary, against which the discrete state is O(1/N^2) off (tolerance: 3x the
measured error at that N).  coarse_segments is lowered from 1000 so that the route runs at N <= 2000.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import eqopt
from eqopt import Gravity, Ground, Pressure, Scene, SolveOptions
from eqopt.result import Status
from eqopt.solvers import get_backend
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.multilevel import coarse_to_fine
from eqopt.solvers.newton import polish

OPTS = SolveOptions()


def _route(scene, method, coarse=100):
    prob = DiscreteProblem.from_scene(scene)
    be = get_backend(method)
    solve = (lambda c, start=None: be.solve(c, OPTS, start)) if method == "nlp" else \
        (lambda c: be._solve_clarabel(c, OPTS))
    raw = coarse_to_fine(solve, prob, OPTS, coarse_segments=coarse)
    return prob, raw


def _ordinary(prob, method):
    be = get_backend(method)
    raw = be.solve(prob, OPTS) if method == "nlp" else be._solve_clarabel(prob, OPTS)
    return polish(prob, raw, OPTS)


def test_pure_pressure_is_the_circular_arc_and_the_nlp_state():
    """Pressure alone (h > 0 sags): the string is a circular arc through the supports, 2 R theta = L,
    2 R sin theta = x0.  N = 800 from N = 100."""
    L, N = 1.5, 800
    scene = Scene(L, (1.0, 0.0), Pressure(1.0), segments=N, self_contact=False)
    prob, raw = _route(scene, "nlp")
    assert raw is not None and raw.status is Status.SOLVED and raw.evidence.newton_state
    ref = _ordinary(prob, "nlp")
    assert np.max(np.abs(raw.nodes - ref.nodes)) < 1e-9
    theta = brentq(lambda t: L * math.sin(t) / t - 1.0, 1e-6, math.pi - 1e-9)
    R = L / (2 * theta)
    centre = np.array([0.5, R * math.cos(theta)])     # above the chord: the arc sags below it
    radii = np.hypot(*(raw.nodes * prob.length_unit - centre).T)
    # the N-gon's nodes lie on a circle of radius R (1 + O((theta / N)^2)): measured 9.1e-7 R; the bound
    # (2 theta / N)^2 R = 8.9e-6 R is 10x that, far below an O(1/N) error (~theta / N = 1.5e-3)
    assert np.max(np.abs(radii - R)) < (2 * theta / N) ** 2 * R


def test_gravity_against_pressure_matches_the_nlp_state():
    """g - 0.3h (smooth), N = 1000 from N = 100: the same discrete equilibrium as IPOPT's."""
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0) - Pressure(0.3), segments=1000)
    prob, raw = _route(scene, "nlp")
    assert raw is not None
    ref = _ordinary(prob, "nlp")
    assert np.max(np.abs(raw.nodes - ref.nodes)) < 1e-9
    assert np.max(np.abs(raw.tension - ref.tension)) < 1e-8 * np.max(ref.tension)


@pytest.mark.parametrize("N", [1000, 2000])
def test_grounded_catenary_is_the_socp_optimum(N):
    """Seabed line (L = 1.4, fairlead (1, 0.6), anchor on the seabed y = 0), from N = 100: the unique SOCP
    optimum (Clarabel + polish) to round-off, and the touchdown of the continuum answer (the grounded closed
    form) within one link."""
    scene = Scene(1.4, (1.0, 0.6), Gravity(1.0), segments=N, ground=Ground(height=0.0))
    prob, raw = _route(scene, "socp")
    assert raw is not None and raw.status is Status.SOLVED
    ref = _ordinary(prob, "socp")
    assert np.max(np.abs(raw.nodes - ref.nodes)) < 1e-9
    exact = eqopt.solve(scene, method="continuum")
    run = exact.evidence.continuum_state[-1][0]
    touchdown = run.s_end / scene.length * N                 # in links
    grounded = raw.obstacle_forces[:, 0].max()
    assert abs(grounded - touchdown) <= 1.0


def test_seabed_lines_above_1500_links_are_solved_with_the_right_shape():
    """Regression (issue 24 §3): from N = 1500 the polish stagnated at the round-off floor and the answer
    ended check_failed with every node reported grounded.  N = 3000 (below the route's threshold, so this is
    Clarabel + polish): solved, grounded length within one link of the closed form's."""
    scene = Scene(1.4, (1.0, 0.6), Gravity(1.0), segments=3000, ground=Ground(height=0.0))
    res = eqopt.solve(scene, verify=False)
    assert res.status is Status.SOLVED
    exact = eqopt.solve(scene, method="continuum")
    s_end = exact.evidence.continuum_state[-1][0].s_end
    grounded = max(c.node for c in res.obstacle_contacts) * scene.length / 3000
    assert abs(grounded - s_end) <= scene.length / 3000


def test_the_route_gives_up_rather_than_answer_when_the_coarse_solve_fails():
    """A coarse solve that fails hands back None (the caller then runs its ordinary solve)."""
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=400)
    prob = DiscreteProblem.from_scene(scene)
    failed = lambda c: _ordinary(c, "socp").with_(status=Status.NUMERICAL_ERROR)   # noqa: E731
    assert coarse_to_fine(failed, prob, OPTS, coarse_segments=100) is None


@pytest.mark.slow   # IPOPT's own solve of the reference takes ~100 iterations (5-35 s on the shared machine)
def test_catenary_on_a_disk_is_the_nlp_state():
    """The catenary resting on Disk((0.35, -0.45), 0.15), N = 400 from N = 100: the coarse contact arc, shortened
    by a coarse link at each end and extended to the deepest penetrating node, settles on IPOPT's contact nodes
    and state (the same KKT point of the non-convex programme; IPOPT's answer polished).  Off-centre on purpose:
    on the symmetric Disk((0.5, -0.45), 0.15) IPOPT lands on the symmetric drape at N = 1000 but on a lower,
    asymmetric state at N = 600 (energy 3.5e-4 lower, nodes 0.08 x0 apart), and the route keeps the drape of its
    coarse level: two equilibria, not one answer to compare."""
    from eqopt import Disk
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=400, obstacles=[Disk((0.35, -0.45), 0.15)])
    prob, raw = _route(scene, "nlp")
    assert raw is not None and raw.status is Status.SOLVED
    ref = _ordinary(prob, "nlp")
    assert set(raw.obstacle_forces[:, 0].astype(int)) == set(ref.obstacle_forces[:, 0].astype(int))
    assert np.max(np.abs(raw.nodes - ref.nodes)) < 1e-9


def test_the_wrapped_start_reaches_the_fine_problem_s_own_state():
    """The coarsest level of the catenary on Disk((0.35, -0.45), 0.15) starts IPOPT from the suspended catenary
    with its nodes inside the disk moved onto the circle (multilevel._wrapped_start) instead of the back-end's
    arcs.  Reference: the back-end's ordinary answer at N = 1000 (IPOPT from its own starts, polished), the
    same discrete equilibrium (a catenary resting on a disk: one state with these contacts), so the contact
    nodes are the same and the states agree to the round-off floor (1e-9 x0, as above).  (The route from the
    cold starts was the reference first; with starts perturbed by 1e-10 it fails at the coarse level, which
    is what the wrapped start avoids, so it cannot be the reference on every machine.)"""
    from eqopt import Disk
    from eqopt.solvers import multilevel as ml
    scene = Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=1000, obstacles=[Disk((0.35, -0.45), 0.15)])
    coarse = DiscreteProblem.from_scene(scene.replace(segments=100))
    start = ml._wrapped_start(coarse, OPTS)
    assert start is not None
    inner = start.x.reshape(-1, 2)
    assert np.min(coarse.obstacles[0].signed_distance(inner)) > -1e-12   # wrapped: no node inside the disk
    prob, wrapped = _route(scene, "nlp", coarse=None)
    cold = _ordinary(prob, "nlp")
    assert wrapped is not None and cold is not None and wrapped.status is cold.status is Status.SOLVED
    assert set(wrapped.obstacle_forces[:, 0].astype(int)) == set(cold.obstacle_forces[:, 0].astype(int))
    assert np.max(np.abs(wrapped.nodes - cold.nodes)) < 1e-9


def test_seabed_line_at_20000_links_one_resolution_verdict_and_exact_anchor():
    """N = 2 10^4 goes coarse-to-fine twice (2000, then 100 links); the fine runs start at the coarse state's
    interpolated touchdowns.  Reference: the continuum answer (the grounded closed form, exact to ~1e-10).
    The last grounded node is the node nearest the touchdown (the discrete touchdown lies within the end node's
    half links, so within one link of it), the reported touchdown within 0.15 l (test_readout's bound), the
    anchor's vertical reaction 0 to round-off (the first link lies on the seabed) and the fairlead's force
    within 1e-6 w L (O(l^2) = 5e-9 relative here; 1e-6 leaves room for the touchdown's fraction).  The verdict
    is decided at one resolution (runs of ~9600 nodes, tension ~1000 nodal loads)."""
    N = 20000
    scene = Scene(1.4, (1.0, 0.6), Gravity(1.0), segments=N, ground=Ground(height=0.0))
    res = eqopt.solve(scene)
    assert res.status is Status.SOLVED and res.regime is eqopt.Regime.GROUND_CONTACT, res.message
    assert res.verdict.confidence is eqopt.verdict.Confidence.CONTACT_ONE_RESOLUTION
    assert len(res.verdict.levels) == 1
    exact = eqopt.solve(scene, method="continuum")
    s_end = exact.evidence.continuum_state[-1][0].s_end
    l = scene.link_length
    last = max(c.node for c in res.obstacle_contacts)
    assert abs(last - s_end / l) <= 1.0
    (td,) = res.touchdowns
    assert abs(td.s - s_end) < 0.15 * l
    assert abs(res.reactions.left[1]) < 1e-12
    err = np.max(np.abs(np.array(res.reactions.right) - np.array(exact.reactions.right)))
    assert err < 1e-6 * 1.4
