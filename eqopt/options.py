"""The options of :func:`eqopt.solve`, as one immutable, validated object.

``solve(scene, tol=1e-8, stability=True)`` builds a :class:`SolveOptions`
from its keywords; ``solve(scene, options=SolveOptions(...))`` passes one
directly (sweeps and grids keep one object for every point).  Every field is
checked on construction, and an error names the field, the value and the fix.

Algorithm settings of the individual back-ends (IPOPT options, Newton limits,
self-contact loop parameters) are not options of ``solve``: they belong to
each back-end (see :mod:`eqopt.solvers`).  The limits of the independent
check and of the regime classification live in :mod:`eqopt.tolerances`.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, fields, replace

from . import tolerances

__all__ = ["SolveOptions", "METHODS"]

#: The method names ``solve`` accepts ("auto" asks every back-end which one fits).
METHODS = ("auto", "socp", "nlp", "equations", "continuum")


#: how many copies :meth:`SolveOptions.replace` remembers per options object (the pipeline asks for a few; a
#: sweep over an option asks for many, which are then built as before)
REPLACED_MEMO_SIZE = 16


def _check_bool(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return value


@dataclass(frozen=True)
class SolveOptions:
    """Immutable options of :func:`eqopt.solve` (and of every back-end it calls).

    method    : "auto" (the cheapest discrete formulation exact for the scene), "socp", "nlp", "equations",
                or "continuum" (the smooth solution of the continuum equations; see
                :mod:`eqopt.solvers.continuum`).
    tol       : solver tolerance in (0, 1) (IPOPT ``tol``, Clarabel gap/feasibility), default
                :data:`eqopt.tolerances.SOLVER_TOL`.
    polish    : refine the solution with Newton steps on the active set
                (removes the interior-point error; costs a few sparse solves).
    max_iter  : iteration limit of the underlying solver (a positive integer).
    stability : assess linear stability (reduced Hessian / reduced force Jacobian).  None (the default):
                every result says whether it is stable - a dead-load SOCP answer by convexity, any other from
                the reduced stiffness (dense up to :data:`eqopt.stability.STABILITY_DENSE_MAX_SEGMENTS` links,
                beyond that its eigenvalues nearest zero by sparse shift-invert, O(N); a stable verdict there
                may come from one banded Cholesky, its eigenvalues then computed when first read); True: always
                (also a SOCP answer), with the spectrum; False: never.
    descend   : leave an unstable conservative state along its unstable mode and re-minimise;
                needs stability (the descent acts on what the stability check finds).  None (the default):
                wherever stability was assessed, as the command line does.
    rtol      : requested relative accuracy against the continuum string (positions / x0, tensions /
                max tension): eqopt chooses the number of links (see :mod:`eqopt.accuracy`); None
                solves at the scene's own ``segments``.
    estimate_error : attach a Richardson error estimate (``result.error``) from a second resolution
                (on by itself whenever ``rtol`` is given).
    verify    : attach ``result.verdict`` (:class:`eqopt.verdict.Verdict`): the regime of the string from
                a second resolution and the continuum theory (measured 2.0-2.4x a smooth point at N = 100 - 1000:
                the N/2 solve costs nearly as much as the N solve there; more in the critical ranges).
    restart   : when the start does not lead to an answer, start again elsewhere: the NLP retries a failed
                warm start from its cold start, and with self-contact under pressure a cold start, or a warm
                start whose branch has ended, ramps the pressure up from the dead load (see
                :mod:`eqopt.solvers.contact`).  False only follows the warm start's branch and reports its end
                as a failure (ITERATION_LIMIT): what a sweep's bisection probe asks ("does the branch
                continue?"); a restart costs up to ~10 solves and may land on another branch.
    throw     : raise :class:`eqopt.SolveError` unless the status is SOLVED.
    verbose   : let the underlying solver print its log.
    """

    method: str = "auto"
    tol: float = tolerances.SOLVER_TOL
    polish: bool = True
    max_iter: int = 3000
    stability: bool | None = None
    descend: bool | None = None
    rtol: float | None = None
    estimate_error: bool = False
    verify: bool = True
    restart: bool = True
    throw: bool = False
    verbose: bool = False

    def __post_init__(self):
        if not isinstance(self.method, str) or self.method not in METHODS:
            raise ValueError(f"method must be one of {list(METHODS)}, got {self.method!r}")
        if isinstance(self.tol, bool) or not (isinstance(self.tol, numbers.Real) and 0.0 < float(self.tol) < 1.0):
            raise ValueError(f"tol must be a number in (0, 1), got {self.tol!r}")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, numbers.Integral) or self.max_iter < 1:
            raise ValueError(f"max_iter must be a positive integer, got {self.max_iter!r}")
        object.__setattr__(self, "tol", float(self.tol))
        object.__setattr__(self, "max_iter", int(self.max_iter))
        if self.rtol is not None:
            if isinstance(self.rtol, bool) or not (isinstance(self.rtol, numbers.Real)
                                                   and 1e-12 <= float(self.rtol) < 1.0):
                raise ValueError(f"rtol must be None or a number in [1e-12, 1), got {self.rtol!r}")
            object.__setattr__(self, "rtol", float(self.rtol))
        for name in ("polish", "estimate_error", "verify", "restart", "throw", "verbose"):
            _check_bool(name, getattr(self, name))
        for name in ("stability", "descend"):
            if getattr(self, name) is not None:
                _check_bool(name, getattr(self, name))
        if self.descend is True and self.stability is False:
            raise ValueError("descend=True needs stability (True, or the default None): the descent leaves a state "
                             "only when the stability check finds it unstable")

    def replace(self, **changes) -> "SolveOptions":
        """A copy with some fields changed (validated again).  Options are immutable, so the copy is remembered
        per object and changes (REPLACED_MEMO_SIZE of them): the pipeline derives its inner options from the
        caller's on every solve, which validated the same fields again each time."""
        try:
            key = tuple((k, type(v), v) for k, v in sorted(changes.items()))
            memo = self.__dict__.setdefault("_replaced", {})   # frozen: the instance dict is written directly
            known = memo.get(key)
        except TypeError:           # an unhashable value: not remembered (it is refused below anyway)
            key, known = None, None
        if known is not None:
            return known
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"unknown solve option(s) {sorted(unknown)}; the options are "
                             f"{[f.name for f in fields(self)]}")
        copy = replace(self, **changes)
        if key is not None and len(memo) < REPLACED_MEMO_SIZE:
            memo[key] = copy
        return copy

    def __getstate__(self):
        """The fields only (not the remembered copies)."""
        return {k: v for k, v in self.__dict__.items() if k != "_replaced"}

    @property
    def solver_key(self) -> tuple:
        """The fields that change what a back-end computes (for caches and sweep resume checks)."""
        return (self.tol, self.max_iter, self.polish, self.restart)
