r"""Chebyshev-Lobatto collocation tools on an interval [0, L] (used by the spectral BVP engine).

Nodes s_k = L (1 - cos(pi k / n)) / 2, k = 0..n (increasing, both ends included).  A function
sampled there is represented by its degree-n interpolant; ``integration_matrix`` returns the
matrix J with (J f)_k = int_0^{s_k} p_f(s) ds (exact for polynomials of degree n), its last row
is the Clenshaw-Curtis quadrature over [0, L].  ``coefficients`` gives the Chebyshev
coefficients (their tail measures how well the grid resolves a function), ``interpolate`` the
barycentric interpolant at arbitrary points (stable for any n).
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["nodes", "integration_matrix", "coefficients", "interpolate", "refine"]


@functools.lru_cache(maxsize=32)
def _unit(n: int):
    """Nodes on [-1, 1] (increasing), values->coefficients matrix, antiderivative matrix, weights."""
    k = np.arange(n + 1)
    theta = np.pi - np.pi * k / n          # t_k = cos(theta_k) = -cos(pi k / n), increasing
    t = np.cos(theta)
    tj = np.cos(np.outer(k, theta))        # tj[j, k] = T_j(t_k)
    half = np.ones(n + 1)
    half[0] = half[-1] = 0.5
    coef = (2.0 / n) * tj * half[None, :] * half[:, None]   # c = coef @ f
    # antiderivatives P_j(t) = int_{-1}^t T_j, evaluated at the nodes: pk[k, j]
    pk = np.empty((n + 1, n + 1))
    pk[:, 0] = t + 1.0
    if n >= 1:
        pk[:, 1] = 0.5 * (t * t - 1.0)
    for j in range(2, n + 1):
        tp = np.cos((j + 1) * theta)
        tm = np.cos((j - 1) * theta)
        sgn_p = (-1.0) ** (j + 1)
        sgn_m = (-1.0) ** (j - 1)
        pk[:, j] = 0.5 * (tp / (j + 1) - tm / (j - 1)) - 0.5 * (sgn_p / (j + 1) - sgn_m / (j - 1))
    integ = pk @ coef                       # on [-1, 1]
    bary = (-1.0) ** k * half
    for arr in (t, coef, integ, bary):
        arr.setflags(write=False)
    return t, coef, integ, bary


def nodes(n: int, length: float) -> np.ndarray:
    """The n + 1 Chebyshev-Lobatto points on [0, length], increasing."""
    return 0.5 * length * (_unit(n)[0] + 1.0)


def integration_matrix(n: int, length: float) -> np.ndarray:
    """J with (J f)_k = int_0^{s_k} p_f; J[-1] are the Clenshaw-Curtis weights on [0, length]."""
    return 0.5 * length * _unit(n)[2]


def coefficients(values: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients of the interpolant through ``values`` at the n + 1 nodes (last axis)."""
    n = values.shape[-1] - 1
    return values @ _unit(n)[1].T


def interpolate(values: np.ndarray, length: float, s) -> np.ndarray:
    """Barycentric interpolation of node ``values`` (..., n + 1) at points ``s`` in [0, length]."""
    values = np.asarray(values, dtype=float)
    n = values.shape[-1] - 1
    t_nodes, _, _, bary = _unit(n)
    s = np.atleast_1d(np.asarray(s, dtype=float))
    t = 2.0 * s / length - 1.0
    diff = t[:, None] - t_nodes[None, :]
    exact = diff == 0.0
    diff[exact] = 1.0
    w = bary[None, :] / diff
    hit = exact.any(axis=1)
    if hit.any():
        w[hit] = exact[hit].astype(float)
    w /= w.sum(axis=1, keepdims=True)
    return values @ w.T


def refine(values: np.ndarray, length: float, n_new: int) -> np.ndarray:
    """Node values on a grid of degree n_new, interpolated from the current grid."""
    return interpolate(values, length, nodes(n_new, length))
