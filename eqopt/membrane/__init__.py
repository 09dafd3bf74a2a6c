"""eqopt.membrane: axisymmetric membranes with inextensible meridians and wrinkling hoops.

A first membrane release after issue 23: a surface of revolution cut from a pattern whose
meridian cannot stretch (tension >= 0, complementary to slack, as eqopt's strings) and whose
material circles cannot stretch but can shorten by wrinkling (tension-field theory: hoop
tension >= 0, zero where wrinkled).  Loads: internal pressure, self-weight per pattern area,
snow per horizontal projected area of where it landed.  Supports: pole, clamped rim, free rim,
seam (two mirror-image sheets sewn at their rims).  See ``docs/membrane.md``.

Not imported by ``import eqopt``; use ``import eqopt.membrane``::

    import eqopt.membrane as em
    res = em.solve(em.Membrane.mylar_balloon(a=1.0, pressure=1.0), N=100)
    res.radius, res.height, res.volume, res.T2      # T2 == 0: fully wrinkled

TOML scenes: :mod:`eqopt.membrane.io` (``load_scene("mylar")``); command line:
``python -m eqopt.membrane SCENE [--figure PNG] [--json JSON]``; figures: :mod:`eqopt.membrane.plot`.
"""

from .scene import Clamped, Free, Membrane, Pattern, Pole, Seam, Support
from .result import MembraneResult
from .check import BalanceCheck, balance_check, revolved_volume
from .solve import solve
from .stability import Control, MembraneStability, Verdict, stability
from .convergence import convergence
from . import theory

__all__ = ["Membrane", "Pattern", "Pole", "Clamped", "Free", "Seam", "Support", "MembraneResult",
           "BalanceCheck", "balance_check", "revolved_volume", "solve", "theory", "stability", "Control", "Verdict",
           "MembraneStability", "convergence"]
