r"""Spectral collocation of the paper's BVP (eqs. 2-8) for any load given by f_n, f_t.

Unknowns: alpha and T at the n + 1 Chebyshev-Lobatto points of each element of a partition of
[0, L] (the solution of the ODE is analytic wherever f_n, f_t are, so each element's interpolant
converges exponentially).  With J_e the cumulative integration matrix of element e
(eqopt.theory.chebyshev) the equations are the integrated ODE on each element

    alpha_k - alpha_0 = (J_e f_n(alpha, sigma)/T)_k,    T_k - T_0 = (J_e f_t(alpha, sigma))_k,   k >= 1,

continuity of alpha and T between elements, and the two end conditions  int cos(alpha) ds = x0,
int sin(alpha) ds = y0  (Clenshaw-Curtis weights, the last rows of the J_e).  Newton's method with the exact Jacobian of this system (f_n, f_t
differentiated in alpha by central differences, error ~1e-12 relative, which leaves Newton's
convergence quadratic to rounding) converges in a few iterations from a nearby curve.  The tension
keeps the sign of the guess (a step may shrink |T| by at most a factor ``T_SHRINK``): T = 0 is a
singularity of the ODE.  Elements whose Chebyshev coefficients of alpha and T have not decayed
below ``TAIL_TOL`` are halved (interpolated restart) until all are resolved (h-adaptivity: the
sharp bends of nearly slack strings sit in the interior, where a single Chebyshev grid is
coarsest); beyond ``MAX_ELEMENTS`` the solve reports failure (e.g. a |cos| kink of bridge/wind loads past vertical, which is not analytic) and
the caller falls back to shooting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.sparse import csc_matrix

from . import chebyshev as cheb

__all__ = ["Collocated", "Grid", "collocate", "newton_collocation", "TAIL_TOL", "DEGREE", "MAX_ELEMENTS"]

#: Resolved when the last three Chebyshev coefficients of alpha (rad) and T/max|T| are below this:
#: the interpolant's error is of the size of the tail.
TAIL_TOL = 1e-13
#: Polynomial degree on every element (24: resolves a smooth element to ~1e-14 for a few
#: radians of turning; dense per-element matrices stay cheap).
DEGREE = 24
#: Most elements before the solve gives up (a non-analytic load, or a curve beyond reach).
MAX_ELEMENTS = 32
#: Newton stops when the scaled update is below this (radians, T / T scale).
STEP_TOL = 1e-13
#: Newton converged when the scaled residual is below this (x, y misfit / L; alpha; T / T scale).
RESIDUAL_TOL = 1e-11
MAX_NEWTON = 12
#: Once converged (residual below RESIDUAL_TOL), an iteration that reduces the residual by less
#: than this factor shows rounding has been reached: stop.
STALL_FACTOR = 0.5
#: After a step that cut the residual by this factor or more, the next step reuses the factorized Jacobian
#: (a chord step); a chord step that gains less than STALL_FACTOR is redone as a full Newton step, so
#: the iteration still ends at the rounding level.
CHORD_CONTRACTION = 1e-2
#: A Newton step may reduce |T| at a node to at most this fraction (T = 0 is singular).
T_SHRINK = 0.1
#: Relative step of the central differences d f_n / d alpha, d f_t / d alpha.
FD_STEP = 1e-6
#: An unresolved element's tail is assumed to fall at least this much per halving toward its sharpest bend
#: (measured on the near-wedge g - 0.6h: 65, 900, 7000 in successive halvings) when choosing how finely to grade it.
GRADING_GAIN = 300.0
#: A bend closer to an element's end than this fraction of the element is graded toward that end.
GRADING_EDGE = 0.05
#: A curve turning by more than this (radians) is a spiral: reported as a failure.
MAX_TURNING = 4.0 * math.pi

LoadFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Collocated:
    """A converged collocation solution: node values on each element (arrays of shape (K, n + 1))."""

    length: float
    breaks: np.ndarray
    s: np.ndarray
    alpha: np.ndarray
    T: np.ndarray
    x: np.ndarray
    y: np.ndarray
    residual: float
    iterations: int
    condition: float = math.nan

    @property
    def elements(self) -> int:
        return self.breaks.size - 1

    def evaluate(self, s):
        """(x, y, alpha, T) at arc lengths s (piecewise barycentric interpolation, spectrally accurate)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        e = np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0, self.elements - 1)
        out = np.empty((4, s.size))
        for k in np.unique(e):
            m = e == k
            h = self.breaks[k + 1] - self.breaks[k]
            vals = np.vstack([self.x[k], self.y[k], self.alpha[k], self.T[k]])
            out[:, m] = cheb.interpolate(vals, h, s[m] - self.breaks[k])
        return out[0], out[1], out[2], out[3]

    def tails(self) -> np.ndarray:
        """Per element: the larger relative size of the last three Chebyshev coefficients of alpha, T."""
        ca = np.abs(cheb.coefficients(self.alpha))
        ct = np.abs(cheb.coefficients(self.T))
        ta = ca[:, -3:].max(axis=1) / max(1.0, float(ca.max()))
        tt = ct[:, -3:].max(axis=1) / max(float(np.max(np.abs(self.T))), 1e-300)
        return np.maximum(ta, tt)


def _derivative(f, a, sig):
    h = FD_STEP * np.maximum(1.0, np.abs(a))
    return (f(a + h, sig) - f(a - h, sig)) / (2.0 * h)


class Grid:
    """Index patterns and integration blocks of one partition (K elements of n + 1 nodes)."""

    def __init__(self, breaks: np.ndarray, n: int, length: float):
        kel, m = breaks.size - 1, n + 1
        self.kel, self.m, self.size = kel, m, kel * m
        widths = np.diff(breaks)
        self.blocks = np.stack([cheb.integration_matrix(n, h) for h in widths])     # (K, m, m)
        self.w = self.blocks[:, -1, :].ravel()
        self.s = (breaks[:-1, None] + cheb.nodes(n, 1.0)[None, :] * widths[:, None]).ravel()
        self.first = np.arange(kel) * m
        self.last = self.first + n
        self.owner = np.repeat(self.first, m)
        self.jmask = np.ones(self.size)
        self.jmask[self.first] = 0.0                      # first rows carry no integral
        base = np.arange(kel)[:, None, None] * m
        ii = np.arange(m)[None, :, None]
        jj = np.arange(m)[None, None, :]
        self.bd_rows = np.broadcast_to(base + ii, (kel, m, m)).ravel()
        self.bd_cols = np.broadcast_to(base + jj, (kel, m, m)).ravel()
        self.bd_mask = (self.blocks * self.jmask.reshape(kel, m)[:, :, None]).ravel()
        # "eye" part: row i (not first) -> +1 at i, -1 at its first node; first rows of e >= 1:
        # continuity +1 at first[e], -1 at last[e-1]; row 0 is an end condition
        rest = np.setdiff1d(np.arange(self.size), self.first)
        self.eye_rows = np.concatenate([rest, rest, self.first[1:], self.first[1:]])
        self.eye_cols = np.concatenate([rest, self.owner[rest], self.first[1:], self.last[:-1]])
        self.eye_vals = np.concatenate([np.ones(rest.size), -np.ones(rest.size), np.ones(kel - 1),
                                        -np.ones(kel - 1)])

    def integrate(self, v):
        """J v, element by element (zero on first rows)."""
        return np.einsum("kij,kj->ki", self.blocks, v.reshape(self.kel, self.m)).ravel() * self.jmask

    def difference(self, v):
        out = v - v[self.owner]
        out[self.first[1:]] = v[self.first[1:]] - v[self.last[:-1]]
        return out

    def jacobian_entries(self, dfn_t, fn_t2, dft_s, t_scale):
        """COO (rows, cols, vals) of the integrated-ODE and continuity rows (end-condition rows empty).

        Unknowns (alpha, T) of size 2 * size; rows 0 and ``size`` (the first nodes) are left for
        the caller's two end conditions.
        """
        size = self.size
        rows = np.concatenate([self.bd_rows, self.bd_rows, self.bd_rows + size, self.eye_rows,
                               self.eye_rows + size])
        colz = np.concatenate([self.bd_cols, self.bd_cols + size, self.bd_cols, self.eye_cols,
                               self.eye_cols + size])
        return rows, colz, self._values(dfn_t, fn_t2, dft_s, t_scale)

    def _values(self, dfn_t, fn_t2, dft_s, t_scale):
        """The values of :meth:`jacobian_entries` alone (its index arrays do not change)."""
        bd = self.bd_mask.reshape(self.kel, self.m, self.m)
        cols = lambda v: (bd * v.reshape(self.kel, 1, self.m)).ravel()  # noqa: E731
        return np.concatenate([-cols(dfn_t), cols(fn_t2), -cols(dft_s), self.eye_vals, self.eye_vals / t_scale])

    def jacobian(self, dfn_t, fn_t2, dft_s, t_scale, bc_x, bc_y):
        """Sparse Jacobian of the collocation residual (see newton_collocation).

        The sparsity pattern is the same at every Newton step of a grid: it is converted to CSC once
        (duplicate entries summed through ``self._slot``) and only the values are recomputed."""
        size, n = self.size, 2 * self.size
        if getattr(self, "_slot", None) is None:
            rows, colz, vals = self.jacobian_entries(dfn_t, fn_t2, dft_s, t_scale)
            r0 = np.arange(size)
            rows = np.concatenate([rows, np.zeros(size, int), np.full(size, size)])
            colz = np.concatenate([colz, r0, r0])
            uniq, self._slot = np.unique(colz.astype(np.int64) * n + rows, return_inverse=True)
            self._indices = (uniq % n).astype(np.int32)
            self._indptr = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int32)
        else:
            vals = self._values(dfn_t, fn_t2, dft_s, t_scale)
        vals = np.concatenate([vals, bc_x, bc_y])
        data = np.bincount(self._slot, weights=vals, minlength=self._indices.size)
        return csc_matrix((data, self._indices, self._indptr), shape=(n, n))


def newton_collocation(fn: LoadFn, ft: LoadFn, length: float, x0: float, y0: float, breaks: np.ndarray,
                       alpha: np.ndarray, tension: np.ndarray, t_scale: float) -> Collocated | None:
    """Newton on the collocation equations on elements ``breaks`` (node values (K, n + 1)), or None."""
    from scipy.sparse.linalg import splu  # imported on use (scipy.sparse.linalg ~0.1 s)
    kel, m = alpha.shape
    grid = Grid(np.asarray(breaks, dtype=float), m - 1, length)
    size, w = grid.size, grid.w
    sig = grid.s / length
    a, t = np.array(alpha, dtype=float).ravel(), np.array(tension, dtype=float).ravel()
    sign = 1.0 if t[0] > 0 else -1.0
    if not np.all(sign * t > 0):
        return None

    def residual(a, t):
        fnv, ftv = fn(a, sig), ft(a, sig)
        ra = grid.difference(a) - grid.integrate(fnv / t)
        rt = (grid.difference(t) - grid.integrate(ftv)) / t_scale
        ra[0] = (w @ np.cos(a) - x0) / length
        rt[0] = (w @ np.sin(a) - y0) / length
        return np.concatenate([ra, rt]), fnv, ftv

    r, fnv, ftv = residual(a, t)
    norm = float(np.max(np.abs(r)))
    reuse, lu, it = False, None, 0
    while it < MAX_NEWTON:
        it += 1
        if not reuse:
            dfn = _derivative(fn, a, sig)
            dft = _derivative(ft, a, sig)
            jac = grid.jacobian(dfn / t, fnv / (t * t), dft / t_scale, t_scale, -w * np.sin(a) / length,
                                w * np.cos(a) / length)
        try:
            if not reuse:
                lu = splu(jac)
            dz = lu.solve(-r)
        except (np.linalg.LinAlgError, RuntimeError):
            return None
        if not np.all(np.isfinite(dz)):
            return None
        da, dt = dz[:size], dz[size:]
        step = 1.0
        shrink = sign * dt < 0
        if np.any(shrink):  # keep sign(T): |T + step dT| >= T_SHRINK |T|
            step = min(1.0, float(np.min((1.0 - T_SHRINK) * np.abs(t[shrink]) / np.abs(dt[shrink]))))
        accepted = False
        for _ in range(12):
            a_new, t_new = a + step * da, t + step * dt
            r_new, fn_new, ft_new = residual(a_new, t_new)
            norm_new = float(np.max(np.abs(r_new)))
            if np.isfinite(norm_new) and (norm_new < (1.0 - 1e-4 * step) * norm or norm_new <= RESIDUAL_TOL):
                accepted = True
                break
            step *= 0.5
        if reuse and (not accepted or norm_new > STALL_FACTOR * norm):
            reuse = False   # the old factorization no longer contracts: take a full Newton step instead
            if not accepted:
                continue
        elif not accepted:
            if norm <= RESIDUAL_TOL:
                break
            return None
        stalled = norm_new > STALL_FACTOR * norm and not reuse  # no more quadratic gain: rounding level reached
        reuse = norm_new <= CHORD_CONTRACTION * norm    # a strong contraction: the next step may reuse the LU
        a, t, r, fnv, ftv, norm = a_new, t_new, r_new, fn_new, ft_new, norm_new
        if np.ptp(a) > MAX_TURNING:
            return None
        scaled = max(float(np.max(np.abs(step * da))), float(np.max(np.abs(step * dt))) / t_scale)
        if norm <= RESIDUAL_TOL and (scaled <= STEP_TOL or stalled):
            break
    if norm > RESIDUAL_TOL:
        return None
    a2, t2 = a.reshape(kel, m), t.reshape(kel, m)
    xl = np.einsum("kij,kj->ki", grid.blocks, np.cos(a2))
    yl = np.einsum("kij,kj->ki", grid.blocks, np.sin(a2))
    xl += np.concatenate([[0.0], np.cumsum(xl[:-1, -1])])[:, None]
    yl += np.concatenate([[0.0], np.cumsum(yl[:-1, -1])])[:, None]
    res = max(abs(xl[-1, -1] - x0), abs(yl[-1, -1] - y0)) / length
    # condition estimate of the last Newton matrix, ||J||_inf ||J^-1 v||_inf for a +-1 vector v (a
    # lower bound of the 1-norm condition, good to a small factor): a large value flags a
    # (near-)singular BVP, e.g. a bifurcation point, where the solution is less accurate
    probe = np.where(np.arange(2 * size) % 2 == 0, 1.0, -1.0)
    cond = float(np.max(np.abs(jac).sum(axis=1))) * float(np.max(np.abs(lu.solve(probe))))
    return Collocated(length, np.asarray(breaks, dtype=float), grid.s.reshape(kel, m), a2, t2, xl, yl, res, it,
                      cond)


def _nodes_on(breaks, n):
    widths = np.diff(breaks)
    return breaks[:-1, None] + cheb.nodes(n, 1.0)[None, :] * widths[:, None]


def _graded_breaks(sol: Collocated, bad: np.ndarray, tail_tol: float) -> np.ndarray:
    """New breaks in the unresolved elements, graded toward the sharpest bend of each (a near-wedge's apex).

    An element whose Chebyshev tail is tau gets k = ceil(log(tau / tail_tol) / log(GRADING_GAIN)) breaks
    at distances 1/2, 1/4, ... 1/2^k of the way to its largest |alpha'| on either side: the h-refinement
    that repeated halving reaches in k rounds, in one (an under-estimate is refined further as before)."""
    tails = sol.tails()
    out = []
    for e in np.flatnonzero(bad):
        s, a = sol.s[e], sol.alpha[e]
        b0, b1 = sol.breaks[e], sol.breaks[e + 1]
        apex = float(s[int(np.argmax(np.abs(np.gradient(a, s))))])
        k = max(1, int(math.ceil(math.log(tails[e] / tail_tol) / math.log(GRADING_GAIN))))
        frac = 0.5 ** np.arange(1, k + 1)
        for side in (apex - b0, b1 - apex):
            if side > GRADING_EDGE * (b1 - b0):
                out.append(apex - side * frac if side == apex - b0 else apex + side * frac)
        if GRADING_EDGE * (b1 - b0) < apex - b0 < (1 - GRADING_EDGE) * (b1 - b0):
            out.append(np.array([apex]))
    return np.concatenate(out) if out else np.zeros(0)


def collocate(fn: LoadFn, ft: LoadFn, length: float, x0: float, y0: float, guess: Callable, t_scale: float,
              breaks: np.ndarray | None = None, tail_tol: float = TAIL_TOL) -> Collocated | None:
    """Solve, halving unresolved elements until all are resolved; ``guess(s) -> (alpha, T)`` starts it.

    ``breaks`` is the first partition of [0, L] (default: 4 equal elements); an element is
    resolved when its Chebyshev tail is below ``tail_tol``.
    """
    breaks = np.linspace(0.0, length, 5) if breaks is None else np.asarray(breaks, dtype=float)
    s = _nodes_on(breaks, DEGREE)
    a, t = guess(s.ravel())
    a, t = np.reshape(a, s.shape), np.reshape(t, s.shape)
    iterations = 0
    while True:
        sol = newton_collocation(fn, ft, length, x0, y0, breaks, a, t, t_scale)
        if sol is None:
            return None
        iterations += sol.iterations
        bad = sol.tails() > tail_tol
        if not np.any(bad):
            return Collocated(sol.length, sol.breaks, sol.s, sol.alpha, sol.T, sol.x, sol.y, sol.residual,
                              iterations, sol.condition)
        breaks = np.unique(np.concatenate([breaks, _graded_breaks(sol, bad, tail_tol)]))
        if breaks.size - 1 > MAX_ELEMENTS:
            return None
        s = _nodes_on(breaks, DEGREE)
        _, _, a, t = sol.evaluate(s.ravel())
        a, t = a.reshape(s.shape), t.reshape(s.shape)
