"""eqopt: optimisation-based equilibria of flexible, inextensible strings.

Physics after G. Csanyi and G. Domokos, *Non-smooth geometry and collapse of
flexible structures under smooth loads*.  Sign convention: every load
intensity is positive when it acts like gravity, so the inflated tent is
``Gravity(1) - Pressure(0.8)``.
"""

from .loads import Bridge, Gravity, Load, Pressure, Weight, WeightProfile, Wind
from .scene import Disk, Ground, HalfPlane, Scene, SceneError, builtin_scene

__version__ = "0.1.0"

__all__ = [
    "Load", "Gravity", "Bridge", "Wind", "Pressure", "Weight", "WeightProfile",
    "Scene", "SceneError", "Ground", "HalfPlane", "Disk", "builtin_scene",
]
