"""The no-equilibrium certificate without IPOPT: Levenberg-Marquardt on the sign-constrained equations.

An equilibrium with T >= 0 of a string without obstacles or contact rows is a zero of

    ``R(r, T) = [ (F(r) + sum_j T_j (+-e_j)) / l ,  phi(T_j / l, g_j / l) ]``

where the first block is the interior nodal force balance (nodal loads) and ``phi(a, b) = a + b -
sqrt(a^2 + b^2)`` is the Fischer-Burmeister function of each link's tension and slack
``g_j = (l^2 - |d_j|^2) / (2 l)``: ``phi = 0`` iff ``T_j >= 0, g_j >= 0, T_j g_j = 0``.  So the
merit ``|R|^2`` vanishes exactly at the equilibria (taut, slack or zero-tension links alike), and a
positive local minimum is the *best residual of the sign-constrained equations* from that start: the
same kind of evidence as the IPOPT complementarity least squares (a local optimum), at O(N) per step.

:func:`fb_least_squares` runs a damped Gauss-Newton (Levenberg-Marquardt) on R with the banded
Jacobian of the shared Newton core (:class:`eqopt.solvers.newton.system.ActiveSystem`, every link
row active) and one sparse LU per step, from each start it is given, and reports the smallest
residual reached (``force_residual``: the larger of the force imbalance in nodal loads and the
largest |phi|, so neither a stretched link nor a compressive tension can make it small).  It stops
at a zero (an equilibrium: the caller polishes it with the active-set Newton), when the merit
stalls (FB_CERTIFICATE.stall_rtol over FB_CERTIFICATE.stall_steps steps: a local minimum), or - a
later start only - when after FB_CERTIFICATE.abandon_steps steps its residual is still
FB_CERTIFICATE.abandon_factor times an earlier start's minimum (it could only find a second,
higher minimum: the reported best would not change).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from . import settings as cfg
from ..constraints import RowKind
from ..result import Status
from .complementarity import LSQOutcome
from .newton.system import ActiveSystem

__all__ = ["fb_applicable", "fb_least_squares"]


def fb_applicable(cons) -> bool:
    """Only link rows (no obstacle or contact row): the certificate's sign convention covers links."""
    return bool(np.all(cons.kind == RowKind.LINK))


def _fb(a: np.ndarray, b: np.ndarray):
    """phi(a, b) and its partial derivatives (the generalised gradient (1 - 1/sqrt 2) at the origin)."""
    rho = np.hypot(a, b)
    tiny = rho <= 1e-300
    safe = np.where(tiny, 1.0, rho)
    phi = a + b - rho
    da = np.where(tiny, 1.0 - np.sqrt(0.5), 1.0 - a / safe)
    db = np.where(tiny, 1.0 - np.sqrt(0.5), 1.0 - b / safe)
    return phi, da, db


class _System:
    """R(z) and its Jacobian (columns in band order) for z = (interior nodes, link tensions)."""

    def __init__(self, problem, cons):
        self.sysm = ActiveSystem(problem, cons, cons.kind == RowKind.LINK)
        self.nx, self.N, self.l = self.sysm.nx, problem.N, problem.l
        self.perm = self.sysm.band_order()             # unknowns along the string: J^T J is banded
        self.inv = np.argsort(self.perm)
        self.nodal = max(float(np.max(problem.model.nodal_weight()[1:-1])) if problem.N > 1 else problem.l,
                         float(problem.model.nodal_scale), 1e-300)

    def residual(self, z, jacobian: bool = False):
        s = self.sysm
        Rk = s.residual(z)             # force rows / l, then (|d|^2 / l^2 - 1) / 2 = -g / l
        a = z[self.nx:] / self.l       # T / l
        b = -Rk[self.nx:]              # g / l
        phi, da, db = _fb(a, b)
        R = np.concatenate([Rk[:self.nx], phi])
        if not jacobian:
            return R, None
        rows, cols, vals = s.jacobian(z)
        # the link rows: d phi = da d(T / l) + db d(g / l), d(g / l) = -d(link equation); their T columns
        # are 0 in the Newton matrix, so the da entries are appended; columns in band order
        link = rows >= self.nx
        vals = np.where(link, vals * -db[np.where(link, rows - self.nx, 0)], vals)
        t = self.nx + np.arange(self.N)
        rows = np.concatenate([rows, t])
        cols = self.inv[np.concatenate([cols, t])]
        vals = np.concatenate([vals, da / self.l])
        return R, sp.csr_matrix((vals, (rows, cols)), shape=(s.size, s.size))

    def measure(self, z) -> tuple[float, float, float]:
        """(the reported residual, force imbalance in nodal loads, largest |phi|) at z."""
        R, _ = self.residual(z)
        force = float(np.max(np.abs(R[:self.nx]), initial=0.0)) * self.l / self.nodal
        comp = float(np.max(np.abs(R[self.nx:]), initial=0.0))
        return max(force, comp), force, comp


def _banded(A: sp.spmatrix, n: int):
    """The lower bands of a symmetric sparse matrix (already in band order) for solveh_banded, and the
    main diagonal."""
    C = A.tocoo()
    low = C.row >= C.col
    i, j, v = C.row[low], C.col[low], C.data[low]
    k = int(np.max(i - j, initial=0))
    # bincount sums in input order as np.add.at does (the same sums to the last bit), without add.at's cost
    return np.bincount((i - j) * n + j, weights=v, minlength=(k + 1) * n).astype(float, copy=False).reshape(k + 1, n)


def _lm(sysf: _System, z: np.ndarray, max_iter: int, best: float = np.inf):
    """Levenberg-Marquardt from z: (the end state, its merit |R|^2, steps taken).  The normal equations
    are solved in the band order of the shared Newton core (O(N) per step, no fill-in)."""
    from scipy.linalg import LinAlgError, solveh_banded
    S = cfg.FB_CERTIFICATE
    perm = sysf.perm
    R, J = sysf.residual(z, jacobian=True)
    f = float(R @ R)
    mu = S.mu0
    history = [f]
    it = 0
    for it in range(1, max_iter + 1):
        JT = J.T.tocsr()
        ab = _banded(JT @ J, z.size)
        g = JT @ R
        diag = ab[0].copy()
        scale = np.maximum(diag, S.diag_floor * max(float(diag.max(initial=0.0)), 1e-300))
        accepted = False
        while mu < S.mu_max:
            ab[0] = diag + mu * scale
            try:
                dp = solveh_banded(ab, -g, lower=True, check_finite=False)
            except (LinAlgError, ValueError):
                dp = np.full(z.size, np.nan)
            if np.all(np.isfinite(dp)):
                zt = z.copy()
                zt[perm] += dp
                Rt, _ = sysf.residual(zt)
                ft = float(Rt @ Rt)
                if np.isfinite(ft) and ft < f:
                    z, f = zt, ft
                    mu = max(mu / S.mu_down, S.mu_min)
                    accepted = True
                    break
            mu *= S.mu_up
        history.append(f)
        if not accepted or np.sqrt(f) <= S.zero_tol:
            break
        if len(history) > S.stall_steps and history[-1] > (1.0 - S.stall_rtol) * history[-1 - S.stall_steps]:
            break
        if it >= S.abandon_steps and np.sqrt(f) > S.abandon_factor * best:
            break   # far above the best minimum of an earlier start: this start cannot lower the evidence
        R, J = sysf.residual(z, jacobian=True)
    return z, f, it


def fb_least_squares(problem, cons, starts, max_iter: int | None = None) -> LSQOutcome:
    """The smallest residual of the sign-constrained equations reached by Levenberg-Marquardt from each of
    ``starts`` ((nodes (N+1, 2), tensions (N,)) pairs), as an :class:`LSQOutcome` (``native_status`` names
    the method and the starts; ``status`` SOLVED at a zero, INACCURATE at a positive local minimum)."""
    t0 = time.perf_counter()
    S = cfg.FB_CERTIFICATE
    max_iter = S.max_iter if max_iter is None else max_iter
    sysf = _System(problem, cons)
    # a pilot of FB_CERTIFICATE.pilot_steps from every start, then the starts continued best first; a later
    # one is abandoned once it is far above the best minimum (see _lm)
    runs, total = [], 0
    for nodes, T in starts:
        z0 = np.concatenate([np.asarray(nodes, dtype=float)[1:-1].ravel(), np.maximum(np.asarray(T, float), 0.0)])
        z, f, it = _lm(sysf, z0, S.pilot_steps)
        total += it
        runs.append((f, z))
    runs.sort(key=lambda fz: fz[0])
    best, n = None, len(runs)
    for f0, z in runs:
        if best is not None and np.sqrt(f0) > S.abandon_factor * np.sqrt(best[2]):
            continue
        z, f, it = _lm(sysf, z, max(max_iter - S.pilot_steps, 0), np.inf if best is None else float(np.sqrt(best[2])))
        total += it
        value = sysf.measure(z)
        if best is None or value[0] < best[1][0]:
            best = (z, value, f)
        if value[0] <= S.zero_tol:
            break
    z, (value, force, comp), f = best
    nodes, T, _, _ = sysf.sysm.unpack(z)
    lam = np.zeros(cons.size)
    lam[:problem.N] = np.maximum(T, 0.0)
    zero = value <= S.zero_tol
    native = (f"Levenberg-Marquardt on the Fischer-Burmeister equations from {n} start(s): "
              + ("zero residual" if zero else "local minimum"))
    return LSQOutcome(nodes, lam, 0.5 * f, value, comp, native, Status.SOLVED if zero else Status.INACCURATE,
                      total, time.perf_counter() - t0)
