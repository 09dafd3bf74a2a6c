"""Linear stability of a membrane equilibrium (numpy/scipy only; never calls the solver).

Pressure work ``-p V``, self-weight and landed snow are conservative, so an equilibrium is a stationary point
of the energy ``E = -p V + sum_j W_j (a_j z_j + (1 - a_j) z_j+1)`` under the constraints (links no longer than
their material, circles r_i <= R0_i, supports, floor).  Second-order test on the Lagrangian of the reported
state, in physical units [N/m], built from the *reported* tensions (the result's ``T``) - not from IPOPT's
multipliers:

    K = -p d2V/dx2 + sum_j T_j / d_j (I - u_j u_j^T) (x) [[1, -1], [-1, 1]]

(the volume's Hessian written out by hand; the hoop, support and floor constraints are linear in (r, z) and
add no curvature).  ``K`` is restricted to the tangent space of the active constraints:

* the *strongly* active ones (links with tension, circles with hoop tension, floor nodes with a push, support
  coordinates; under volume control also the volume) as equalities: ``K`` positive definite there is the
  second-order sufficient condition - a strict local minimum of the energy, **stable**.  With no free direction
  left (e.g. a taut dome: every link and circle taut, the shape rigid) it is stable by the first-order
  conditions alone (positive multipliers on a rigid set);
* *all* active ones (also taut links or circles at their length with zero tension): a negative eigenvalue there
  violates the second-order necessary condition - **unstable**, the eigenvector is the mode;
* otherwise (a zero eigenvalue, or negative only along directions that open a weakly active constraint) the
  test is inconclusive: **marginal**.

Eigenvalues are reported relative to the scale ``|p| Lref + max T / l`` (the stiffness of a loaded node).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Verdict", "Control", "MembraneStability", "stability", "stiffness"]

#: an eigenvalue within this fraction of the stiffness scale counts as zero (the reported tensions carry
#: IPOPT's tolerance ~1e-10 relative; a real softening mode near a fold is ~1e-3 and larger at N <= 400)
EIG_RTOL = 1e-7
#: relative size of a pivot of the constraint Jacobian's QR below which it counts as dependent (the rows are unit
#: vectors; dependent rows, e.g. implied hoops, give pivots at round-off ~1e-15)
NULL_RTOL = 1e-10
#: a link is active when it is within this fraction of its material length, a circle of its R0, a node of the floor
ACTIVE_RTOL = 1e-7
#: a tension (T, hoop ring force, floor push) above this fraction of the force scale counts as strongly active
STRONG_RTOL = 1e-6


class Verdict(enum.Enum):
    STABLE = "stable"
    UNSTABLE = "unstable"
    MARGINAL = "marginal"


class Control(enum.Enum):
    """What the gas does: the pressure is given (``PRESSURE``, a dead-pressure gas supply) or the enclosed volume
    (``VOLUME``, a sealed incompressible fill: the volume is one more equality constraint)."""

    PRESSURE = "pressure"
    VOLUME = "volume"


@dataclass(frozen=True)
class MembraneStability:
    verdict: Verdict
    control: Control
    smallest: float            # smallest eigenvalue on the strongly active constraints' tangent space (relative)
    smallest_weak: float       # ... on all active constraints' tangent space (relative); nan if no free direction
    free_directions: int       # dimension of the strongly active tangent space
    scale: float               # [N/m] the stiffness scale eigenvalues are divided by
    mode: np.ndarray | None    # (N+1, 2) the unstable mode (unit norm) when UNSTABLE
    message: str

    @property
    def stable(self) -> bool:
        return self.verdict is Verdict.STABLE

    def as_dict(self) -> dict:
        fin = (lambda x: x if math.isfinite(x) else None)   # JSON: no NaN
        return {"verdict": self.verdict.value, "control": self.control.value, "smallest_eigenvalue": fin(self.smallest),
                "smallest_eigenvalue_all_active": fin(self.smallest_weak), "free_directions": self.free_directions,
                "scale": self.scale, "message": self.message}


def _add_link_blocks(K, n, a, b, B):
    """Add, for each link k between nodes a_k and b_k, the 2x2 block B_k (r, z) times [[1, -1], [-1, 1]]."""
    for (p, q), sg in (((0, 0), 1.0), ((1, 1), 1.0), ((0, 1), -1.0), ((1, 0), -1.0)):
        i, j = (a, b)[p], (a, b)[q]
        for c in range(2):
            for d in range(2):
                np.add.at(K, (i + c * n, j + d * n), sg * B[:, c, d])


def volume_hessian(r, z) -> np.ndarray:
    """(2(N+1))^2 Hessian of the revolved volume in the variables (r_0..r_N, z_0..z_N)."""
    r, z = np.asarray(r, float), np.asarray(z, float)
    n = r.size
    H = np.zeros((2 * n, 2 * n))
    c = math.pi / 3
    ia, ib = np.arange(n - 1), np.arange(1, n)
    a, b, dz = r[:-1], r[1:], z[:-1] - z[1:]
    for i, j, v in ((ia, ia, 2 * dz), (ib, ib, 2 * dz), (ia, ib, dz), (ib, ia, dz)):
        np.add.at(H, (i, j), c * v)
    for ir, q in ((ia, 2 * a + b), (ib, 2 * b + a)):   # d2V / dr dz: dQ/dr * d(dz)/dz
        for iz, sgn in ((ia + n, 1.0), (ib + n, -1.0)):
            np.add.at(H, (ir, iz), sgn * q * c)
            np.add.at(H, (iz, ir), sgn * q * c)
    return H


def stiffness(res) -> np.ndarray:
    """The Lagrangian Hessian K [N/m] of the result at its reported tensions (module docstring)."""
    r, z, n = res.r, res.z, res.r.size
    K = -res.membrane.pressure * volume_hessian(r, z)
    d = np.diff(np.column_stack([r, z]), axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    on = (ln > 0) & (res.T != 0)
    u = d[on] / ln[on][:, None]
    B = (np.eye(2)[None] - u[:, :, None] * u[:, None, :]) * (res.T[on] / ln[on])[:, None, None]
    j = np.flatnonzero(on)
    _add_link_blocks(K, n, j, j + 1, B)
    return K


def _tangent(res, strong: bool, control: Control):
    """Basis (columns) of the tangent space of the active (strong: strongly active) constraints."""
    from scipy.linalg import qr
    from .check import volume_gradient
    r, z, n = res.r, res.z, res.r.size
    d = np.diff(np.column_stack([r, z]), axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    fscale = max(float(np.nanmax(np.abs(res.T))) if res.T.size else 0.0, res.force_unit, 1e-300)
    fixed = np.concatenate([res.fixed[:, 0], res.fixed[:, 1]])
    H = 2 * math.pi * np.nan_to_num(res.T2) * _hoop_ds(res)
    hoop_active = (res.R0 > 0) & (r >= res.R0 * (1 - ACTIVE_RTOL))
    if strong:
        hoop_active &= H > STRONG_RTOL * fscale
    held = fixed.copy()
    held[:n] |= hoop_active
    if res.membrane.ground is not None:
        on = np.abs(z - res.membrane.ground) <= ACTIVE_RTOL * max(1.0, float(np.max(np.abs(r))))
        if strong:
            on &= res.ground_force > STRONG_RTOL * fscale
        held[n:] |= on
    free = np.flatnonzero(~held)
    link = ln >= res.link_length * (1 - ACTIVE_RTOL)
    if strong:
        link &= res.T > STRONG_RTOL * fscale
    rows = []
    for j in np.flatnonzero(link):
        g = np.zeros(2 * n)
        u = d[j] / ln[j]
        g[[j, n + j]] -= u
        g[[j + 1, n + j + 1]] += u
        rows.append(g)
    if control is Control.VOLUME:
        gv = volume_gradient(r, z)
        rows.append(np.concatenate([gv[:, 0], gv[:, 1]]))
    if free.size == 0:
        return free, np.zeros((0, 0))
    if not rows:
        return free, np.eye(free.size)
    J = np.array(rows)[:, free]
    # null space from a pivoted QR of J^T (3x cheaper than the SVD at N = 400; the rank from |diag R|)
    Q, Rm, _ = qr(J.T, mode="full", pivoting=True)
    d = np.abs(np.diag(Rm))
    rank = int(np.sum(d > NULL_RTOL * (d[0] if d.size else 1.0)))
    return free, Q[:, rank:]


def _hoop_ds(res):
    from .check import hoop_lengths
    return hoop_lengths(res.s, res.r)


def stability(res, control: Control = Control.PRESSURE) -> MembraneStability:
    """The second-order stability test of a :class:`~eqopt.membrane.MembraneResult` (module docstring)."""
    if not isinstance(control, Control):
        raise ValueError(f"stability: control must be a Control (PRESSURE or VOLUME), got {control!r}")
    K = stiffness(res)
    lmax = float(np.max(res.link_length))
    Lref = max(float(np.max(res.R0)), float(res.s[-1]) / 100)
    scale = abs(res.membrane.pressure) * Lref + float(np.nanmax(np.abs(res.T), initial=0.0)) / (2 * math.pi * lmax)
    scale = max(scale, max(abs(res.membrane.weight), abs(res.membrane.snow)) * Lref, 1e-300)

    def smallest(strong):
        free, Z = _tangent(res, strong, control)
        if Z.shape[1] == 0:
            return math.nan, None, 0
        Kr = Z.T @ K[np.ix_(free, free)] @ Z
        w, v = np.linalg.eigh(0.5 * (Kr + Kr.T))
        mode = np.zeros(K.shape[0])
        mode[free] = Z @ v[:, 0]
        n = res.r.size
        return float(w[0]) / scale, np.column_stack([mode[:n], mode[n:]]), Z.shape[1]

    ls, _, dim = smallest(True)
    if dim == 0 or ls > EIG_RTOL:
        what = ("no free direction (every coordinate held by taut links, taut circles and supports)" if dim == 0
                else f"smallest reduced-Hessian eigenvalue {ls:.3g} > 0 on {dim} free directions")
        return MembraneStability(Verdict.STABLE, control, ls, math.nan, dim, scale, None, f"stable: {what}")
    lw, mode, dimw = smallest(False)
    if dimw and lw < -EIG_RTOL:
        return MembraneStability(Verdict.UNSTABLE, control, ls, lw, dim, scale, mode,
                                 f"unstable: reduced-Hessian eigenvalue {lw:.3g} < 0 keeping every active "
                                 "constraint (a saddle of the energy; reach this load by continuation or under "
                                 "volume control)")
    return MembraneStability(Verdict.MARGINAL, control, ls, lw, dim, scale, None,
                             f"marginal: smallest eigenvalue {ls:.3g} on the strongly active set, "
                             f"{lw:.3g} on all active constraints (second-order test inconclusive)")
