"""Mooring lines: MoorPy-compatible statics of elastic lines with seabed contact and friction.

``eqopt.mooring.catenary(XF, ZF, L, EA, W, CB=0, alpha=0, ...)`` solves one elastic line between two points
with MoorPy's argument meanings, sign conventions and outputs (see :mod:`eqopt.mooring.catenary` and
docs/mooring.md); ``multisegment(XF, ZF, segments, points, CB=0, ...)`` a line of segments with their own
length, weight and EA, with clump weights and buoys at the joints; :mod:`eqopt.mooring.system` planar systems
of lines meeting at free points; :mod:`eqopt.mooring.files` mooring TOML files.  Pure numpy: importing this
never loads the optimisation back-ends.
"""

from ._solve import CatenaryError
from .catenary import catenary
from .multiline import multisegment
from .profile import LineProfile
from .segments import PointLoad, Segment

__all__ = ["catenary", "multisegment", "Segment", "PointLoad", "CatenaryError", "LineProfile"]
