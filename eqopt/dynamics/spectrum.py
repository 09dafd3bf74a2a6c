"""The linearised bead dynamics about a rest state (:class:`Linearisation`) and its assembly from a bead
state's forces (:func:`linearise_state`); :mod:`eqopt.dynamics.linear` explains the model and builds it from a
shape, :mod:`eqopt.dynamics.model` uses it to test whether a rest is stable.  This module imports neither."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Linearisation", "linearise_state", "upper_rates", "damped_growth_rate", "BEAD_FD_STEP", "BEAD_NEWTON_RTOL", "BEAD_STEP_FLOOR",
           "COMPLEX_RTOL", "PERTURBATION_RTOL"]

#: central-difference step (x0 units) of the bead forces' Jacobian: truncation ~ (k / l^2) h^2 ~ 1e-7 of
#: entries ~ k = EA / (2 l) ~ 1e4 at the default EA, round-off ~ eps |F| / h ~ 1e-10: both negligible
BEAD_FD_STEP = 1e-7
#: the bead equilibrium's Newton stops when the largest force is below this times the largest nodal load
#: (round-off of the spring forces, k |X| eps ~ 1e-12 of them)
BEAD_NEWTON_RTOL = 1e-9
_BEAD_NEWTON_MAX = 12
#: ... or when a Newton step moves no bead by more than this (x0 units): the positions' round-off, reached
#: where the loads are tiny and the force floor above is below the springs' round-off
BEAD_STEP_FLOOR = 1e-13
#: relative size of the random perturbations of K / m whose effect on max Re s measures how well the spectrum
#: is determined (:meth:`Linearisation.sensitivity`): a few hundred eps, the size of assembly round-off
PERTURBATION_RTOL = 1e-13
#: a ``nu`` counts as complex (the undamped flutter test) when |Im nu| exceeds this times |nu|: round-off splits
#: a double eigenvalue of a non-symmetric matrix by ~sqrt(eps) ~ 1e-8 relative, so the test is robust above
#: that, and |Im nu| grows like sqrt(distance) past a coalescence: the onset is then located to ~(1e-6)^2
COMPLEX_RTOL = 1e-6


def upper_rates(nu, damping: float) -> np.ndarray:
    """Re s of the faster-growing root of ``s^2 + damping s + nu = 0`` for each eigenvalue ``nu``."""
    g = float(damping)
    return (-0.5 * g + np.sqrt(0.25 * g * g - np.asarray(nu, dtype=complex))).real


def damped_growth_rate(nu, damping: float) -> float:
    """max Re s over the roots of ``s^2 + damping s + nu = 0`` for the eigenvalues ``nu`` (-inf when none)."""
    rates = upper_rates(nu, damping)
    return float(np.max(rates)) if rates.size else -np.inf


@dataclass(frozen=True, eq=False)
class Linearisation:
    """The linearised bead dynamics about one equilibrium: ``m q'' + gamma m q' + K q = 0`` in the coordinates ``basis``."""

    mass: float
    damping: float
    stiffness: np.ndarray   # Kr in units |g| (force per length)
    basis: np.ndarray       # Z: the tangent space of the active constraints, (2 (N - 1), n)

    @property
    def nu(self) -> np.ndarray:
        """Eigenvalues of Kr / m (omega^2 of the undamped modes when real positive), sorted by real part."""
        ev = np.linalg.eigvals(self.stiffness / self.mass) if self.stiffness.size else np.zeros(0, complex)
        return ev[np.argsort(ev.real, kind="stable")].astype(complex)

    def eigenvalues(self) -> np.ndarray:
        """The 2n eigenvalues s of the motion (``s^2 + gamma s + nu = 0``), sorted by decreasing real part."""
        nu, g = self.nu, self.damping
        root = np.sqrt(0.25 * g * g - nu + 0j)
        s = np.concatenate([-0.5 * g + root, -0.5 * g - root])
        return s[np.argsort(-s.real, kind="stable")]

    def growth_rate(self) -> float:
        """max Re s: the exponential rate of the fastest-growing (or slowest-decaying) small motion."""
        s = self.eigenvalues()
        return float(s[0].real) if s.size else -np.inf

    def fastest_mode(self) -> tuple[float, np.ndarray]:
        """(max Re s, the real part of its mode as interior-node displacements (N - 1, 2), largest |move| 1),
        from one eigendecomposition of K / m (growth_rate and mode would take one each)."""
        if not self.stiffness.size:
            return -np.inf, np.zeros((0, 2))
        ev, vec = np.linalg.eig(self.stiffness / self.mass)
        rate = upper_rates(ev, self.damping)
        k = int(np.argmax(rate))
        move = (self.basis @ vec[:, k]).real.reshape(-1, 2)
        return float(rate[k]), move / max(float(np.max(np.abs(move))), 1e-300)

    def sensitivity(self, samples: int = 4) -> float:
        """The spread of max Re s over ``samples`` random perturbations of K / m of relative size
        PERTURBATION_RTOL (seeded): ~1e-12 for a well-conditioned spectrum; O(1) near a cluster of nearly
        defective eigenvalues (non-normal K: eigenvector condition numbers ~1e15), where no double-precision
        eigensolver determines the spectrum, and so neither the growth rate nor a crossing."""
        K = self.stiffness / self.mass
        if not K.size:
            return 0.0
        rng = np.random.default_rng(0)
        rates = []
        for _ in range(samples):
            nu = np.linalg.eigvals(K + PERTURBATION_RTOL * float(np.max(np.abs(K))) * rng.standard_normal(K.shape))
            rates.append(damped_growth_rate(nu, self.damping))
        return float(max(rates) - min(rates))

    def flutter_pair(self) -> int | None:
        """Index (into :attr:`nu`) of the complex pair with the smallest frequency, or None when every ``nu``
        is real (|Im nu| <= COMPLEX_RTOL |nu|): the undamped test."""
        nu = self.nu
        cplx = np.flatnonzero(np.abs(nu.imag) > COMPLEX_RTOL * np.maximum(np.abs(nu), 1e-300))
        return None if not cplx.size else int(cplx[np.argmin(nu[cplx].real)])

    def mode(self, k: int) -> np.ndarray:
        """The complex mode of ``nu[k]`` as interior-node displacements (N - 1, 2), largest |move| 1."""
        ev, vec = np.linalg.eig(self.stiffness / self.mass)
        order = np.argsort(ev.real, kind="stable")
        move = (self.basis @ vec[:, order[k]]).reshape(-1, 2)
        return move / max(float(np.max(np.abs(move))), 1e-300)


def linearise_state(st, gamma: float) -> tuple[Linearisation, np.ndarray]:
    """(the linearisation, the bead equilibrium's non-dimensional nodes) of a bead state ``st`` (a
    :class:`~eqopt.dynamics.model.BeadState`) at the bead model's own equilibrium near its positions: Newton on
    its forces with a central-difference Jacobian, all 2 (N - 1) interior coordinates free.  Raises
    ``RuntimeError`` when Newton does not converge (no bead equilibrium near the state)."""
    X = st.X.copy()
    free = slice(1, X.shape[0] - 1)

    def F(x):
        Y = X.copy()
        Y[free] = x.reshape(-1, 2)
        return st.forces(Y)[free].ravel()

    def jac(x):
        J = np.empty((x.size, x.size))
        for j in range(x.size):
            e = np.zeros(x.size)
            e[j] = BEAD_FD_STEP
            J[:, j] = (F(x + e) - F(x - e)) / (2 * BEAD_FD_STEP)
        return J

    x = X[free].ravel().copy()
    scale = max(float(np.max(np.abs(st.loads.forces(X)))), 1e-300)
    for _ in range(_BEAD_NEWTON_MAX):
        R = F(x)
        if float(np.max(np.abs(R))) <= BEAD_NEWTON_RTOL * scale:
            break
        try:
            dx = np.linalg.solve(jac(x), R)
        except np.linalg.LinAlgError as exc:   # an exactly singular Jacobian (measured: a tent h/g = 1.6 contact
            # state, N = 30): no Newton step, so no bead equilibrium found - the documented RuntimeError
            raise RuntimeError(f"no bead-model equilibrium near the given shape (singular force Jacobian: "
                               f"{exc})") from exc
        x = x - dx
        if float(np.max(np.abs(dx))) <= BEAD_STEP_FLOOR:   # converged to round-off of the positions
            break
    else:
        raise RuntimeError(f"no bead-model equilibrium near the given shape (force residual "
                           f"{float(np.max(np.abs(F(x)))):.2e} after {_BEAD_NEWTON_MAX} Newton steps)")
    X[free] = x.reshape(-1, 2)
    return Linearisation(st.mass, float(gamma), -jac(x), np.eye(x.size)), X
