"""What a solve found out besides the state itself: typed evidence records.

Every back-end, the Newton polish, the self-contact loop, the descent out of saddles and the
accuracy-targeted solve report what they did in one :class:`Evidence` record (``RawSolution.evidence``,
``Equilibrium.evidence``).  Each field has one meaning and one writer; the nested records group what
belongs together.  ``as_dict()`` gives the JSON form (``eqopt solve --json``).

==========================  ===============  ====================================================
field                       written by       meaning
==========================  ===============  ====================================================
start, attempts             equations        which start converged; one line per start tried
newton_residual             equations, socp  the final scaled Newton residual
active_links, slack_links   equations        taut link count; indices of slack (folded) links
newton_state                socp warm path   the state is a converged, sign-checked Newton state
                                             (the polish then has nothing to do)
warm_newton, rounds         socp warm path   Newton on the warm start's active set; its rounds
duality_gap                 socp             Clarabel's primal - dual objective gap
structure_reused            socp             the cached SOCP structure served this solve
warm_retry, bulge_retry     nlp              why the NLP was re-solved cold / from the other side
negative_multiplier         nlp              the most negative link multiplier IPOPT returned
contact_history             contact loop     one record per detect-add-resolve round
contact_continuation        contact loop     why the pressure was ramped from 0 on a warm start
continuum_state             continuum        slopes and tensions (physical) at the nodes, what its check integrates
continuum_curve             continuum        the continuum solution (x, y, alpha, T)(s), what tension_at evaluates
polish                      Newton polish    :class:`PolishReport`
degeneracy                  equations        :class:`Degeneracy` (zero-tension families)
no_equilibrium              equations        :class:`NoEquilibrium` (the certificate's data)
certified_starts            pipeline         the theory's starts tried (Newton from each, restart=False)
                                             after every start of a restart=True solve failed
theory_starts_failed        equations        the theory's starts Newton failed from inside a pairs-free cold
                                             cascade (the pipeline's certificate does not repeat them)
descent                     solve            :class:`Descent` (leaving a saddle)
accuracy                    solve(rtol=)     :class:`Accuracy` (the refinement towards rtol)
==========================  ===============  ====================================================
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

__all__ = ["Evidence", "PolishReport", "Degeneracy", "NoEquilibrium", "Descent", "Accuracy", "GroundedRun"]


class GroundedRun(NamedTuple):
    """An exact run of the string resting on obstacle ``obstacle`` from arc length ``s_start`` to ``s_end``
    (touchdown points ``start`` / ``end``), pressed with ``pressure`` per unit length (a continuum answer, in
    ``Evidence.continuum_state``; a named tuple, so that it goes into JSON with the rest of the evidence).
    Also importable from :mod:`eqopt.readout`; defined here so that the continuum back-end's grounded answer
    need not load the readouts (~1.5 ms of dataclasses on a process's first solve, issue 24 goal 4)."""

    obstacle: int
    s_start: float
    s_end: float
    start: tuple[float, float]
    end: tuple[float, float]
    pressure: float


@dataclass(frozen=True)
class PolishReport:
    """The Newton polish: accepted or not (``reason`` says why not), its rounds and iterations."""

    accepted: bool
    rounds: int = 0
    iterations: int = 0
    residual: float | None = None
    taut_links: int | None = None
    reason: str = ""
    note: str = ""


@dataclass(frozen=True)
class Degeneracy:
    """Zero-tension links and the dimension of the family of equilibria through the state.

    ``smallest_singular_values``: of the active-set Newton matrix, from block inverse iteration
    (:func:`eqopt.solvers.newton.linalg.smallest_singular_values`).  Values at the null space's level (below
    :data:`eqopt.tolerances.DEGENERACY_SVD_RTOL` of the largest) are resolved in one sweep and decide
    ``null_space_dimension``; the others are Rayleigh-Ritz *upper bounds* that converge like (sigma_i /
    sigma_{k+1})^(2 sweeps) and can lie far above the true values where the spectrum is clustered (measured, a
    degenerate g - p state at p/g 1.2: 13.6 and 243 reported, 0.41 and 0.63 by a dense SVD)."""

    zero_tension_links: tuple[int, ...]
    null_space_dimension: int | None
    smallest_singular_values: tuple[float, ...]
    null_space_dimension_zero_links_free: int | None
    family_dimension: int

    @property
    def degenerate(self) -> bool:
        return self.family_dimension > 0


@dataclass(frozen=True)
class NoEquilibrium:
    """Why no equilibrium with T >= 0 is reported: the best residual reachable with T >= 0 and where
    the sign-free equations need compression; ``certificate`` states the strength of the claim (the local
    least squares, the global shooting scan over the taut tension-positive states, the constructed
    zero-tension states).  ``ipopt_status`` is the least squares' status: IPOPT's return status, or for
    link-only scenes the description of the Levenberg-Marquardt run on the Fischer-Burmeister equations
    (eqopt.solvers.fb_certificate; its ``best_force_residual`` is the larger of the force imbalance in
    nodal loads and the largest Fischer-Burmeister residual)."""

    best_force_residual: float
    best_objective: float
    best_complementarity: float
    ipopt_status: str
    sign_free_converged: bool
    compressive_links: tuple[int, ...] | None
    min_sign_free_tension: float | None
    sign_free_nodes: np.ndarray | None
    sign_free_tension: np.ndarray | None
    certificate: str
    #: the shooting scan (eqopt.solvers.shooting) where it ran: its description, sample count, the
    #: smallest right-end miss it reached (link lengths) and its grid steps (T_0 ratio, a_0 in rad)
    shooting: str | None = None
    shooting_samples: int | None = None
    shooting_best_miss: float | None = None
    shooting_resolution: tuple[float, float] | None = None
    #: what the zero-tension (H = 0) construction of weight against bridge load tried
    #: (eqopt.solvers.zero_tension), None where it does not apply
    zero_tension: str | None = None


@dataclass(frozen=True)
class Descent:
    """Leaving an unstable state along its unstable mode (``solve(stability=True, descend=True)``)."""

    from_energy: float | None
    to_energy: float | None
    from_smallest_eigenvalue: float
    left_saddle: bool
    verdict: str


@dataclass(frozen=True)
class Accuracy:
    """An accuracy-targeted solve: the request, whether it was met, and (N, estimated error) per level."""

    rtol: float
    met: bool
    history: tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class Evidence:
    """Everything a solve reports besides the state (see the module docstring for each field)."""

    start: str = ""
    attempts: tuple[str, ...] = ()
    newton_residual: float | None = None
    active_links: int | None = None
    slack_links: tuple[int, ...] = ()
    newton_state: bool = False
    warm_newton: bool = False
    rounds: int | None = None
    duality_gap: float | None = None
    structure_reused: bool | None = None
    warm_retry: str = ""
    bulge_retry: str = ""
    negative_multiplier: float | None = None
    contact_history: tuple[dict, ...] = ()
    contact_continuation: str = ""
    continuum_state: tuple[np.ndarray, np.ndarray] | None = None
    #: the continuum solution itself, (x, y, alpha, T) at arc lengths s (physical units): what tension_at reads
    continuum_curve: Any = field(default=None, repr=False, compare=False)
    polish: PolishReport | None = None
    degeneracy: Degeneracy | None = None
    no_equilibrium: NoEquilibrium | None = None
    certified_starts: tuple[str, ...] = ()
    theory_starts_failed: tuple[str, ...] = ()
    descent: Descent | None = None
    accuracy: Accuracy | None = None

    def replace(self, **changes) -> "Evidence":
        return replace(self, **changes)

    @property
    def degenerate(self) -> bool:
        return self.degeneracy is not None and self.degeneracy.degenerate

    def as_dict(self) -> dict:
        """The set fields as plain data (arrays as lists), for JSON."""
        default = Evidence()
        out = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if callable(value):   # the continuum solution itself: data only
                continue
            if value is None or (not isinstance(value, np.ndarray) and value == getattr(default, name)):
                continue
            out[name] = _plain(asdict(value) if hasattr(value, "__dataclass_fields__") else value)
        return out


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
