"""The typed answer of :func:`eqopt.discover`: the distinct equilibria found at one parameter, and the search.

Every record is a frozen dataclass; kinds are enums (no string or integer codes):

* :class:`Source` - where the start that found a state came from;
* :class:`Symmetry` - the state under the mirror x -> x0 - x of a mirror-symmetric scene;
* :class:`Stable` - the stability claim (the reduced Hessian on the tangent space of the strongly active
  constraints, contact forces >= 0; see :mod:`eqopt.stability`);
* :class:`Claim` - the claim with the linearisation it comes from (:class:`LinearisationKind`,
  :func:`stability_claim`: under a live load the damped one, the undamped verdict kept beside it);
* :class:`FoundState` - one distinct equilibrium with its pattern and verdict;
* :class:`SearchRecord` - one source: how many starts it tried, how many solved, how many were new;
* :class:`DiscoveryResult` - all of it, the time taken, and whether the search was exhausted by its own
  criterion (:data:`eqopt.discovery.search.SATURATION_ROUNDS` rounds without a new state).
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass

import numpy as np

from ..dynamics.options import DynamicsOptions
from ..dynamics.spectrum import damped_growth_rate   # re-exported: the claims' growth rate
from ..result import Equilibrium
from ..scene import Scene
from .distance import scene_is_mirror_symmetric
from .folds import contact_blocks, depth_candidates, depth_step, mirrored_pattern

__all__ = ["Source", "Symmetry", "Stable", "LinearisationKind", "Claim", "stability_claim", "damped_growth_rate",
           "CLAIM_DAMPING", "FoundState", "SearchRecord", "DiscoveryResult", "run_agrees"]


class Source(enum.Enum):
    """Where the start of a found state came from."""

    SOLVE = "solve"                  # eqopt.solve's own answer (cold start, descent off and on)
    FAMILY = "family"                # a non-smooth state of the theory (eqopt.families.candidate_starts)
    CONTACT_SEED = "contact_seed"    # a contact-pattern seed (arcs up / down, a V: double strand) relaxed by beads
    SOFT_MODE = "soft_mode"          # a known state moved along a soft mode (symmetric / antisymmetric), relaxed
    DEFLATION = "deflation"          # deflated Newton from a start that led back to a known state
    BEADS = "beads"                  # the bead dynamics from a perturbed start
    SHIFT = "shift"                  # a known state's contact block shifted by whole links (Newton on the shifted pairs)
    GIVEN = "given"                  # a start handed in by the caller


class Symmetry(enum.Enum):
    """A state under the mirror x -> x0 - x (node order reversed) of a mirror-symmetric scene."""

    SYMMETRIC = "symmetric"          # its own mirror image
    ASYMMETRIC = "asymmetric"        # its mirror image is another equilibrium (reported once, as a pair)
    NOT_APPLICABLE = "n/a"           # the scene itself is not mirror-symmetric


class Stable(enum.Enum):
    """The stability claim of a state: eqopt.stability's verdict (:meth:`of`), or under a live load that of the
    damped linearisation (:func:`stability_claim`)."""

    STABLE = "stable"
    UNSTABLE = "unstable"
    NEUTRAL = "neutral"
    UNKNOWN = "unknown"              # not assessed (see the note)
    #: the string's claim (:meth:`DiscoveryResult.string_stable`, never a state's ``stable``) for an interlock-held
    #: state other than its shift family's least energy: held only by the N-link node contact, a continuous
    #: string slides along the family (docs/discover_coverage.md, "Interlock-held states")
    SLIDING = "sliding"

    @classmethod
    def of(cls, result: Equilibrium) -> "Stable":
        return cls.UNKNOWN if result.stability is None else cls(result.stability.verdict)


#: the damping rate (1/time, units sqrt(rho x0 / q)) of the claims under a live load: the bead model's own default
#: (DynamicsOptions.damping), which eqopt.dynamics.simulate, the discovery's relaxations and the coverage study's
#: state check run with
CLAIM_DAMPING = DynamicsOptions().damping


class LinearisationKind(enum.Enum):
    """Which linearisation a stability claim comes from (:func:`stability_claim`)."""

    HESSIAN = "reduced Hessian of the energy (conservative load: damping does not move the boundary)"
    DAMPED = "damped linearisation (inextensible limit, the bead model's damping)"


@dataclass(frozen=True)
class Claim:
    """A state's stability claim: ``stable`` from ``linearisation``, ``growth_rate`` max Re s of the damped
    linearisation (1/time; None when not assessed), ``damping`` its rate, and ``undamped`` eqopt.stability's verdict
    (the undamped linearisation: a complex pair is flutter; the same as ``stable`` for a conservative load)."""

    stable: Stable
    linearisation: LinearisationKind
    growth_rate: float | None
    damping: float
    undamped: Stable

    def describe(self) -> str:
        """'' when the claim is eqopt.stability's verdict, else both claims, labelled."""
        if self.undamped is self.stable:
            return ""
        return (f"{self.stable.value} by the damped linearisation (gamma = {self.damping:g}, max Re s "
                f"{self.growth_rate:.3g}); {self.undamped.value} undamped (eqopt.stability)")


def stability_claim(res: Equilibrium, damping: float = CLAIM_DAMPING) -> Claim:
    r"""The stability claim ``discover`` reports for ``res``, and the linearisation it uses (issue 20, item 4).

    ``eqopt.stability`` assesses a state by the reduced stiffness ``Kr = Z^T K Z`` on the tangent space of its
    active constraints.  Its small motions are those of the bead model's linearisation in the inextensible limit
    (:func:`eqopt.continuation.hopf.linearise`): ``s^2 + gamma s + nu = 0`` for each eigenvalue ``nu`` of ``Kr / m``
    (uniform masses, mass-proportional damping ``gamma``).

    * Conservative loads (g, h): ``Kr`` is symmetric, every ``nu`` real, and damping does not move the boundary
      (stable iff every ``nu > 0``, for any ``gamma >= 0``): the claim is eqopt.stability's verdict.
    * Live loads (p, w): ``Kr`` is not symmetric.  Undamped a complex ``nu`` is flutter (eqopt.stability's
      verdict, "unstable"); with damping it decays when ``(Im nu)^2 < gamma^2 Re nu``, so the two disagree where
      the flutter is slower than the damping (measured, g - w at w/g = 1.5, N = 30: 9 of the 20 states discover
      returns).  The claim is the damped one with the bead model's own damping (``damping``, default
      :data:`CLAIM_DAMPING`): the system the paper's beads are, and the one the coverage study's dynamic check
      runs.  The undamped verdict stays beside it (:attr:`Claim.undamped`).

    The damped verdict is the sign of max Re s with eqopt.stability's neutral band carried over: a real ``nu``
    near 0 gives ``s ~ -nu / gamma``, so the band in ``nu`` (:func:`~eqopt.stability.neutral_threshold` of the
    largest ``|nu|``) over ``gamma``.  Above ``STABILITY_DENSE_MAX_SEGMENTS`` links eqopt.stability computes only
    the eigenvalues nearest zero, and both verdicts read those."""
    from ..dynamics.linear import stiffness_to_nu
    from ..stability import neutral_threshold
    if not (np.isfinite(damping) and damping > 0):
        raise ValueError(f"damping must be a finite number > 0, got {damping!r}")
    undamped = Stable.of(res)
    conservative = res.scene.load.is_conservative
    kind = LinearisationKind.HESSIAN if conservative else LinearisationKind.DAMPED
    ev = np.zeros(0) if res.stability is None else np.asarray(res.stability.eigenvalues)
    if not ev.size:   # not assessed, degenerate (neutral by definition), or fully constrained
        return Claim(undamped, kind, None, float(damping), undamped)
    nu = ev * stiffness_to_nu(res.scene)
    rate = damped_growth_rate(nu, damping)
    if conservative:
        return Claim(undamped, kind, rate, float(damping), undamped)
    thr = neutral_threshold(float(np.max(np.abs(nu))), res.scene.segments) / damping
    stable = Stable.UNSTABLE if rate > thr else Stable.STABLE if rate < -thr else Stable.NEUTRAL
    return Claim(stable, kind, rate, float(damping), undamped)


def run_agrees(claim: Stable, stays: bool) -> bool:
    """Whether a perturbed dynamic run agrees with a stability claim: a stable claim keeps the run on the state
    (``stays``), an unstable one and the string's sliding one (:attr:`Stable.SLIDING`) do not; a neutral or
    unknown claim is not tested by a run (True)."""
    if claim is Stable.STABLE:
        return bool(stays)
    if claim in (Stable.UNSTABLE, Stable.SLIDING):
        return not stays
    return True


@dataclass(frozen=True, eq=False)
class FoundState:
    """One distinct equilibrium.

    ``result`` is the full :class:`~eqopt.Equilibrium` (independent check passed: status SOLVED), with the
    string's verdict where one was made.  ``stable`` is the claim, ``claim`` says which linearisation it comes
    from (:func:`stability_claim`: under a live load the damped one, the undamped verdict beside it; None for a
    state made by hand, whose claim is ``stable``).  ``smallest_eigenvalue`` is the smallest (real part of the)
    reduced-stiffness eigenvalue, the number behind a conservative claim (under a live load the damped claim's
    number is ``growth_rate``); ``energy`` None for a non-conservative load.
    ``contacts`` the self-contact node pairs, ``obstacle_nodes`` the nodes resting on obstacles, ``kinks``
    the string's kinks; ``mirror_distance`` the distance (x0) to the mirror image (0 when symmetric).
    """

    index: int
    result: Equilibrium
    source: Source
    how: str
    stable: Stable
    smallest_eigenvalue: float
    energy: float | None
    symmetry: Symmetry
    mirror_distance: float
    contacts: tuple[tuple[int, int], ...]
    obstacle_nodes: tuple[int, ...]
    kinks: tuple[int, ...]
    claim: Claim | None = None

    @property
    def nodes(self) -> np.ndarray:
        return self.result.nodes

    @property
    def stable_undamped(self) -> Stable:
        """eqopt.stability's verdict (the undamped linearisation), whatever the claim uses."""
        return self.stable if self.claim is None else self.claim.undamped

    @property
    def growth_rate(self) -> float | None:
        """max Re s (1/time) of the damped linearisation (:attr:`Claim.growth_rate`; None when not assessed)."""
        return None if self.claim is None else self.claim.growth_rate

    @property
    def regime(self):
        return self.result.regime

    @property
    def verdict(self):
        return self.result.verdict

    def label(self) -> str:
        """A short description: regime, contact pattern, symmetry."""
        r = self.result
        where = _contact_words(self.contacts, r.scene.segments)
        ob = f", {len(self.obstacle_nodes)} nodes on obstacles" if self.obstacle_nodes else ""
        sym = "" if self.symmetry is Symmetry.NOT_APPLICABLE else f", {self.symmetry.value}"
        return f"{r.regime.value}{where}{ob}{sym}"

    def as_dict(self) -> dict:
        r = self.result
        return {"index": self.index, "label": self.label(), "source": self.source.value, "how": self.how,
                "stable": self.stable.value, "stable_undamped": self.stable_undamped.value,
                "linearisation": None if self.claim is None else self.claim.linearisation.value,
                "growth_rate": self.growth_rate, "damping": None if self.claim is None else self.claim.damping,
                "smallest_eigenvalue": self.smallest_eigenvalue,
                "energy": self.energy, "regime": r.regime.value, "discrete_regime": r.discrete_regime.value,
                "symmetry": self.symmetry.value, "mirror_distance": self.mirror_distance,
                "contacts": [list(p) for p in self.contacts], "obstacle_nodes": list(self.obstacle_nodes),
                "kinks": list(self.kinks), "sag": r.sag, "rise": r.rise, "min_tension": r.min_tension,
                "max_tension": r.max_tension, "residual_force": r.residuals.force,
                "verdict": None if r.verdict is None else r.verdict.regime.value,
                "nodes": r.nodes.tolist()}


def _contact_words(pairs, N: int) -> str:
    """Where the self-contacts sit: within one half of the string (that end curled into a loop), or between
    the halves (a double strand), or both."""
    if not pairs:
        return ""
    left = any(max(i, j) < N / 2 for i, j in pairs)       # a loop inside the left half: that end curled
    right = any(min(i, j) > N / 2 for i, j in pairs)
    middle = any(min(i, j) < N / 2 < max(i, j) for i, j in pairs)   # strands from both halves touch
    words = [w for w, on in (("left end curled", left), ("right end curled", right),
                             ("double strand", middle)) if on]
    return f" ({len(pairs)} contact pairs: {', '.join(words) or 'elsewhere'})"


@dataclass(frozen=True)
class SearchRecord:
    """One source of starts: ``starts`` tried, ``solved`` of them reached an equilibrium, ``new`` distinct states."""

    source: Source
    starts: int
    solved: int
    new: int
    seconds: float
    note: str = ""

    def as_dict(self) -> dict:
        return {"source": self.source.value, "starts": self.starts, "solved": self.solved, "new": self.new,
                "seconds": self.seconds, "note": self.note}


@dataclass(frozen=True, eq=False)
class DiscoveryResult:
    """The distinct equilibria found at one parameter (``states``, stable ones first, by energy), what was
    searched (``searched``: one record per source and round), the wall time, and whether the search was
    ``exhausted`` by its own criterion (``reason`` says which, or what stopped it first)."""

    scene: Scene
    states: tuple[FoundState, ...]
    searched: tuple[SearchRecord, ...]
    seconds: float
    exhausted: bool
    reason: str
    duplicate_distance: float
    #: bead steps of all relaxations (the search's main cost) and Newton probes that ended on a known state
    #: (no full solve needed)
    bead_steps: int = 0
    known_by_newton: int = 0

    @property
    def stable(self) -> tuple[FoundState, ...]:
        return tuple(s for s in self.states if s.stable is Stable.STABLE)

    empty = property(lambda self: not self.states)

    def nearest(self, nodes) -> tuple[FoundState | None, float]:
        """The found state closest to ``nodes`` (mirror images included) and its distance in x0."""
        from .distance import state_distance
        best, dist = None, np.inf
        for s in self.states:
            d = state_distance(self.scene, s.nodes, nodes, mirror=s.symmetry is Symmetry.ASYMMETRIC)
            if d < dist:
                best, dist = s, d
        return best, float(dist)

    # the families, the interlock set and the depth candidates are derived from the (immutable) states once per
    # result: per call, as_dict's and summary's per-state claims and notes recomputed them all (pairwise over the
    # states) for every state - 50 s / 26 s at 51 states (tent N = 60, h/g 1.45) for a 5 s search
    @functools.cached_property
    def shift_families(self) -> tuple[tuple[int, ...], ...]:
        """Groups (state indices, lowest energy first) of states that are one contact pattern at successive
        whole-link positions (:func:`shift_families`): N-link states held by the interlocking of node contacts,
        not separate states of the string (see :func:`shift_families`)."""
        return shift_families(self.states, self.scene.segments,
                              mirror=isinstance(self.scene, Scene) and scene_is_mirror_symmetric(self.scene))

    @functools.cached_property
    def depth_families(self) -> tuple[tuple[int, ...], ...]:
        """The shift families that hold a support hairpin at successive depths (a step of
        :func:`_one_depth_apart`): their string's claim is :meth:`string_stable`'s depth rule."""
        by = {s.index: s for s in self.states}
        return tuple(f for f in self.shift_families if any(_one_depth_apart(by[i], by[j], self.scene.segments)
                                                           for i in f for j in f if i < j))

    @functools.cached_property
    def interlock_held(self) -> frozenset[int]:
        """Indices of the states held by the node-to-node interlock: the members of a shift family (a stable state
        with the same contact pattern one link along the strand).  Their stability claim is that of the N-link
        string with hard node contact; a soft contact (the beads' repulsion with a skin) or a continuous string
        need not hold them (docs/discover_coverage.md: tent h/g = 1.2 and 1.6, N = 30, the beads left 29 of the
        31 family members, to another member or off the family)."""
        return frozenset(k for fam in self.shift_families for k in fam)

    def string_stable(self, index: int) -> Stable:
        """The stability claim of state ``index`` for the string (the limit N -> infinity) rather than its N links:
        :attr:`Stable.SLIDING` for an interlock-held state (:attr:`interlock_held`) other than its shift family's
        least energy (under a live load, no energy: every member), else the state's own claim ``stable``.

        Measured (``studies/interlock_claims.py``, tent h/g = 1.2 and 1.6, N = 30 - 240): with the hard node
        contact each member is stable at every N (the gradient flow with hard contact returns to it from 1e-3 x0
        perturbations; its smallest stiffness eigenvalue as a frequency^2 does not fall with N) but the energy
        barrier between neighbouring members falls like 1/N, as the energy step between them does (the holding
        force, barrier per unit slide, does not vanish: refining N does not remove the interlock), while the
        energy along the family converges to a curve of finite slope: a continuous string, whose strands have no
        teeth, slides along it, so of a family only the least energy is a candidate state of the string, to a
        link.  Not "neutral": the slope along the family is finite, not its curvature zero.

        A *depth family* (:attr:`depth_families`: a support hairpin at successive depths, its fold node a link
        along, two pairs more, with its shift steps) is SLIDING but for a strict interior minimum of the energy
        along depth and the family's least energy when that is no hairpin (:func:`~.folds.depth_candidates`:
        a double strand the released fold's shifts lead to keeps the shift family's rule); a hairpin of least
        energy at the end of the depth chain slides too (measured: no interior minimum in any depth family
        found, :mod:`.folds`; docs/discovery.md, "The depth family")."""
        s = next((st for st in self.states if st.index == index), None)
        if s is None:
            raise ValueError(f"no state with index {index!r} (indices 0 - {len(self.states) - 1})")
        fam = next((f for f in self.shift_families if index in f), None)
        if fam is not None and fam in self.depth_families:
            return s.stable if index in self._depth_candidates[fam] else Stable.SLIDING
        if fam is None or (self.states[0].energy is not None and fam[0] == index):
            return s.stable
        return Stable.SLIDING

    @functools.cached_property
    def _depth_candidates(self) -> dict[tuple[int, ...], frozenset[int]]:
        """Per depth family, its members that are candidate states of the string (:func:`~.folds.depth_candidates`)."""
        N = self.scene.segments
        by = {s.index: s for s in self.states}
        return {fam: depth_candidates([by[k] for k in fam], N,
                                      lambda a, b: _one_link_apart(a, b) or _one_depth_apart(a, b, N))
                for fam in self.depth_families}

    @functools.cached_property
    def string_candidates(self) -> tuple[int, ...]:
        """Indices of the candidate states of the string (N -> infinity): :meth:`string_stable` not SLIDING."""
        return tuple(s.index for s in self.states if self.string_stable(s.index) is not Stable.SLIDING)

    def stability_note(self, index: int) -> str:
        """What the stability claim of state ``index`` rests on: '' for the plain claim; under a live load where the
        damped and undamped linearisations disagree, both (:meth:`Claim.describe`); where the interlock holds it
        (:attr:`interlock_held`), :data:`INTERLOCK_NOTE` with its family and the claim for the string
        (:meth:`string_stable`)."""
        claim = next((getattr(s, "claim", None) for s in self.states if s.index == index), None)
        parts = [claim.describe()] if claim is not None and claim.describe() else []
        fam = next((f for f in self.shift_families if index in f), None)
        if fam is not None:
            low = "" if self.states[0].energy is None else f", lowest energy [{fam[0]}]"
            string = self.string_stable(index)
            parts.append(f"{INTERLOCK_NOTE} (shift family {list(fam)}{low}); {INTERLOCK_SLIDES}; for the string: "
                         + (STRING_SLIDING if string is Stable.SLIDING else f"{string.value}, {STRING_LEAST}")
                         + (f" (depth family: {STRING_DEPTH})" if fam in self.depth_families else ""))
        return "; ".join(parts)

    def summary(self) -> str:
        sc = self.scene
        lines = [f"discover: {sc.name}, L/x0 = {sc.length_ratio:.6g}, load {sc.load.describe()}, N = {sc.segments}",
                 f"  {len(self.states)} distinct equilibria ({len(self.stable)} stable) in {self.seconds:.1f} s; "
                 f"search {'exhausted by its sources' if self.exhausted else 'NOT exhausted'}: {self.reason}"]
        cand = self.string_candidates
        if len(cand) < len(self.states):   # the count for the string, where shift families slide
            lines.append(f"  for the string (N -> infinity): {len(cand)} candidate state(s) ("
                         f"{sum(self.string_stable(k) is Stable.STABLE for k in cand)} stable); the other "
                         f"{len(self.states) - len(cand)} are members of shift families a string slides along")
        for s in self.states:
            e = "" if s.energy is None else f", energy {s.energy:.6g}"
            note = self.stability_note(s.index)
            lines.append(f"  [{s.index}] {s.stable.value:8s} {s.label()}: sag {s.result.sag:.4g}, rise "
                         f"{s.result.rise:.4g}{e}, smallest eigenvalue {s.smallest_eigenvalue:.3g} "
                         f"(from {s.source.value}: {s.how})" + (f" - {note}" if note else ""))
        depth = self.depth_families
        for fam in self.shift_families:
            if fam in depth:
                lines.append(f"  states {list(fam)}: a support hairpin at successive depths (with the shifts of its "
                             f"released fold, if any) - {STRING_DEPTH}")
                continue
            lines.append(f"  states {list(fam)}: one contact pattern at {len(fam)} successive whole-link positions - "
                         "N-link states held by the interlocking of node-to-node contacts (contact distance = one "
                         "link, friction-like), along which a frictionless string slides"
                         + ("" if self.states[0].energy is None else f" to the lowest, [{fam[0]}]"))
        starts = sum(r.starts for r in self.searched)
        lines.append(f"  searched: {starts} starts - " + "; ".join(
            f"{r.source.value} {r.starts}/{r.solved}/{r.new}" for r in self.searched) + " (starts/solved/new); "
            f"{self.bead_steps} bead steps, {self.known_by_newton} Newton probes ended on a known state")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        sc = self.scene
        return {"scene": sc.name, "length_ratio": sc.length_ratio, "load": sc.load.describe(),
                "segments": sc.segments, "seconds": self.seconds, "exhausted": self.exhausted,
                "reason": self.reason, "duplicate_distance": self.duplicate_distance, "bead_steps": self.bead_steps,
                "known_by_newton": self.known_by_newton,
                "states": [{**s.as_dict(), "interlock_held": s.index in self.interlock_held,
                            "string_stable": self.string_stable(s.index).value,
                            "stability_note": self.stability_note(s.index)} for s in self.states],
                "searched": [r.as_dict() for r in self.searched],
                "shift_families": [list(f) for f in self.shift_families],
                "string_candidates": list(self.string_candidates)}


#: the stability note of an interlock-held state (DiscoveryResult.stability_note)
INTERLOCK_NOTE = "stable as N links with hard node contact (held by the interlock)"
INTERLOCK_SLIDES = "the bead model's soft contact and a continuous string need not hold it: they slide"
#: ... and its claim for the string (DiscoveryResult.string_stable): sliding, or the family's least energy
STRING_SLIDING = ("sliding (the barrier to its neighbours falls like 1/N, the energy along the family has a "
                  "finite slope: not a state of the string)")
STRING_LEAST = "the family's least energy: the string's candidate state, to a link"
#: ... and of a depth family (DiscoveryResult.depth_families)
STRING_DEPTH = ("held by the interlock at each depth; the string slides along depth unless a depth is a strict "
                "interior energy minimum (none measured: the energy is monotone along depth to the family's end, "
                "past which the support holds no hairpin); a least-energy member that is no hairpin keeps the "
                "shift family's claim")


def _same_pattern(a: FoundState, b: FoundState) -> bool:
    """Both stable with self-contacts, the same obstacle nodes and regime."""
    return bool(a.contacts and b.contacts) and a.stable is Stable.STABLE and b.stable is Stable.STABLE \
        and a.obstacle_nodes == b.obstacle_nodes and a.regime == b.regime


def _one_depth_apart(a: FoundState, b: FoundState, N: int) -> bool:
    """Two stable states of one pattern (:func:`_same_pattern`) that are one support hairpin at depths a link
    apart (:func:`~.folds.depth_step`): not a shift, though it may look like one where the support releases pairs."""
    return _same_pattern(a, b) and depth_step(a.contacts, b.contacts, N) != 0


def _one_link_apart(a: FoundState, b: FoundState) -> bool:
    """Two stable states with the same contact pattern (blocks of overlapping pairs, obstacle nodes, regime, the
    pair count within one) where one block moved along the string by a link (both ends one node the same way,
    or one end one node), the others not."""
    if not _same_pattern(a, b) or abs(len(a.contacts) - len(b.contacts)) > 1:
        return False
    ba, bb = contact_blocks(a.contacts), contact_blocks(b.contacts)
    if len(ba) != len(bb):
        return False
    moves = [(y0 - x0, y1 - x1) for (x0, x1), (y0, y1) in zip(ba, bb)]
    moved = [m for m in moves if m != (0, 0)]
    return len(moved) == 1 and moved[0] in ((0, 1), (1, 0), (1, 1), (0, -1), (-1, 0), (-1, -1))


def shift_families(states, segments: int | None = None, mirror: bool = False) -> tuple[tuple[int, ...], ...]:
    """Stable states that are one contact pattern (a double strand, a curl) at successive whole-link positions,
    grouped (two or more members; lowest energy first where the load is conservative, else by index).

    The lumped string's node-to-node contact at one link interlocks two strands like a zipper's teeth: each
    whole-link position is held (stable at N links) while the energy changes smoothly along the family (tent h/g
    = 1.2, N = 100: 38 positions, energies -0.12894 to -0.11022); a continuous string slides, so of a family
    only the least energy is a candidate state of the string (DiscoveryResult.string_stable).  With ``segments``
    (N) a support hairpin's depth steps join its family too (:func:`_one_depth_apart`), and with ``mirror`` (a
    mirror-symmetric scene; needs ``segments``) a state joins a neighbour reported as its mirror image."""
    states = list(states)
    parent = list(range(len(states)))

    def root(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    images = [mirrored_pattern(s, segments) for s in states] if mirror and segments is not None else None
    for i in range(len(states)):
        for j in range(i + 1, len(states)):
            if any(_one_link_apart(states[i], b) or (segments is not None and _one_depth_apart(states[i], b, segments))
                   for b in ((states[j],) if images is None else (states[j], images[j]))):
                parent[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for k in range(len(states)):
        groups.setdefault(root(k), []).append(k)
    key = (lambda k: (states[k].energy, k)) if all(s.energy is not None for s in states) else (lambda k: k)
    fams = [tuple(states[k].index for k in sorted(g, key=key)) for g in groups.values() if len(g) > 1]
    return tuple(sorted(fams, key=lambda f: f[0]))
