"""The smooth solver's statuses and its no-self-crossing margin, in a module of their own.

:mod:`eqopt.theory.smooth` re-exports both.  They live here so that what only reports a status or tests a
curve for self-crossing - the grounded closed form of ``solve(method="continuum")`` and the continuum check -
need not load the reference solver (its module body, mostly the SmoothSolution dataclass, is ~2 ms, a quarter of
a process's first continuum solve: issue 24 goal 4).
"""

from __future__ import annotations

from enum import Enum

__all__ = ["SolveStatus", "TURNING_MARGIN"]

#: A curve whose tangent turns by less than pi - TURNING_MARGIN lies in a strip of directions of
#: an open half plane, so its projection on the bisecting direction is strictly monotone: it
#: cannot cross itself (no pairwise segment test needed).
TURNING_MARGIN = 1e-9


class SolveStatus(str, Enum):
    SOLVED = "solved"
    SELF_INTERSECTING = "self-intersecting"
    NONPOSITIVE_TENSION = "non-positive tension"
    NOT_CONVERGED = "not converged"
