"""Gauss-Legendre quadrature rules on [0, 1], without numpy.polynomial.

The continuum check integrates the tangent over each link by composite Gauss rules.  numpy's
``polynomial.legendre.leggauss`` gives the same nodes and weights (to ~1e-16, tests/test_continuum_check.py),
but importing numpy.polynomial (and the numpy.ma it pulls in) made the continuum route's first solve of a
process ~3x its steady cost; the Golub-Welsch construction below needs only ``numpy.linalg``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["gauss_legendre"]


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The n-point Gauss-Legendre rule on [0, 1]: nodes (ascending) and weights (summing to 1).

    Golub & Welsch (1969): the nodes on [-1, 1] are the eigenvalues of the symmetric Jacobi matrix of the
    Legendre three-term recurrence (off-diagonal k / sqrt(4 k^2 - 1)), the weights 2 v_0^2 from the first
    components of its normalised eigenvectors; mapped to [0, 1] (x -> (x + 1) / 2, weights halved)."""
    if int(n) != n or n < 1:
        raise ValueError(f"gauss_legendre: n must be a positive integer, got {n!r}")
    k = np.arange(1, int(n))
    off = k / np.sqrt(4.0 * k * k - 1.0)
    x, v = np.linalg.eigh(np.diag(off, 1) + np.diag(off, -1))
    return 0.5 * (x + 1.0), v[0] ** 2
