"""What eqopt shares about IPOPT (via CasADi): the return-status map and the common options.

Used by the NLP back-end (:mod:`eqopt.solvers.nlp`) and the IPOPT
complementarity fallback of the equations back-end
(:mod:`eqopt.solvers.equations`).  The return codes are IPOPT's
``ApplicationReturnStatus`` (``IpReturnCodes_inc.h``), reported by CasADi as
``solver.stats()["return_status"]``.
"""

from __future__ import annotations

from ..result import Status

__all__ = ["STATUS_MAP", "RESTORATION_STOP", "ipopt_status", "quiet_options"]

#: the native status of a warm run that stopped on entering the restoration phase (see STATUS_MAP)
RESTORATION_STOP = "Restoration_Entered_From_Warm_Start"

#: IPOPT return status -> (eqopt status, what it means here); the same shape as every back-end's map
#: (see :data:`eqopt.solvers.conic.STATUS_MAP`).  Anything not listed is a NUMERICAL_ERROR.
STATUS_MAP: dict[str, tuple[Status, str]] = {
    "Solve_Succeeded": (Status.SOLVED, "IPOPT converged to the requested tolerance"),
    "Solved_To_Acceptable_Level": (Status.INACCURATE, "IPOPT met only its acceptable (looser) tolerances"),
    "Feasible_Point_Found": (Status.INACCURATE, "IPOPT found a feasible point but not an optimum"),
    "Search_Direction_Becomes_Too_Small": (Status.INACCURATE, "IPOPT's steps fell below round-off before the "
                                                               "requested tolerance"),
    "Maximum_Iterations_Exceeded": (Status.ITERATION_LIMIT, "IPOPT reached max_iter"),
    "Maximum_CpuTime_Exceeded": (Status.ITERATION_LIMIT, "IPOPT reached its CPU-time limit"),
    "Maximum_WallTime_Exceeded": (Status.ITERATION_LIMIT, "IPOPT reached its wall-time limit"),
    # IPOPT code 5: an intermediate callback (or an interrupt) cut the iteration short.  The iterate is
    # unfinished, not numerically broken, so it is an effort limit like the three above.
    "User_Requested_Stop": (Status.ITERATION_LIMIT, "IPOPT was stopped by a callback or an interrupt"),
    # eqopt's own name (not an IPOPT code) for a warm run stopped on entering IPOPT's feasibility restoration
    # (``max_resto_iter`` 0: IPOPT reports Maximum_Iterations_Exceeded before its iteration limit; see
    # eqopt.solvers.settings.ContactSettings.stop_at_restoration): the warm start's branch is lost, an effort
    # limit like the iteration cap it replaces.
    RESTORATION_STOP: (Status.ITERATION_LIMIT, "IPOPT needed its feasibility restoration from the warm start "
                                               "(stopped there: the start's branch is lost)"),
    "Infeasible_Problem_Detected": (Status.INFEASIBLE, "IPOPT found the constraints locally infeasible"),
    "Restoration_Failed": (Status.NUMERICAL_ERROR, "IPOPT's feasibility restoration failed"),
    "Error_In_Step_Computation": (Status.NUMERICAL_ERROR, "IPOPT could not compute a step"),
    "Diverging_Iterates": (Status.NUMERICAL_ERROR, "IPOPT's iterates diverged"),
    # IPOPT code -10: more equality constraints than free variables, detected before iterating.  eqopt's
    # NLPs have inequality constraints only, so it can only come from a broken transcription.
    "Not_Enough_Degrees_Of_Freedom": (Status.NUMERICAL_ERROR, "the NLP was written down wrongly (too few degrees "
                                                             "of freedom)"),
    "Invalid_Problem_Definition": (Status.NUMERICAL_ERROR, "the NLP was written down wrongly"),
    "Invalid_Option": (Status.NUMERICAL_ERROR, "an IPOPT option was refused"),
    "Invalid_Number_Detected": (Status.NUMERICAL_ERROR, "IPOPT met a NaN or an infinity"),
    "Unrecoverable_Exception": (Status.NUMERICAL_ERROR, "IPOPT raised an unrecoverable exception"),
    "NonIpopt_Exception_Thrown": (Status.NUMERICAL_ERROR, "an exception outside IPOPT stopped it"),
    "Insufficient_Memory": (Status.NUMERICAL_ERROR, "IPOPT ran out of memory"),
    "Internal_Error": (Status.NUMERICAL_ERROR, "IPOPT reported an internal error"),
}


def ipopt_status(native: str) -> Status:
    """eqopt status for an IPOPT return status (unknown codes are numerical errors)."""
    return STATUS_MAP.get(native, (Status.NUMERICAL_ERROR, ""))[0]


def quiet_options(verbose: bool) -> dict:
    """CasADi ``nlpsol`` options every eqopt IPOPT instance sets: IPOPT's banner and log only when verbose."""
    return {"ipopt.print_level": 5 if verbose else 0, "ipopt.sb": "yes", "print_time": bool(verbose)}
