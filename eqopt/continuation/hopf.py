r"""Hopf (flutter) points along a traced branch: the linearised bead dynamics and where it starts to oscillate.

**The linearisation.**  The paper's bead model (:mod:`eqopt.dynamics.model`) gives every bead the mass of one
link, ``m = l`` (unit line density, lengths in x0, loads in |g|, time in ``sqrt(rho x0 / |g|)``) and the
damping ``-gamma m v`` (mass-proportional, ``DynamicsOptions.damping``).  In the limit of its stiff springs
(EA -> infinity: the inextensible string the traces follow) the small motions about an equilibrium keep the
active links' lengths (and active contacts) to first order: with ``Z`` an orthonormal basis of the tangent
space of the active constraints and ``K = -dF/dr - sum_k lambda_k Hess g_k`` the linearised restoring
stiffness (:func:`eqopt.stability.reduced_stiffness`: the load Jacobian ``dF/dr`` is NOT symmetric for the
follower loads p and w)

    m q'' + gamma m q' + Kr q = 0,        Kr = Z^T K Z.

Uniform masses and mass-proportional damping make ``Z^T M Z = m I`` and ``Z^T C Z = gamma m I``, so the
quadratic eigenproblem decouples in the eigenvectors of Kr exactly: with ``nu`` an eigenvalue of ``Kr / m``,
``s^2 + gamma s + nu = 0``.  Conservative loads (g, h) make ``Kr`` symmetric: ``nu`` real, ``s`` real or
with real part ``-gamma / 2``: the only crossing of the imaginary axis is ``nu`` through 0 (a fold or branch
point, s = 0) - no Hopf point can occur.

**The test functions** along the branch (``hopf_scan``):

* damped (``damping`` > 0, the bead model's own by default): ``max Re s`` over all eigenvalues; a sign change
  is a crossing of the imaginary axis, a Hopf point when the crossing pair has ``Im s != 0`` (else s = 0: a
  divergence, the trace's fold or branch point, not reported as Hopf);
* undamped (``damping=0``): ``s = +- sqrt(-nu)`` lies on the imaginary axis while every ``nu`` is real and
  positive; flutter starts where two real ``nu`` meet and leave the real axis as a complex pair (frequency
  coalescence; Ziegler's circulatory flutter).  Test function: ``min_k Re (nu_{k+1} - nu_k)^2`` over the
  ``nu`` sorted by real part, relative to the pair's ``max |nu|^2`` - the squared gap of the closest pair, positive while
  they are real and distinct, ``-4 (Im nu)^2`` once they are a complex pair, zero at the coalescence.

A sign change between two points of the trace is located by regula falsi in the parameter
(:func:`~eqopt.continuation.locate.bracket_root`), each evaluation an equilibrium re-solved at fixed
parameter from the interpolated bracketing states (Newton on the active links); the frequency reported is
``Im s`` at the crossing (damped) or ``sqrt(nu)`` of the coalescing pair (undamped).  States with
self-contacts or obstacle contacts are scanned, but their crossings are only bracketed, not located.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from .. import tolerances as tol
from ..dynamics.model import load_scale
from ..dynamics.linear import COMPLEX_RTOL, Linearisation, bead_linearisation
from ..dynamics.options import DynamicsOptions
from ..result import Equilibrium
from ..solvers.newton import NewtonOptions, solve_constraints
from ..stability import reduced_stiffness
from .bordered import Family
from .branches import TraceResult
from .locate import bracket_root
from .sweeps import scene_at

__all__ = ["linearise", "LinearModel", "hopf_scan", "HopfScan", "HopfPoint", "HopfKind", "IMAG_RTOL", "COMPLEX_RTOL"]

#: an eigenvalue s counts as real (a divergence crossing, not Hopf) when |Im s| is below this times the
#: largest |s| of the spectrum: round-off of the dense eigensolver is ~1e-13 relative, an oscillatory
#: crossing has |Im s| = omega of the order of the lowest frequencies (>= 1e-3 relative at N <= 400)
IMAG_RTOL = 1e-8
#: the undamped onset is bisected to this width in the parameter (relative to max(1, |value|))
BISECT_RTOL = 1e-9
_RESOLVE = NewtonOptions(max_iter=20)


class LinearModel(str, Enum):
    INEXTENSIBLE = "inextensible limit (constrained linearisation)"
    BEAD = "bead model (its springs, at its own equilibrium)"


class HopfKind(str, Enum):
    DAMPED = "Hopf point (a complex pair crosses the imaginary axis, bead-model damping)"
    UNDAMPED = "flutter onset (undamped: two frequencies coalesce into a complex pair)"


def linearise(eq: Equilibrium, damping: float = 0.0) -> Linearisation:
    """The linearised bead dynamics about ``eq`` with damping rate ``damping`` (0: undamped)."""
    if not (np.isfinite(damping) and damping >= 0):
        raise ValueError(f"damping must be a finite number >= 0, got {damping!r}")
    Kr, _info, Z = reduced_stiffness(eq)
    from ..solvers.base import DiscreteProblem
    q_s = DiscreteProblem.from_scene(eq.scene).load_unit    # reduced_stiffness's load unit
    m = eq.scene.length / (eq.scene.segments * eq.scene.x0)  # one link's mass (unit line density)
    return Linearisation(m, float(damping), Kr * (q_s / load_scale(eq.scene)), Z)


@dataclass(frozen=True, eq=False)
class HopfPoint:
    """A located (or bracketed) crossing: the parameter ``value``, ``frequency`` omega (time unit
    sqrt(rho x0 / |g|)), ``accuracy`` the bracket width, ``damping`` the rate it was found with."""

    kind: HopfKind
    value: float
    frequency: float
    accuracy: float
    damping: float
    bracket: tuple[float, float]
    located: bool
    mode: np.ndarray | None = field(default=None, repr=False)
    equilibrium: Equilibrium | None = field(default=None, repr=False)


@dataclass(frozen=True, eq=False)
class HopfScan:
    """The test functions along a trace and the crossings found (``damping`` says which system)."""

    trace: TraceResult
    damping: float
    model: LinearModel
    values: np.ndarray          # the parameter at each trace point
    growth_rate: np.ndarray     # max Re s at each point
    max_imag_nu: np.ndarray     # max |Im nu| / max |nu| at each point (0: all real)
    points: tuple[HopfPoint, ...]
    divergences: tuple[float, ...]   # parameter brackets' mid-values where a real s crosses 0 (folds / branch points)

    @property
    def test_function(self) -> np.ndarray:
        """The damped test (max Re s) or the undamped one (+1: every nu real, -1: a complex pair)."""
        return self.growth_rate if self.damping > 0 else np.where(self.max_imag_nu > COMPLEX_RTOL, -1.0, 1.0)

    @property
    def found(self) -> bool:
        return bool(self.points)


def _resolve(tr: TraceResult, value: float, a: Equilibrium, va: float, b: Equilibrium, vb: float) -> Equilibrium | None:
    """The equilibrium at ``value`` from states ``a`` (at ``va``) and ``b`` (at ``vb``) interpolated to it
    (Newton on the active links at fixed parameter); None for contact states or when Newton fails."""
    if a is None or b is None or a.contacts or a.obstacle_contacts or b.contacts or b.obstacle_contacts:
        return None
    f = 0.0 if vb == va else (value - va) / (vb - va)
    fam = Family(tr.scene, tr.parameter)
    prob, cons = fam.at(value)
    x0, N = tr.scene.x0, prob.N
    nodes = ((1 - f) * a.nodes + f * b.nodes) / x0
    lam = np.zeros(cons.size)
    lam[:N] = ((1 - f) * a.tension + f * b.tension) / (fam.q * x0)
    active = np.zeros(cons.size, dtype=bool)
    active[:N] = np.hypot(*np.diff(a.nodes / x0, axis=0).T) >= prob.l * (1 - tol.SLACK_RTOL)
    r, lam, run = solve_constraints(prob, cons, nodes, lam, active, _RESOLVE)
    if not run.converged:
        return None
    return replace(a, scene=scene_at(tr.scene, tr.parameter, value), nodes=r * x0, tension=lam[:N] * fam.q * x0)


def hopf_scan(tr: TraceResult, damping: float | None = None, *, model: "LinearModel | str" = None,
              options: DynamicsOptions | None = None, locate: bool = True) -> HopfScan:
    """The Hopf / flutter test function along ``tr`` and its located crossings (module docstring).

    ``damping``: None - the bead model's own (``options.damping``, default 2); 0 - undamped (flutter onset by
    frequency coalescence); any rate >= 0.  ``model``: :attr:`LinearModel.INEXTENSIBLE` (default: the
    constrained linearisation, the stiff-spring limit) or :attr:`LinearModel.BEAD` (the bead model with the
    springs of ``options``, at its own equilibrium next to each traced one).
    """
    if not isinstance(tr, TraceResult):
        raise ValueError(f"tr must be a TraceResult of eqopt.continuation.trace, got {type(tr).__name__}")
    model = LinearModel.INEXTENSIBLE if model is None else LinearModel(model)
    options = DynamicsOptions() if options is None else options
    gamma = options.damping if damping is None else float(damping)
    if not (np.isfinite(gamma) and gamma >= 0):
        raise ValueError(f"damping must be a finite number >= 0, got {damping!r}")

    def lin(eq):
        if model is LinearModel.INEXTENSIBLE:
            return linearise(eq, gamma)
        try:
            return bead_linearisation(eq.scene, eq.nodes, options, gamma)[0]
        except RuntimeError:
            return None

    lins = [None if p.equilibrium is None else lin(p.equilibrium) for p in tr.points]
    vals = tr.column("value")
    rate = np.array([np.nan if L is None else L.growth_rate() for L in lins])
    imag = np.array([np.nan if L is None else _imag(L) for L in lins])
    f = np.array([np.nan if L is None else _test(L, gamma) for L in lins])
    kind = HopfKind.DAMPED if gamma > 0 else HopfKind.UNDAMPED
    points, divergences = [], []
    for i in range(len(vals) - 1):
        if not (np.isfinite(f[i]) and np.isfinite(f[i + 1])) or (f[i] > 0) == (f[i + 1] > 0):
            continue
        found = _locate(tr, i, gamma, lin, f[i]) if locate else None
        crossing = _crossing(lins[i], lins[i + 1], None if found is None else found[3], gamma)
        if crossing is None:   # a real eigenvalue through 0 (damped test): a fold or branch point of the trace
            divergences.append(0.5 * (vals[i] + vals[i + 1]))
            continue
        omega, mode = crossing
        if found is None:
            points.append(HopfPoint(kind, 0.5 * (vals[i] + vals[i + 1]), omega, abs(vals[i + 1] - vals[i]), gamma,
                                    (vals[i], vals[i + 1]), False, mode))
        else:
            points.append(HopfPoint(kind, found[0], omega, found[2], gamma, (vals[i], vals[i + 1]), True, mode,
                                    found[1]))
    return HopfScan(tr, gamma, model, vals, rate, imag, tuple(points), tuple(divergences))


def _imag(L: Linearisation) -> float:
    nu = L.nu
    return float(np.max(np.abs(nu.imag) / np.maximum(np.abs(nu), 1e-300), initial=0.0))


def _test(L: Linearisation, gamma: float) -> float:
    """The damped test (max Re s) or the undamped one (+1: every nu real, -1: a complex pair)."""
    if gamma > 0:
        return L.growth_rate()
    return 1.0 if L.flutter_pair() is None else -1.0


def _locate(tr, i, gamma, lin, fa):
    """(value, equilibrium, width, linearisation) of the test function's root between points i and i + 1.

    Each evaluation starts Newton from the two nearest states already solved on either side (the bracketing
    trace points at first), interpolated: the bracket shrinks, so the start improves with it.  None for
    contact states or when a re-solve fails at the start."""
    va, vb = tr.points[i].value, tr.points[i + 1].value
    solved = {0.0: tr.points[i].equilibrium, 1.0: tr.points[i + 1].equilibrium}
    fb = _test(lin(solved[1.0]), gamma) if solved[1.0] is not None else None
    if fb is None:
        return None

    def f(s):
        lo = max(k for k in solved if k <= s)
        hi = min(k for k in solved if k >= s)
        value = va + s * (vb - va)
        eq = _resolve(tr, value, solved[lo], va + lo * (vb - va), solved[hi], va + hi * (vb - va))
        L = None if eq is None else lin(eq)
        if L is None:
            return None
        solved[s] = eq
        return _test(L, gamma), (eq, L)

    if f(0.0) is None:
        return None
    out = bracket_root(f, 0.0, 1.0, fa, fb) if gamma > 0 else \
        _bisect(f, fa, BISECT_RTOL * max(1.0, abs(va)) / max(abs(vb - va), 1e-300))
    if out is None or out[1] is None:
        return None
    s, (eq, L), width = out
    return va + s * (vb - va), eq, abs(width * (vb - va)), L


def _bisect(f, fa, width):
    """Bisection of a sign-valued f on [0, 1] (f(0) has the sign of ``fa``) to ``width``: (s, payload, width)
    at the end of the bracket where f has the other sign (past the onset), or None."""
    a, b, best = 0.0, 1.0, None
    while b - a > width:
        m = 0.5 * (a + b)
        out = f(m)
        if out is None:
            break
        if (out[0] > 0) == (fa > 0):
            a = m
        else:
            b, best = m, (m, out[1])
    return None if best is None else (best[0], best[1], b - a)


def _crossing(la: Linearisation | None, lb: Linearisation | None, L: Linearisation | None, gamma: float):
    """(omega, mode) of the crossing pair at the located point (``L``; else the bracketing points'), or None
    for a real crossing (damped test only)."""
    L = L if L is not None else (la if la is not None else lb)
    if gamma > 0:
        s = L.eigenvalues()
        k = int(np.argmin(np.abs(s.real)))
        if abs(s[k].imag) <= IMAG_RTOL * max(float(np.max(np.abs(s))), 1e-300):
            return None
        nu = L.nu
        j = int(np.argmin(np.abs(nu - (-s[k] * s[k] - gamma * s[k]))))
        return float(abs(s[k].imag)), L.mode(j)
    k = L.flutter_pair()
    if k is None:   # the real side of the bracket: the other end's pair
        L = lb if L is la else la
        k = L.flutter_pair()
    nu = L.nu
    return float(np.sqrt(max(nu[k].real, 0.0))), L.mode(k)
