"""The found states of a discovery as :class:`~.result.FoundState` records, each with the string's verdict.

A found state is already solved and checked (status SOLVED, reduced-Hessian stability): :func:`verified` attaches
the verdict stage of ``eqopt.solve`` to it without a re-solve at N.  The verdict's second resolution
(:func:`coarse_level`) is solved only where the verdict needs one: :func:`eqopt.verdict.one_resolution` says
when it decides at the state's own resolution (a smooth state far from zero tension, two strands in self-contact
where the theory allows only that), and :func:`eqopt.verdict.verify` then returns before it looks at a given
coarse level, so skipping it changes no verdict (measured, tent h/g = 1.2, N = 100: all 32 states, 1.3 s of
a 4 s search had gone to their unused coarse levels).
"""

from __future__ import annotations

import numpy as np

from ..options import SolveOptions
from ..result import Equilibrium
from ..scene import Scene
from ..solve import solve
from .distance import state_distance
from .result import FoundState, Stable, Symmetry, stability_claim
from .starts import pairs_start, probe_newton

__all__ = ["report_states", "verified", "coarse_level", "COARSE_DISTANCE"]

#: a found state's coarse level (the verdict's second resolution, :func:`coarse_level`) counts as the same
#: branch within this distance (x0) of the state resampled there: resampling a contact state at N/2 puts
#: strands l/2 inside the coarse contact distance and Newton moves them apart by about that (measured: up to
#: 0.015 x0 at N = 100 -> 50 on the tent's double strand); another branch lies a contact shift or more away
COARSE_DISTANCE = 5e-2


def coarse_level(res: Equilibrium, options: SolveOptions) -> Equilibrium | None:
    """The verdict's second resolution of a found state, on the state's own branch: ``res`` resampled at
    :func:`~eqopt.verdict.comparison_segments`, Newton on the active set the resampled shape holds
    (:func:`~.starts.probe_newton`), then the equations back-end from its root (the independent check).  None
    when that fails or lands farther than :data:`COARSE_DISTANCE` from the resampled shape: the verdict then
    solves the level itself.  Measured (tent h/g = 1.2, N = 100): 0.02 - 0.03 s a state against 0.1 - 2.5 s
    for the verdict's own IPOPT solve at N/2, which landed up to 0.63 x0 away (on another branch) for 3 of 5."""
    from ..accuracy import resampled
    from ..pipeline.core import solve_discrete
    from ..verdict import comparison_segments
    M = comparison_segments(res.scene.segments)
    coarse_scene = res.scene.replace(segments=M)
    start = resampled(res, M)
    got = probe_newton(coarse_scene, start.nodes, start.tension)
    if got is None:
        return None
    d, pairs = got
    out = solve_discrete(coarse_scene, options.replace(method="equations", stability=False, restart=False),
                         warm_start=pairs_start(coarse_scene, d.nodes, d.tension, "coarse level", pairs))
    if not out.success or state_distance(coarse_scene, out.nodes, start.nodes) > COARSE_DISTANCE:
        return None
    return out


def verified(res: Equilibrium, options: SolveOptions, tol: float) -> Equilibrium:
    """``res`` with the string's verdict attached (the verdict stage of ``eqopt.solve``), its second resolution
    from :func:`coarse_level` where that finds one and the verdict is decided by it (a found state is already
    solved and checked: no re-solve at N).  No second resolution where the verdict decides at the state's own
    (:func:`eqopt.verdict.one_resolution`: :func:`eqopt.verdict.verify` then returns before it reads a given
    coarse level, so the verdict is the one it gives with the level)."""
    from ..pipeline.stages import verdict_stage
    from ..result import Regime
    from ..verdict import one_resolution
    opts = options.replace(verify=True)
    coarse = None if one_resolution(res) else coarse_level(res, options)
    out = verdict_stage(res, opts, coarse=coarse)
    if out.regime is Regime.UNKNOWN:
        # undecided (measured: tent h/g = 1.2, N = 50 against 26, 3 of 8 states): eqopt.solve's own route - a
        # re-solve at N (its back-end's answer) and the verdict's IPOPT level - decides, kept if on the state
        again = solve(res.scene, options=opts, warm_start=res)
        if again.success and state_distance(res.scene, again.nodes, res.nodes) <= tol:
            out = again
    return out


def report_states(scene: Scene, found, options: SolveOptions, tol: float, symmetric: bool,
                  verify: bool) -> tuple[FoundState, ...]:
    """The found states ((result, source, how) each) as FoundState records (verdicts attached with ``verify``),
    stable first, by energy; ``tol`` the duplicate distance, ``symmetric`` whether the scene is mirror-symmetric."""
    from .distance import mirror_nodes
    rows = []
    for res, src, how in found:
        if verify:
            res = verified(res, options, tol)
        ev = res.stability.eigenvalues if res.stability is not None else np.zeros(0)
        smallest = float(np.min(np.real(ev))) if np.size(ev) else float("nan")
        if symmetric:
            md = state_distance(scene, res.nodes, mirror_nodes(scene, res.nodes))
            sym = Symmetry.SYMMETRIC if md <= tol else Symmetry.ASYMMETRIC
        else:
            md, sym = float("nan"), Symmetry.NOT_APPLICABLE
        rows.append((res, src, how, stability_claim(res), smallest, sym, md))
    order = {Stable.STABLE: 0, Stable.NEUTRAL: 1, Stable.UNKNOWN: 2, Stable.UNSTABLE: 3}
    rows.sort(key=lambda r: (order[r[3].stable], r[0].energy if r[0].energy is not None else 0.0))
    out = []
    for k, (res, src, how, claim, smallest, sym, md) in enumerate(rows):
        out.append(FoundState(index=k, result=res, source=src, how=how, stable=claim.stable, claim=claim,
                              smallest_eigenvalue=smallest, energy=res.energy, symmetry=sym, mirror_distance=md,
                              contacts=tuple((c.i, c.j) for c in res.contacts),
                              obstacle_nodes=tuple(sorted({c.node for c in res.obstacle_contacts})),
                              kinks=tuple(int(k) for k in res.kinks)))
    return tuple(out)
