"""Start states of a discovery: contact-pattern seeds, soft modes, bead relaxation, and warm starts from shapes.

Every start is a shape (nodes, physical units).  A shape far from equilibrium (a seed, a perturbed state) is
first relaxed by a short damped run of the paper's bead model (:func:`relax`): the beads carry the shape to
the basin it lies in, through contacts the static solver would have to guess; the shape they reach is handed
to the equations back-end (Newton on the active set) with the contact pairs the beads hold
(:func:`warm_start`).  Seeds (:func:`contact_seeds`): circular arcs below and above the chord, the arc above
tilted to one side (an end tucked: a curled-end seed), the downward V (the double strand's seed).  Soft
modes (:func:`soft_mode_shapes`): a state moved along the eigenvectors of its smallest reduced-stiffness
eigenvalues, split into the mirror-symmetric and antisymmetric parts on a symmetric scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..dynamics import BeadState, DynamicsOptions, initial_arc
from ..dynamics.model import load_scale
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


@dataclass(frozen=True, eq=False)
class Relaxed:
    """The end of a relaxation: the shape (physical units), whether the beads settled, the time reached."""

    nodes: np.ndarray
    settled: bool
    time: float
    steps: int
    stopped: str = ""


class _StepCap(Exception):
    pass


def relax(scene: Scene, nodes: np.ndarray, *, max_time: float = RELAX_TIME,
          options: DynamicsOptions | None = None) -> Relaxed:
    """A short damped bead run from ``nodes`` (the beads start at rest), at most ``max_time`` and
    :data:`MAX_RELAX_STEPS` steps; its end shape is a start either way (settled or not)."""
    state = BeadState(scene, DynamicsOptions() if options is None else options, np.asarray(nodes, dtype=float))

    def guard(st):
        if st.steps > MAX_RELAX_STEPS:
            raise _StepCap

    try:
        out = state.run(max_time, record=False, monitor=guard)
    except _StepCap:
        return Relaxed(state.nodes(), False, state.t, state.steps, f"step cap {MAX_RELAX_STEPS}")
    except FloatingPointError as exc:   # the beads diverged: the start is unusable
        return Relaxed(np.asarray(nodes, dtype=float), False, state.t, state.steps, str(exc))
    return Relaxed(state.nodes(), bool(out["settled"]), state.t, state.steps)


def contact_pairs_of(scene: Scene, nodes: np.ndarray, reach: float = PAIR_REACH) -> np.ndarray:
    """Non-adjacent node pairs within ``reach`` link lengths (the pairs a start hands to Newton)."""
    if not scene.self_contact:
        return np.zeros((0, 2), dtype=int)
    P = pairs_within(np.asarray(nodes, dtype=float), reach * scene.link_length)
    P = np.asarray(P, dtype=int).reshape(-1, 2)
    return P[np.abs(P[:, 0] - P[:, 1]) >= 2]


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
    s = start_state(scene, nodes, T, name)
    return replace(s, warm=WarmState(method=method, contact_pairs=contact_pairs_of(scene, nodes)))


def _tilted_arc(scene: Scene, side: float, sense: float) -> np.ndarray:
    """The arc above/below the chord with an antisymmetric bulge (one half pushed out, the other in),
    re-spaced evenly along the curve: relaxed, one end tucks under (a curled-end seed)."""
    arc = initial_arc(scene, side)
    s = np.linspace(0.0, 1.0, 8 * arc.shape[0])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(arc, axis=0).T))]) / max(scene.length, 1e-300)
    x = np.interp(s, cum, arc[:, 0])
    y = np.interp(s, cum, arc[:, 1]) + sense * 0.15 * scene.x0 * np.sin(2.0 * math.pi * s)
    return polyline_nodes(np.column_stack([x, y]), scene.segments)


def contact_seeds(scene: Scene) -> list[tuple[str, np.ndarray]]:
    """Seed shapes (name, nodes): arcs below and above the chord, the arc above tilted to either side (an
    end tucked under: curled-end seeds), the downward V (two straight legs: the double strand's seed)."""
    out = [("arc below the chord", initial_arc(scene, -1.0)), ("arc above the chord", initial_arc(scene, 1.0))]
    if scene.chord < scene.length:
        out.append(("arc above the chord with an antisymmetric bulge (curled-end seed)", _tilted_arc(scene, 1.0, 1.0)))
        x0, y0 = scene.span
        half = math.sqrt(max(0.25 * scene.length ** 2 - 0.25 * scene.chord ** 2, 0.0))
        ex = np.array([x0, y0]) / scene.chord
        tip = 0.5 * np.array([x0, y0]) + half * np.array([ex[1], -ex[0]])
        out.append(("downward V (double-strand seed)", polyline_nodes([(0.0, 0.0), tuple(tip), (x0, y0)],
                                                                       scene.segments)))
    return out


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


__all__ += ["perturbed", "contact_pairs_of", "Relaxed", "BEAD_EA", "MAX_RELAX_STEPS"]
