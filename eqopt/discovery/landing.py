"""Where a jump lands: the state the structure reaches when a sweep loses its branch.

At a fold or a branch point the followed state stops being a stable equilibrium; what the structure does
next is dynamics, not whatever a solver converges to from the old state.  :func:`land` follows it from the
lost state under the new load (where the lost branch still exists - past a branch point - from it moved along
its unstable mode, to the side of lower energy, :func:`~.flow.choose_side`):

* conservative scenes: the constrained gradient flow of the energy (:func:`~.flow.gradient_flow`: proximal
  energy minimisations, contacts picked up as they occur) to a state the reduced Hessian calls stable; a flow
  that comes within :data:`~.starts.PROBE_DISTANCE` of the solver's own (stable) answer ends there;
* non-conservative loads (p, w), or a flow that reached no stable state: a short damped run of the paper's
  bead model (:func:`~.starts.relax`; the discovery's relaxation options :data:`~.starts.RELAX_OPTIONS` and
  its Newton probe: once the beads creep, Newton from their shape every time unit, a stable root within
  :data:`~.starts.PROBE_DISTANCE` ends the run), and Newton on the active set from the shape the beads reach.

The landed state replaces the solver's answer when they differ (by more than
:func:`~.distance.duplicate_distance`), and the :class:`Landing` says which state it is (regime, contacts,
symmetry, stability), how it was found and why.  A landing that fails (no shape Newton can finish) keeps the
solver's answer and says so.

``land(..., screen_first=True)`` (the sweep's default, ``land="auto"``) runs the flow or the beads only where the
solver's answer provably is not where the structure goes (:func:`screen`: its energy is not below the start's
on a conservative scene - the motion from rest only descends - or it is not stable); otherwise it keeps the
solver's answer and says that a flow did not confirm it (docs/landing.md, "land='auto'").
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..options import SolveOptions
from ..result import Equilibrium
from ..scene import Scene
from ..stability import assess_stability
from ..solvers.base import DiscreteProblem, elastic_energy
from .flow import applies as flow_applies, choose_side, gradient_flow, unstable_shapes
from .distance import duplicate_distance, mirror_nodes, scene_is_mirror_symmetric, state_distance
from .result import FoundState
from .starts import PROBE_DISTANCE, RELAX_OPTIONS, RELAX_TIME, pairs_start, probe_newton, relax, warm_start

__all__ = ["land", "Landing", "describe", "screen", "Screened"]

#: the lost branch counts as continued to the new load when Newton from the lost state stays this close to it
#: (x0; a sweep step moves a state by up to SWEEP_REFINE_SHAPE = 0.08 x0 before it is bisected)
CONTINUED_DISTANCE = 0.08
#: bead steps of a landing run at most (the discovery's cap, RELAX_STEPS: RELAX_OPTIONS reach t = 25 in
#: ~25 000 steps at N = 100; a run with beads pressed into each other shrinks its step and is cut here)
LANDING_STEPS = 60_000
#: the springs of a landing's bead run (where a jump goes: a motion, not a start for Newton): the EA 150 its
#: measurements were made with (docs/landing.md), set apart from the discovery's RELAX_EA, whose choice is
#: measured on discover's state sets only (docs/discovery.md, "The relaxation's own parameters": EA 40 was tried);
#: damping, step and skin as the discovery's (the damped stability claims use RELAX_OPTIONS.damping)
LANDING_EA = 150.0
LANDING_OPTIONS = RELAX_OPTIONS.replace(axial_stiffness=LANDING_EA)
#: the ways :func:`land` finds where a jump goes
LANDING_METHODS = ("auto", "flow", "beads")
#: :func:`screen`'s energy test rejects a solver state whose energy is above the start's minus this, relative to
#: q L x0 (the sweep's energy unit): the states compared are solved to the solver's tolerance, so their energies
#: are accurate to ~1e-10 of it (the main job's NLP answers against the equations back-end's re-polish at tol
#: 1e-12: 4e-17 at h/g 1.48, 9e-11 at 1.84); 1e-6 is far above that (a state at the bound, within the energies' errors, is
#: rejected: rejection only runs the flow, the safe side) and far below the margins measured on the main job
#: (+1.8e-3 at h/g 1.48, the rejected double strand; -0.048 and -0.089 at 1.84 and 0.76, the kept states)
REJECT_ENERGY_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class Landing:
    """Where a sweep's jump at ``value`` lands.  ``state`` is the state the sweep continues on (the landed
    state, or the solver's when ``changed`` is False); ``solver_distance`` (x0) how far the solver's own
    answer lay from it; ``why`` one line for the summary."""

    value: float
    direction: str
    state: Equilibrium
    changed: bool
    solver_distance: float
    description: str
    why: str
    bead_time: float
    #: the followed branch goes on, stable, at this value: no jump (the solver's step had left it, or not)
    continued: bool = False
    #: how the landing was found: "flow" (the constrained gradient flow, :mod:`.flow`), "beads" (the bead run),
    #: "kept" (``screen_first``: no test rejected the solver's state, no run) or "" (no run: the branch continued)
    how: str = ""

    def as_dict(self) -> dict:
        return {"value": self.value, "direction": self.direction, "changed": self.changed,
                "solver_distance": self.solver_distance, "state": self.description, "why": self.why,
                "bead_time": self.bead_time, "continued": self.continued, "how": self.how}


def describe(result: Equilibrium) -> str:
    """Regime, contact pattern, symmetry and stability of a state, in words."""
    from .result import _contact_words
    sc = result.scene
    words = result.regime.value + _contact_words([(c.i, c.j) for c in result.contacts], sc.segments)
    if scene_is_mirror_symmetric(sc):
        md = state_distance(sc, result.nodes, mirror_nodes(sc, result.nodes))
        words += ", symmetric" if md <= duplicate_distance(sc) else ", asymmetric"
    if result.stability is not None:
        words += f", {result.stability.verdict}"
    return words


def land(scene: Scene, lost: Equilibrium, solver_state: Equilibrium, *, value: float, direction: str = "",
         options: SolveOptions | None = None, max_time: float = RELAX_TIME, method: str = "auto",
         screen_first: bool = False) -> Landing:
    """The state a jump at ``scene`` lands on, from the last state ``lost`` of the branch the sweep followed
    (at the previous parameter value) and the solver's answer ``solver_state`` (see the module docstring).
    ``method``: "flow" (the constrained gradient flow, conservative scenes), "beads" (the damped bead run), or
    "auto" (the flow where the scene is conservative, else the beads).  ``screen_first``: run the flow (or the
    beads) only when :func:`screen` rejects the solver's answer; otherwise keep it (``how`` "kept"), saying that
    no flow confirmed it.  Where it runs, the flow is the one ``screen_first=False`` runs, from the same start."""
    from ..solve import solve
    if method not in LANDING_METHODS:
        raise ValueError(f"method must be one of {', '.join(LANDING_METHODS)}, got {method!r}")
    why_not = flow_applies(scene)
    if method == "flow" and why_not:
        raise ValueError(f"method='flow' needs a conservative scene: {why_not}")
    options = SolveOptions(stability=False, descend=False, verify=False, restart=False) if options is None \
        else options.replace(restart=False, descend=False, verify=False)
    # the lost branch under the new load: where it still exists (past a branch point) it is unstable, and the
    # beads start from it moved along its unstable mode; where it ended (a fold) they start from the lost state
    cont = solve(scene, options=options.replace(method="equations"), warm_start=lost)
    start_nodes, origin, saddle = lost.nodes, "the state lost at the previous step", None
    if cont.success and state_distance(scene, cont.nodes, lost.nodes) <= CONTINUED_DISTANCE:
        stab = assess_stability(cont)
        if stab.verdict == "stable":   # no jump: the branch goes on (the solver's step had left it)
            cont = replace(cont, stability=stab)
            dist = state_distance(scene, cont.nodes, solver_state.nodes) if solver_state.success else float("inf")
            changed = dist > duplicate_distance(scene)
            why = ("the followed branch continues here and is stable: no jump" + (
                f" (the solver's step had converged to another state, {dist:.3g} x0 away)" if changed else ""))
            return Landing(value, direction, cont if changed else solver_state, changed, dist, describe(cont), why,
                           0.0, continued=True)
        shapes = unstable_shapes(cont, stab)
        if shapes:
            start_nodes = choose_side(scene, cont.nodes, [s for _w, s in shapes[:2]])
            word = next(w for w, s in shapes if s is start_nodes)
            origin = f"the continued branch ({stab.verdict}) moved along its unstable mode ({word})"
            saddle = cont
    solver_stab = None
    if screen_first and solver_state.success:
        sc = screen(scene, lost, solver_state, start_nodes, saddle)
        solver_stab = sc.stability
        if not sc.rejected:
            return Landing(value, direction, solver_state, False, 0.0,
                           describe(replace(solver_state, stability=sc.stability)),
                           f"kept the solver's continuation from the old state: {sc.why}", 0.0, how="kept")
        origin += f" (run because {sc.why})"
    eq_options = options.replace(method="equations")
    if method != "beads" and why_not is None:   # conservative: the energy's gradient flow (the beads stay for p, w)
        known = solver_state if solver_state.success else None
        if known is not None and (solver_stab or known.stability or assess_stability(known)).verdict != "stable":
            known = None
        fl = gradient_flow(scene, start_nodes, options=options, known=known)
        if fl.state is not None:
            return _landed(value, direction, fl.state, solver_state, scene,
                           f"a constrained gradient flow ({fl.steps} proximal steps, t = {fl.time:.3g}, "
                           f"{fl.stopped}) from {origin}", 0.0, "flow")
        origin += f" (the gradient flow {fl.stopped}; beads instead)"
    bead = relax(scene, start_nodes, max_time=max_time, options=LANDING_OPTIONS, max_steps=LANDING_STEPS,
                 probe=lambda X, T: _stable_root(scene, X, T, eq_options))
    ended = "stopped at a stable root" if bead.found is not None else "settled" if bead.settled else "not settled"
    how = f"a damped bead run (t = {bead.time:.3g}, {ended}) from {origin}"
    res = bead.found
    if res is None:
        start = warm_start(scene, bead.nodes, "the lost state relaxed by the beads", stiffness=LANDING_EA)
        res = solve(scene, options=eq_options, warm_start=start)
        if not res.success:
            res = solve(scene, options=options, warm_start=start)
    if not res.success:
        return Landing(value, direction, solver_state, False, 0.0, describe(solver_state),
                       f"{how} reached no equilibrium Newton could finish ({res.status.value}); kept the solver's "
                       "continuation from the old state", bead.time, how="beads")
    return _landed(value, direction, res, solver_state, scene, how, bead.time, "beads")


def _landed(value: float, direction: str, res: Equilibrium, solver_state: Equilibrium, scene: Scene, how: str,
            bead_time: float, method: str) -> Landing:
    """The :class:`Landing` on ``res`` (found ``how``), compared with the solver's answer."""
    if res.stability is None:
        res = replace(res, stability=assess_stability(res))
    dist = state_distance(scene, res.nodes, solver_state.nodes) if solver_state.success else float("inf")
    changed = dist > duplicate_distance(scene)
    if changed:
        why = (f"{how} lands here; the solver's continuation from the old state had converged to another state "
               f"({describe(solver_state) if solver_state.success else solver_state.status.value}), "
               f"{dist:.3g} x0 away")
    else:
        why = f"{how} lands on the state the solver continued to (within {dist:.2g} x0)"
    return Landing(value, direction, res if changed else solver_state, changed, dist, describe(res), why, bead_time,
                   how=method)


@dataclass(frozen=True, eq=False)
class Screened:
    """:func:`screen`'s answer: ``rejected`` when a test proves the solver's state is not where the structure
    goes, ``why`` the tests' words (for the summary), ``stability`` the solver state's (assessed once, reused
    by the flow), ``energy_margin`` its energy minus the start's over q L x0 (None: no energy test)."""

    rejected: bool
    why: str
    stability: object
    energy_margin: float | None = None


def energy_of(scene: Scene, nodes, problem: DiscreteProblem | None = None) -> float:
    """The potential energy (physical units, as :attr:`Equilibrium.energy`: the load's plus, with elastic links,
    their strain energy; :func:`~eqopt.solvers.base.elastic_energy`) of the shape ``nodes`` under ``scene``'s
    conservative load; ``problem`` ``scene``'s discrete problem where the caller has it."""
    problem = DiscreteProblem.from_scene(scene) if problem is None else problem
    return (elastic_energy(problem, np.asarray(nodes, dtype=float) / problem.length_unit)
            * problem.tension_unit * problem.length_unit)


def screen(scene: Scene, lost: Equilibrium, solver_state: Equilibrium, start_nodes, saddle: Equilibrium | None = None
           ) -> Screened:
    """Cheap rigorous tests that the solver's answer ``solver_state`` at a jump is *not* the state the
    structure reaches from ``lost`` (docs/landing.md, "land='auto'").  Each can only reject; none confirms.

    * stability: a flow, and the beads' probe, end on a stable state only; a state that is not stable
      (reduced Hessian; under a live load the damped linearisation with the landing beads' damping,
      :func:`~.result.stability_claim`: a state whose small motions grow is no resting place of the damped
      beads) is rejected.  Its assessment is the one the flow's known-state stop would make.
    * energy (conservative loads): the motion from rest at the start only dissipates, the flow's steps (a
      proximal minimisation from a feasible point) only descend, so a state whose energy is not below the
      start's (minus :data:`REJECT_ENERGY_RTOL` q L x0) cannot be its end.  The start is the lost state under
      the new load (a fold: admissible when only the load changed), or, past a branch point, the continued
      unstable state ``saddle`` and its push ``start_nodes`` along the unstable mode (the larger of the two
      energies: the push leaves the links, so the flow's first step is not bounded by it alone).  When the
      sweep changes the constraints (L) the lost state is not admissible there: no energy test."""
    stab = solver_state.stability or assess_stability(solver_state)
    conservative = scene.load.is_conservative
    if conservative:
        verdict, how = stab.verdict, "by the reduced Hessian"
    else:
        from .result import stability_claim
        claim = stability_claim(replace(solver_state, stability=stab), damping=RELAX_OPTIONS.damping)
        verdict = claim.stable.value
        how = f"by the damped linearisation (the landing beads' damping {claim.damping:g})"
    if verdict != "stable":
        return Screened(True, f"the solver's state is {verdict} {how}: a landing ends on a stable state only", stab)
    if not conservative:
        return Screened(False, f"not contradicted by the stability test (stable {how}; a live load has no energy "
                               "to test); not confirmed by a bead run: land=True confirms", stab)
    unit = scene.load.scale * scene.length * scene.x0
    problem = DiscreteProblem.from_scene(scene)
    if saddle is not None:
        e_ref = max(energy_of(scene, saddle.nodes, problem), energy_of(scene, start_nodes, problem))
        ref = "the continued branch's unstable state (and its push along the unstable mode)"
    elif lost.scene.replace(load=scene.load) == scene:
        e_ref, ref = energy_of(scene, lost.nodes, problem), "the lost state under this load"
    else:
        return Screened(False, f"not contradicted by the stability test (stable {how}; the lost state is not "
                               "admissible at this parameter, so no energy test); not confirmed by a flow: "
                               "land=True confirms", stab)
    margin = (energy_of(scene, solver_state.nodes, problem) - e_ref) / unit
    if margin >= -REJECT_ENERGY_RTOL:
        return Screened(True, f"the solver's state is not below the energy of {ref} ({margin:+.3g} q L x0): the "
                              "motion from there only descends, so it cannot end on it", stab, margin)
    return Screened(False, f"not contradicted by the energy and stability tests ({-margin:.3g} q L x0 below {ref}; "
                           f"stable {how}); not confirmed by a flow: land=True confirms", stab, margin)


def _stable_root(scene: Scene, nodes, tension, options: SolveOptions) -> Equilibrium | None:
    """The bead run's probe (the discovery's): :func:`~.starts.probe_newton` from the creeping beads' shape;
    if it ends on admissible multipliers within PROBE_DISTANCE of the shape, the equations back-end from its
    root (the full solve's checks) and, when that state is stable, the state (the run stops on it).  None
    otherwise (the beads go on)."""
    from ..solve import solve
    got = probe_newton(scene, nodes, tension)
    if got is None:
        return None
    d, pairs = got
    if state_distance(scene, d.nodes, nodes) > PROBE_DISTANCE:
        return None
    res = solve(scene, options=options,
                warm_start=pairs_start(scene, d.nodes, d.tension, "the beads' shape, Newton-finished", pairs))
    if not res.success:
        return None
    stab = assess_stability(res)
    return replace(res, stability=stab) if stab.verdict == "stable" else None


def check_against(landing: Landing, found) -> tuple[FoundState | None, float]:
    """The state of a discovery (``eqopt.discover`` at the jump's parameter) the landing matches, and the
    distance (x0; mirror images included)."""
    return found.nearest(landing.state.nodes)


__all__ += ["check_against"]
