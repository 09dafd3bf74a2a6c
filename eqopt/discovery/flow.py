"""A constrained gradient flow from a lost state to the stable state it falls into (conservative scenes).

The flow is a sequence of proximal energy minimisations (:func:`eqopt.solvers.proximal.proximal_step`: the
implicit Euler step of the energy's gradient flow on the constraint manifold, the links inextensible, the
self-contact pairs near the shape constrained, obstacles as in the NLP).  From a saddle pushed along its
unstable mode it follows the steepest-descent path out of it - the path the paper's damped beads take when the
damping dominates - and ends where the path ends, at a local minimum of the energy.  The step ``tau`` adapts to
the motion: it grows while a step moves the nodes less than :data:`TARGET_MOVE` link lengths (a saddle's slow
escape, the final creep into a minimum) and is halved when a step moves them more than :data:`MAX_MOVE` (the
path is then followed, not jumped along: a single large step is the plain minimisation, which from the pushed
arch went to the double strand, not to the curl the beads reach).  Contacts are picked up as they occur:
before each step the pairs within :data:`PAIR_REACH_LINKS` link lengths are constrained, and a step that crosses
the string or brings an unconstrained pair into contact is redone with those pairs.

The flow ends when a step moves less than :data:`SETTLE_MOVE` link lengths and its force (move / tau) is below
:data:`SETTLE_FORCE` nodal loads: Newton on the active set (the equations back-end) then polishes the shape and the reduced Hessian decides.  If the state is not
stable (the path ended on another saddle: an exactly symmetric path, a weakly active constraint) the flow goes on
from it moved along its unstable mode, at most :data:`MAX_PUSHES` times.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..options import SolveOptions
from ..result import Equilibrium, Status
from ..scene import Scene
from ..solvers.base import DiscreteProblem, elastic_energy
from ..solvers.contact import contact_violations, pairs_to_add
from ..solvers.pair_rules import as_pairs
from ..solvers.proximal import proximal_step
from ..solvers.proximal_newton import Refusal, newton_proximal_step
from ..solvers.newton.polish import taut_links
from ..stability import assess_stability
from .distance import duplicate_distance, state_distance
from .starts import (PROBE_DISTANCE, contact_pairs_of, pairs_start, probe_newton, relaid_collapsed,
                     root_start)

__all__ = ["gradient_flow", "Flowed", "applies", "unstable_shapes"]

#: the move per step the step control aims at, in link lengths: the next tau is tau * TARGET_MOVE / move,
#: at most GROWTH and at least 1 / GROWTH times tau (the path's resolution: the curl at N = 100 forms over ~50
#: link lengths of node travel, ~25 steps)
TARGET_MOVE = 2.0
#: ... a step moving more than this is redone with tau halved (a step that long is no longer the flow's path: past
#: tau ~ 1 / |negative eigenvalue| the proximal problem is not convex and its minimiser jumps)
MAX_MOVE = 6.0
GROWTH = 3.0
#: after a step redone at tau_r the step stays below this fraction of tau_r, the cap growing by CAP_RELAX per
#: accepted step (near a fold's ghost the step that jumps is a fixed size: growing straight back to it had cost a
#: failed 30-iteration solve every other step)
CAP_FRACTION = 0.5
CAP_RELAX = 1.25
#: the first tau (scaled time: a nodal load moves a node by ~tau x0 per step); small, the move control grows it
TAU_START = 1e-2
#: the flow has settled when a step's move, as a force (move / tau), is below this fraction of a nodal load and
#: the move itself below SETTLE_MOVE link lengths: Newton on the active set finishes from there (its basin is
#: ~0.1 link lengths wide), and the reduced Hessian says whether the end is a minimum (a saddle's slow escape
#: is faster than this: a pushed saddle of eigenvalue -1e-3 moves at ~2e-3 nodal loads)
SETTLE_FORCE = 1e-4
SETTLE_MOVE = 0.05
#: a flow stops after this many proximal steps, settled or not (measured: 30 - 60 at N = 100)
MAX_STEPS = 200
#: tau below this after halvings: the step cannot be made (IPOPT fails from the shape whatever the step)
TAU_MIN = 1e-8
#: node pairs closer than this many link lengths are constrained before a step (MAX_MOVE of both nodes could
#: close a wider gap; the redone step catches those)
PAIR_REACH_LINKS = 2.0
#: ... and when one is missing, every pair within this many link lengths is added (a neighbour list with a skin:
#: each new pair set is a new compiled structure, ~50 ms at N = 100, so a skin saves compilations; but every
#: constrained pair is an IPOPT row each iteration, active or not.  The main job's three landings replayed in one
#: process (studies/landing_replay.py's method, best of 3, one BLAS thread): 2.6 s of CPU at 2.5 links (26
#: compilations of 99 - 279 pair rows) against 3.4 s at 4 (14 of 294 - 552), 3.1 s at 3, 4.1 s at 2 (42
#: compilations); the destinations the same to round-off)
PAIR_SKIN_LINKS = 2.5
#: pushes along an unstable mode when the flow ends on an unstable state
MAX_PUSHES = 2
#: IPOPT iterations per proximal step (a step from the previous one with its multipliers takes 1 - 15; one
#: that needs more is redone with tau halved: at N = 100 a jumping step ran to 200 iterations, 1 - 3 s)
STEP_MAX_ITER = 30
#: each proximal step by Newton on its active set first (:mod:`eqopt.solvers.proximal_newton`: no compiled
#: structure per pair set), IPOPT's step where Newton's answer is not the step's minimiser.  On the main job's
#: three landings Newton takes 60 of the 117 steps, the destinations and step counts unchanged (<= 3e-16 x0);
#: the sweep with landing, default BLAS threads, two runs in one process: 9.95 / 9.90 s of CPU against 12.0 /
#: 12.1 s with IPOPT's steps only (probably the fewer IPOPT solves, whose BLAS threads spin on a loaded machine;
#: not profiled); with one
#: BLAS thread the landings' CPU is the same within noise (studies/landing_replay.py).  Newton failed where a
#: curl rolls over the support (the active-set loop cycled there: 10 of 35 Newton steps of the 0.76 landing not
#: converged; with the roll rule of newton.active_set._rolled 7 of 30, no cycle, 51 steps instead of 65, the same
#: state; docs/landing.md)
NEWTON_STEPS = True
#: after a step Newton did not converge on, this many steps are IPOPT's (a degenerate shape - a folded link, a
#: curl pressed on a support - stays degenerate for a few steps, and a failed Newton solve costs 2 - 5 steps;
#: a refusal by the descent or parity test costs one Newton solve and does not count)
NEWTON_COOLDOWN = 3


@dataclass(frozen=True, eq=False)
class Flowed:
    """The end of a flow: ``state`` the polished stable equilibrium (None when the flow did not reach one),
    the last shape (physical units), the steps, the flow time (scaled), the pushes along unstable modes, why it
    stopped."""

    state: Equilibrium | None
    nodes: np.ndarray
    steps: int
    time: float
    pushes: int
    stopped: str


def applies(scene: Scene) -> str | None:
    """None when the flow applies to ``scene`` (a conservative load: an energy), else why not."""
    from ..solvers.nlp import NLPBackend
    return NLPBackend().applicable(DiscreteProblem.from_scene(scene))


def _pairs(problem: DiscreteProblem, scene: Scene, x: np.ndarray, reach: float | None = None) -> set:
    """The pairs within ``reach`` link lengths of shape ``x`` (scaled; default :data:`PAIR_SKIN_LINKS`)."""
    reach = PAIR_SKIN_LINKS if reach is None else reach
    return as_pairs(contact_pairs_of(scene, x * problem.length_unit, reach=reach))


def _polish(scene: Scene, problem: DiscreteProblem, x: np.ndarray, tension: np.ndarray, pairs,
            options: SolveOptions) -> Equilibrium:
    """Newton on the active set from the flow's last shape: the bead landing's probe (:func:`~.starts.probe_newton`:
    the pairs within 1.1 link lengths, those of negative force released; the links the shape holds taut,
    :func:`~eqopt.solvers.newton.polish.taut_links`, its collapsed slack links laid again, :func:`~.starts.relaid_collapsed`), then the
    equations back-end from its root with its pairs (and, where a link is slack, its active set and multipliers:
    :func:`~.starts.root_start`); where the probe fails, the equations back-end from the shape
    with the flow's pairs, then the NLP.  The first of these that succeeds within :data:`~.starts.PROBE_DISTANCE`
    of the shape is returned (the state the flow settled on); when none does, the last one's answer, and the
    caller reads its distance.  (The flow's own pair set, every pair within the skin, had left a pair at contact
    distance with zero force free, and the reduced Hessian then called the double strand of the main job at
    h/g = 0.76 unstable.  A probe with every link taut had failed from folds whose tip link is slack - the tent's
    curls at h/g = 1.6, N = 30, their tip link of zero length - and the NLP had then gone to the kinked state,
    0.5 x0 away: docs/landing.md.)"""
    from ..pipeline.certificate import start_state
    from ..solve import solve
    nodes, T = x * problem.length_unit, np.maximum(tension, 0.0) * problem.tension_unit
    eq = options.replace(method="equations")
    taut = taut_links(problem, x, tension)

    def near(r):
        return r.success and state_distance(scene, r.nodes, nodes) <= PROBE_DISTANCE

    got = probe_newton(scene, relaid_collapsed(scene, nodes, ~taut), T, taut=taut)
    if got is not None:
        d, found = got
        name = "the gradient flow's end, Newton-finished"
        # a root with a slack link: the back-end on the root's own active set, its collapsed links laid again
        # (given only the pairs, its Newton starts with every link taut: a zero-length link's row has a zero
        # gradient there, the line search fails at once, and restart=False ends the solve)
        start = pairs_start(scene, d.nodes, d.tension, name, found) if d.taut.all() else root_start(scene, d, name)
        res = solve(scene, options=eq, warm_start=start)
        if near(res):
            return res
    arr = np.array(sorted(pairs), dtype=int).reshape(-1, 2)
    res = solve(scene, options=eq, warm_start=pairs_start(scene, nodes, T, "the gradient flow's end", arr))
    if not near(res):   # the NLP from the same shape (its own active-set loop)
        res = solve(scene, options=options.replace(method="nlp"),
                    warm_start=start_state(scene, nodes, T, "the gradient flow's end"))
    return res


def _push(res: Equilibrium, stab) -> np.ndarray | None:
    """``res`` moved along its unstable mode, to the side of lower energy (a tie, the mirror-symmetric case:
    the side whose left half moves up - a convention, the two are mirror images)."""
    shapes = unstable_shapes(res, stab)
    if not shapes:
        return None
    return choose_side(res.scene, res.nodes, [s for _w, s in shapes[:2]])


def unstable_shapes(res: Equilibrium, stab) -> list[tuple[str, np.ndarray]]:
    """``res`` moved by +- :data:`~.starts.SOFT_AMPLITUDE` link lengths along its most unstable mode (the two
    shapes :func:`~.starts.soft_mode_shapes` gives with ``modes=1, negative_only=True``, same words), or [] when
    it has no negative eigenvalue.  A conservative scene above the dense assessment's size takes the mode from
    :func:`eqopt.stability.unstable_mode` (the shift-invert Lanczos on the sparse KKT matrix, O(N)) instead of
    the dense reduced stiffness: its ``null_space`` SVD of the 200 x 120 constraint gradients cost 0.3 - 0.5 s of
    CPU on the loaded machine with OpenBLAS's threads spinning (the main job's 1.48 landing; 5 - 19 ms with one
    thread), the sparse solve ~10 ms.  The eigenvector's sign is arbitrary, and so is it here: both signs are
    returned and :func:`choose_side` takes the lower energy's."""
    from ..stability import STABILITY_DENSE_MAX_SEGMENTS, unstable_mode
    from .starts import SOFT_AMPLITUDE, soft_mode_shapes
    sc = res.scene
    if not (sc.load.is_conservative and sc.segments > STABILITY_DENSE_MAX_SEGMENTS):
        return soft_mode_shapes(replace(res, stability=stab), modes=1, negative_only=True)
    found = unstable_mode(res)
    if found is None:   # no eigenvalue below -(the neutral threshold): a neutral state's slightly negative one
        return soft_mode_shapes(replace(res, stability=stab), modes=1, negative_only=True)
    ev, mode = found
    move = np.zeros((sc.segments + 1, 2))
    move[1:-1] = mode   # largest node move 1 (unstable_mode's normalisation)
    # ARPACK's start vector is random, so the mode's sign is too: fixed here (the entry of largest magnitude
    # positive, the first of those within round-off of it) so that the words "x +1" / "x -1" say the same
    # thing in every run (the shape taken is choose_side's either way)
    flat = move.ravel()
    big = int(np.flatnonzero(np.abs(flat) >= (1.0 - MODE_SIGN_RTOL) * np.max(np.abs(flat)))[0])
    move *= np.sign(flat[big])
    return [(f"mode 0 (eigenvalue {ev:.3g}) x {sign:+g}", res.nodes + sign * SOFT_AMPLITUDE * sc.link_length * move)
            for sign in (1.0, -1.0)]


def choose_side(scene: Scene, centre: np.ndarray, shapes: list) -> np.ndarray:
    """Of the two shapes ``centre`` +- a mode, the one of lower energy (the load's plus, with elastic links,
    their strain energy: :func:`~eqopt.solvers.base.elastic_energy`, the energy a state reports); when the
    energies agree to the round-off of the energy's sum (a mirror-symmetric saddle: a pitchfork, both ways down are mirror images),
    the one whose left half moves up (a fixed convention, not round-off)."""
    if len(shapes) == 1:
        return shapes[0]
    problem = DiscreteProblem.from_scene(scene)
    e = [elastic_energy(problem, np.asarray(s) / problem.length_unit) for s in shapes]
    scale = max(abs(e[0]), abs(e[1]), 1e-300)
    if abs(e[0] - e[1]) > ENERGY_TIE_RTOL * scale:
        return shapes[int(np.argmin(e))]
    half = scene.segments // 2
    up = [float(np.sum((np.asarray(s) - centre)[1:half, 1])) for s in shapes]
    return shapes[int(np.argmax(up))]


#: entries of a unit mode within this relative difference of the largest magnitude count as tied for fixing its
#: sign (ARPACK's eigenvector is accurate to ~1e-8 relative, SPARSE_EIGEN_RTOL; a tie below that is round-off)
MODE_SIGN_RTOL = 1e-6
#: two energies within this relative difference are equal (the energy is a sum of N terms of O(1): round-off
#: ~1e-15 N; a saddle pushed by 1.5 link lengths differs between its sides by the cubic term, ~1e-6 and more
#: when the saddle is not symmetric)
ENERGY_TIE_RTOL = 1e-10


def gradient_flow(scene: Scene, nodes: np.ndarray, *, options: SolveOptions | None = None,
                  max_steps: int = MAX_STEPS, known: Equilibrium | None = None) -> Flowed:
    """The gradient flow from ``nodes`` (physical units) to the stable state it ends on (module docstring).
    ``known``: a stable state of ``scene`` (the solver's answer at a sweep's jump); a flow that comes within
    :data:`~.starts.PROBE_DISTANCE` of it, and from whose shape Newton ends on it, ends there (the rest of the
    flow would only creep into it)."""
    why = applies(scene)
    if why:
        raise ValueError(f"the gradient flow needs a conservative scene: {why}")
    base = SolveOptions(stability=False, descend=False, verify=False, restart=False) if options is None else \
        options.replace(restart=False, descend=False, verify=False, stability=False)
    step_opts = base.replace(max_iter=STEP_MAX_ITER)
    problem = DiscreteProblem.from_scene(scene)
    l = problem.l
    x = np.asarray(nodes, dtype=float) / problem.length_unit
    pairs = _pairs(problem, scene, x)
    tau, t, lam, tension = TAU_START, 0.0, None, np.zeros(problem.N)
    steps, pushes, stopped = 0, 0, f"stopped after {max_steps} steps, not settled"
    res, cap, last, skip = None, np.inf, None, 0
    while steps < max_steps:
        steps += 1
        st, why = (None, None)
        if NEWTON_STEPS and skip <= 0:
            st, why = newton_proximal_step(problem, x, tau, pairs, last)
        if st is None:
            skip = NEWTON_COOLDOWN if why is Refusal.NOT_CONVERGED else max(skip - 1, 0)
            st = proximal_step(problem, x, tau, pairs, step_opts, lam)
        if st.status not in (Status.SOLVED, Status.INACCURATE):
            cap = CAP_FRACTION * tau
            tau *= 0.5
            lam = None
            if tau < TAU_MIN:
                stopped = f"a proximal step failed at every step size ({st.native})"
                break
            continue
        cross, close = contact_violations(problem, st.nodes, pairs)
        if cross.shape[0] or close:   # contact picked up: the same step with the pairs it needs
            pairs = pairs | pairs_to_add(problem, st.nodes, cross) | close
            lam = None
            if cross.shape[0]:
                tau *= 0.5
            continue
        move = float(np.max(np.hypot(*(st.nodes - x).T))) / l
        if move > MAX_MOVE and tau > TAU_MIN:
            cap = CAP_FRACTION * tau
            tau *= 0.5
            continue
        x, lam, tension, t, last = st.nodes, st.lam_g, st.tension, t + tau, st
        if known is not None and state_distance(scene, x * problem.length_unit, known.nodes) < PROBE_DISTANCE:
            # near the known state: Newton from the flow's shape decides whether it is where the flow goes
            # (distinct double strands lie 0.013 x0 apart on the main job, inside PROBE_DISTANCE)
            probe = _polish(scene, problem, x, tension, pairs, base)
            if probe.success and state_distance(scene, probe.nodes, known.nodes) <= duplicate_distance(scene):
                res = replace(known, stability=known.stability or assess_stability(known))
                stopped = f"reached the known stable state (Newton from within {PROBE_DISTANCE:g} x0 ends on it)"
                break
            known = None   # Newton went elsewhere: the flow goes on to its own end
        if move < SETTLE_MOVE and move * l / tau < SETTLE_FORCE:
            res = _polish(scene, problem, x, tension, pairs, base)
            if not res.success:
                stopped = f"settled, but Newton from the flow's end failed ({res.status.value})"
                break
            gone = state_distance(scene, res.nodes, x * problem.length_unit)
            if gone > PROBE_DISTANCE:   # the polish went elsewhere: not where the flow settled
                stopped = (f"settled, but the polish from the flow's end went {gone:.3g} x0 away (more than "
                           f"{PROBE_DISTANCE:g} x0): not the state the flow settled on")
                res = None
                break
            stab = assess_stability(res)
            res = replace(res, stability=stab)
            if stab.verdict == "stable":
                stopped = "settled on a stable state"
                break
            moved = _push(res, stab) if pushes < MAX_PUSHES else None
            if moved is None:
                stopped = f"settled on a {stab.verdict} state"
                break
            pushes += 1
            x, lam, tau, cap, last = moved / problem.length_unit, None, TAU_START, np.inf, None
            res = None
        tau = min(tau * min(max(TARGET_MOVE / max(move, 1e-300), 1.0 / GROWTH), GROWTH), cap)
        cap *= CAP_RELAX
        if _pairs(problem, scene, x, PAIR_REACH_LINKS) - pairs:
            pairs, lam = pairs | _pairs(problem, scene, x), None
    stable = res is not None and res.success and res.stability is not None and res.stability.verdict == "stable"
    return Flowed(res if stable else None, x * problem.length_unit, steps, t, pushes, stopped)
