"""Options of the bead model (:class:`DynamicsOptions`), validated on construction.

Units (non-dimensional, the same as :mod:`eqopt.tolerances`): lengths are
divided by the span x0, load intensities (force per length) by the load scale
q (``|g|`` when the scene has gravity, else the largest load intensity), and
the string has unit mass per unit length rho.  Forces are then in units of
q x0, energies in q x0^2, time in ``sqrt(rho x0 / q)`` and velocities in
``sqrt(q x0 / rho)``.  A bead carries the mass of one link, l = L / (N x0).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

__all__ = ["DynamicsOptions", "DynamicsError"]


class DynamicsError(ValueError):
    """Bad input to the bead model; ``field`` names the offending option, ``value`` its value."""

    def __init__(self, field: str, value, reason: str):
        self.field = field
        self.value = value
        super().__init__(f"{field}: {reason} (got {value!r})")


#: (field, lower bound, lower bound inclusive?, upper bound or None) of every real option
_BOUNDS = {
    "axial_stiffness": (0.0, False, None),
    "repulsion": (0.0, True, None),
    "contact_distance": (0.0, False, 2.0),
    "obstacle_stiffness": (0.0, False, None),
    "damping": (0.0, True, None),
    "dt_safety": (0.0, False, 1.0),
    "max_displacement": (0.0, False, 1.0),
    "velocity_tol": (0.0, False, None),
    "settle_window": (0.0, True, None),
    "min_time": (0.0, True, None),
    "max_time": (0.0, False, None),
    "record_interval": (0.0, False, None),
    "skin": (0.0, False, None),
    "saddle_kick": (0.0, False, None),
}
_INTS = {"dt_adjust_every": 1, "check_every": 1, "max_escapes": 0}
_BOOLS = ("rest_check",)


@dataclass(frozen=True)
class DynamicsOptions:
    """Parameters of the paper's bead model (Section 4), all non-dimensional (see the module docstring).

    axial_stiffness
        EA = 2 k l, the spring force per unit strain (units q x0).  The paper's springs are "very stiff";
        a link under tension T stretches by the strain T / EA, which is the model's accuracy floor
        (a longer string sags more).  The stable time step shrinks like 1 / sqrt(EA).
    repulsion
        The repulsion energy scale eps of ``eps (0.8 l / r)^5`` in units of k l^2 (the paper's unit-length
        energy ``k (r - 1)^2 + (0.8 / r)^5`` has eps = 1 and a large k, i.e. a small ratio).  Acts between
        beads i, j with ``|i - j| >= 2`` closer than ``contact_distance * l``; the force is shifted to vanish
        at that distance (continuous forces keep velocity Verlet stable).  Neighbours are held apart by
        their spring already: the neighbour repulsion would only shorten the springs' rest length.
        0 switches self-contact off (as does ``scene.self_contact = False``).
    contact_distance
        Range of the repulsion in units of l; 1 matches the static solver's node-node distance >= l.
    obstacle_stiffness
        Penalty stiffness of obstacles, per bead, in units of the spring constant 2k (a bead pressed with
        force f sinks f / (obstacle_stiffness * EA / l)).  Softer than the springs by default: a bead
        entering or leaving contact within a step meets a kink in the force law, where velocity Verlet's
        energy error grows with the contact stiffness times dt^2; at 1 a string resting on a ground
        (N = 40) kept chattering at max velocity ~5e-3, at 0.1 it settles.
    damping
        Artificial velocity damping rate gamma (units 1/time): ``dv/dt = ... - gamma v``.
    dt_safety, max_displacement, dt_adjust_every
        The time step is ``dt_safety * 2 / omega_max`` (omega_max: the stiffest bead mode of springs,
        repulsion and penalties), reduced every ``dt_adjust_every`` steps so that no bead moves more than
        ``max_displacement * l`` in one step (the paper's "time step infrequently adjusted").
    velocity_tol, settle_window, min_time
        The paper's settling rule: a state has settled when the largest velocity component stays below
        ``velocity_tol`` for ``settle_window`` time units, counted from ``min_time`` after the start (a
        state at rest just after a load change, or at a turning point of an oscillation, is not settled).
    max_time
        Time cap of one run (a level of a load cycle is held at most this long).
    check_every
        Velocity / energy histories are sampled (and the settling rule applied) every this many steps.
    record_interval
        Time between stored frames of the decimated trajectory.
    rest_check, saddle_kick, max_escapes
        The velocity rule alone also accepts a state resting on an *unstable* equilibrium: a symmetric start
        stays symmetric to round-off, so an antisymmetric unstable mode starts from ~1e-16 and needs tens of
        time units to show (g - h at h/g = 0.9, N = 50: the beads "settle" at t = 10 on a double strand whose
        linearisation grows like e^(1.03 t)).  With ``rest_check`` (default) a state that meets the velocity
        rule is linearised (:func:`eqopt.dynamics.linear.bead_linearisation`, the bead model's own forces);
        if a small motion grows (max Re s > :data:`~eqopt.dynamics.model.REST_GROWTH_TOL`) the beads are
        displaced by ``saddle_kick`` (x0 units, largest bead move) along the growing mode, at rest, and the
        run goes on - at most ``max_escapes`` times, after which the state is reported as resting on a
        saddle, not settled.  ``DynamicsResult.rest_growth`` is the growth rate at the final state.
    skin
        The repulsion neighbour list (k-d tree) holds pairs within ``(contact_distance + skin) * l`` and is
        rebuilt when some bead has moved more than ``skin * l / 2`` since the last build.
    """

    axial_stiffness: float = 1000.0
    repulsion: float = 0.01
    contact_distance: float = 1.0
    obstacle_stiffness: float = 0.1
    damping: float = 2.0
    dt_safety: float = 0.5
    max_displacement: float = 0.05
    dt_adjust_every: int = 100
    velocity_tol: float = 1e-4
    settle_window: float = 1.0
    min_time: float = 1.0
    max_time: float = 60.0
    check_every: int = 20
    record_interval: float = 0.05
    skin: float = 0.5
    rest_check: bool = True
    saddle_kick: float = 1e-3
    max_escapes: int = 4

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in _BOOLS:
                if not isinstance(v, bool):
                    raise DynamicsError(f.name, v, "must be True or False")
                object.__setattr__(self, f.name, bool(v))
                continue
            if f.name in _INTS:
                if isinstance(v, bool) or not isinstance(v, numbers.Integral):
                    raise DynamicsError(f.name, v, "must be an integer")
                if v < _INTS[f.name]:
                    raise DynamicsError(f.name, v, f"must be at least {_INTS[f.name]}")
                object.__setattr__(self, f.name, int(v))
                continue
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
                raise DynamicsError(f.name, v, "must be a finite real number")
            lo, inclusive, hi = _BOUNDS[f.name]
            v = float(v)
            if v < lo or (v == lo and not inclusive):
                raise DynamicsError(f.name, v, f"must be {'>=' if inclusive else '>'} {lo:g}")
            if hi is not None and v > hi:
                raise DynamicsError(f.name, v, f"must be <= {hi:g}")
            object.__setattr__(self, f.name, v)

    def replace(self, **changes) -> "DynamicsOptions":
        """A copy with some options changed (validated again)."""
        known = {f.name for f in fields(self)}
        for key in changes:
            if key not in known:
                raise DynamicsError(key, changes[key], f"unknown option; known options are {sorted(known)}")
        return DynamicsOptions(**{**{k: getattr(self, k) for k in known}, **changes})
