"""eqopt: optimisation-based equilibria of flexible, inextensible strings.

Physics after G. Csanyi and G. Domokos, *Non-smooth geometry and collapse of
flexible structures under smooth loads*.  Sign convention: every load
intensity is positive when it acts like gravity, so the inflated tent is
``Gravity(1) - Pressure(0.8)``.

Entry points: :class:`Scene`, :func:`solve`, :mod:`eqopt.theory` and (for
load-ratio studies) :func:`eqopt.sweep` and :func:`eqopt.grid` (:mod:`eqopt.continuation`).
"""

from .options import SolveOptions
from .loads import Bridge, Gravity, Load, Pressure, SlopeLoad, Snow, Weight, WeightProfile, Wind
from .result import Equilibrium, Regime, SolveError, Status
from .scene import Disk, Ground, HalfPlane, Obstacle, Scene, SceneError, builtin_scene
from .constraints.obstacle_base import dim, register_obstacle
from .solve import choose_method, solve

__version__ = "0.2.0"

__all__ = [
    "Load", "Gravity", "Bridge", "Wind", "Pressure", "Weight", "WeightProfile", "SlopeLoad", "Snow",
    "Scene", "SceneError", "Ground", "HalfPlane", "Disk", "Obstacle", "register_obstacle", "dim", "builtin_scene",
    "solve", "SolveOptions", "choose_method", "Equilibrium", "Status", "Regime", "SolveError",
]
__all__ += ["sweep", "SweepResult", "grid", "fold_curve", "discover"]


def __getattr__(name: str):
    """``eqopt.sweep``, ``eqopt.SweepResult``, ``eqopt.grid`` and ``eqopt.fold_curve`` come from :mod:`eqopt.continuation`,
    loaded on first use: importing the physics layers (``eqopt.loads``, ``eqopt.theory``, ...) never
    loads the sweep and file layers."""
    if name in ("sweep", "SweepResult", "grid", "fold_curve"):
        from . import continuation
        return getattr(continuation, name)
    if name == "discover":   # every equilibrium at one parameter (eqopt.discovery), loaded on first use
        from .discovery import discover
        return discover
    raise AttributeError(f"module 'eqopt' has no attribute {name!r}")
