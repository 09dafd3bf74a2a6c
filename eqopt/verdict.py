"""Regime verdicts about the string, not about N links: a second resolution and the continuum theory.

A discrete result certifies the lumped model of N links.  :func:`verify` turns it into a statement
about the string by solving the same scene at N/2 (a quarter of the cost of a smooth point; 2N when
N < 16, and also 2N when the result itself is a lumping artefact) and comparing:

* a **kink** of the string: a discrete kink at both resolutions (same arc length within
  VERDICT_KINK_MATCH_LINKS coarse links) whose tension falls like 1/N (T_N / T_N/2 <=
  VERDICT_KINK_FALL_MAX) and whose turning angle persists (>= VERDICT_KINK_ANGLE_PERSIST of the
  coarse one; a smooth bend's discrete turning halves);
* a **smooth** string otherwise, with its minimum tension at both resolutions and the Richardson
  continuum value T_N + (T_N - T_N/2)/3 (order 2, as :mod:`eqopt.accuracy`); where the theory says
  the string is smooth and both resolutions lie within VERDICT_SMOOTH_MATCH_LINKS links of the
  continuum solution, a discrete "kink" is a near-kink below the resolution (its continuum minimum
  tension is smaller than one nodal load) and the verdict is smooth;
* **lumping artefacts** (a zigzag of zero-tension links outside a degenerate family, curls of slack
  links outside the span) are never a physical regime: ``Verdict.artefact`` says what they are;
* **no equilibrium** only when it holds at two resolutions, with a best force residual of at least
  VERDICT_NO_EQ_RESIDUAL_MIN nodal loads at both that does not fall under refinement
  (VERDICT_NO_EQ_PERSIST), after the non-smooth candidates of :mod:`eqopt.families` were tried as
  starts (``Verdict.certificate`` states the strength: local, starts, resolutions, theory);
* **degenerate** only with zero-tension links at both resolutions (a taut string's singular
  Jacobian near L/x0 = 1 is not a family of equilibria).

Where the continuum theory decides (:func:`eqopt.families.theory_statement`), the verdict must be
one of its allowed regimes; ``Verdict.agrees_with_theory`` says whether it is.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from . import tolerances as tol
from .families import TheoryStatement, candidate_starts, theory_statement
from .pipeline.certificate import start_state
from .pipeline.core import solve_discrete
from .result import Equilibrium, Regime, Status, obstacle_contact_arrays
from .verdict_levels import LevelEvidence, assess_level, clearly_grounded, clearly_self_contact, clearly_smooth

__all__ = ["Verdict", "LevelEvidence", "KinkTrack", "Confidence", "verify", "assess_level", "comparison_segments",
           "physical_kink_nodes", "one_resolution"]

#: Fewest links of the comparison level (the accuracy module's coarsest level).
MIN_SEGMENTS = 16
#: Regimes whose continuum state :mod:`eqopt.families` constructs explicitly (an exact equilibrium of
#: the string): where the theory decides one of them, a discrete failure does not change the verdict.
CONSTRUCTED = (Regime.DEGENERATE, Regime.KINKED)
#: A self-contact of nodes at most this many links apart sits at a kink, not between two strands.
NEAR_CONTACT_LINKS = 3


class Confidence(str, Enum):
    """How a verdict is backed."""

    THEORY_AND_RESOLUTIONS = "theory and two resolutions"
    RESOLUTIONS = "two resolutions"
    THEORY = "theory (the resolutions alone are inconclusive)"
    #: one resolution, smooth with every tension far above the nodal loads a kink's tension falls to
    TENSION = "tension far from zero (one resolution)"
    #: one smooth resolution where the theory allows the smooth state only (no kink, no contact, no zero tension)
    THEORY_ONE_RESOLUTION = "theory (smooth only) and one smooth resolution"
    #: one resolution resting on obstacles along runs of several nodes, every tension far above the nodal loads
    CONTACT_ONE_RESOLUTION = "contact runs of several nodes, tension far from zero (one resolution)"
    #: one resolution pressing two strands together where the theory allows the self-contact state only
    THEORY_SELF_CONTACT_ONE_RESOLUTION = "theory (self-contact only) and one resolution in self-contact"
    WEAK = "weak"


@dataclass(frozen=True)
class KinkTrack:
    """A kink followed from N/2 to N: tensions and angles at both, the fall and persistence ratios."""

    s: float
    tension: tuple[float, float]
    angle: tuple[float, float]
    fall: float
    persist: float
    physical: bool


@dataclass(frozen=True)
class Verdict:
    """What is true of the string (see the module docstring)."""

    regime: Regime
    confidence: Confidence
    levels: tuple[LevelEvidence, ...]
    theory: TheoryStatement | None
    agrees_with_theory: bool | None
    artefact: str = ""
    kinks: tuple[KinkTrack, ...] = ()
    min_tension: float | None = None
    min_tension_extrapolated: float | None = None
    certificate: str = ""
    starts_tried: tuple[str, ...] = ()
    note: str = ""
    cost: float = 0.0
    #: the discrete states compared (finer first)
    results: tuple = field(default=(), repr=False, compare=False)
    #: a usable state at the result's own N found from a non-smooth candidate start (None: the result)
    state: Equilibrium | None = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict:
        return {"regime": self.regime.value, "confidence": self.confidence.value, "artefact": self.artefact,
                "levels": [vars(lv) | {"min_tension_nodal": lv.min_tension_nodal} for lv in self.levels],
                "theory": None if self.theory is None else self.theory.as_dict(),
                "agrees_with_theory": self.agrees_with_theory, "kinks": [vars(k) for k in self.kinks],
                "min_tension": self.min_tension, "min_tension_extrapolated": self.min_tension_extrapolated,
                "certificate": self.certificate, "starts_tried": list(self.starts_tried), "note": self.note,
                "cost": self.cost}


# ---------------------------------------------------------------------------
def _inner_options(result: Equilibrium, options):
    from .options import SolveOptions
    from .pipeline.stacked import STACKED_START
    base = options if options is not None else SolveOptions()
    # the discrete back-end of the result (a continuum answer has no resolution: "auto" picks one; nor has a
    # stacked strand's NLP its own start at another N: auto builds it there, a plain NLP start heaps up, slowly)
    keep = result.method in ("socp", "nlp", "equations") and result.evidence.start != STACKED_START
    return base.replace(method=result.method if keep else "auto",
                        rtol=None, estimate_error=False, stability=False, descend=False, throw=False,
                        verify=False)


def _candidate_equilibrium(scene, cand) -> Equilibrium:
    """A start state (not an answer) in the form ``solve(warm_start=)`` takes."""
    return start_state(scene, cand.nodes, cand.tension, cand.name)


def _usable(result: Equilibrium) -> bool:
    if not result.success:
        return False
    lv = assess_level(result)
    return not lv.artefact


def _repair(result: Equilibrium, opts, tried: list) -> Equilibrium:
    """A state whose only contacts are between near neighbours (at most NEAR_CONTACT_LINKS links
    apart: a kink sharper than the discrete contact distance l allows, openings below 60 degrees),
    re-solved without self-contact; the answer replaces it only if it does not cross itself (then
    the contact forces were an artefact of the contact distance, not forces of the string)."""
    active = [c for c in result.contacts if c.force > 0.0]
    if not (result.success and result.scene.self_contact and active
            and all(abs(c.i - c.j) <= NEAR_CONTACT_LINKS for c in active)):
        return result
    tried.append(f"N={result.scene.segments}: self-contact off")
    free = solve_discrete(result.scene.replace(self_contact=False), opts, warm_start=result)
    if _usable(free) and free.residuals.self_intersections == 0:
        return replace(free, scene=result.scene, evidence=free.evidence.replace(
            start="self-contact off: a kink sharper than the contact distance, no crossing"))
    return result


def _with_candidates(result: Equilibrium, opts, tried: list) -> Equilibrium:
    """``result`` if it is a usable state, else the first candidate start that converges to one."""
    result = _repair(result, opts, tried)
    if _usable(result):
        return result
    # a claim of no equilibrium whose certificate found Newton from a candidate failing at once: a solve from it
    # would repeat that Newton and the claim's own cascade (eqopt.pipeline.certificate._exhausted)
    done = result.evidence.certified_starts if result.status is Status.NO_EQUILIBRIUM else ()
    for cand in candidate_starts(result.scene):
        tried.append(f"N={result.scene.segments}: {cand.name}")
        if cand.name in done:
            continue
        trial = solve_discrete(result.scene, opts, warm_start=_candidate_equilibrium(result.scene, cand))
        trial = _repair(trial, opts, tried)
        if _usable(trial):
            return replace(trial, evidence=trial.evidence.replace(start=trial.evidence.start or cand.name))
    return result


def _track_kinks(f: LevelEvidence, c: LevelEvidence, coarse_l: float) -> tuple[KinkTrack, ...]:
    out = []
    for s, t, a in f.kinks:
        near = [k for k in c.kinks if abs(k[0] - s) <= tol.VERDICT_KINK_MATCH_LINKS * coarse_l
                and np.sign(k[2]) == np.sign(a)]
        if not near:
            out.append(KinkTrack(s, (t, float("nan")), (a, float("nan")), float("nan"), 0.0, False))
            continue
        sc, tc, ac = min(near, key=lambda k: abs(k[0] - s))
        if tc <= tol.VERDICT_ZERO_TENSION_NODAL * c.nodal_load:
            # the coarse kink sits inside a zero-tension link (odd N): a kink if the fine one carries
            # at most a nodal-load-sized tension
            fall = 0.0 if t <= tol.KINK_TENSION_NODAL * f.nodal_load else float("inf")
        else:
            fall = t / tc
        persist = abs(a) / abs(ac) if ac != 0 else 0.0
        out.append(KinkTrack(s, (t, tc), (a, ac), float(fall), float(persist),
                             bool(fall <= tol.VERDICT_KINK_FALL_MAX and persist >= tol.VERDICT_KINK_ANGLE_PERSIST)))
    return tuple(out)


def _matches_continuum(results) -> tuple[bool, float | None]:
    """Every level within VERDICT_SMOOTH_MATCH_LINKS links of the continuum smooth solution (one
    solve, evaluated at each level's node arc lengths), and its minimum tension (None: no solution)."""
    from .theory import smooth_solution
    scene = results[0].scene
    if scene.all_obstacles:
        return False, None
    sol = smooth_solution(scene)
    if not sol.ok or sol.evaluate is None:
        return False, None
    for r in results:
        x, y, _, _ = sol.evaluate(np.linspace(0.0, scene.length, r.scene.segments + 1))
        d = float(np.max(np.hypot(np.asarray(x) - r.nodes[:, 0], np.asarray(y) - r.nodes[:, 1])))
        if d > tol.VERDICT_SMOOTH_MATCH_LINKS * r.scene.link_length:
            return False, float(sol.min_tension)
    return True, float(sol.min_tension)


def _no_equilibrium(f: LevelEvidence, c: LevelEvidence) -> tuple[bool, str]:
    rf, rc = f.residual, c.residual
    if rf is None or rc is None:
        return False, "a no-equilibrium level has no residual evidence"
    strong = min(rf, rc) >= tol.VERDICT_NO_EQ_RESIDUAL_MIN and rf >= tol.VERDICT_NO_EQ_PERSIST * rc
    text = (f"best force residual with T >= 0: {rf:.3g} nodal loads at N = {f.segments}, {rc:.3g} at "
            f"N = {c.segments}")
    if not strong:
        text += (f" (below {tol.VERDICT_NO_EQ_RESIDUAL_MIN:g} or falling faster than "
                 f"{tol.VERDICT_NO_EQ_PERSIST:g}x per halving: may vanish under refinement)")
    return strong, text


def physical_kink_nodes(state: Equilibrium, verdict: Verdict) -> np.ndarray:
    """The nodes of ``state`` at the string's kinks: none for a smooth string, the kinks that persist under
    refinement (:class:`KinkTrack`, physical) for a kinked one, the N-link kinks otherwise - except those at
    or beside a node resting on an obstacle: the obstacles are smooth curves, on which the string touches
    down tangentially (a touchdown's discrete kink carries the lumped contact force and vanishes under
    refinement: 0.2 l at N = 50, gone at N = 800 on the built-in mooring line)."""
    if verdict.regime is Regime.SMOOTH:
        return np.zeros(0, dtype=int)
    if verdict.regime is Regime.KINKED and any(k.physical for k in verdict.kinks):
        l = state.scene.link_length
        nodes = {int(round(k.s / l)) for k in verdict.kinks if k.physical}
        return np.array(sorted(n for n in nodes if 0 < n < state.scene.segments), dtype=int)
    # the contact block's node array, not its per-contact objects (48 285 of them built for this at N = 1e5)
    on = obstacle_contact_arrays(state.obstacle_contacts)[0]
    kinks = np.asarray(state.kinks, dtype=int).reshape(-1)
    resting = np.concatenate([on - 1, on, on + 1])
    return kinks[~np.isin(kinks, resting)].astype(int)


def _on_the_same_branch(result: Equilibrium, segments: int, opts) -> Equilibrium:
    """The scene of ``result`` at another resolution, started from ``result`` resampled there (where two
    branches coexist - the tent between its folds - a cold start at N/2 may land on the other one, and the
    comparison then says the regime changes with N); a cold solve where that start fails or there is none."""
    scene = result.scene.replace(segments=segments)
    if result.success and not _strand_there(result, scene) and not _zero_tension_there(result, scene):
        from .accuracy import resampled
        # only follow the resampled state's branch (restart=False: no pressure ramp, no cold retry inside)
        # with an iteration cap: a start that is on the branch converges in tens of iterations, one that is not
        # can run IPOPT to its limit at every contact round (minutes at N = 400: the anchor heap on a slope)
        warm = solve_discrete(scene, opts.replace(restart=False, max_iter=min(opts.max_iter, tol.VERDICT_WARM_MAX_ITER)),
                              warm_start=_with_contact_pairs(resampled(result, segments)))
        if warm.success:
            return warm
    return solve_discrete(scene, opts)


def _strand_there(result: Equilibrium, scene) -> bool:
    """Whether ``result`` was solved from the continuum double strand (:mod:`eqopt.solvers.strand_start`) and
    that start exists for ``scene`` (the other N) too: the cold solve there starts from the same construction,
    the same branch, in one solve, where the resampled strand's nodes no longer face the other strand's
    (measured: N = 100 -> 50 at h/g = 0.8 and 1.3, 60 iterations to the cap, then the cold solve anyway)."""
    from .solvers.base import DiscreteProblem
    from .solvers.strand_start import STRAND_START, double_strand_start
    history = result.evidence.contact_history   # every round the strand's (none fell back to the ramp)
    return bool(history) and all(e.get("stage") == STRAND_START and not e.get("fallback") for e in history) \
        and double_strand_start(DiscreteProblem.from_scene(scene)) is not None


def _zero_tension_there(result: Equilibrium, scene) -> bool:
    """Whether ``result`` is a degenerate N-link state (the H = 0 strands + V) and :mod:`eqopt.solvers.zero_tension`
    builds such states for ``scene`` (the other N): the cold solve there starts from them, in one Newton solve,
    where the resampled state stagnates (measured on g - p at p/g = 1.2 - 1.382, N = 20 ... 1000, every degenerate
    result of the tests and studies/bench_critical.py: 25-31 Newton steps, 40-120 ms, then the cold solve anyway)."""
    if result.regime is not Regime.DEGENERATE:
        return False
    from .solvers.base import DiscreteProblem
    from .solvers.zero_tension import zero_tension_states
    return bool(zero_tension_states(DiscreteProblem.from_scene(scene), limit=1))


def _with_contact_pairs(start: Equilibrium) -> Equilibrium:
    """A resampled start of a state in self-contact with its pairs: the node pairs closer than the contact distance
    of its own N, with the self-contact loop's margin (the strands, a contact distance of the other N apart, lie
    closer than that of a coarser N), so that its first solve constrains the contact region instead of finding it
    round by round, each round a new pair set (measured on g - h at N = 400: five rounds at N = 200 for the
    verdict, half its cost); the result's contacts themselves are dropped (their node numbers are the other N's)."""
    if not (start.contacts and start.scene.self_contact):
        return start
    from .solvers.pair_rules import near_pairs, pairs_array
    from .warm import WarmState
    pairs = pairs_array(near_pairs(start.nodes, start.scene.link_length))
    return replace(start, contacts=(), warm=WarmState(contact_pairs=pairs))


def one_resolution(result: Equilibrium) -> bool:
    """Whether :func:`verify` decides ``result``'s verdict at its own resolution alone, whatever second level it is
    given (smooth far from zero tension or where the theory allows only that, two strands in self-contact where
    the theory allows only that): a sweep then solves no coarse level for it."""
    theory = theory_statement(result.scene)
    return clearly_smooth(result, theory) is not None or \
        clearly_self_contact(result, theory, NEAR_CONTACT_LINKS) is not None


def comparison_segments(N: int) -> int:
    """The second resolution: N/2, made even when N is (a kink at the middle node of a symmetric scene then
    has a node at both levels; at odd N/2 it falls inside a link and its tension no longer falls like 1/N:
    the wedge at h/g = x0/L, N = 50 against 25, was judged smooth), or 2N where N/2 is too coarse."""
    half = N // 2 + (N % 2 == 0 and (N // 2) % 2 == 1)
    return half if half >= MIN_SEGMENTS else 2 * N


def verify(result: Equilibrium, *, options=None, coarse: Equilibrium | None = None,
           candidates: bool = True) -> Verdict:
    """The verdict about the string for a discrete ``result`` (see the module docstring).

    ``options``: the :class:`~eqopt.options.SolveOptions` of the comparison solves (the result's
    method is kept); ``coarse``: an already solved second resolution of the same scene (fewer
    segments); ``candidates``: try the non-smooth starts of :mod:`eqopt.families` where a level has
    no usable state.
    """
    t0 = time.perf_counter()
    scene, N = result.scene, result.scene.segments
    theory = theory_statement(scene)
    clear = clearly_smooth(result, theory)
    if clear is not None:
        far = clear.min_tension_nodal >= tol.VERDICT_CLEAR_TENSION_NODAL
        why = (f"(>= {tol.VERDICT_CLEAR_TENSION_NODAL:g}): no kink can form there under refinement" if far else
               f"and the theory allows only the smooth state ({theory.reason})")
        return Verdict(regime=Regime.SMOOTH, confidence=Confidence.TENSION if far else
                       Confidence.THEORY_ONE_RESOLUTION, levels=(clear,), theory=theory,
                       agrees_with_theory=None if theory is None else True, min_tension=clear.min_tension,
                       note=(f"smallest tension {clear.min_tension:.3g} = {clear.min_tension_nodal:.3g} nodal "
                             f"loads at N = {N} {why}"), cost=time.perf_counter() - t0, results=(result,))
    grounded = clearly_grounded(result, theory) if coarse is None else None
    if grounded is not None:
        return Verdict(regime=Regime.GROUND_CONTACT, confidence=Confidence.CONTACT_ONE_RESOLUTION,
                       levels=(grounded,), theory=theory, agrees_with_theory=None if theory is None else True,
                       min_tension=grounded.min_tension,
                       note=(f"smallest tension {grounded.min_tension:.3g} = {grounded.min_tension_nodal:.3g} "
                             f"nodal loads at N = {N} (>= {tol.VERDICT_CLEAR_TENSION_NODAL:g}), contact runs of "
                             f">= {tol.VERDICT_CLEAR_CONTACT_NODES} nodes, kinks only at touchdowns: resting on "
                             "the obstacles under refinement"), cost=time.perf_counter() - t0, results=(result,))
    strands = clearly_self_contact(result, theory, NEAR_CONTACT_LINKS)
    if strands is not None:
        return Verdict(regime=Regime.SELF_CONTACT, confidence=Confidence.THEORY_SELF_CONTACT_ONE_RESOLUTION,
                       levels=(strands,), theory=theory, agrees_with_theory=True,
                       note=(f"two strands in self-contact at N = {N} where the theory allows only that state "
                             f"({theory.reason})"), cost=time.perf_counter() - t0, results=(result,))
    opts = _inner_options(result, options)
    constructed = theory is not None and theory.decides and theory.allowed[0] in CONSTRUCTED
    tried: list[str] = []
    fine = None
    if coarse is None and candidates and constructed and result.status is Status.NO_EQUILIBRIUM:
        fine = _with_candidates(result, opts, tried)
        if fine.status is Status.NO_EQUILIBRIUM:
            return _by_theory(fine, theory, tried, t0)
    if coarse is None and constructed and theory.allowed == (Regime.DEGENERATE,) and _lumped_bend(result):
        return _by_theory(result, theory, tried, t0)
    if coarse is None:
        other = comparison_segments(N)
        coarse = _on_the_same_branch(result, other, opts)
    if fine is None:
        fine = _with_candidates(result, opts, tried) if candidates else result
    coarse = _with_candidates(coarse, opts, tried) if candidates else coarse
    pair = [fine, coarse]
    levels = [assess_level(fine), assess_level(coarse)]
    artefact = assess_level(result).artefact
    def bad(r, lv):
        return bool(lv.artefact) or not (r.success or r.status is Status.NO_EQUILIBRIUM)

    if (bad(fine, levels[0]) and not constructed) or (fine.success and not _usable(coarse)):
        # no usable state at one level (an artefact, a failure, or no equilibrium at N/2 only):
        # a third resolution 2N decides (not needed where the theory constructs the state and N fails)
        # 2N, or 4N where the comparison level already is 2N (N < 2 MIN_SEGMENTS): three distinct resolutions
        extra = _on_the_same_branch(result, 2 * N if coarse.scene.segments != 2 * N else 4 * N, opts)
        extra = _with_candidates(extra, opts, tried) if candidates else extra
        if bad(fine, levels[0]):
            pair, levels = [extra, coarse], [assess_level(extra), levels[1], levels[0]]
        else:
            pair, levels = [extra, fine], [assess_level(extra), levels[0], levels[1]]
    if pair[0].scene.segments < pair[1].scene.segments:  # N < 2 MIN_SEGMENTS: the comparison level is 2N
        pair, levels = pair[::-1], [levels[1], levels[0]] + levels[2:]
    regime, confidence, note, certificate = _decide(pair, levels[:2], theory)
    tracks: tuple[KinkTrack, ...] = ()
    tmin = textr = None
    f, c = levels[0], levels[1]
    if regime in (Regime.SMOOTH, Regime.KINKED):
        coarse_l = pair[1].scene.link_length
        tracks = _track_kinks(f, c, coarse_l)
        regime = Regime.KINKED if any(k.physical for k in tracks) else Regime.SMOOTH
        tmin = f.min_tension
        if regime is Regime.SMOOTH:
            ratio = f.segments / c.segments
            textr = f.min_tension + (f.min_tension - c.min_tension) / (ratio ** 2 - 1.0)
        if theory is not None and theory.allowed == (Regime.SMOOTH,) and regime is Regime.KINKED:
            match, tcont = _matches_continuum(pair)
            if match:
                regime, confidence, textr = Regime.SMOOTH, Confidence.THEORY, tcont
                note = (f"near-kink below the resolution: the continuum minimum tension {tcont:.3g} is "
                        f"{tcont / f.nodal_load:.2g} nodal loads at N = {f.segments}; both resolutions lie "
                        f"within {tol.VERDICT_SMOOTH_MATCH_LINKS:g} links of the smooth solution")
        elif theory is not None and theory.decides and theory.allowed == (Regime.DEGENERATE,):
            # g - p inside Corollary 1's range: no smooth state exists (a theorem); the discrete states are the
            # lumped strands + V (tension ~1e-3 nodal loads on the legs) of the string's degenerate family
            note = (f"the string's state is degenerate ({theory.reason}); the discrete model gives "
                    + ", ".join(f"N = {lv.segments}: {lv.regime}" for lv in (f, c))
                    + f" (judged {regime.value} from the resolutions): the lumped form of that family")
            regime, confidence, tracks, textr = Regime.DEGENERATE, Confidence.THEORY, (), None
        elif regime is Regime.SMOOTH and f.min_tension_nodal < tol.KINK_TENSION_NODAL:
            note = (f"smooth near-kink: minimum tension {f.min_tension:.3g} ({f.min_tension_nodal:.2g} nodal "
                    f"loads) at N = {f.segments}, {c.min_tension:.3g} at N = {c.segments}; continuum estimate "
                    f"{textr:.3g}")
    if regime in (Regime.NONE, Regime.UNKNOWN) and theory is not None and theory.decides \
            and theory.allowed[0] in CONSTRUCTED:
        # the theory's state is an explicit exact equilibrium of the string (module docstring of
        # eqopt.families); the discrete model at these N has none or fails: a lumping effect
        want = theory.allowed[0]
        note = (f"the string's state is {want.value} ({theory.reason}); the discrete model gives "
                + ", ".join(f"N = {lv.segments}: {lv.status}" for lv in levels)
                + (f" ({note})" if note else "") + ": a lumping effect, not a property of the string")
        regime, confidence, certificate = want, Confidence.THEORY, ""
    agrees = None if theory is None else regime in theory.allowed
    if agrees is not None and confidence is not Confidence.THEORY:
        if agrees and confidence is Confidence.RESOLUTIONS:
            confidence = Confidence.THEORY_AND_RESOLUTIONS
        elif not agrees:
            confidence = Confidence.WEAK
            note = (note + "; " if note else "") + f"the theory allows only {[r.value for r in theory.allowed]}"
    if regime is Regime.NONE:
        certificate += ("; starts tried: cold" + (", " + ", ".join(tried) if tried else "")
                        + ("; the theory agrees (" + theory.reason + ")" if agrees else "")
                        + "; local evidence at each resolution, not a proof")
    return Verdict(regime=regime, confidence=confidence, levels=tuple(levels), theory=theory,
                   agrees_with_theory=agrees, artefact=artefact, kinks=tracks, min_tension=tmin,
                   min_tension_extrapolated=None if textr is None else float(textr), certificate=certificate,
                   starts_tried=tuple(tried), note=note, cost=time.perf_counter() - t0, results=tuple(pair),
                   state=fine if fine is not result and _usable(fine) else None)


def _by_theory(fine: Equilibrium, theory: TheoryStatement, tried: list, t0: float) -> Verdict:
    """The theory's constructed regime (CONSTRUCTED) as the verdict on one resolution, where no second one can change
    the regime, its confidence or the kinks: a claim of no equilibrium at N the theory's candidates did not turn
    into a state (:func:`_decide` gives NONE or UNKNOWN whatever N/2 gives; the N/2 level was a third of the verdict
    on g - p at p/g = 1.13), or a smooth or kinked state at N (:func:`_lumped_bend`) where the theory decides the
    degenerate family only (:func:`_decide` gives SMOOTH or UNKNOWN, both that family by the theory, the kinks
    ``fine``'s own; the N/2 level, its warm start stagnating, was 2.4x a smooth point's time at p/g = 1.073, N = 400)."""
    want = theory.allowed[0]
    level = assess_level(fine)
    claim = fine.status is Status.NO_EQUILIBRIUM
    note = (f"the string's state is {want.value} ({theory.reason}); the discrete model gives N = {level.segments}: "
            + (f"{level.status}: a lumping effect, not a property of the string (no second resolution: where the "
               "theory constructs the state, a claim of no equilibrium at N decides the verdict whatever N/2 gives)"
               if claim else f"{level.regime}: the lumped form of that family (no second resolution: where the "
               "theory decides the degenerate family, a smooth or kinked state at N decides it whatever N/2 gives)"))
    return Verdict(regime=want, confidence=Confidence.THEORY, levels=(level,), theory=theory,
                   agrees_with_theory=True, artefact=level.artefact, starts_tried=tuple(tried), note=note,
                   cost=time.perf_counter() - t0, results=(fine,), state=None)


def _lumped_bend(result: Equilibrium) -> bool:
    """A usable state, smooth or kinked at N, no contact force (nothing to :func:`_repair`): the comparison's fine level."""
    return result.discrete_regime in (Regime.SMOOTH, Regime.KINKED) and not any(c.force > 0 for c in result.contacts) \
        and _usable(result)


def _decide(pair, levels, theory) -> tuple[Regime, Confidence, str, str]:
    """Regime from two levels before the kink tracking: (regime, confidence, note, certificate)."""
    f, c = levels
    statuses = (f.status, c.status)
    if statuses == (Status.NO_EQUILIBRIUM.value,) * 2:
        strong, text = _no_equilibrium(f, c)
        if strong:
            return Regime.NONE, Confidence.RESOLUTIONS, "", text
        return Regime.UNKNOWN, Confidence.WEAK, "no equilibrium found, but " + text, ""
    if not all(s == Status.SOLVED.value for s in statuses):
        return Regime.UNKNOWN, Confidence.WEAK, (f"the resolutions disagree or fail: N = {f.segments}: "
                                                 f"{f.status}/{f.regime}, N = {c.segments}: {c.status}/{c.regime}"), ""
    if f.artefact or c.artefact:
        which = f if f.artefact else c
        return Regime.UNKNOWN, Confidence.WEAK, f"N = {which.segments}: {which.artefact}", ""
    rf, rc = Regime(f.regime), Regime(c.regime)
    bend = {Regime.SMOOTH, Regime.KINKED}
    if rf in bend and rc in bend:
        return Regime.SMOOTH, Confidence.RESOLUTIONS, "", ""
    if rf is rc:
        if rf is Regime.DEGENERATE:
            note = f"zero-tension links: {f.zero_tension_links} at N = {f.segments}, {c.zero_tension_links} at N = {c.segments}"
            return rf, Confidence.RESOLUTIONS, note, ""
        return rf, Confidence.RESOLUTIONS, "", ""
    return Regime.UNKNOWN, Confidence.WEAK, (f"the regime changes with N: {rf.value} at N = {f.segments}, "
                                             f"{rc.value} at N = {c.segments}"), ""
