"""What eqopt shares about IPOPT (via CasADi): the return-status map and the common options.

Used by the NLP back-end (:mod:`eqopt.solvers.nlp`) and the IPOPT
complementarity fallback of the equations back-end
(:mod:`eqopt.solvers.equations`).  The return codes are IPOPT's
``ApplicationReturnStatus`` (``IpReturnCodes_inc.h``), reported by CasADi as
``solver.stats()["return_status"]``.
"""

from __future__ import annotations

from ..result import Status

__all__ = ["STATUS_MAP", "ipopt_status", "quiet_options"]

#: IPOPT return status -> eqopt Status.  Anything not listed is a NUMERICAL_ERROR.
STATUS_MAP: dict[str, Status] = {
    "Solve_Succeeded": Status.SOLVED,
    "Solved_To_Acceptable_Level": Status.INACCURATE,
    "Feasible_Point_Found": Status.INACCURATE,
    "Search_Direction_Becomes_Too_Small": Status.INACCURATE,
    "Maximum_Iterations_Exceeded": Status.ITERATION_LIMIT,
    "Maximum_CpuTime_Exceeded": Status.ITERATION_LIMIT,
    "Maximum_WallTime_Exceeded": Status.ITERATION_LIMIT,
    # IPOPT code 5, "Stopping optimization at current point as requested by user": an intermediate
    # callback (or an interrupt) cut the iteration short.  The iterate is unfinished, not numerically
    # broken, so it is an effort limit like the three above (the equations back-end's choice; the NLP
    # back-end had NUMERICAL_ERROR, whose advice "try another method" does not fit a deliberate stop).
    "User_Requested_Stop": Status.ITERATION_LIMIT,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "Restoration_Failed": Status.NUMERICAL_ERROR,
    "Error_In_Step_Computation": Status.NUMERICAL_ERROR,
    "Diverging_Iterates": Status.NUMERICAL_ERROR,
    # IPOPT code -10, "Problem has too few degrees of freedom": more equality constraints than free
    # variables, detected before iterating.  That is a property of how the NLP was written down, not
    # evidence that the scene's constraints cannot hold (INFEASIBLE, the NLP back-end's old choice,
    # would tell the user to check the scene geometry and would stop the NLP back-end's retry logic
    # from treating it as a failure to work around).  eqopt's NLPs have inequality constraints only,
    # so it can only come from a broken transcription: a problem-definition error, grouped with
    # Invalid_Problem_Definition (the equations back-end's choice).
    "Not_Enough_Degrees_Of_Freedom": Status.NUMERICAL_ERROR,
    "Invalid_Problem_Definition": Status.NUMERICAL_ERROR,
    "Invalid_Option": Status.NUMERICAL_ERROR,
    "Invalid_Number_Detected": Status.NUMERICAL_ERROR,
    "Unrecoverable_Exception": Status.NUMERICAL_ERROR,
    "NonIpopt_Exception_Thrown": Status.NUMERICAL_ERROR,
    "Insufficient_Memory": Status.NUMERICAL_ERROR,
    "Internal_Error": Status.NUMERICAL_ERROR,
}


def ipopt_status(native: str) -> Status:
    """eqopt status for an IPOPT return status (unknown codes are numerical errors)."""
    return STATUS_MAP.get(native, Status.NUMERICAL_ERROR)


def quiet_options(verbose: bool) -> dict:
    """CasADi ``nlpsol`` options every eqopt IPOPT instance sets: IPOPT's banner and log only when verbose."""
    return {"ipopt.print_level": 5 if verbose else 0, "ipopt.sb": "yes", "print_time": bool(verbose)}
