"""The proximal step by Newton on its active set (eqopt.solvers.proximal_newton) against IPOPT's step.

References: IPOPT's proximal step (eqopt.solvers.proximal, the same minimisation: its minimiser is the reference,
to IPOPT's tolerance); the step's defining inequality (the minimiser is no worse than the feasible start); the
reduced Hessian's smallest eigenvalue from eqopt.stability (a saddle is a stationary point of the proximal
problem, a minimiser of it only while tau is small against 1 / |negative eigenvalue|)."""

from __future__ import annotations

import numpy as np
import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery import flow
from eqopt.discovery.distance import duplicate_distance, state_distance
from eqopt.options import SolveOptions
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.proximal import proximal_step
from eqopt.solvers.proximal_newton import Refusal, newton_proximal_step
from eqopt.stability import assess_stability

KW = dict(verify=False, stability=False, descend=False)


def _saddle(N: int = 30):
    """The tent's symmetric arch continued by Newton from h/g = 1.9 to 1.4, past its branch point (unstable)."""
    tent = eqopt.builtin_scene("tent").replace(segments=N)
    s = eqopt.solve(scene_at(tent, "h", 1.9), **KW)
    for h in (1.8, 1.7, 1.6, 1.5, 1.45, 1.4):
        s = eqopt.solve(scene_at(tent, "h", h), method="equations", warm_start=s, **KW)
    return s


def test_newtons_proximal_step_is_ipopts_minimiser():
    """Tent N = 30, from the arch of h/g = 1.4 (feasible: every link taut) under h/g = 1.3 (not an equilibrium
    there): Newton's step and IPOPT's step of the same proximal problem agree to 1e-6 x0 (IPOPT's tolerance 1e-8
    on the O(1) scaled gradient over the step's smallest stiffness, >= 1 / tau - |negative curvature| ~ 1e-2;
    Newton's residual is 1e-11), the step satisfies the defining inequality (1e-9: round-off of the O(1)
    objective), it moved, and every link is at its length to Newton's tolerance."""
    opts = SolveOptions(**KW, restart=False)
    saddle = _saddle()
    prob = DiscreteProblem.from_scene(scene_at(saddle.scene, "h", 1.3))
    x0 = saddle.nodes / prob.length_unit
    for tau in (0.05, 1.0):
        nw, why = newton_proximal_step(prob, x0, tau, [])
        assert why is None and nw is not None and nw.status.value == "solved", why
        ip = proximal_step(prob, x0, tau, [], opts)
        assert float(np.max(np.abs(nw.nodes - ip.nodes))) < 1e-6
        f1 = prob.model.energy(nw.nodes) / prob.l + float(np.sum((nw.nodes - x0) ** 2)) / (2 * tau)
        assert f1 <= prob.model.energy(x0) / prob.l + 1e-9
        assert float(np.max(np.abs(nw.nodes - x0))) > 1e-3
        d = np.hypot(*np.diff(nw.nodes, axis=0).T)
        assert float(np.max(np.abs(d - prob.l))) < 1e-9 * prob.l + 1e-12
        assert np.all(nw.tension > 0.0)


def test_newtons_step_from_a_saddle_is_refused_once_tau_makes_it_a_saddle_of_the_step():
    """Tent N = 30, the unstable arch of h/g = 1.4 (smallest reduced-Hessian eigenvalue < 0, eqopt.stability)
    under its own load: it is a stationary point of every proximal problem from it.  For small tau it is the
    step's minimiser (the proximal term dominates: Newton stays on it, to round-off 1e-12 x0); for tau = 1e4
    (far past 1 / |eigenvalue|) it is a saddle of the step, and Newton's answer is refused as not a minimiser
    (the flow then takes IPOPT's step)."""
    s = _saddle()
    assert assess_stability(s).eigenvalues[0] < 0.0
    prob = DiscreteProblem.from_scene(s.scene)
    x = s.nodes / prob.length_unit
    st, why = newton_proximal_step(prob, x, 1e-3, [])
    assert why is None and float(np.max(np.abs(st.nodes - x))) < 1e-12
    st, why = newton_proximal_step(prob, x, 1e4, [])
    assert st is None and why is Refusal.NOT_A_MINIMISER


def test_newtons_step_refuses_what_it_does_not_cover():
    """Elastic links (the NLP's extension variables, not Newton's law rows here) are IPOPT's."""
    s = _saddle()
    prob = DiscreteProblem.from_scene(s.scene.replace(ea=1e4))
    st, why = newton_proximal_step(prob, s.nodes / prob.length_unit, 0.1, [])
    assert st is None and why is Refusal.NOT_APPLICABLE


def test_the_flow_with_newton_steps_ends_where_ipopts_steps_end(monkeypatch):
    """Tent N = 30: the flow from the unstable arch of h/g = 1.4 moved 1.5 link lengths along its unstable mode
    (the landing's start) ends, with Newton's steps (at least a third of them Newton's) and with IPOPT's only,
    on one stable state: the same Newton root (within the duplicate
    distance, 0.05 link lengths; the two paths agree to the solvers' tolerances, far below it), after the same
    number of steps."""
    s = _saddle()
    start = flow._push(s, assess_stability(s))
    monkeypatch.setattr(flow, "NEWTON_STEPS", False)
    ref = flow.gradient_flow(s.scene, start)
    taken, real = [], flow.newton_proximal_step

    def counting(*a):
        st, why = real(*a)
        taken.append(st is not None)
        return st, why
    monkeypatch.setattr(flow, "NEWTON_STEPS", True)
    monkeypatch.setattr(flow, "newton_proximal_step", counting)
    got = flow.gradient_flow(s.scene, start)
    assert ref.state is not None and got.state is not None, (ref.stopped, got.stopped)
    assert 3 * sum(taken) >= got.steps, (sum(taken), got.steps)   # measured: 5 of 10 (the first refused: the
    # pushed start is off the links, not a feasible point to descend from; the steps at the contact event too)
    assert got.steps == ref.steps
    assert state_distance(s.scene, got.state.nodes, ref.state.nodes) < duplicate_distance(s.scene)
