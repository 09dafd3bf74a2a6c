r"""What the continuum theory says about a scene's regime, and the non-smooth candidates it allows.

For the paper's pairs (gravity g against p, w or h; y0 = 0, no obstacles) the string's regime is
decided by the exact ranges of :mod:`eqopt.theory.ranges` *and* by the non-smooth families, which
the Corollaries do not speak of (derivations in docs/regimes.md):

g - p   f_n = cos a (g - p cos a), f_t = sin a (g - p cos a); H = T cos a is constant.  T = 0 at one
        point forces H = 0, so T = 0 wherever cos a != 0: a non-smooth state is made of vertical
        hanging strands (T = g x depth below) and zero-tension straight legs at +-theta_p
        (cos theta_p = g/p, where f_n = f_t = 0).  Strands of total depth L - x0 p/g plus any
        zigzag of +-theta_p legs spanning x0: a continuum of equilibria (DEGENERATE) exactly for
        1 <= p/g <= L/x0 (p/g = 1: the flat rectangle; p/g = L/x0: a wedge without strands).
        The discrete H = 0 states (strands + a chain of zero-tension links whose projections
        alternate, with two slack links: a one-parameter family) are built directly by
        eqopt.solvers.zero_tension inside the equations back-end.
g - w   f_n = cos a (g - w |cos a|), f_t = g sin a (wind has no tangential part);
        T - g y and T cos a / (g - w cos a) = K are constant on every arc (cos a > 0), so every arc is
        a catenary with T = K g (sec a - w/g).  T = 0 only at a downward kink whose sides leave at
        -+theta_w (cos theta_w = g/w; near it the linearised slope equation is regular).  Hanging
        arcs (K > 0) are steeper than theta_w, inverted ones (K < 0) flatter: the kinked V of two
        catenary arcs exists for EVERY w/g > 1 (hanging arcs for w/g < L/x0, straight legs at
        w/g = L/x0, inverted arcs above; verified discretely at N = 50 ... 200).  So inside the exact
        range (1, cosh z) the string is KINKED, not without equilibrium, and above cosh z the kinked V
        coexists with the smooth inverted catenary.  No zero-tension segments (f_t = g sin a vanishes
        only where f_n does not).
g - h   f_n = g cos a - h, f_t = g sin a.  Near a point where T -> 0 at slope -theta_h
        (cos theta_h = h/g) the linearised slope equation d(delta)/ds = delta / (s_k - s) makes every
        curved approach diverge: only straight legs reach T = 0, i.e. the downward wedge, at the
        single ratio h/g = x0/L.  Between x0/L and the exact range's upper end there is no smooth and
        no kinked state; the string's answer is a self-contact state (the paper's double strand).

:func:`theory_statement` returns these facts as a :class:`TheoryStatement` (the regimes allowed);
:func:`candidate_starts` builds the non-smooth shapes as start states (nodes and link tensions) for
the discrete solver, used before a verdict says no equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .result import Regime
from .theory.double_strand import double_strand, staggered_nodes
from .theory.limiting import polyline_nodes
from .theory.pairs import identify_pair
from .theory.ranges import catenary_parameter, nonsmooth_range

__all__ = ["TheoryStatement", "theory_statement", "candidate_starts", "Candidate"]


@dataclass(frozen=True)
class TheoryStatement:
    """What the continuum theory allows for a scene: ``allowed`` regimes of the string (a verdict
    must be one of them), with the reason and the source (exact range, family analysis)."""

    pair: str
    ratio: float
    length_ratio: float
    allowed: tuple[Regime, ...]
    reason: str

    @property
    def decides(self) -> bool:
        """The theory names exactly one regime."""
        return len(self.allowed) == 1

    def as_dict(self) -> dict:
        return {"pair": self.pair, "ratio": self.ratio, "length_ratio": self.length_ratio,
                "allowed": [r.value for r in self.allowed], "reason": self.reason}


@dataclass(frozen=True)
class Candidate:
    """A non-smooth start: ``nodes`` (N+1, 2) and link ``tension`` (N,) in the scene's units."""

    name: str
    nodes: np.ndarray
    tension: np.ndarray


#: the g - w candidate's name inside (1, cosh z): the continuum's kinked V (:func:`candidate_starts`)
KINKED_V = "V of two bent legs ending at theta_w"
#: the g - h candidate's name where the continuum double strand exists (:func:`candidate_starts`)
DOUBLE_STRAND = "continuum double strand, strands staggered"
#: points of the continuum double strand's half sampled before its nodes are laid (>> any N)
STRAND_SAMPLES = 2000
#: a double strand needs a fold node and two strand nodes at least
MIN_STRAND_NODES = 4
#: ... and a strand of this many links: shorter (h/g -> x0/L), the lumped state is the wedge's fold held by a
#: contact or none, which the V reaches robustly; measured (tent, N = 30, 31, 50, h/g = 0.7 ... 1.6, starts
#: perturbed by 0 ... 1e-8): the staggered strand and the V end on one state where the strand is > 0.85 l, on
#: different ones (each reached from every perturbation) at 0.1 - 0.5 l
STRAND_MIN_LINKS = 1.0

#: Relative band around a range end inside which the theory is not used (the end itself is a
#: limiting geometry: the discrete answer there depends on which side N falls).
THEORY_END_BAND = 1e-3


@lru_cache(maxsize=64)
def _h_upper(length_ratio: float) -> float:
    return nonsmooth_range("h", length_ratio, exact=True).upper


def _below_h_upper(lam: float, length_ratio: float) -> bool | None:
    """Whether ``lam`` lies below the g - h exact range's upper end (False: above), as the statement needs it;
    None within THEORY_END_BAND of it.  Decided from :func:`eqopt.theory.arch.pressure_arch_bracket`
    (lo <= upper <= hi, the continuation to the fold without the end's bisection: ~0.14 s instead of ~0.35 s at
    L/x0 = 1.5) wherever ``lam`` is more than the band outside the bracket (the answer of the exact end is then
    implied: |lam - upper| > band for every upper in it); the exact end only inside or near the bracket."""
    from .theory.arch import pressure_arch_bracket
    lo, hi = pressure_arch_bracket(length_ratio)
    pad = THEORY_END_BAND * max(abs(hi), 1.0)   # >= the band of _near at any upper in [lo, hi]
    if lam < lo - pad:
        return True
    if lam > hi + pad:
        return False
    upper = _h_upper(length_ratio)
    return None if _near(lam, upper) else bool(lam < upper)


def _near(a: float, b: float) -> bool:
    return abs(a - b) <= THEORY_END_BAND * max(abs(b), 1.0)


def _free_level(scene) -> bool:
    return (not scene.all_obstacles) and scene.span[1] == 0.0 and scene.span[0] > 0.0


def theory_statement(scene) -> TheoryStatement | None:
    """The regimes the continuum theory allows for ``scene``, or None where it does not decide
    (other loads, y0 != 0, obstacles, a ratio within THEORY_END_BAND of a range end)."""
    if not _free_level(scene):
        return None
    r = scene.length / scene.span[0]
    load = scene.load
    kinds = {t.kind for t in load.terms}
    if kinds == {"g"} and load.intensity("g") > 0:
        return TheoryStatement("g", 0.0, r, (Regime.SMOOTH,), "gravity alone: the catenary, T >= H > 0")
    pair = identify_pair(load)
    if pair is None:
        return None
    lam, k = pair.ratio, pair.kind
    S, K, D, C = Regime.SMOOTH, Regime.KINKED, Regime.DEGENERATE, Regime.SELF_CONTACT
    if k == "p":
        ends = (1.0, r)
        if any(_near(lam, e) for e in ends):
            return None
        if 1.0 < lam < r:
            return TheoryStatement("g-p", lam, r, (D,), "inside the exact range [1, L/x0]: no smooth state; "
                                   "vertical strands + zero-tension legs at +-theta_p (a continuum)")
        return TheoryStatement("g-p", lam, r, (S,), "outside the exact range [1, L/x0]: the smooth "
                               + ("sag" if lam < 1 else "arch") + " (closed form), no zero-tension state")
    if k == "w":
        top = math.cosh(catenary_parameter(r))
        if any(_near(lam, e) for e in (1.0, r, top)):
            return None
        if lam < 1.0:
            return TheoryStatement("g-w", lam, r, (S,), "w/g < 1: the hanging catenary (closed form), no "
                                   "critical root for a kink")
        if lam < top:
            return TheoryStatement("g-w", lam, r, (K,), f"1 < w/g < cosh z = {top:.6g}: no smooth state "
                                   "(exact range); two catenary arcs meet at a downward kink at +-theta_w")
        return TheoryStatement("g-w", lam, r, (S, K), f"w/g > cosh z = {top:.6g}: the inverted catenary, and "
                               "the kinked V of two catenary arcs")
    lower = 1.0 / r
    if _near(lam, lower):
        return None
    if lam < lower:
        return TheoryStatement("g-h", lam, r, (S,), "h/g < x0/L (Theorem 1): the smooth sag; no kinked "
                               "state (only straight legs reach T = 0: the wedge at h/g = x0/L alone)")
    below = _below_h_upper(lam, r)
    if below is None:
        return None
    if below:
        return TheoryStatement("g-h", lam, r, (C,), "inside the exact range: no smooth and no kinked state; "
                               "the double strand in self-contact")
    return TheoryStatement("g-h", lam, r, (S, C), "above the exact range: the smooth arch, and the "
                           "self-contact branch may persist (snap-through)")


def _tension_from_height(scene, nodes: np.ndarray) -> np.ndarray:
    """T = g (y - y_min) at the link midpoints: T' = g sin a holds for every pair's non-smooth state
    where T > 0 (the second load has no tangential part on a strand or on a theta_w leg)."""
    g = scene.load.intensity("g")
    mid = 0.5 * (nodes[1:, 1] + nodes[:-1, 1])
    return g * (mid - float(np.min(nodes[:, 1])))


def _bent_v(x0: float, L: float, theta: float):
    """Vertices of a symmetric downward V whose halves are two straight pieces, the inner one at slope
    theta (the kink's side), the outer one flatter (L/x0 < sec theta: inverted arcs) or steeper."""
    X, S = 0.5 * x0, 0.5 * L
    sec_t = 1.0 / math.cos(theta)
    beta = 0.5 * theta if S / X < sec_t else 0.5 * (theta + 0.5 * math.pi)
    sec_b = 1.0 / math.cos(beta)
    if abs(sec_t - sec_b) < 1e-12:
        return None
    u = (S - X * sec_b) / (sec_t - sec_b)
    if not 0.0 <= u <= X:
        return None
    y1 = -(X - u) * math.tan(beta)
    yk = y1 - u * math.tan(theta)
    return [(0.0, 0.0), (X - u, y1), (X, yk), (x0 - (X - u), y1), (x0, 0.0)]


def candidate_starts(scene) -> list[Candidate]:
    """Non-smooth start states the continuum allows for ``scene`` (see the module docstring):
    g - p: strands + upward and downward V of +-theta_p legs (T = 0 on the legs); g - w: a V of two
    bent legs ending at theta_w; g - h: the continuum double strand (:mod:`eqopt.theory.double_strand`) laid on
    the links with its strands staggered (:func:`~eqopt.theory.double_strand.staggered_nodes`) where it exists,
    otherwise (and for p, w outside those ranges) the plain downward V of length L.  Empty off the pairs."""
    if not _free_level(scene):
        return []
    pair = identify_pair(scene.load)
    if pair is None:
        return []
    x0, L, N = scene.span[0], scene.length, scene.segments
    out = []
    lam = pair.ratio
    if pair.kind == "p" and 1.0 < lam <= L / x0:
        depth = 0.5 * (L - x0 * lam)
        rise = 0.5 * x0 * math.sqrt(lam * lam - 1.0)  # (x0/2) tan theta_p, cos theta_p = g/p
        for sense in (1.0, -1.0):
            v = [(0.0, 0.0), (0.0, -depth), (0.5 * x0, -depth + sense * rise), (x0, -depth), (x0, 0.0)]
            nodes = polyline_nodes(v, N)
            mid_y = 0.5 * (nodes[1:, 1] + nodes[:-1, 1])
            leg = np.abs(np.diff(nodes[:, 0])) > 1e-12 * x0
            T = np.where(leg, 0.0, scene.load.intensity("g") * np.maximum(mid_y + depth, 0.0))
            out.append(Candidate(f"strands + {'up' if sense > 0 else 'down'}ward V of legs at theta_p", nodes, T))
        return out
    if pair.kind == "w" and lam > 1.0:
        v = _bent_v(x0, L, math.acos(1.0 / lam))
        if v is not None:
            nodes = polyline_nodes(v, N)
            out.append(Candidate(KINKED_V, nodes, _tension_from_height(scene, nodes)))
            return out
    strand = double_strand(lam, 1.0, L / x0) if pair.kind == "h" and N >= MIN_STRAND_NODES else None
    if strand is not None and strand.strand * x0 >= STRAND_MIN_LINKS * scene.link_length:
        # the continuum double strand laid as the lumped one sits (strands staggered): the plain V is a
        # knife-edge start (mirror-symmetric, where the lumped double strand is not: tent h/g = 1.6, N = 30,
        # perturbed by 1e-14 its equations and NLP solves end at their iteration limits; this one is solved
        # by the equations back-end in 11 iterations under perturbations of 1e-14 ... 1e-8)
        nodes = x0 * staggered_nodes(strand.half(STRAND_SAMPLES), N, scene.link_length / x0)
        out.append(Candidate(DOUBLE_STRAND, nodes, _tension_from_height(scene, nodes)))
        return out
    half = math.sqrt(max(0.25 * L * L - 0.25 * x0 * x0, 0.0))
    nodes = polyline_nodes([(0.0, 0.0), (0.5 * x0, -half), (x0, 0.0)], N)
    out.append(Candidate("downward V of length L", nodes, _tension_from_height(scene, nodes)))
    return out
