"""Before a claim of non-existence stands: the starts a back-end's certificate does not try.

A back-end's NO_EQUILIBRIUM is local evidence: every start it tried ended with a force residual that does not
vanish.  Two kinds of start it does not build can still reach an equilibrium (measured: gravity against wind at
w/g = 4.308, L/x0 = 2, N = 200 claimed no equilibrium; a warm start from w/g = 4.108 solves it to 2.5e-13):

* the continuum's smooth equilibrium, where a short homotopy finds one with T > 0 (:func:`smooth_start`;
  measured: g - 2.3754 p, L = 2.19, supports (1, -0.447), N = 200 claimed no equilibrium while N = 50 and 100
  solve it and the continuum's minimum tension is 0.043), sampled at the nodes;
* the non-smooth states the continuum theory constructs for the scene (:func:`eqopt.families.candidate_starts`:
  strands and zero-tension legs, kinked Vs), each handed to the core as a warm start;
* where the theory constructs no such state: equilibria at nearby load ratios - the shape-dependent load terms
  scaled by :data:`NEARBY_RAMPS` (a ramp of the live part, the dead part kept) - each continued to the scene by
  a warm start (inside a critical range each nearby solve may be a claim of its own, up to ~1 s: where the
  theory knows the non-smooth state, its candidates are the informed starts and the ramps are skipped).

:func:`confirm_no_equilibrium` tries them in that order and returns the first SOLVED state (its
``evidence.start`` says which start found it), or the claim with the starts tried appended to its message and,
in ``evidence.certified_starts``, the candidates a restart=True solve from them would only repeat (the verdict
skips them).
"""

from __future__ import annotations

from dataclasses import replace

from ..families import candidate_starts
from ..options import SolveOptions
from ..result import Equilibrium, Residuals, SolverStats, Status
from ..scene import Scene

__all__ = ["confirm_no_equilibrium", "start_state", "smooth_start", "NEARBY_RAMPS", "SMOOTH_START",
           "SMOOTH_START_STEPS"]

#: the live load terms scaled by these factors give the nearby scenes whose equilibria are continued to the
#: scene (closest first; 0.95 of w/g = 4.308 is 4.09, the start that solved the measured case)
NEARBY_RAMPS = (0.97, 0.9, 0.75)
#: collocation homotopy steps of the continuum's smooth start at most (the measured case needs 1, 20 ms; inside
#: a critical range the unlimited homotopies took 45-64 s CPU to fail)
SMOOTH_START_STEPS = 4
#: the name of the continuum smooth start (``evidence.start`` of a claim it refutes)
SMOOTH_START = "the continuum's smooth equilibrium sampled at the nodes"


def smooth_start(scene: Scene) -> Equilibrium | None:
    """The continuum's smooth tension-positive equilibrium of ``scene`` at the N-link nodes (link tensions at the
    link midpoints), from the closed form or a short collocation homotopy (:data:`SMOOTH_START_STEPS`; no
    obstacles); None without one."""
    if scene.all_obstacles:
        return None
    import numpy as np
    from ..theory.smooth import smooth_solution
    sol = smooth_solution(scene, max_steps=SMOOTH_START_STEPS)
    if not sol.ok or sol.evaluate is None or not sol.min_tension > 0:
        return None
    l = scene.length / scene.segments
    x, y, _a, _t = sol.evaluate(l * np.arange(scene.segments + 1))
    T = np.asarray(sol.evaluate(l * (np.arange(scene.segments) + 0.5))[3], dtype=float)
    nodes = np.column_stack([x, y]).astype(float)
    nodes[0], nodes[-1] = (0.0, 0.0), (scene.x0, scene.y0)      # the supports exactly
    return start_state(scene, nodes, T, SMOOTH_START)


def start_state(scene: Scene, nodes, tension, name: str) -> Equilibrium:
    """A start state (not an answer) in the form a ``warm_start`` takes."""
    ok = Residuals(0.0, 0.0, 0.0, 0.0, 0.0, 0, True)
    return Equilibrium(scene=scene, nodes=nodes, tension=tension, status=Status.SOLVED, method="candidate",
                       method_reason=name, stats=SolverStats("candidate", "", 0, 0.0), residuals=ok)


def confirm_no_equilibrium(scene: Scene, options: SolveOptions, claim: Equilibrium, solve) -> Equilibrium:
    """``claim`` (a NO_EQUILIBRIUM result of ``scene``) checked against the starts above; ``solve(scene,
    options, warm_start)`` is the core without this check."""
    tried = []
    elapsed = claim.stats.solve_time

    def found(res: Equilibrium, how: str) -> Equilibrium:
        return replace(res, evidence=res.evidence.replace(start=how), stats=replace(
            res.stats, solve_time=res.stats.solve_time + elapsed),
            method_reason=f"{res.method_reason}; the back-end's claim of no equilibrium was refuted by {how}")

    certified = []
    smooth = None if _no_smooth_state(scene) else smooth_start(scene)
    if smooth is not None:
        tried.append(SMOOTH_START)
        res = solve(scene, options.replace(restart=False), smooth)
        elapsed += res.stats.solve_time
        if res.success:
            return found(res, SMOOTH_START)
    # Newton failed from these inside the claim's own pairs-free cascade (eqopt.solvers.equations.newton_starts.
    # TheoryStarts): the solve below would repeat that Newton, on the same rows, and end after its first round
    done = claim.evidence.theory_starts_failed
    for cand in candidate_starts(scene):
        tried.append(cand.name)
        if cand.name in done:
            if _direct_only(claim):
                certified.append(cand.name)
            continue
        # Newton from the candidate only (restart=False): the back-end's own starts already failed
        res = solve(scene, options.replace(restart=False), start_state(scene, cand.nodes, cand.tension, cand.name))
        elapsed += res.stats.solve_time
        if res.success:
            # imported on use: the equations back-end's modules (~0.1 s) are not needed by a verdict without a claim
            from ..solvers.equations.newton_starts import theory_start_label
            return found(res, theory_start_label(cand.name))
        if _exhausted(claim, res):
            certified.append(cand.name)
    if not tried and scene.load.dead_part() != scene.load:   # no constructed state: the generic starts
        for f in NEARBY_RAMPS:
            near = solve(scene.replace(load=scene.load.ramped(f)), options, None)
            elapsed += near.stats.solve_time
            tried.append(f"the live load x {f:g}: {near.status.value}")
            if near.success:
                res = solve(scene, options, near)
                elapsed += res.stats.solve_time
                if res.success:
                    return found(res, f"continuation from the live load x {f:g}")
    if not tried:
        return claim
    return replace(claim, message=f"{claim.message}; also tried before the claim: " + "; ".join(tried),
                   stats=replace(claim.stats, solve_time=elapsed),
                   evidence=claim.evidence.replace(certified_starts=claim.evidence.certified_starts + tuple(certified)))


def _no_smooth_state(scene: Scene) -> bool:
    """The theory allows only a degenerate family (g - p inside Corollary 1's range: no smooth state exists), so the
    smooth start's homotopy can only fail (measured 0.26 s at p/g = 1.13, N = 100, half the claim's cost)."""
    from ..families import theory_statement
    from ..result import Regime
    theory = theory_statement(scene)
    return theory is not None and theory.allowed == (Regime.DEGENERATE,)


def _exhausted(claim: Equilibrium, trial: Equilibrium) -> bool:
    """Whether a restart=True solve warm-started from the candidate of ``trial`` must end as ``claim`` did: Newton
    from the candidate failed in its first self-contact round (no pair yet), and the claim's solve had only direct
    rounds (no pressure continuation, whose warm-start variant takes other rounds).  Such a solve runs that same
    Newton, then the claim's own cold cascade on the same rows: the same failure, and this same certificate."""
    first = trial.evidence.contact_history
    return len(first) == 1 and first[0].get("pairs") == 0 and "status" in first[0] and _direct_only(claim)


def _direct_only(claim: Equilibrium) -> bool:
    """The claim's solve had direct contact rounds only (no pressure continuation)."""
    return bool(claim.evidence.contact_history) and all(e.get("stage") == "direct"
                                                        for e in claim.evidence.contact_history)

