"""Loads on a flexible string, as sums of load terms (a linear space).

Sign convention (used everywhere in eqopt, stated once here and in the README):
every load intensity is **positive when it acts like gravity** (downward for a
string hanging below its chord).  The paper's combined loads therefore read

    Gravity(1) - Pressure(0.8)      # inflated tent: pressure pushes up, h/g = 0.8
    Gravity(1) - Bridge(1.2)        # bridge load acting upward, p/g = 1.2
    Gravity(1) - Wind(1.1)          # Newtonian wind blowing upward, w/g = 1.1

A load is described per unit arc length by its normal and tangential
components in the paper's convention (eqs. 2-3 of Csanyi & Domokos):

    dalpha/ds = f_n(alpha) / T,     dT/ds = f_t(alpha).

With c = cos(alpha) the built-in terms are (one module each)

    ===========  =======================  ======================  ==============
    load         f_n                      f_t                     conservative
    ===========  =======================  ======================  ==============
    gravity g    g c                      g sin(alpha)            yes (g y)
    bridge  p    p c |c|                  p |c| sin(alpha)        no
    wind    w    w c |c|                  0                       no
    pressure h   h                        0                       yes (-h area)
    weight       g(s/L) c                 g(s/L) sin(alpha)       yes
    SlopeLoad    user f_n(alpha)          user f_t(alpha)         with a potential
    ===========  =======================  ======================  ==============

Bridge and wind loads are loads per unit *horizontal projection*; the paper
writes them as ``p cos^2`` which is only right for |alpha| <= pi/2.  The forms
with ``|cos|`` above stay physical for curled strings (past vertical), where
``cos^2`` would create spurious critical roots.

The protocol every term implements is :class:`eqopt.loads.base.LoadTerm`; every kind (these and any
registered from a user's file) is listed in one registry, :mod:`eqopt.loads.registry`, that the
scene files, sweep / trace parameters and the command line read.
"""

from .base import LOAD_KINDS, Load, LoadTerm
from .bridge import Bridge, BridgeTerm
from .gravity import Gravity, GravityTerm
from .pressure import Pressure, PressureTerm
from .registry import LoadKind, load_kinds, register_load_kind
from .slope import SlopeLoad, SlopeTerm
from .snow import Drift, Shedding, Snow, SnowTerm
from .weight import Weight, WeightProfile, WeightTerm
from .wind import Wind, WindTerm

__all__ = [
    "Load", "Gravity", "Bridge", "Wind", "Pressure", "Weight", "WeightProfile", "SlopeLoad", "Snow", "Shedding", "Drift", "LOAD_KINDS",
    "LoadKind", "load_kinds", "register_load_kind",
    "LoadTerm", "GravityTerm", "BridgeTerm", "WindTerm", "PressureTerm", "WeightTerm", "SlopeTerm", "SnowTerm",
]
