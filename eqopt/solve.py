"""The single entry point :func:`solve`.

``solve(scene)`` validates its options and runs the solve pipeline (:mod:`eqopt.pipeline`): the core
picks the cheapest formulation that is exact for the scene (``method="auto"``), runs it, polishes the
result with Newton steps on the active set, converts it to physical units, runs the independent residual
check, finds kinks and classifies the regime; the stages around it (accuracy target, stability and
descent, error estimate, verdict) are listed in :mod:`eqopt.pipeline.stages`.  Returns an
:class:`~eqopt.result.Equilibrium`.
"""

from __future__ import annotations

from dataclasses import fields

from .options import SolveOptions
from .pipeline import assemble, choose_method, run
from .result import Equilibrium
from .scene import Scene

__all__ = ["solve", "choose_method", "assemble"]

#: the default options (immutable: one object serves every call) and the names of the options
_DEFAULT = SolveOptions()
_OPTION_NAMES = frozenset(f.name for f in fields(SolveOptions))


def solve(scene: Scene, *, options: SolveOptions | None = None, warm_start: Equilibrium | None = None,
          **option_values) -> Equilibrium:
    """Find a discrete equilibrium of ``scene``.

    Options are the fields of :class:`~eqopt.options.SolveOptions`, given either as keywords
    (``solve(scene, tol=1e-8, stability=True)``) or as one object (``solve(scene, options=opts)``);
    both together mean the keywords change that object's default fields, and a keyword that
    contradicts a field the object sets to a non-default value (``options=SolveOptions(tol=1e-8),
    tol=1e-6``) raises ValueError naming both values: neither silently wins.  Every option is
    validated before any solver runs.

    method : "auto" | "socp" | "nlp" | "equations"
        "auto" asks each back-end whether its formulation is exact for the scene and takes the
        cheapest that is (see :func:`choose_method`); the result's ``method_reason`` says why.
    tol : solver tolerance (default :data:`eqopt.tolerances.SOLVER_TOL`).
    polish : refine with Newton steps on the active set (default True).
    max_iter : iteration limit of the underlying solver.
    stability : also assess linear stability (reduced Hessian / force Jacobian).
    descend : (needs ``stability=True``) on a conservative scene, if the state found is unstable (an
        interior-point method can stop on a saddle, e.g. a symmetric state whose asymmetric
        neighbours have lower energy), perturb it along the unstable mode, re-minimise, and return
        the lower-energy state; ``evidence.descent`` records what was left and why.
    throw : raise :class:`SolveError` unless the status is SOLVED.
    verbose : print the underlying solver's log.

    warm_start : a previous :class:`Equilibrium` of a nearby scene with the same
        number of segments (primal and dual warm start).
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt.Scene, got {type(scene).__name__}")
    if options is None:   # the default's copies are remembered (SolveOptions.replace): validated once
        options = _DEFAULT.replace(**_option_keywords(option_values)) if option_values else _DEFAULT
    elif not isinstance(options, SolveOptions):
        raise ValueError(f"options must be an eqopt.SolveOptions or None, got {type(options).__name__}")
    elif option_values:
        options = options.replace(**_option_keywords(option_values, options))
    if warm_start is not None and not isinstance(warm_start, Equilibrium):
        raise ValueError(f"warm_start must be an Equilibrium or None, got {type(warm_start).__name__}")
    return run(scene, options, warm_start)


def _option_keywords(values: dict, options: SolveOptions | None = None) -> dict:
    """The keyword options of :func:`solve`, with ``tol=None`` meaning the default; unknown names refused.

    With ``options`` (an object passed too): a keyword may change a field the object leaves at its
    default, or repeat the object's value; one contradicting a non-default field is a ValueError."""
    known = _OPTION_NAMES
    unknown = sorted(set(values) - known)
    if unknown:
        raise TypeError(f"solve() got unknown option(s) {unknown}; the options are {sorted(known)} "
                        "(plus scene, options= and warm_start=)")
    kw = {k: v for k, v in values.items() if not (k == "tol" and v is None)}
    if options is not None:
        default = _DEFAULT
        for k, v in kw.items():
            mine = getattr(options, k)
            if mine != getattr(default, k) and mine != v:
                raise ValueError(f"{k}: the keyword {k}={v!r} contradicts options={type(options).__name__}(..., "
                                 f"{k}={mine!r}); give it in one place")
    return kw
