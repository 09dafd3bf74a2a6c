r"""The symmetric smooth g - h arch family (y0 = 0, units x0 = g = 1) and where it stops being admissible.

Every admissible solution has an apex (a = 0, Lemma 1) and the ODE is reversible (f_n even, f_t odd
in a), so a solution is mirror-symmetric about its apex.  The symmetric arches are the half arms
from the apex, a(0) = 0, T(0) = tau, over s in [0, L/2] with x(L/2) = 1/2, and the load ratio
lambda = h/g as the unknown of that end condition:

    a_k = (J (cos a - lambda)/T)_k,   T_k = tau + (J sin a)_k,   int_0^{L/2} cos a ds = 1/2

(Chebyshev collocation on [0, L/2], eqopt.theory.chebyshev; Newton on the exact Jacobian, degree
doubled until the coefficients of a and T have decayed to ``collocation.TAIL_TOL``).  The family is
parametrised by the apex tension tau, from a nearly circular arch at large lambda downward; the
Newton matrix also gives d lambda / d tau (implicit function theorem), whose zero is the **fold**
(saddle-node) of the family: the smallest lambda any symmetric arch reaches.

Admissibility of a member (paper's definition): T > 0 and the whole curve (arm + mirror image)
is simple.  The mirror image meets the arm only on the axis x = 0, so the curve is simple iff the
arm itself is and it stays off the axis for s > 0.  Near the fold the arms are curled through
more than 300 degrees and cross themselves (e.g. L/x0 = 1.5), so the admissible part of the family
ends before the fold: at the **end of self-intersection** on the upper (larger tau) branch, found by
bisection in tau.  If the fold's arches are simple, the fold ends the range (open end).  The
lower branch beyond the fold curls further; it is scanned from the fold while its h/g is below
the upper branch's end (within a budget of solves, down to LOWER_BRANCH_SCAN of the fold's apex
tension at most) and reported admissible or not.  Near L/x0 = 1 the supports go nearly slack
before any fold; the family is then reported as ending by zero tension at its last member.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.sparse import csc_matrix

from . import chebyshev as cheb
from .bracket import brent_root
from .collocation import DEGREE, Collocated, Grid
from .smooth import self_intersects

__all__ = ["ArchBranchEnd", "ArchFamilyEnd", "pressure_arch_end", "pressure_arch_bracket", "arch_member",
           "ArchMember"]

#: A member is resolved when the last Chebyshev coefficients of a (rad) and T (relative) are
#: below this: lambda along the family is then good to ~1e-10, far below the differences
#: that matter (fold vs self-intersection end differ by ~1e-3).
ARCH_TAIL_TOL = 1e-11
#: Most elements of the half arm before a member counts as not solved.
ARCH_MAX_ELEMENTS = 64
#: Newton on the half-arm equations: residual tolerance and iteration cap.
ARCH_RESIDUAL_TOL = 1e-12
ARCH_MAX_NEWTON = 20
#: After a Newton step that cut the residual by this factor or more, the next step reuses the factorised
#: matrix (a chord step, as collocation.CHORD_CONTRACTION); a chord step gaining less than ARCH_STALL_FACTOR is
#: redone as a Newton step (the factorisation is ~80 % of a member's cost near the slack ends).
ARCH_CHORD_CONTRACTION = 1e-2
ARCH_STALL_FACTOR = 0.5
#: The family starts at this h/g: nearly a circular arc (gravity a small perturbation).
ARCH_LAMBDA_START = 4.0
#: Continuation step in log(tau) (shrunk on failure down to ARCH_MIN_STEP).
ARCH_LOG_STEP = 0.3
ARCH_MIN_STEP = 1e-4
#: Fold, self-intersection end and zero-tension end are located to this relative width in tau
#: (lambda is quadratic in tau at the fold, so lambda there is far more accurate).
ARCH_TAU_RTOL = 1e-9
#: The fold's apex tension is located to this relative width (lambda is stationary there).
FOLD_TAU_RTOL = 1e-7
#: Points on the half arm for the self-intersection and axis checks: the polyline's chords deviate
#: from the curve by kappa ds^2 / 8 (~1e-6 x0 for the curled arms, kappa ~ 60 / x0), which bounds
#: how precisely a self-contact can be located.
ARCH_CHECK_POINTS = 2001
#: The self-contact end is bisected in tau to this relative width (beyond the polyline's accuracy
#: it would only resolve the polyline).
CONTACT_TAU_RTOL = 1e-6
#: If the continuation cannot go on while min T < SLACK_FRACTION * (apex tension), the family is
#: reported as ending by zero tension at its last member (supports nearly slack: the ODE
#: a' = f_n/T is singular there).  The end is then known only to the last member's h/g.
SLACK_FRACTION = 0.02
#: The lower branch is scanned down to this fraction of the fold's apex tension.
LOWER_BRANCH_SCAN = 0.8
#: Step in log(tau) of that scan, and its budget of member solves (the nearly slack members
#: of short strings are expensive; ``lower_branch_scanned`` reports how far it got).
LOWER_BRANCH_STEP = 0.1
LOWER_BRANCH_MAX_SOLVES = 12


class ArchBranchEnd(str, Enum):
    SELF_CONTACT = "self-contact"
    ZERO_TENSION = "zero tension"
    FOLD = "fold of the branch"


@dataclass(frozen=True)
class ArchMember:
    """One symmetric arch: the half arm, collocated on elements ``breaks`` of [0, L/2]."""

    length_ratio: float
    tau: float
    ratio: float          # lambda = h/g
    dratio_dtau: float
    breaks: np.ndarray
    alpha: np.ndarray     # (K, n + 1) node values
    T: np.ndarray
    dalpha_dtau: np.ndarray
    dT_dtau: np.ndarray

    def curve(self) -> Collocated:
        half = 0.5 * self.length_ratio
        widths = np.diff(self.breaks)
        n = self.alpha.shape[1] - 1
        blocks = np.stack([cheb.integration_matrix(n, h) for h in widths])
        x = np.einsum("kij,kj->ki", blocks, np.cos(self.alpha))
        y = np.einsum("kij,kj->ki", blocks, np.sin(self.alpha))
        x += np.concatenate([[0.0], np.cumsum(x[:-1, -1])])[:, None]
        y += np.concatenate([[0.0], np.cumsum(y[:-1, -1])])[:, None]
        s = self.breaks[:-1, None] + cheb.nodes(n, 1.0)[None, :] * widths[:, None]
        return Collocated(half, self.breaks, s, self.alpha, self.T, x, y, 0.0, 0)

    def arm(self, points: int = ARCH_CHECK_POINTS):
        """(s, x, y, alpha, T) of the half arm at ``points`` equally spaced arc lengths."""
        s = np.linspace(0.0, 0.5 * self.length_ratio, points)
        x, y, a, t = self.curve().evaluate(s)
        return s, x, y, a, t

    @property
    def min_tension(self) -> float:
        return float(np.min(self.T))

    @functools.cached_property   # (5 ms a member: asked by the bracket and again by the exact end)
    def self_intersecting(self) -> bool:
        """True if the full symmetric curve (arm and mirror image) crosses or touches itself."""
        s, x, y, a, _ = self.arm()
        if float(np.min(x[1:])) <= 0.0:
            return True  # the arm reaches the axis: contact with its mirror image
        return self_intersects(x, y, a)

    @property
    def admissible(self) -> bool:
        return self.min_tension > 0.0 and not self.self_intersecting


@dataclass(frozen=True)
class ArchFamilyEnd:
    """Where the smooth symmetric g - h arch family stops (x0 = g = 1).

    ``fold``: the smallest h/g of the family (saddle-node), ``fold_apex_tension`` there;
    ``self_intersection_end``: the h/g where the upper branch becomes simple again if the arches
    at the fold cross themselves (else None); ``upper`` = the smallest h/g with an admissible
    symmetric arch (the exact range's upper end), reached by ``end``; ``upper_closed``: whether
    ``upper`` itself has no admissible arch (self-contact and zero tension: yes; fold: no);
    ``lower_branch_admissible``: whether a member beyond the fold with h/g below the upper
    branch's end is admissible (then ``upper`` is its h/g), and ``lower_branch_scanned`` the apex
    tension reached by that scan, as a fraction of the fold's (it stops once h/g exceeds the end).
    """

    length_ratio: float
    fold: float
    fold_apex_tension: float
    self_intersection_end: float | None
    upper: float
    upper_closed: bool
    end: ArchBranchEnd
    apex_tension: float
    margin: float
    lower_branch_admissible: bool
    lower_branch_scanned: float = math.nan

    @property
    def ratio(self) -> float:  # the name used before the fold / self-intersection split
        return self.upper


def _jacobian_assembler(grid):
    """The half arm's Newton matrix as a function of (a, T, lambda): its sparsity pattern (the same at every
    step on one grid) is converted to CSC once, each step only sums the values into their slots (as
    :meth:`Grid.jacobian`), instead of a COO -> CSC conversion a step."""
    size = grid.size
    n = 2 * size + 1
    r0 = np.arange(size)
    rows, cols, _ = grid.jacobian_entries(np.zeros(size), np.zeros(size), np.zeros(size), 1.0)
    rows = np.concatenate([rows, [0, size], r0, np.full(size, 2 * size)])
    cols = np.concatenate([cols, [0, size], np.full(size, 2 * size), r0])
    uniq, slot = np.unique(cols.astype(np.int64) * n + rows, return_inverse=True)
    indices = (uniq % n).astype(np.int32)
    indptr = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int32)

    def assemble(ca, sa, t, lam):
        vals = np.concatenate([grid._values(-sa / t, (ca - lam) / (t * t), ca, 1.0), [1.0, 1.0],
                               grid.integrate(1.0 / t), -grid.w * sa])
        data = np.bincount(slot, weights=vals, minlength=indices.size)
        return csc_matrix((data, indices, indptr), shape=(n, n))

    return assemble


def _newton(ell, tau, breaks, a, t, lam):
    """Newton on the half-arm equations at apex tension tau; (a, T, lambda, dz/dtau) or None.

    After a full step that cut the residual by ARCH_CHORD_CONTRACTION or more, the next step reuses the
    factorised matrix (a chord step); a chord step that needs backtracking or gains less than
    ARCH_STALL_FACTOR is discarded and redone as a full Newton step, so the iterate still ends at the
    rounding level, and dz/dtau is always solved with the matrix factorised at the solution."""
    from scipy.sparse.linalg import splu  # imported on use (scipy.sparse.linalg ~0.1 s)
    half = 0.5 * ell
    n = a.shape[1] - 1
    grid = Grid(breaks, n, half)
    size = grid.size
    a, t = a.ravel().copy(), t.ravel().copy()
    if np.any(t <= 0):
        return None
    assemble = _jacobian_assembler(grid)

    def residual(a, t, lam):
        ra = grid.difference(a) - grid.integrate((np.cos(a) - lam) / t)
        ra[0] = a[0]
        rt = grid.difference(t) - grid.integrate(np.sin(a))
        rt[0] = t[0] - tau
        return np.concatenate([ra, rt, [grid.w @ np.cos(a) - 0.5]])

    r = residual(a, t, lam)
    norm = float(np.max(np.abs(r)))
    converged = chord = False
    lu = None
    full = steps = 0
    while full < ARCH_MAX_NEWTON and steps < 2 * ARCH_MAX_NEWTON:
        steps += 1
        if not chord:
            full += 1
            if norm <= ARCH_RESIDUAL_TOL and converged:
                break
            try:
                lu = splu(assemble(np.cos(a), np.sin(a), t, lam))
            except RuntimeError:
                return None
        dz = lu.solve(-r)
        if not np.all(np.isfinite(dz)):
            if chord:
                chord = False
                continue
            return None
        dt = dz[size:2 * size]
        step = 1.0
        if np.any(t + dt <= 0.1 * t):  # keep T > 0 (the ODE is singular at T = 0)
            step = min(1.0, float(np.min(np.where(dt < 0, 0.9 * t / np.maximum(-dt, 1e-300), np.inf))))
        for _ in range(1 if chord else 12):  # backtracking: the residual must decrease (near-slack ends are stiff)
            r_new = residual(a + step * dz[:size], t + step * dt, lam + step * dz[-1])
            norm_new = float(np.max(np.abs(r_new)))
            if norm_new < (1.0 - 1e-4 * step) * norm or norm_new <= ARCH_RESIDUAL_TOL:
                break
            step *= 0.5
        else:
            if chord:
                chord = False
                continue
            if norm > 1e3 * ARCH_RESIDUAL_TOL:
                return None
        if chord and step == 1.0 and norm_new > ARCH_STALL_FACTOR * norm and norm_new > ARCH_RESIDUAL_TOL:
            chord = False  # a slow chord step: redo it as a Newton step
            continue
        converged = norm_new <= ARCH_RESIDUAL_TOL and (np.max(np.abs(step * dz)) < 1e-12 or norm_new > 0.5 * norm)
        chord = (not converged and step == 1.0 and norm_new < ARCH_CHORD_CONTRACTION * norm)
        a, t, lam = a + step * dz[:size], t + step * dt, lam + step * dz[-1]
        r, norm = r_new, norm_new
    if norm > 1e3 * ARCH_RESIDUAL_TOL:
        return None
    lu = splu(assemble(np.cos(a), np.sin(a), t, lam))
    e = np.zeros(2 * size + 1)
    e[size] = 1.0  # dF/dtau = -e_{T_0}, so dz/dtau = jac^{-1} e_{T_0}
    return a, t, float(lam), lu.solve(e)


def _tangent_on(member: ArchMember, breaks: np.ndarray):
    """(d alpha/d tau, d T/d tau) of ``member`` interpolated to the nodes of the elements ``breaks``."""
    if member.breaks.shape == breaks.shape and np.array_equal(member.breaks, breaks):
        return member.dalpha_dtau, member.dT_dtau
    s = breaks[:-1, None] + cheb.nodes(DEGREE, 1.0)[None, :] * np.diff(breaks)[:, None]
    curve = dataclasses.replace(member.curve(), alpha=member.dalpha_dtau, T=member.dT_dtau)
    _, _, da, dt = curve.evaluate(s.ravel())
    return da.reshape(s.shape), dt.reshape(s.shape)


def arch_member(ell: float, tau: float, guess: "ArchMember | None" = None, previous: "ArchMember | None" = None):
    """The symmetric arch with apex tension tau, from the tangent predictor at ``guess`` (or the circle).

    With ``previous`` (the member before ``guess`` on the family) the predictor is quadratic: the second
    derivative in tau is the difference of the two members' tangents.  Near nearly slack ends the end
    tensions fall steeply with tau and the linear predictor's residual is O(1)."""
    half = 0.5 * ell
    if guess is not None:
        breaks = guess.breaks
        d = tau - guess.tau
        a, t = guess.alpha + d * guess.dalpha_dtau, guess.T + d * guess.dT_dtau
        lam = guess.ratio + d * guess.dratio_dtau
        if previous is not None and previous.tau != guess.tau:
            da, dt = _tangent_on(previous, breaks)
            c = 0.5 * d * d / (guess.tau - previous.tau)
            a = a + c * (guess.dalpha_dtau - da)
            t = t + c * (guess.dT_dtau - dt)
            lam = lam + c * (guess.dratio_dtau - previous.dratio_dtau)
    else:
        phi = brent_root(lambda p: math.sin(p) / p - 1.0 / ell, 1e-12, math.pi - 1e-12)
        radius = ell / (2.0 * phi)
        breaks = np.linspace(0.0, half, 5)
        s = breaks[:-1, None] + cheb.nodes(DEGREE, 1.0)[None, :] * np.diff(breaks)[:, None]
        lam, a, t = tau / radius, -s / radius, np.full(s.shape, tau)
    while True:
        out = _newton(ell, tau, breaks, a, t, lam)
        if out is None:
            return None
        a, t, lam, dz = out
        size = a.size
        shape = (breaks.size - 1, DEGREE + 1)
        member = ArchMember(ell, float(tau), lam, float(dz[-1]), breaks, a.reshape(shape), t.reshape(shape),
                            dz[:size].reshape(shape), dz[size:2 * size].reshape(shape))
        tails = member.curve().tails()
        bad = tails > ARCH_TAIL_TOL
        if not np.any(bad):
            return member
        breaks = np.sort(np.concatenate([breaks, 0.5 * (breaks[:-1] + breaks[1:])[bad]]))
        if breaks.size - 1 > ARCH_MAX_ELEMENTS:
            return None
        s = breaks[:-1, None] + cheb.nodes(DEGREE, 1.0)[None, :] * np.diff(breaks)[:, None]
        _, _, a, t = member.curve().evaluate(s.ravel())
        a, t = a.reshape(s.shape), t.reshape(s.shape)


def _bisect(ell, lo: ArchMember, hi: ArchMember, good, rtol=ARCH_TAU_RTOL) -> tuple[ArchMember, ArchMember]:
    """Bisect tau between members with good(lo) != good(hi) to ``rtol``; returns the pair."""
    g_lo = good(lo)
    while abs(hi.tau - lo.tau) > rtol * abs(lo.tau):
        tau = 0.5 * (lo.tau + hi.tau)
        mid = arch_member(ell, tau, guess=lo) or arch_member(ell, tau, guess=hi)
        if mid is None:
            break
        if good(mid) == g_lo:
            lo = mid
        else:
            hi = mid
    return lo, hi


@functools.lru_cache(maxsize=256)
def _family_to_fold(ell: float, start: float) -> "ArchFamilyEnd | tuple[tuple[ArchMember, ...], ArchMember]":
    """The family followed from h/g = ``start`` down to its fold: (the members, the fold member), or the family's
    end where it ends before a fold (zero tension).  Shared by :func:`pressure_arch_end` and
    :func:`pressure_arch_bracket` (one continuation a process for both)."""
    if not math.isfinite(ell) or ell <= 1.0:
        raise ValueError(f"length_ratio L/x0 must be a finite number > 1, got {ell!r}")
    phi = brent_root(lambda p: math.sin(p) / p - 1.0 / ell, 1e-12, math.pi - 1e-12)
    tau = start * ell / (2.0 * phi)
    cur = arch_member(ell, tau)
    if cur is None or cur.dratio_dtau <= 0:
        raise RuntimeError(f"could not start the g - h arch family at h/g = {start} for L/x0 = {ell}")
    step = ARCH_LOG_STEP
    members = [cur]
    prev = None  # the member before cur: with it the predictor is quadratic
    zero_tension = None
    while step > ARCH_MIN_STEP:
        step = _limit_step(cur, step)
        # quadratic predictor from the last two members (near-slack ends: it halves the members and cuts the
        # failed ones 4x at L/x0 = 1.05)
        nxt = arch_member(ell, cur.tau * math.exp(-step), guess=cur, previous=prev)
        if nxt is None or abs(nxt.ratio - cur.ratio) > 0.5 * max(abs(cur.ratio - 1.0), 0.05):
            step *= 0.5
            continue
        if nxt.min_tension <= 0:
            zero_tension = (cur, nxt)
            break
        members.append(nxt)
        if nxt.dratio_dtau <= 0:  # passed the fold
            break
        prev, cur = cur, nxt
        step = min(step * 1.5, ARCH_LOG_STEP)
    if zero_tension is not None:
        lo, hi = _bisect(ell, zero_tension[0], zero_tension[1], lambda m: m.min_tension > 0)
        return ArchFamilyEnd(ell, lo.ratio, lo.tau, None, lo.ratio, True, ArchBranchEnd.ZERO_TENSION, lo.tau,
                             lo.min_tension, False)
    if len(members) < 2 or members[-1].dratio_dtau > 0:
        last = members[-1]
        if last.min_tension < SLACK_FRACTION * last.tau:  # followed until the supports are nearly slack
            return ArchFamilyEnd(ell, last.ratio, last.tau, None, last.ratio, True, ArchBranchEnd.ZERO_TENSION,
                                 last.tau, last.min_tension, False)
        raise RuntimeError(f"the g - h arch family for L/x0 = {ell} was lost before its fold")
    a_m, b_m = members[-2], members[-1]
    known = {a_m.tau: a_m, b_m.tau: b_m}

    def slope(tt):  # d lambda / d tau of the member at tt, from the nearest member already solved
        if tt not in known:
            near = known[min(known, key=lambda k: abs(k - tt))]
            m = arch_member(ell, tt, guess=near)
            if m is None:
                raise RuntimeError(f"the g - h arch family for L/x0 = {ell} was lost at its fold")
            known[tt] = m
        return known[tt].dratio_dtau

    # lambda is quadratic in tau at the fold: tau to FOLD_TAU_RTOL gives lambda to ~1e-14
    tau_fold = brent_root(slope, b_m.tau, a_m.tau, xtol=FOLD_TAU_RTOL * b_m.tau)
    slope(tau_fold)
    return tuple(members), known[tau_fold]


def _admissible_above(members, fold: ArchMember) -> tuple[ArchMember, ArchMember] | None:
    """Walking up the upper branch from the fold: the last inadmissible member and the first admissible one."""
    prev = fold
    for m in reversed(members[:-1]):
        if m.tau <= fold.tau:
            continue
        if m.admissible:
            return prev, m
        prev = m
    return None


@functools.lru_cache(maxsize=256)
def pressure_arch_end(length_ratio: float, start: float = ARCH_LAMBDA_START) -> ArchFamilyEnd:
    """Follow the symmetric g - h arch family from h/g = ``start`` to its fold; see the module docstring."""
    ell = float(length_ratio)
    to_fold = _family_to_fold(ell, float(start))
    if isinstance(to_fold, ArchFamilyEnd):
        return to_fold
    members, fold = to_fold
    if fold.admissible:  # near the fold the lower branch has larger h/g: the fold ends the range
        return ArchFamilyEnd(ell, fold.ratio, fold.tau, None, fold.ratio, False, ArchBranchEnd.FOLD, fold.tau,
                             _margin(fold), False, 1.0)
    # the fold's arches cross themselves: walk up the upper branch until admissible, then bisect
    above = _admissible_above(members, fold)
    if above is None:
        raise RuntimeError(f"no admissible symmetric g - h arch found for L/x0 = {ell}")
    lo, hi = _bisect(ell, above[0], above[1], lambda mm: mm.admissible, CONTACT_TAU_RTOL)
    end = hi if hi.admissible else lo
    # lower branch (beyond the fold): scan down in tau while its h/g is still below the upper end
    lower_ok, low, step, tries = False, fold, LOWER_BRANCH_STEP, 0
    while (low.tau > LOWER_BRANCH_SCAN * fold.tau and low.ratio <= end.ratio and step > ARCH_MIN_STEP
           and tries < LOWER_BRANCH_MAX_SOLVES):
        tries += 1
        step = _limit_step(low, step)
        nxt = arch_member(ell, low.tau * math.exp(-step), guess=low)
        if nxt is None:
            step *= 0.5
            continue
        if nxt.min_tension <= 0:
            break
        low, step = nxt, LOWER_BRANCH_STEP
        if low.admissible and low.ratio < end.ratio:
            lower_ok = True
            break
    upper = low.ratio if lower_ok else end.ratio
    return ArchFamilyEnd(ell, fold.ratio, fold.tau, end.ratio, upper, True, ArchBranchEnd.SELF_CONTACT, end.tau,
                         _margin(end), lower_ok, low.tau / fold.tau)


@functools.lru_cache(maxsize=256)
def pressure_arch_bracket(length_ratio: float, start: float = ARCH_LAMBDA_START) -> tuple[float, float]:
    """(lo, hi) with lo <= ``pressure_arch_end(length_ratio).upper`` <= hi, without the end's bisection.

    lo is the fold's h/g (the smallest any symmetric arch reaches, to ~1e-14: every end lies on the family),
    hi the h/g of the first admissible member above the fold that the continuation met (the self-contact end
    lies between it and the fold on the upper branch, where h/g rises with tau; a lower-branch end lies below
    the upper one).  Where the family ends at its fold or by zero tension, lo = hi = the end.  Costs the
    continuation to the fold and a few admissibility checks: about half of the exact end (its bisection to
    CONTACT_TAU_RTOL and the lower-branch scan are skipped), which a caller needs only when its h/g lies inside
    the bracket (:func:`eqopt.families.theory_statement` decides with it away from the end)."""
    ell = float(length_ratio)
    to_fold = _family_to_fold(ell, float(start))
    if isinstance(to_fold, ArchFamilyEnd):
        return to_fold.upper, to_fold.upper
    members, fold = to_fold
    if fold.admissible:
        return fold.ratio, fold.ratio
    above = _admissible_above(members, fold)
    if above is None:  # no admissible arch met: the exact end says so (it raises)
        end = pressure_arch_end(ell, start).upper
        return end, end
    return fold.ratio, above[1].ratio


def _limit_step(cur: ArchMember, step: float) -> float:
    """Shrink a step down in log(tau) so the tangent predictor keeps every nodal T above half its value."""
    falling = cur.dT_dtau > 0
    if np.any(falling):
        room = 0.5 * float(np.min(cur.T[falling] / cur.dT_dtau[falling])) / cur.tau
        step = min(step, max(room, ARCH_MIN_STEP))
    return step


def _margin(m: ArchMember) -> float:
    """min(min T, clearance of the arm from the axis for s beyond its widest point)."""
    s, x, _, _, t = m.arm()
    i = int(np.argmax(x))
    return float(min(np.min(t), np.min(x[i:])))
