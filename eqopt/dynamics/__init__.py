"""The paper's own method: bead dynamics (Csanyi & Domokos, Section 4) as baseline and as witness.

:func:`simulate` runs N + 1 beads (stiff springs, steep short-range repulsion,
the scene's loads, penalty obstacles, artificial damping, velocity Verlet)
until they settle or a time cap passes; :func:`load_cycle` is the paper's load
protocol (gravity fixed, another load raised by constant increments and back,
each level held until the beads settle or a time cap).  Units are
non-dimensional, see :mod:`eqopt.dynamics.options`.
"""

from .options import DynamicsError, DynamicsOptions
from .model import BeadState, DynamicsResult, initial_arc, simulate

__all__ = ["simulate", "DynamicsResult", "DynamicsOptions", "DynamicsError", "BeadState", "initial_arc"]
from .protocol import CYCLE_PARAMETERS, CycleResult, Level, load_cycle, motion_character  # noqa: E402

__all__ += ["load_cycle", "CycleResult", "Level", "motion_character", "CYCLE_PARAMETERS"]
