"""The result of a membrane solve: nodes, stress resultants, wrinkling, kinks, volume, status, check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..result import Status
from .check import BalanceCheck
from .scene import Membrane, Seam

__all__ = ["MembraneResult"]


@dataclass(frozen=True)
class MembraneResult:
    """An equilibrium of an axisymmetric membrane with N meridian links (units as in :mod:`eqopt.membrane.scene`).

    Node arrays (N+1): ``s`` material arc length, ``r``, ``z`` position, ``R0`` pattern radius,
    ``T2`` hoop resultant [N/m] per unit meridian length (NaN where a support holds r),
    ``wrinkled`` (hoop resultant zero: the material circle is shortened by wrinkles),
    ``turning`` angle of the meridian [rad] (positive turning left).
    Link arrays (N): ``T`` total meridian force around the circle [N], ``T1 = T / (2 pi r_c)``
    meridian resultant [N/m] (r_c: centroid radius of the link's frustum), ``slack`` (link shorter than
    its material, no tension), ``band_weight`` [N] and ``band_split`` (its share on the link's first node).
    ``kinks``: nodes that turn the meridian much more than their neighbours (see
    :data:`eqopt.membrane.solve.KINK_RATIO`), where a concentrated ring force (:attr:`ring_tension`) acts.
    ``volume``: enclosed volume (of both sheets if one end is a seam).
    ``status`` is SOLVED only when IPOPT converged *and* ``check`` (the independent balance) passed.
    """

    membrane: Membrane
    N: int
    s: np.ndarray
    r: np.ndarray
    z: np.ndarray
    R0: np.ndarray
    T: np.ndarray
    T1: np.ndarray
    T2: np.ndarray
    wrinkled: np.ndarray
    slack: np.ndarray
    turning: np.ndarray
    kinks: np.ndarray
    volume: float
    band_weight: np.ndarray
    band_split: np.ndarray
    link_length: np.ndarray        # material length of each link (Pattern.chords)
    fixed: np.ndarray              # (N+1, 2) coordinates held by the supports
    force_unit: float              # the solver's nodal load unit F0 = 2 pi P Lref l [N]
    ground_force: np.ndarray       # (N+1) upward push of the floor on each node, total around the circle [N]
    status: Status
    native_status: str
    iterations: int
    solve_time: float
    setup_time: float
    check: BalanceCheck
    message: str

    def recheck(self, T1=None, T2=None) -> BalanceCheck:
        """:func:`~eqopt.membrane.check.balance_check` of these positions and loads with the given (default:
        the reported) resultants - e.g. to see that a perturbed stress field fails."""
        from .check import balance_check, hoop_lengths
        ds = hoop_lengths(self.s, self.r)
        return balance_check(self.r, self.z, self.T1 if T1 is None else T1, self.T2 if T2 is None else T2, ds=ds,
                             band_weight=self.band_weight, band_split=self.band_split,
                             pressure=self.membrane.pressure, fixed=self.fixed,
                             material_length=self.link_length, R0=self.R0, force_unit=self.force_unit,
                             ground_force=self.ground_force, ground=self.membrane.ground)

    @property
    def ok(self) -> bool:
        return self.status is Status.SOLVED

    @property
    def radius(self) -> float:
        """Largest radius of the inflated shape."""
        return float(np.max(self.r))

    @property
    def height(self) -> float:
        """Extent in z (for a seam: of both sheets, i.e. the thickness of a balloon)."""
        m = self.membrane
        if m.mirrored:
            z0 = m.start.z if isinstance(m.start, Seam) else m.end.z
            return 2.0 * float(np.max(np.abs(self.z - z0)))
        return float(np.max(self.z) - np.min(self.z))

    @property
    def wrinkled_fraction(self) -> float:
        """Fraction of the nodes whose r is free that are wrinkled."""
        free = np.isfinite(self.T2)
        return float(np.mean(self.wrinkled[free])) if free.any() else 0.0

    @property
    def reactions(self) -> np.ndarray:
        """(N+1, 2) support forces [N] from the independent balance (zero at free coordinates).  At a
        clamped rim this includes the pressure on the closing (base) disc, whose share the discrete
        volume puts on the rim node; :attr:`end_forces` is the meridian's pull alone."""
        return self.check.reactions

    @property
    def on_ground(self) -> np.ndarray:
        """Nodes pressed on the floor (ground force above 1e-6 of the nodal load unit; IPOPT's barrier
        leaves ~1e-10 on nodes off the floor)."""
        return self.ground_force > 1e-6 * self.force_unit

    @property
    def ring_tension(self) -> np.ndarray:
        """Tension [N] of the material circle at each node taken as a ring: ``T2 * ds`` with ``ds`` the
        pattern meridian length of the node (:func:`~eqopt.membrane.check.hoop_lengths`), i.e. the ring
        force / 2 pi.  At a kink held by a concentrated ring (a belt) T2 grows like N but the ring tension
        converges."""
        from .check import hoop_lengths
        return self.T2 * hoop_lengths(self.s, self.r)

    @property
    def end_forces(self) -> np.ndarray:
        """(2, 2) force [N] (r, z components, totals around the circle) with which the meridian pulls on
        its support at node 0 and at node N (the tension of the end link along it).  Unlike
        :attr:`reactions`, this excludes the pressure on the closing disc of a clamped rim."""
        d = np.diff(np.column_stack([self.r, self.z]), axis=0)
        u = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)[:, None]
        return np.array([self.T[0] * u[0], -self.T[-1] * u[-1]])

    def T1_ends(self) -> tuple[float, float]:
        """T1 at the two ends (s = 0 and s = L), extrapolated linearly from the two links next to each end (T1 is
        read at the link centroids, O(l) from the end: the end link's own value is O(l) off, this is O(l^2))."""
        a, b = self.r[:-1], self.r[1:]
        with np.errstate(invalid="ignore", divide="ignore"):
            frac = np.where(a + b > 0, (a + 2 * b) / (3 * (a + b)), 0.5)
        sc = self.s[:-1] + frac * np.diff(self.s)
        t = self.T1

        def ext(i, j, at):
            return float(t[i] + (t[j] - t[i]) * (at - sc[i]) / (sc[j] - sc[i]))

        return ext(0, 1, self.s[0]), ext(-1, -2, self.s[-1])

    def T1_nodes(self) -> np.ndarray:
        """Meridian resultant at the nodes (mean of the adjacent links; the end links at the ends)."""
        t = np.nan_to_num(self.T1, nan=0.0)
        out = np.empty(self.N + 1)
        out[0], out[-1] = self.T1[0], self.T1[-1]
        out[1:-1] = 0.5 * (t[:-1] + t[1:])
        return out

    def summary(self) -> str:
        return (f"{self.membrane.name}: N={self.N} {self.status.value} radius={self.radius:.6g} "
                f"height={self.height:.6g} volume={self.volume:.6g} wrinkled={self.wrinkled_fraction:.2f} "
                f"kinks={self.kinks.tolist()} | {self.message}")
