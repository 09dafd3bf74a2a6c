"""Start states of a discovery: contact-pattern seeds, soft modes, bead relaxation, and warm starts from shapes.

Every start is a shape (nodes, physical units).  A shape far from equilibrium (a seed, a perturbed state) is
first relaxed by a short damped run of the paper's bead model (:func:`relax`): the beads carry the shape to
the basin it lies in, through contacts the static solver would have to guess; the shape they reach is handed
to the equations back-end (Newton on the active set) with the contact pairs the beads hold
(:func:`warm_start`).  Seeds (:func:`contact_seeds`): circular arcs below and above the chord, the arc above
tilted to one side (an end tucked: a curled-end seed), the downward V (the double strand's seed), an end
wound into a loop the support holds (:mod:`.curls`).  Soft
modes (:func:`soft_mode_shapes`): a state moved along the eigenvectors of its smallest reduced-stiffness
eigenvalues, split into the mirror-symmetric and antisymmetric parts on a symmetric scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..dynamics import BeadState, DynamicsOptions, initial_arc
from ..dynamics.model import load_scale
from .. import tolerances as tol
from ..geometry import pairs_within
from ..pipeline.certificate import start_state
from ..result import Equilibrium
from ..scene import Scene
from ..stability import reduced_stiffness
from ..theory.limiting import polyline_nodes
from ..warm import WarmState

__all__ = ["relax", "warm_start", "contact_seeds", "soft_mode_shapes", "RELAX_TIME", "PAIR_REACH",
           "SOFT_AMPLITUDE"]

#: time cap of a relaxation run (units sqrt(rho x0 / q)): with the default damping 2 a perturbation decays as
#: e^-t, so 25 time units bring a start within the settling threshold of its basin's state (measured: tent
#: N = 50 - 100 relaxations settle at t = 11 - 23); a saddle's slow unstable mode is left by then too
RELAX_TIME = 25.0
#: bead pairs closer than this many link lengths are handed to Newton as contact pairs (the beads' repulsion
#: vanishes at one link length; a bead pressed into contact sits a little inside it, one released a little out)
PAIR_REACH = 1.1
#: largest node move of a soft-mode perturbation, in link lengths (large enough to leave a saddle's basin
#: edge, small enough to stay near the state: neighbouring contact states differ by ~1 link)
SOFT_AMPLITUDE = 1.5


#: the bead runs' axial stiffness EA (DynamicsOptions' default): a relaxed shape's strain times it gives the
#: start tensions
BEAD_EA = 1000.0
#: a relaxation stops after this many bead steps whatever its time (a start with beads pressed deep into each
#: other makes the repulsion stiff and the time step tiny; measured: a normal relaxation of t = 25 takes
#: 25 000 steps at N = 50 and ~50 000 at N = 100)
MAX_RELAX_STEPS = 150_000


#: the relaxation runs of a discovery (:data:`RELAX_OPTIONS`) use springs this stiff, not the dynamics' default
#: EA = 1000: the time step grows as 1 / sqrt(EA) (2.6x here) and a relaxed shape only has to lie in the basin
#: Newton finishes; the stretch bias T / EA (1.7e-3 x0 at the tent's largest tension, h/g = 1.6) is inside the
#: probe's distance (Newton removes it).  Softer springs were measured (studies/bench_relax_params.py,
#: docs/discovery.md "The relaxation's own parameters"): EA 40 took 1.5 - 3.3x fewer bead steps with the same
#: states in five cold searches (tent h/g 1.2 / 1.6 at N = 50 / 100, g - w 0.5) and was adopted, then reverted:
#: at g - w, w/g = 1.5, N = 30 (a coverage scene) it returned 15 states where EA 150 returns 21 - seven
#: saddles lost, one other gained (the 11 stable states the same)
RELAX_EA = 150.0
#: ... and a time step 0.8 of velocity Verlet's stability limit (the default 0.5 leaves margin for long runs
#: whose energy is measured; a relaxation only needs to stay stable, and the damping and the displacement
#: limit hold it; 0.9 was measured too: no clear further cut): with RELAX_EA 4x fewer steps than the dynamics'
#: defaults
RELAX_DT_SAFETY = 0.8
#: the discovery's relaxation options: the two above, and a neighbour-list skin of 1.5 links (the k-d tree was
#: rebuilt every ~6 steps with the default 0.5 while a start falls: a large part of a step's time at N = 50)
RELAX_OPTIONS = DynamicsOptions(axial_stiffness=RELAX_EA, skin=1.5, dt_safety=RELAX_DT_SAFETY)
#: a probe (Newton from the beads' shape, :func:`relax` ``probe``) is tried once per this many time units ...
PROBE_INTERVAL = 1.0
#: ... from this time on (the start's first fall is over: the beads have left the start's neighbourhood) ...
PROBE_START = 2.0
#: ... while the largest bead velocity is below this (units sqrt(q x0 / rho)): the beads are creeping into a
#: basin, not passing through (a fall moves at 0.1 - 1)
PROBE_VELOCITY = 1e-2
#: a probe's root counts as where the beads are going when it lies this close to their shape (x0): the
#: coverage acceptance's distance (a bead run ending this close to a state ends on it)
PROBE_DISTANCE = 2e-2
#: two Newton roots closer than this (largest node difference, x0) are one root solved twice: Newton's roots of one
#: active set agree to its 1e-9 residual (measured, tent h/g = 1.2 - 1.6, N = 30 - 100: a root reached again -
#: a saddle probed again as the beads creep past it - lies 1e-16 - 2e-11 x0 from the first, distinct roots
#: >= 1.3e-3 x0 apart), and the full solve from either is the same state: the search solves it once
#: (:meth:`eqopt.discovery.search._Search.newton`)
SAME_ROOT = 1e-8
#: Newton iterations of a probe from a shape (beads creeping into a basin, a soft-mode move): converging
#: Newton from such a shape takes 5 - 15; a shape outside Newton's basin is given up early (the beads go on)
NEWTON_PROBE_ITER = 30
#: ... and halvings of its line search (a start that needs a step below 1/256 of Newton's is outside its basin;
#: the 30 of deflation made a failing probe cost ~900 residuals)
NEWTON_PROBE_HALVINGS = 8
#: a probe's multipliers (tensions, pair forces; scaled) below minus this mean the shape's active set is not
#: the root's: the full solve's active-set loop, not the probe, decides such a start
MULTIPLIER_TOL = 1e-8
#: Newton passes of a probe (each releasing the pairs and links of negative multiplier: a bead pair inside the
#: reach that carries no force, a slack tip link)
NEWTON_PROBE_PASSES = 3
#: a run whose time after JAM_STEPS steps is below JAM_FRACTION of what the stable step would give is jammed:
#: beads pressed into each other make the repulsion stiff and the displacement limit shrinks the step (a
#: soft-mode start of the double strand moved its strands into each other: t = 0.09 after 60 000 steps).
#: Measured (tent h/g = 1.2, N = 50 and 100, the random bead runs from the double strand): a jammed run's
#: clock stops after ~100 steps (t / (steps dt_stable) = 0.10 at 1000 steps, 0.05 at 2000), a free one dips
#: while it falls and recovers (0.31 - 0.63 at 1000 steps); 1000 steps and 0.2 sit a factor 1.5 - 2 from
#: both and save 1000 steps a jammed run (7 of 14 relaxations at N = 100)
JAM_STEPS = 1000
JAM_FRACTION = 0.2
#: ... and a run whose time step has collapsed below this fraction of the stable step is jammed at once (at the
#: first check after the step's adjustment, every ``dt_adjust_every`` = 100 steps): a start with beads inside the
#: repulsion core, or links crossing, blows the beads' velocity up in its first 100 steps at the stable step, and
#: the displacement limit then shrinks the step until their clock stops.  Measured (tent h/g = 1.2, N = 100, the
#: 7 jammed random bead runs of a discover): step 4e-6 - 2e-4 of the stable one from step 100 on (velocity
#: 4e3 - 2e5, t = 0.0882 - 0.0884 at step 1000); a free run's step while it falls (velocity 0.1 - 3) stays
#: >= 0.3 of it; 1e-2 sits a factor 50 above the first and 30 below the second, and cuts a jammed run at step 100
#: instead of 1000 (the 900 steps between move the fastest bead 0.05 links a step at a frozen clock: no
#: relaxation, a shape as meaningless as the one at step 100; tests/test_relax_jam.py, the state sets of
#: studies/bench_probe_gate.py)
JAM_DT_FRACTION = 1e-2


#: beads farther than this many string lengths from the origin have diverged (the neighbour search overflows
#: squaring positions of ~1e150 before the run's velocity check sees a non-finite value)
DIVERGED_EXTENT = 1e3


def jammed(t: float, dt: float, steps: int, dt_stable: float) -> bool:
    """Whether a relaxation at time ``t`` after ``steps`` steps, its step now ``dt``, is jammed
    (:data:`JAM_STEPS`, :data:`JAM_DT_FRACTION`)."""
    return (steps >= JAM_STEPS and t < JAM_FRACTION * steps * dt_stable) or dt < JAM_DT_FRACTION * dt_stable


def diverged(nodes: np.ndarray, scene: Scene) -> bool:
    """Whether bead positions ``nodes`` (physical units) have diverged: non-finite, or farther than
    :data:`DIVERGED_EXTENT` string lengths from the origin (a ValueError of beads that have not is a bug)."""
    X = np.asarray(nodes, dtype=float)
    return not (np.all(np.isfinite(X)) and float(np.max(np.abs(X))) <= DIVERGED_EXTENT * scene.length)


@dataclass(frozen=True, eq=False)
class Relaxed:
    """The end of a relaxation: the shape (physical units), whether the beads settled, the time reached;
    ``found`` what a probe returned when it stopped the run (None otherwise)."""

    nodes: np.ndarray
    settled: bool
    time: float
    steps: int
    stopped: str = ""
    found: object = None


class _StepCap(Exception):
    pass


class _Probed(Exception):
    def __init__(self, found):
        self.found = found


def relax(scene: Scene, nodes: np.ndarray, *, max_time: float = RELAX_TIME,
          options: DynamicsOptions | None = None, probe=None, max_steps: int | None = None) -> Relaxed:
    """A short damped bead run from ``nodes`` (the beads start at rest), at most ``max_time`` and
    ``max_steps`` (default :data:`MAX_RELAX_STEPS`) steps; its end shape is a start either way (settled or not).

    ``probe(nodes, tension)``: called (physical units; tensions from the bead strain) every
    :data:`PROBE_INTERVAL` from :data:`PROBE_START` on while the beads creep (largest velocity below
    :data:`PROBE_VELOCITY`); a return value other than None stops the run early (``Relaxed.found``): Newton
    from the shape reached the state the beads were settling on, the rest of the run would only polish it."""
    opts = DynamicsOptions() if options is None else options
    state = BeadState(scene, opts, np.asarray(nodes, dtype=float))
    cap = MAX_RELAX_STEPS if max_steps is None else max_steps
    q = load_scale(scene) * scene.x0
    last = [PROBE_START - PROBE_INTERVAL]

    def guard(st):
        if st.steps > cap:
            raise _StepCap
        if jammed(st.t, st.dt, st.steps, st.dt_stable):
            raise _StepCap(f"jammed: t = {st.t:.3g} after {st.steps} steps")
        if probe is None or st.t - last[0] < PROBE_INTERVAL or st.max_velocity() >= PROBE_VELOCITY:
            return
        last[0] = st.t
        X = st.nodes()
        strain = np.hypot(*np.diff(X, axis=0).T) / scene.link_length - 1.0
        got = probe(X, np.maximum(opts.axial_stiffness * strain, 0.0) * q)
        if got is not None:
            raise _Probed(got)

    try:
        out = state.run(max_time, record=False, monitor=guard)
    except _StepCap as exc:
        return Relaxed(state.nodes(), False, state.t, state.steps, str(exc) or f"step cap {cap}")
    except _Probed as p:
        return Relaxed(state.nodes(), False, state.t, state.steps, "probe", p.found)
    except FloatingPointError as exc:   # the beads diverged: the start is unusable
        return Relaxed(np.asarray(nodes, dtype=float), False, state.t, state.steps, str(exc))
    except ValueError as exc:
        # diverged between two velocity checks: the neighbour search meets non-finite positions (measured: g - w
        # at w/g = 0.5, N = 50, a wind-loaded perturbed start; main raised this out of discover)
        if not diverged(state.nodes(), scene):
            raise
        return Relaxed(np.asarray(nodes, dtype=float), False, state.t, state.steps, f"beads diverged: {exc}")
    return Relaxed(state.nodes(), bool(out["settled"]), state.t, state.steps)


def contact_pairs_of(scene: Scene, nodes: np.ndarray, reach: float = PAIR_REACH) -> np.ndarray:
    """Non-adjacent node pairs within ``reach`` link lengths (the pairs a start hands to Newton)."""
    if not scene.self_contact:
        return np.zeros((0, 2), dtype=int)
    P = pairs_within(np.asarray(nodes, dtype=float), reach * scene.link_length)
    P = np.asarray(P, dtype=int).reshape(-1, 2)
    return P[np.abs(P[:, 0] - P[:, 1]) >= 2]


def probe_newton(scene: Scene, nodes: np.ndarray, tension: np.ndarray, pairs=None, taut=None):
    """Plain Newton on the active set a shape holds (every link taut, or the links of the mask ``taut``; the
    pairs within reach, or ``pairs`` when given; deflated Newton with nothing deflated: a few banded solves),
    pairs with a negative force and links with a negative tension released and Newton repeated (at most
    :data:`NEWTON_PROBE_PASSES` times).  ``(root, pairs)`` (a :class:`~.deflation.DeflationResult` with
    admissible multipliers, the pairs it holds) or None when Newton did not get there."""
    from .deflation import deflated_newton
    pairs = contact_pairs_of(scene, nodes) if pairs is None else np.asarray(pairs, dtype=int).reshape(-1, 2)
    taut = np.ones(scene.segments, dtype=bool) if taut is None else np.asarray(taut, dtype=bool).copy()
    X, T = nodes, tension
    for _ in range(NEWTON_PROBE_PASSES):
        d = deflated_newton(scene, X, T, pairs, [], taut=taut, max_iter=NEWTON_PROBE_ITER,
                            max_halvings=NEWTON_PROBE_HALVINGS)
        if not d.converged:
            return None
        if d.min_multiplier >= -MULTIPLIER_TOL:
            return d, pairs
        tscale = MULTIPLIER_TOL * max(float(np.max(np.abs(d.tension))), 1e-300)
        keep = d.pair_forces >= -MULTIPLIER_TOL if d.pair_forces is not None else np.ones(len(pairs), bool)
        pairs, taut = pairs[keep], taut & (d.tension >= -tscale)
        X, T = d.nodes, np.maximum(d.tension, 0.0)
    return None


def warm_start(scene: Scene, nodes: np.ndarray, name: str, *, stiffness: float | None = None,
               method: str = "equations") -> Equilibrium:
    """A warm start from a shape: link tensions from the bead strain (``stiffness`` EA) where given, else from
    the height above the lowest node (T = g (y - y_min): a hanging string's tension), the contact pairs the
    shape holds."""
    nodes = np.asarray(nodes, dtype=float)
    q = load_scale(scene) * scene.x0
    if stiffness is not None:
        strain = np.hypot(*np.diff(nodes, axis=0).T) / scene.link_length - 1.0
        T = np.maximum(stiffness * strain, 0.0) * q
    else:
        mid = 0.5 * (nodes[1:, 1] + nodes[:-1, 1])
        T = q * (mid - float(np.min(nodes[:, 1])) + 0.1 * scene.x0) / scene.x0
    return pairs_start(scene, nodes, T, name, contact_pairs_of(scene, nodes), method=method)


def pairs_start(scene: Scene, nodes: np.ndarray, tension: np.ndarray, name: str, pairs, *,
                method: str = "equations") -> Equilibrium:
    """A warm start from a state (nodes and link tensions, physical units) that hands the back-end the contact
    pairs ``pairs`` ((k, 2) node indices) as its active set (the equations back-end's Newton starts there)."""
    return replace(start_state(scene, nodes, tension, name), warm=WarmState(method=method, contact_pairs=pairs))


#: a slack link shorter than this fraction of a link has collapsed to a point (a fold's tip: Newton leaves its two
#: nodes ~1e-16 l apart, or on one point, where a crossing test - any sign change - reads the links on either side
#: as crossing or not by round-off, or by a perturbation of the start); :func:`collapsed` lays it again, TIP_LINK long
COLLAPSED_LINK = tol.COLLAPSED_LINK_RTOL
#: the length (fraction of a link) a collapsed slack link is laid with in a start (:func:`collapsed`), its nodes
#: folded apart to the sides of the links on either side, so that those two links lie apart by about this much:
#: far above the round-off and the robustness check's 1e-10 x0 (2e-9 l at N = 30, 3e-8 l at N = 400), which
#: then cannot make them cross; far below Newton's reach (its first step returns to the root to ~TIP_LINK**2 l).
#: Measured (the tent's curl at the right support, h/g = 1.6, N = 30, its tip link collapsed: both nodes on one
#: point): perturbed by 1e-10 x0, 79 of 200 starts crossed there (links 24 and 26), and the back-end, which drops
#: a crossing warm start, started cold and landed on the arch
TIP_LINK = 1e-6


#: iteration limit of the equations back-end's solve of a Newton root from :func:`root_start` in the shift pass
#: (:mod:`.shifts`) and the support hairpins (:mod:`.hairpins`); the back-end's default is SolveOptions.max_iter =
#: 3000.  The solve starts on the root's own active set, so a root whose shape holds no other contact confirms in
#: 0 - 1 iterations and one that closes a new contact in ~15.  Measured (cold default discovers, both solves: tent
#: g - h at h/g 1.2 and 1.6, N = 50 and 100; 1.45 at N = 40 and 60; 1.6 at N = 40; g - w at w/g 0.5, N = 50): the
#: 262 successes took at most 15 iterations; 10 of the 11 failures ran 32 - 115 (0.03 - 0.1 s each) before the
#: back-end gave up, ~9 % of the search at h/g 1.2, N = 100.  With the cap all eight searches find the same states
#: and claims (a failure now stops at the cap; a failed shift ends its chain, a failed hairpin adds nothing)
ROOT_SOLVE_ITER = 30


def root_start(scene: Scene, root, name: str) -> Equilibrium:
    """A warm start from a Newton root (a :class:`~.deflation.DeflationResult` with admissible multipliers) that
    hands the equations back-end the root's active set - its pairs and taut links - and multipliers
    (:func:`~.deflation.root_warm_state`), at the nodes :func:`collapsed` gives."""
    from .deflation import root_warm_state
    return replace(start_state(scene, collapsed(scene, root), root.tension, name), warm=root_warm_state(scene, root))


def collapsed(scene: Scene, root) -> np.ndarray:
    """The nodes of a Newton root with each collapsed slack link laid again (:func:`relaid_collapsed`)."""
    return relaid_collapsed(scene, root.nodes, ~np.asarray(root.taut, dtype=bool))


def relaid_collapsed(scene: Scene, nodes: np.ndarray, slack) -> np.ndarray:
    """``nodes`` with each collapsed link (:data:`COLLAPSED_LINK`) of the mask ``slack`` laid again
    :data:`TIP_LINK` long: its two nodes about their midpoint, moved apart along the chord of the links on either
    side (from the far node of the link after it to the far node of the link before it), each node on its own
    link's side, so that the fold's two links lie apart and no perturbation of the start below TIP_LINK makes them
    cross.  (On one point, the crossing test of the links on either side was decided by the perturbation's
    direction: round-off, or the robustness check's 1e-10.)  At a support the support's node stays and the other
    joins it (no link before it: nothing to cross)."""
    X = np.array(nodes, dtype=float)
    N = scene.segments
    length = np.hypot(*np.diff(X, axis=0).T)
    for j in np.flatnonzero(np.asarray(slack, dtype=bool) & (length < COLLAPSED_LINK * scene.link_length)):
        if j == 0 or j + 1 == N:
            X[j] = X[j + 1] = X[0] if j == 0 else X[N]
            continue
        point = 0.5 * (X[j] + X[j + 1])
        side = X[j - 1] - X[j + 2]
        size = float(np.hypot(*side))
        if size <= COLLAPSED_LINK * scene.link_length:   # the fold's links on one another: no side to fold to
            X[j] = X[j + 1] = point
            continue
        half = 0.5 * TIP_LINK * scene.link_length * side / size
        X[j], X[j + 1] = point + half, point - half
    return X


def _tilted_arc(scene: Scene, side: float, sense: float) -> np.ndarray:
    """The arc above/below the chord with an antisymmetric bulge (one half pushed out, the other in),
    re-spaced evenly along the curve: relaxed, one end tucks under (a curled-end seed)."""
    arc = initial_arc(scene, side)
    s = np.linspace(0.0, 1.0, 8 * arc.shape[0])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(arc, axis=0).T))]) / max(scene.length, 1e-300)
    x = np.interp(s, cum, arc[:, 0])
    y = np.interp(s, cum, arc[:, 1]) + sense * 0.15 * scene.x0 * np.sin(2.0 * math.pi * s)
    return polyline_nodes(np.column_stack([x, y]), scene.segments)


def contact_seeds(scene: Scene, *, symmetric: bool = False) -> list[tuple[str, np.ndarray]]:
    """Seed shapes (name, nodes): arcs below and above the chord, the arc above tilted to either side (an
    end tucked under: curled-end seeds), the downward V (two straight legs: the double strand's seed), then
    the constructed curls held by a support (:func:`~.curls.curl_shapes`; the right end's only on a
    ``symmetric`` scene, whose left curl is its mirror image)."""
    from .curls import curl_shapes
    out = [("arc below the chord", initial_arc(scene, -1.0)), ("arc above the chord", initial_arc(scene, 1.0))]
    if scene.chord < scene.length:
        out.append(("arc above the chord with an antisymmetric bulge (curled-end seed)", _tilted_arc(scene, 1.0, 1.0)))
        x0, y0 = scene.span
        half = math.sqrt(max(0.25 * scene.length ** 2 - 0.25 * scene.chord ** 2, 0.0))
        ex = np.array([x0, y0]) / scene.chord
        tip = 0.5 * np.array([x0, y0]) + half * np.array([ex[1], -ex[0]])
        out.append(("downward V (double-strand seed)", polyline_nodes([(0.0, 0.0), tuple(tip), (x0, y0)],
                                                                       scene.segments)))
    return out + curl_shapes(scene, both_ends=not symmetric)


def soft_mode_shapes(result: Equilibrium, *, modes: int = 2, symmetric_scene: bool = False,
                     amplitude: float = SOFT_AMPLITUDE, negative_only: bool = False) -> list[tuple[str, np.ndarray]]:
    """``result`` moved by +- ``amplitude`` link lengths along the eigenvectors of its ``modes`` smallest
    reduced-stiffness eigenvalues; on a symmetric scene each mode's mirror-symmetric and antisymmetric parts
    separately (a mode of a symmetric state is one of them; of an asymmetric state, a mix).
    ``negative_only``: only modes of negative eigenvalue (an unstable state's ways down)."""
    Kr, _info, Z = reduced_stiffness(result)
    if Kr.size == 0:
        return []
    sym = 0.5 * (Kr + Kr.T)
    ev, vec = np.linalg.eigh(sym) if result.scene.load.is_conservative else _real_eig(Kr)
    scene = result.scene
    N = scene.segments
    out = []
    for k in range(min(modes, ev.size)):
        if negative_only and ev[k] >= 0.0:
            break
        move = np.zeros((N + 1, 2))
        move[1:-1] = (Z @ vec[:, k]).reshape(-1, 2) * scene.x0
        parts = [("", move)]
        if symmetric_scene:
            image = _mirror_move(move)
            parts = [(" (symmetric part)", 0.5 * (move + image)), (" (antisymmetric part)", 0.5 * (move - image))]
        for word, part in parts:
            size = float(np.max(np.hypot(*part.T)))
            if size <= 1e-6 * scene.x0:
                continue
            for sign in (1.0, -1.0):
                nodes = result.nodes + sign * amplitude * scene.link_length * part / size
                out.append((f"mode {k} (eigenvalue {ev[k]:.3g}){word} x {sign:+g}", nodes))
    return out


def _real_eig(K: np.ndarray):
    ev, vec = np.linalg.eig(K)
    order = np.argsort(ev.real)
    return ev.real[order], np.real(vec[:, order])


def _mirror_move(move: np.ndarray) -> np.ndarray:
    """The mirror image of a displacement field: x components change sign, the node order reverses."""
    out = move[::-1].copy()
    out[:, 0] = -out[:, 0]
    return out


def perturbed(scene: Scene, nodes: np.ndarray, rng: np.random.Generator, amplitude: float) -> np.ndarray:
    """``nodes`` plus a smooth random displacement (a few sine modes along the string, random amplitudes and
    directions) whose largest node move is ``amplitude`` (units x0); the supports stay."""
    N = scene.segments
    s = np.linspace(0.0, 1.0, N + 1)
    move = np.zeros((N + 1, 2))
    for k in range(1, 5):
        move += rng.normal(size=2)[None, :] * np.sin(k * math.pi * s)[:, None] / k
    size = float(np.max(np.hypot(*move.T)))
    return np.asarray(nodes, dtype=float) + amplitude * scene.x0 * move / max(size, 1e-300)


#: non-adjacent beads closer than this many link lengths start inside each other's repulsion core (0.8 l)
CORE_DISTANCE = 0.8
#: draws of :func:`perturbed_clear` at most
CLEAR_DRAWS = 20


def perturbed_clear(scene: Scene, nodes: np.ndarray, rng: np.random.Generator, amplitude: float) -> np.ndarray:
    """:func:`perturbed`, redrawn (at most :data:`CLEAR_DRAWS` times, then the amplitude halved each time) until
    no two non-adjacent nodes lie closer than :data:`CORE_DISTANCE` link lengths: a start with strands pushed
    through each other puts beads inside the repulsion core, and the bead model's displacement limit then
    shrinks its step until a run takes minutes (measured: a perturbed double strand at N = 30)."""
    base = np.asarray(nodes, dtype=float)
    out = perturbed(scene, base, rng, amplitude)
    if not scene.self_contact:
        return out
    for k in range(2 * CLEAR_DRAWS):
        P = np.asarray(pairs_within(out, CORE_DISTANCE * scene.link_length), dtype=int).reshape(-1, 2)
        if not np.any(np.abs(P[:, 0] - P[:, 1]) >= 2):
            return out
        amp = amplitude if k < CLEAR_DRAWS else amplitude * 0.5 ** (k - CLEAR_DRAWS + 1)
        out = perturbed(scene, base, rng, amp)
    return out


__all__ += ["probe_newton", "root_start", "collapsed", "relaid_collapsed", "SAME_ROOT", "COLLAPSED_LINK", "TIP_LINK",
            "NEWTON_PROBE_ITER", "NEWTON_PROBE_HALVINGS", "NEWTON_PROBE_PASSES", "MULTIPLIER_TOL",
            "JAM_DT_FRACTION", "jammed",
            "perturbed", "perturbed_clear", "contact_pairs_of", "Relaxed", "BEAD_EA", "MAX_RELAX_STEPS", "RELAX_EA",
            "RELAX_OPTIONS"]
