"""The interlock of a shift family measured: the energy barrier between neighbouring members (conservative scenes).

A shift family (:func:`~.result.shift_families`) is one contact pattern at successive whole-link positions,
each held by the lumped string's node-to-node contact at one link's distance (the strands' nodes sit in each
other's grooves).  Moving from one member A to its neighbour B lifts a strand's nodes over the other's: the
energy rises by a barrier and falls to B.  :func:`interlock_barrier` measures that barrier along the path of
restrained minimisers (:func:`eqopt.solvers.restrained.restrained_minimum`): the energy minimised with the
coordinate along ``x_B - x_A`` held, stepped from A to B, the self-contact pairs near the path constrained
(hard contact, the NLP's rows).  Where the minimisers move continuously (:attr:`Barrier.largest_jump` a small
fraction of a link) the path's largest energy bounds the least barrier from above, and equals it where each is
its hyperplane's global minimum (every path from A to B crosses every hyperplane).

:func:`neighbours` lists a discovery's one-link-apart pairs of family members.  The study
``studies/interlock_claims.py`` tracks a family over N = 30 - 240 with both (docs/discover_coverage.md,
"Interlock-held states: the hard-contact flow and the limit N -> infinity").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..options import SolveOptions
from ..result import Equilibrium, Status
from ..solvers.base import DiscreteProblem
from ..solvers.contact import contact_violations, pairs_to_add
from ..solvers.pair_rules import as_pairs
from ..solvers.restrained import restrained_minimum
from .result import _one_link_apart
from .starts import contact_pairs_of

__all__ = ["Barrier", "interlock_barrier", "neighbours", "BARRIER_STEPS", "BARRIER_REACH_LINKS"]

#: hyperplanes between A and B, spaced as the Chebyshev points 0.5 (1 - cos(pi k / steps)): the ridge lies near
#: the member of higher energy when the energy step is near the barrier (measured, tent h/g = 1.2, N = 30: a
#: hold of < 2e-10 on an even grid of 20, where the member's basin is shorter than the grid's step), so the points
#: crowd at both ends (first step 0.006 of the move); the maximum is refined by a parabola through its neighbours
BARRIER_STEPS = 24
#: node pairs within this many link lengths of A or B are constrained (the pairs of both members and their
#: neighbours: a strand lifted over the other moves by ~0.15 l off it); pairs the path brings closer are added
#: and the step redone (contact_violations)
BARRIER_REACH_LINKS = 2.5
#: a step that picks up pairs is redone at most this many times
MAX_REDO = 4


@dataclass(frozen=True)
class Barrier:
    """The restrained path from A to B: ``coordinate`` (0 at A, 1 at B), ``energy`` along it (physical), the
    largest node move between successive minimisers (``largest_jump``, link lengths: small where the path is
    continuous), ``peak`` the largest energy (refined by a parabola through the largest three), and the barriers
    ``from_a = peak - E_A``, ``from_b = peak - E_B`` (the higher member's is the interlock's hold); ``ok`` False
    when a restrained minimisation failed (``message`` says which)."""

    coordinate: np.ndarray
    energy: np.ndarray
    largest_jump: float
    peak: float
    energy_a: float
    energy_b: float
    ok: bool
    message: str = ""

    @property
    def from_a(self) -> float:
        return self.peak - self.energy_a

    @property
    def from_b(self) -> float:
        return self.peak - self.energy_b

    @property
    def escape_a(self) -> float:
        """The climb out of A along the path: the largest energy above E_A before the path first falls below
        E_A (a path that visits a lower minimum on the way to B - at N = 240 two neighbours in the pair pattern
        lie more than a link apart - leaves A's basin there)."""
        return _escape(self.energy - self.energy_a)

    @property
    def escape_b(self) -> float:
        """The climb out of B along the path reversed (:attr:`escape_a`)."""
        return _escape(self.energy[::-1] - self.energy_b)

    @property
    def tooth(self) -> float:
        """The largest rise between a local minimum of the path's energy and the next local maximum, either way
        along it: the height of the interlock's largest tooth on the path."""
        e = self.energy
        if e.size < 2:
            return float("nan")
        fwd = np.max(e - np.minimum.accumulate(e))
        back = np.max(e[::-1] - np.minimum.accumulate(e[::-1]))
        return float(max(fwd, back))

    @property
    def hold(self) -> float:
        """The barrier seen from the member of higher energy: what holds it against sliding to the lower."""
        return self.peak - max(self.energy_a, self.energy_b)

    def as_dict(self) -> dict:
        return {"coordinate": self.coordinate.tolist(), "energy": self.energy.tolist(),
                "largest_jump_links": self.largest_jump, "peak": self.peak, "energy_a": self.energy_a,
                "energy_b": self.energy_b, "from_a": self.from_a, "from_b": self.from_b, "hold": self.hold,
                "escape_a": self.escape_a, "escape_b": self.escape_b, "tooth": self.tooth,
                "ok": self.ok, "message": self.message}


def neighbours(states) -> list[tuple[int, int]]:
    """The (i, j) index pairs, i < j, of found states one contact block one link apart (the edges of
    :func:`~.result.shift_families`)."""
    states = list(states)
    return [(a.index, b.index) for k, a in enumerate(states) for b in states[k + 1:] if _one_link_apart(a, b)]


def _escape(rise: np.ndarray) -> float:
    """The largest of ``rise`` (energies above the start, the start first) before it first falls below
    -:data:`ESCAPE_TOL` (the path then has left the start's basin); 0 when it falls at once."""
    if rise.size < 2:
        return float("nan")
    below = np.flatnonzero(rise[1:] < -ESCAPE_TOL)
    stop = rise.size if below.size == 0 else below[0] + 1
    return float(max(np.max(rise[:stop]), 0.0))


#: energies of the path (physical, q x0^2) within this of the start's count as not below it: the restrained
#: minimum at the start itself is the state to IPOPT's tolerance (measured: 1.8e-10 above it at N = 30)
ESCAPE_TOL = 1e-9


def _peak(c: np.ndarray, e: np.ndarray) -> float:
    """The largest of ``e`` refined by the parabola through it and its two neighbours (the ridge is smooth on
    the scale of the scan's step); the plain largest at an end."""
    k = int(np.argmax(e))
    if k == 0 or k == len(e) - 1:
        return float(e[k])
    (c0, c1, c2), (e0, e1, e2) = c[k - 1:k + 2], e[k - 1:k + 2]
    A = np.array([[c0 * c0, c0, 1.0], [c1 * c1, c1, 1.0], [c2 * c2, c2, 1.0]])
    a, b, d = np.linalg.solve(A, [e0, e1, e2])
    if a >= 0.0:
        return float(e1)
    return float(max(e1, d - b * b / (4.0 * a)))


def interlock_barrier(a: Equilibrium, b: Equilibrium, *, steps: int = BARRIER_STEPS,
                      options: SolveOptions | None = None) -> Barrier:
    """The energy barrier between two neighbouring equilibria ``a`` and ``b`` of one conservative scene along the
    path of restrained minimisers (module docstring)."""
    scene = a.scene
    if b.scene.segments != scene.segments:
        raise ValueError(f"a and b must be states of one scene, got N = {scene.segments} and {b.scene.segments}")
    if not scene.load.is_conservative:
        raise ValueError("interlock_barrier needs a conservative load (an energy)")
    if steps < 2:
        raise ValueError(f"steps must be >= 2, got {steps!r}")
    opts = SolveOptions() if options is None else options
    problem = DiscreteProblem.from_scene(scene)
    Lu, l = problem.length_unit, problem.l
    xa, xb = a.nodes / Lu, b.nodes / Lu
    move = xb - xa
    direction = move / float(np.sum(move[1:-1] ** 2))   # direction . x = 0 at A, 1 at B (plus direction . xa)
    ref = float(np.sum(direction[1:-1] * xa[1:-1]))
    pairs = set()
    for X in (a.nodes, b.nodes):
        pairs |= as_pairs(contact_pairs_of(scene, X, BARRIER_REACH_LINKS))
    cs = 0.5 * (1.0 - np.cos(np.pi * np.arange(steps + 1) / steps))
    energies, x, lam, jump = [], xa, None, 0.0
    for k, c in enumerate(cs):
        start = x + (c - (cs[k - 1] if k else 0.0)) * move
        for _ in range(MAX_REDO + 1):
            got = restrained_minimum(problem, start, pairs, direction, ref + c, opts, lam)
            if got.status not in (Status.SOLVED, Status.INACCURATE):
                return Barrier(cs[:k], np.array(energies), jump, float("nan"), a.energy, b.energy, False,
                               f"restrained minimum at coordinate {c:.3g} failed: {got.native}")
            cross, close = contact_violations(problem, got.nodes, pairs)
            if not (cross.shape[0] or close):
                break
            pairs, lam = pairs | pairs_to_add(problem, got.nodes, cross) | close, None
        else:
            return Barrier(cs[:k], np.array(energies), jump, float("nan"), a.energy, b.energy, False,
                           f"pairs kept closing at coordinate {c:.3g}")
        jump = max(jump, float(np.max(np.hypot(*(got.nodes - x).T))) / l) if k else 0.0
        x, lam = got.nodes, got.lam_g
        energies.append(got.energy)
    e = np.array(energies)
    return Barrier(cs, e, jump, _peak(cs, e), a.energy, b.energy, True)
