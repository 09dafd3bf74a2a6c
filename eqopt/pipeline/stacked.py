"""A start for strands stacked on a straight ground: the zero-thickness cone answer with its upper strand lifted.

On a frictionless ground line that slopes, surplus length runs down the slope as a doubled strand (issue 19: a
line anchored on a seabed rising towards the fairlead, or anchored above a sloping seabed with much slack).  The
SOCP of the scene without self-contact is convex, so its answer is the global minimum of the zero-thickness
string: the doubled strand with both arms on the ground line, one on top of the other at distance 0.  That
breaks the self-contact distance l, so ``auto`` re-solves with the NLP; from a cold start IPOPT builds a heap of
zigzagging slack links in self-contact instead (34-300 s, or its iteration limit, and a higher energy).

:func:`stacked_start` turns the cone answer into a start that keeps the contact distance: every node that lies
of the upper arm of a doubled strand (closer than l to a non-adjacent node of the other arm, which rests on the
ground; where both arms rest on it, the later one) is lifted along the ground's normal to the gap l.  The NLP then solves the user's scene (self-contact on, nothing added)
from there in about a second, to the stacked strand of the N-link model.  Only for a straight ground
(:class:`~eqopt.constraints.obstacles.HalfPlane`) that is the scene's only obstacle and where every stacked pair
rests on it; anything else keeps the cold re-solve.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from .. import tolerances as tol
from ..constraints.obstacles import HalfPlane
from ..geometry import close_node_pairs
from ..result import Equilibrium
from ..warm import WarmState

__all__ = ["stacked_start", "STACKED_START", "SlopeState", "continuum_states"]

#: the result's ``evidence.start`` when the NLP ran from :func:`stacked_start`
STACKED_START = ("stacked strands: the zero-thickness cone answer (SOCP without self-contact, the global minimum "
                 "of the convex relaxation) with the upper strand lifted by the contact distance")


def stacked_start(relaxed: Equilibrium) -> Equilibrium | None:
    """The NLP warm start built from ``relaxed`` (the SOCP answer for a scene with self-contact that breaks it),
    or None when the pattern is not strands stacked on a straight ground (module docstring)."""
    scene = relaxed.scene
    ground = scene.ground
    if not isinstance(ground, HalfPlane) or len(scene.all_obstacles) != 1 or scene.points or scene.constraints:
        return None
    P = np.asarray(relaxed.nodes, dtype=float)
    if P.shape != (scene.segments + 1, 2) or not np.all(np.isfinite(P)):
        return None
    l = scene.link_length
    n = np.asarray(ground.normal, dtype=float)
    gap = (P - np.asarray(ground.point, dtype=float)) @ n
    pairs = close_node_pairs(P, l * (1.0 - tol.STACKED_CLOSE_RTOL))
    if not len(pairs):
        return None
    # one doubled strand: the earlier nodes of the pairs form one arm, the later ones the other; the arm nearer
    # the ground rests on it and stays, the other is on top (both on the ground: the later arm, which passes over
    # the earlier one, e.g. over an anchor on the ground)
    first, second = np.unique(pairs[:, 0]), np.unique(pairs[:, 1])
    if np.intersect1d(first, second).size:
        return None          # more than one fold (a node in both arms): not this pattern
    on_top_first = float(np.mean(gap[first])) > float(np.mean(gap[second])) + tol.STACKED_ON_GROUND_RTOL * l
    upper, lower = (first, second) if on_top_first else (second, first)
    if not np.all(gap[lower] <= tol.STACKED_ON_GROUND_RTOL * l):
        return None          # a pair off the ground (a loop in the air, a pile on something): not this pattern
    lift = np.zeros(len(P), dtype=bool)
    lift[upper] = True
    lift[[0, -1]] = False    # the supports stay where they are
    P = P.copy()
    P[lift] += np.maximum(l - gap[lift], 0.0)[:, None] * n     # the upper strand one contact distance up
    return replace(relaxed, nodes=P, warm=WarmState())


class SlopeState(NamedTuple):
    """A continuum state of a string anchored on a frictionless slope ``y = m x`` (w = 1): catenary parameter
    ``a`` (H = a), the constant ``c = T - y`` (the tension at the anchor), touchdown x ``xt``, grounded run from
    the anchor to the touchdown, suspended length, the surplus (``heap``: piled at the anchor; ``doubled``: run down
    the slope past it and back, fold at depth ``c``), the energy ``E = int y ds``, the fairlead tension."""

    a: float
    c: float
    xt: float
    grounded: float
    suspended: float
    surplus: float
    energy: float
    fairlead_tension: float


def continuum_states(length: float, span, height: float, slope: float) -> dict[str, SlopeState]:
    """For the anchor on the ground (``height`` 0, ``slope`` > 0 rising to the fairlead): ``"heap"``, the state
    with T = 0 at the anchor and the surplus piled there (an equilibrium), and ``"doubled"``, the surplus run down
    the slope as a doubled strand with its zero-tension fold at depth c (T = y + c everywhere); both from the
    tangency of the catenary ``y + c = a cosh((x - xm)/a)`` to the slope and the fairlead height (and, for the
    doubled strand, the length).  Empty when the scene is not of that kind or no such state exists."""
    from scipy.optimize import brentq
    x0, y0, m, L = float(span[0]), float(span[1]), float(slope), float(length)
    if height != 0.0 or not (m > 0.0 and x0 > 0.0 and y0 > m * x0):
        return {}
    q, ut = math.sqrt(1.0 + m * m), math.asinh(m)

    def catenary(a, c):
        xt = (a * q - c) / m
        xm = xt - a * ut
        u0 = (x0 - xm) / a
        if u0 > 700.0:
            return xt, math.inf, 0.0, 0.0
        cosh0, sinh0 = math.cosh(u0), math.sinh(u0)
        energy = a * a * ((u0 + sinh0 * cosh0) - (ut + m * q)) / 2.0 - c * a * (sinh0 - m)
        return xt, a * cosh0 - c - y0, a * (sinh0 - m), energy

    def state(c):
        hi = (m * x0 + c) / q * (1.0 - 1e-13)      # touchdown short of the fairlead
        lo = hi
        while catenary(lo, c)[1] <= 0.0 and lo > 1e-300:
            lo *= 0.5
        a = brentq(lambda a: catenary(a, c)[1], lo, hi, xtol=1e-15, rtol=1e-15)
        xt, _, suspended, energy = catenary(a, c)
        grounded = xt * q
        doubled = 2.0 * c * q / m
        energy += m * xt * grounded / 2.0 - c * c * q / m   # the grounded run; the doubled strand (mean depth c/2)
        return SlopeState(a, c, xt, grounded, suspended, L - grounded - suspended, energy, y0 + c), doubled

    heap, _ = state(0.0)
    if heap.surplus <= 0.0:
        return {}
    c = brentq(lambda c: (lambda s, d: s.surplus - d)(*state(c)), 0.0, L * m / (2.0 * q), xtol=1e-15)   # doubled = L at the top
    return {"heap": heap, "doubled": state(c)[0]}
