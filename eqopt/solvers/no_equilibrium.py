"""The NO_EQUILIBRIUM answer of the equations back-end and the words for its certificate's strength."""

from __future__ import annotations

import time

import numpy as np

from .. import tolerances as tol
from ..cache import BoundedCache
from ..constraints import RowKind
from ..evidence import Evidence, NoEquilibrium
from ..result import Status
from .base import RawSolution, initial_guess
from .complementarity import LSQOutcome

__all__ = ["no_equilibrium_result", "certificate"]


def no_equilibrium_result(problem, cons, lsq: LSQOutcome, iters: int, t0: float, tried: list, report=None,
                          constructed: str | None = None) -> RawSolution:
    """The NO_EQUILIBRIUM answer (or the least squares' failure status) with its evidence (see
    :mod:`eqopt.solvers.equations`): ``lsq`` the best least-squares outcome, ``report`` the shooting
    search's, ``constructed`` what the zero-tension construction tried (None: not applicable)."""
    N = problem.N
    sf = _sign_free(problem, cons, report is not None)
    compressive = [int(j) for j in np.flatnonzero(sf.lam[:N] < 0)] if sf.converged else None
    evidence = Evidence(attempts=tuple(tried), no_equilibrium=NoEquilibrium(
        best_force_residual=float(lsq.force_residual),
        best_objective=float(lsq.objective),
        best_complementarity=float(lsq.complementarity),
        ipopt_status=lsq.native_status,
        sign_free_converged=bool(sf.converged),
        compressive_links=None if compressive is None else tuple(compressive),
        min_sign_free_tension=float(np.min(sf.lam[:N])) if sf.converged else None,
        sign_free_nodes=sf.nodes.copy() if sf.converged else None,
        sign_free_tension=sf.lam[:N].copy() if sf.converged else None,
        certificate=certificate(lsq, report, constructed),
        shooting=None if report is None else report.describe(),
        shooting_samples=None if report is None else report.samples,
        shooting_best_miss=None if report is None else report.best_miss,
        shooting_resolution=None if report is None else report.resolution,
        zero_tension=constructed))
    # after a shooting search, IPOPT's iteration cap (not its wall-time cap) ends a settled search
    settled = lsq.status in (Status.SOLVED, Status.INACCURATE) or (
        report is not None and lsq.native_status == "Maximum_Iterations_Exceeded")
    if settled and lsq.force_residual >= tol.NO_EQUILIBRIUM_FORCE_RTOL:
        status = Status.NO_EQUILIBRIUM
        msg = (f"no equilibrium with T >= 0 found: the smallest force residual reachable with T >= 0 is "
               f"{lsq.force_residual:.3g} nodal loads ({lsq.native_status})")
        if report is not None:
            msg += (f"; no taut tension-positive state in the shooting scan (best right-end miss "
                    f"{report.best_miss:.3g} link lengths)")
        if compressive:
            msg += f"; the sign-free equations need compression in {len(compressive)} of {N} links"
        aside = sum("... skipped:" in a for a in tried)
        if aside:
            msg += (f"; {aside} converged state(s) were set aside because they cross themselves or bring nodes "
                    "closer than the self-contact distance (evidence.attempts; verify=True re-solves sharp "
                    "kinks without self-contact)")
    else:
        status = lsq.status if lsq.status is not Status.SOLVED else Status.INACCURATE
        msg = f"equations back-end did not converge: {'; '.join(tried)}"
    return RawSolution(lsq.nodes, lsq.lam[:N].copy(), status, lsq.native_status, iters,
                       time.perf_counter() - t0, "equations", message=msg, evidence=evidence)



#: sign-free states of recent problems: a claim at N/2 is certified twice in a verdict (inside the coarse seed of
#: the solve at N, then as the verdict's second resolution, resumed at the same rows, eqopt.solvers.equations.
#: cascade._BEFORE_COARSE); the solve is deterministic in its inputs, so the second takes the first's state
_SIGN_FREE = BoundedCache(4, "no-equilibrium: sign-free states")


def _sign_free(problem, cons, after_scan: bool):
    """Where compression would be needed: all links taut, multipliers of either sign (None: not tried).
    With a shooting certificate (``after_scan``) the sign-free state is secondary evidence: one start, on
    the side the load at the boundary slope points to.  Not to be modified (it may be shared)."""
    from .newton_solves import active_set_solve, bulge_order
    key = (problem.scene, problem.N, float(problem.l), float(problem.length_unit), float(problem.tension_unit),
           cons.kind.tobytes(), cons.a.tobytes(), cons.b.tobytes(), after_scan)

    def solve():
        sf = None
        for bulge in bulge_order(problem)[:1 if after_scan else 2]:
            sf = active_set_solve(problem, cons, initial_guess(problem, bulge), None, cons.kind == RowKind.LINK,
                                  sign_free=True)
            if sf.converged:
                break
        return sf
    return _SIGN_FREE.get_or_build(key, solve)


def certificate(lsq: LSQOutcome, report, constructed: str | None = None) -> str:
    """The strength of a no-equilibrium claim, in words."""
    text = (f"local: least squares of the sign-constrained equations ({lsq.native_status}, {lsq.iterations} "
            "iterations) and Newton from every start")
    if report is not None:
        text += ("; global over the taut states with T > 0 that the shooting scan resolves (" + report.describe()
                 + "); not excluded: states whose tension stays near a nodal load over many links (the shooting "
                 "map is exponentially sensitive there) and states with zero-tension or slack links away from the "
                 "least squares' starts")
    if constructed is not None:
        text += "; zero-tension (H = 0) states: " + constructed
    return text + "; evidence of non-existence, not a proof"
