"""The solve pipeline, read top to bottom: :func:`run` composes the stages below around the core.

==============  ======================================================================  =====================
stage           what it adds                                                            calls
==============  ======================================================================  =====================
core            the discrete equilibrium of one back-end, checked (:mod:`.core`)         a back-end
accuracy        as many links as ``rtol`` asks for (:mod:`eqopt.accuracy`)               core, several N
stability       linear stability; ``descend``: leave a saddle along its unstable mode    core (descent)
error           a Richardson error estimate (``estimate_error``)                         core at N/2 (N/4)
verdict         the regime of the string, from a second resolution (``verify``)          core at N/2 or 2N
==============  ======================================================================  =====================

Every stage calls only downward (the core, never :func:`eqopt.solve`); each adds typed evidence to the
result (``stability``, ``evidence.descent``, ``error``, ``evidence.accuracy``, ``verdict``).
"""

from __future__ import annotations

from dataclasses import replace

from ..evidence import Descent
from ..options import SolveOptions
from ..result import Equilibrium, SolveError
from ..scene import Scene
from ..solvers.settings import DESCENT
from .core import solve_discrete

__all__ = ["run"]


def run(scene: Scene, options: SolveOptions, warm_start: Equilibrium | None = None) -> Equilibrium:
    """The pipeline for validated ``options`` (see the module docstring)."""
    inner = options.replace(verify=False, throw=False)
    if inner.rtol is not None:
        from ..accuracy import solve_to_accuracy
        result = solve_to_accuracy(scene, inner.rtol, inner, warm_start=warm_start)   # stability included
    else:
        result = solve_discrete(scene, inner, warm_start)
        result = stability_stage(result, inner)
        result = error_stage(result, inner)
    if options.verify:
        before = result
        result = verdict_stage(result, options)
        if result.nodes is not before.nodes:   # the verdict's own state: its stability, not the replaced one's
            result = stability_stage(replace(result, stability=None), inner.replace(descend=False))
    if options.throw and not result.success:
        raise SolveError(result)
    return result


def stability_stage(result: Equilibrium, options: SolveOptions) -> Equilibrium:
    """``options.stability``: the result's linear stability (:func:`eqopt.stability.default_stability` for
    the default None); with ``options.descend`` (None: wherever stability was assessed) an unstable
    conservative state is left along its unstable mode (:func:`_descend`)."""
    from ..stability import default_stability
    st = default_stability(result, options.stability)
    if st is None:
        return result
    result = replace(result, stability=st)
    if options.descend is not False and st.verdict == "unstable" and result.scene.load.is_conservative:
        result = _descend(result, options.replace(stability=False, descend=False, estimate_error=False))
    return result


def error_stage(result: Equilibrium, options: SolveOptions) -> Equilibrium:
    """``options.estimate_error``: a Richardson error estimate from coarser resolutions."""
    if not (options.estimate_error and result.success):
        return result
    from ..accuracy import estimate_error
    return replace(result, error=estimate_error(result, options=options))


def verdict_stage(result: Equilibrium, options: SolveOptions, keep_state: bool = False,
                  coarse: Equilibrium | None = None) -> Equilibrium:
    """``options.verify``: the verdict about the string.  Its repaired state replaces the result's if it has
    one (unless ``keep_state``: a sweep labels the state of the branch it follows; ``coarse``: its second
    resolution, continued along the sweep); ``regime`` and ``kinks``
    become the string's (the kinks that persist under refinement), the N-link label stays in
    ``discrete_regime`` / ``discrete_kinks``."""
    if result.method == "continuum":   # the continuum answer is already about the string (smooth, or not_smooth)
        return result
    from ..verdict import physical_kink_nodes, verify
    from ..result import Regime, Status
    if result.method == "geometry":    # no state fits the obstacles at all: nothing to judge at another N
        return replace(result, regime=Regime.NONE)
    if result.status not in (Status.SOLVED, Status.NO_EQUILIBRIUM):
        # a solver failure (iteration limit, numerical error, a rejected answer) is no claim about the string:
        # its regime is unknown; a verdict would re-solve at N/2 and 2N from scratch (minutes on hard scenes)
        return replace(result, regime=Regime.UNKNOWN)
    verdict = verify(result, options=options, coarse=coarse)
    state = result if keep_state else (verdict.state or result)
    if state is not result and not _honours(state, result.scene):
        # e.g. the V re-solved without self-contact (a kink sharper than the contact distance l allows): a
        # statement about the zero-thickness string, but not a state of the scene asked for; keep the result
        state = result
    return replace(state, verdict=verdict, regime=verdict.regime, kinks=physical_kink_nodes(state, verdict))


def _honours(state: Equilibrium, scene: Scene) -> bool:
    """Whether ``state`` passes the independent check as a state of ``scene`` (every constraint it asks for)."""
    from ..check import check_equilibrium
    return check_equilibrium(scene, state.nodes, state.tension, state.contacts, state.obstacle_contacts,
                             state.row_forces, [p.position for p in state.points]).ok


def _descend(result: Equilibrium, options: SolveOptions) -> Equilibrium:
    """Leave an unstable conservative state along its unstable mode (both senses) and re-minimise.

    Each step moves the nodes by at most DESCENT.step link lengths along the mode; a trial
    is accepted when it is SOLVED, not unstable, and lower in energy.  Bounded by
    DESCENT.max_steps descents (each may land on another saddle).
    """
    from ..stability import assess_stability, unstable_mode
    start = result
    for _ in range(DESCENT.max_steps):
        found = unstable_mode(result)
        if found is None:
            break
        eigenvalue, move = found
        best = None
        for sense in (1.0, -1.0):
            nodes = result.nodes.copy()
            nodes[1:-1] += sense * DESCENT.step * result.scene.link_length * move
            # a cold primal start from the perturbed nodes, keeping the contact pairs and multipliers
            warm = result.warm.replace(x=None, non_crossing=False)
            trial = solve_discrete(result.scene, options, warm_start=replace(result, nodes=nodes, warm=warm))
            if trial.success and trial.energy is not None and trial.energy < result.energy - \
                    DESCENT.energy_rtol * abs(result.energy) and \
                    (best is None or trial.energy < best.energy):
                best = trial
        if best is None:
            break
        result = replace(best, stability=assess_stability(best))
        if result.stability.verdict != "unstable":
            break
    descent = Descent(from_energy=start.energy, to_energy=result.energy,
                      from_smallest_eigenvalue=float(start.stability.eigenvalues[0]),
                      left_saddle=result is not start, verdict=result.stability.verdict)
    return replace(result, evidence=result.evidence.replace(descent=descent))
