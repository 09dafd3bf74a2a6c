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
  coalescence; Ziegler's circulatory flutter).  Test: +1 while every ``nu`` is real (|Im nu| <= COMPLEX_RTOL
  |nu|) and positive, -1 otherwise, bisected; the crossing is a flutter onset when the unstable side has a
  complex pair, else a divergence (a real nu through 0).

A sign change between two points of the trace is located by regula falsi (damped;
:func:`~eqopt.continuation.locate.bracket_root`) or bisection (undamped) in the fraction along the chord
between the two points, each evaluation a state of the traced branch on the hyperplane across the chord
there (the trace's bordered corrector: it stays on the traced branch, also near a fold); the frequency reported is
``Im s`` at the crossing (damped) or ``sqrt(Re nu)`` of the coalescing pair (undamped).  Each crossing
carries ``sensitivity`` (how far round-off-size perturbations move the growth rate: near the g - p wedge the
non-symmetric K is nearly defective, eigenvector condition numbers up to 1e16) and ``uncertainty`` (that
spread over the rate's slope: how far round-off can move the crossing).  States with self-contacts or
obstacle contacts are located the same way, their contact forces unknowns of the corrector, when the step's
two ends share the active set; a crossing in a step where it changes (a contact or slack event inside the
step) is only bracketed.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np

from .. import tolerances as tol
from ..dynamics.linear import COMPLEX_RTOL, Linearisation, bead_linearisation, link_mass, stiffness_to_nu
from ..dynamics.options import DynamicsOptions
from ..result import Equilibrium, ObstacleContacts, obstacle_contact_arrays
from ..solvers.newton import NewtonOptions, iterate
from ..stability import reduced_stiffness
from .bordered import Bordered, Family, weights
from .events import contact_multipliers
from .branches import TraceResult
from .locate import bracket_root
from .sweeps import parameter_value, scene_at

__all__ = ["linearise", "LinearModel", "hopf_scan", "HopfScan", "HopfPoint", "HopfKind", "IMAG_RTOL", "COMPLEX_RTOL"]

#: an eigenvalue s counts as real (a divergence crossing, not Hopf) when |Im s| is below this times the
#: largest |s| of the spectrum: round-off of the dense eigensolver is ~1e-13 relative, an oscillatory
#: crossing has |Im s| = omega of the order of the lowest frequencies (>= 1e-3 relative at N <= 400)
IMAG_RTOL = 1e-8
#: the undamped onset is bisected to this width in chord fraction between two trace points (steps of ~0.01
#: in the parameter: ~1e-11 there, far below the onset's sensitivity to the discretisation)
BISECT_STEP = 1e-9
#: the chord states' corrector (started on the chord between two converged trace points: 2-5 steps)
_RESOLVE = NewtonOptions(max_iter=20)
#: a crossing counts as reliable when round-off-size perturbations of the spectrum (which move the growth rate
#: by ~1e-12 for a well-conditioned spectrum, by 1e-4 .. 0.3 near a nearly defective cluster) move it by less
#: than this fraction of the bracketing trace step
RELIABLE_FRACTION = 0.1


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
    m = link_mass(eq.scene)
    return Linearisation(m, float(damping), Kr * (stiffness_to_nu(eq.scene) * m), Z)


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
    #: spread of max Re s at the point under round-off-size perturbations (Linearisation.sensitivity)
    sensitivity: float = 0.0
    mode: np.ndarray | None = field(default=None, repr=False)
    equilibrium: Equilibrium | None = field(default=None, repr=False)

    #: how far round-off can move the crossing: sensitivity / |d(max Re s)/d parameter| over the bracket
    uncertainty: float = 0.0

    @property
    def reliable(self) -> bool:
        """Whether round-off leaves the crossing inside a tenth of its bracket (RELIABLE_FRACTION): near a
        cluster of nearly defective eigenvalues it does not, and the location is only known to ``uncertainty``."""
        return self.uncertainty <= RELIABLE_FRACTION * abs(self.bracket[1] - self.bracket[0])


@dataclass(frozen=True, eq=False)
class HopfScan:
    """The test functions along a trace and the crossings found (``damping`` says which system)."""

    trace: TraceResult
    damping: float
    model: LinearModel
    values: np.ndarray          # the parameter at each trace point
    growth_rate: np.ndarray     # max Re s at each point
    max_imag_nu: np.ndarray     # max |Im nu| / |nu| at each point (0: all real)
    sensitivity: np.ndarray     # spread of max Re s under round-off-size perturbations at each point
    points: tuple[HopfPoint, ...]
    divergences: tuple[float, ...]   # parameter brackets' mid-values where a real s crosses 0 (folds / branch points)

    @property
    def test_function(self) -> np.ndarray:
        """The damped test (max Re s) or the undamped one (+1: every nu real, -1: a complex pair)."""
        return self.growth_rate if self.damping > 0 else np.where(self.max_imag_nu > COMPLEX_RTOL, -1.0, 1.0)

    @property
    def found(self) -> bool:
        return bool(self.points)


class _Chord:
    """States on the traced branch between points i and i + 1: the trace's bordered corrector
    (:class:`~eqopt.continuation.bordered.Bordered`) on the hyperplane through ``(1 - s) u_i + s u_{i+1}``
    normal to the chord, so that the located point stays on the traced branch (also through a fold, where
    a re-solve at fixed parameter could land on another branch).  The two points' active sets (taut links,
    self-contact pairs, obstacle contacts) must be the same, with their multipliers unknowns of the corrector;
    ``ok`` False otherwise (the active set changes inside the step: the crossing stays bracketed)."""

    def __init__(self, tr: TraceResult, i: int):
        self.tr = tr
        a, b = tr.points[i].equilibrium, tr.points[i + 1].equilibrium
        self.a = a
        pattern = None if a is None or b is None else _pattern(a)
        self.ok = pattern is not None and pattern == _pattern(b)
        if not self.ok:
            return
        pairs = np.array(sorted(pattern[1]), dtype=int).reshape(-1, 2)
        self.fam = Family(tr.scene, tr.parameter, pairs if pairs.size else None)
        prob, cons = self.fam.at(tr.points[i].value)
        self.active = np.zeros(cons.size, dtype=bool)
        self.active[:prob.N] = pattern[0]
        #: rows of a's contacts (its pairs, then its obstacle nodes, in a's order): the same at every value
        self.contact_rows = contact_multipliers(cons, a, 1.0)[0]
        self.active[self.contact_rows] = True
        self.ua, self.ub = (self._u(e, p.value) for e, p in ((a, tr.points[i]), (b, tr.points[i + 1])))
        self.w = weights(self.ua.size)
        d = self.ub - self.ua
        self.t = d / max(float(np.sqrt(np.sum(self.w * d * d))), 1e-300)

    def _u(self, eq, value):
        cons = self.fam.at(value)[1]
        sysm = self.fam.system(value, self.active)
        unit = self.fam.q * self.tr.scene.x0
        lam = np.zeros(cons.size)
        lam[:cons.N] = np.asarray(eq.tension, float) / unit
        rows, vals = contact_multipliers(cons, eq, unit)
        lam[rows] = vals
        return np.append(sysm.pack(np.asarray(eq.nodes, float) / self.tr.scene.x0, lam[sysm.rows]), value)

    def state(self, s: float) -> Equilibrium | None:
        """The branch's equilibrium on the hyperplane at chord fraction ``s`` (None if the corrector fails)."""
        pred = (1 - s) * self.ua + s * self.ub
        run = iterate(Bordered(self.fam, self.active, pred, self.t, self.w), pred, _RESOLVE)
        if not run.converged:
            return None
        value = float(run.z[-1])
        sysm = self.fam.system(value, self.active)
        nodes, T = sysm.unpack(run.z[:-1])[:2]
        x0, unit = self.tr.scene.x0, self.fam.q * self.tr.scene.x0
        tension = np.zeros(sysm.N)
        tension[sysm.taut] = T
        eq = replace(self.a, scene=scene_at(self.tr.scene, self.tr.parameter, value), nodes=nodes * x0,
                     tension=tension * unit)
        if not self.contact_rows.size:
            return eq
        # the contact forces enter the linearisation (their constraints' curvature): the corrector's multipliers
        lam = np.zeros(self.active.size)
        lam[sysm.rows] = sysm.multipliers(run.z[:-1])
        forces = lam[self.contact_rows] * unit
        n = len(self.a.contacts)
        contacts = tuple(replace(c, force=float(f)) for c, f in zip(self.a.contacts, forces[:n]))
        node, k, _f, direction = obstacle_contact_arrays(self.a.obstacle_contacts)
        # (the directions are the end point's: the linearisation reads only nodes, obstacles and forces)
        touching = ObstacleContacts(node, k, forces[n:], direction) if node.size else self.a.obstacle_contacts
        return replace(eq, contacts=contacts, obstacle_contacts=touching)


def _pattern(eq: Equilibrium) -> tuple:
    """(taut links mask as a tuple, self-contact pairs, obstacle contacts (node, obstacle)) of a state."""
    sc = eq.scene
    l = sc.length / sc.segments
    taut = tuple(bool(v) for v in np.hypot(*np.diff(np.asarray(eq.nodes, float), axis=0).T) >= l * (1 - tol.SLACK_RTOL))
    pairs = frozenset((min(c.i, c.j), max(c.i, c.j)) for c in eq.contacts)
    node, k = obstacle_contact_arrays(eq.obstacle_contacts)[:2]
    return taut, pairs, frozenset(zip(node.tolist(), k.tolist()))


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
    spread = np.array([np.nan if L is None else L.sensitivity() for L in lins])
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
        slope = abs(rate[i + 1] - rate[i]) / max(abs(vals[i + 1] - vals[i]), 1e-300)
        if found is None:
            points.append(HopfPoint(kind, 0.5 * (vals[i] + vals[i + 1]), omega, abs(vals[i + 1] - vals[i]), gamma,
                                    (vals[i], vals[i + 1]), False, float(max(spread[i], spread[i + 1])), mode,
                                    None, float(max(spread[i], spread[i + 1])) / max(slope, 1e-300)))
        else:
            sens = found[3].sensitivity()
            points.append(HopfPoint(kind, found[0], omega, found[2], gamma, (vals[i], vals[i + 1]), True, sens,
                                    mode, found[1], sens / max(slope, 1e-300)))
    return HopfScan(tr, gamma, model, vals, rate, imag, spread, tuple(points), tuple(divergences))


def _imag(L: Linearisation) -> float:
    nu = L.nu
    return float(np.max(np.abs(nu.imag) / np.maximum(np.abs(nu), 1e-300), initial=0.0))


def _test(L: Linearisation, gamma: float) -> float:
    """The damped test (max Re s) or the undamped one (+1: every nu real and positive - neutral oscillations;
    -1: a complex pair or a nu <= 0)."""
    if gamma > 0:
        return L.growth_rate()
    return 1.0 if L.flutter_pair() is None and float(np.min(L.nu.real, initial=np.inf)) > 0 else -1.0


def _locate(tr, i, gamma, lin, fa):
    """(value, equilibrium, width, linearisation) of the test function's root between points i and i + 1.

    Evaluations are states of the traced branch on hyperplanes across the chord between the two points
    (:class:`_Chord`); None when the active set changes inside the step."""
    chord = _Chord(tr, i)
    b = tr.points[i + 1].equilibrium
    if not chord.ok:
        return None
    fb = _test(lin(b), gamma)

    def f(s):
        eq = chord.state(s)
        L = None if eq is None else lin(eq)
        return None if L is None else (_test(L, gamma), (eq, L))

    out = bracket_root(f, 0.0, 1.0, fa, fb) if gamma > 0 else _bisect(f, fa, BISECT_STEP)
    if out is None or out[1] is None:
        return None
    s, (eq, L), width = out
    va, vb = tr.points[i].value, tr.points[i + 1].value
    # the accuracy: the final bracket's width in chord fraction, times the step's parameter change
    return parameter_value(eq.scene, tr.parameter), eq, abs(width * (vb - va)), L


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
    # undamped: classify on the unstable side (the located state, else the bracketing point that is unstable)
    L = next((x for x in (L, la, lb) if x is not None and _test(x, 0.0) < 0), None)
    k = None if L is None else L.flutter_pair()
    if k is None:   # a real nu through 0: a divergence (a fold or branch point, or a pair back on the real axis)
        return None
    nu = L.nu
    return float(np.sqrt(max(nu[k].real, 0.0))), L.mode(k)
