"""A bracketing root finder of our own: Brent's method on one scalar unknown, pure ``math``.

The closed forms of the theory (the catenary's sinh z / z = ratio, the parabola's length, the circular
arc, the grounded catenary's span equation) each need one root of a smooth monotone function on a known
bracket.  ``scipy.optimize.brentq`` did this, but importing scipy.optimize costs ~0.2 s (most of the first
``solve(method="continuum")`` of a process, issue 24 goal 4) for a few dozen lines of arithmetic.

:func:`brent_root` is Brent's method (R. P. Brent, *Algorithms for Minimization without Derivatives*,
1973, ch. 4) in the form of scipy's ``brentq`` (scipy/optimize/Zeros/brentq.c): the bracket [a, b] with
f(a) f(b) <= 0 is kept throughout; each step tries inverse quadratic interpolation (or the secant through
the last two points), and takes it only if it falls well inside the bracket and shrinks faster than
bisection would; otherwise it bisects.  So it never leaves the bracket and converges at least as fast as
bisection, superlinearly near a simple root.  The stopping rule is scipy's: stop when half the bracket
is below (xtol + rtol |x|) / 2, or f(x) == 0.  With the same f, tolerances and bracket the iterates are
the same as scipy's, so answers that were computed with brentq are unchanged (tests/test_bracket.py
compares them on hard brackets: a steep sinh, a flat cubic root, a root at a bracket end, a root at
1e-300, a discontinuous sign change).
"""

from __future__ import annotations

import math
from typing import Callable

__all__ = ["brent_root", "RootBracketError", "RootNotConverged", "BRENT_RTOL", "BRENT_XTOL", "BRENT_MAXITER"]

#: the smallest relative tolerance that means anything in double precision: a few units in the last place
#: of x (scipy's brentq refuses anything below 4 eps for the same reason); the default
BRENT_RTOL = 4.0 * 2.220446049250313e-16
#: default absolute tolerance (scipy's brentq default, 2e-12); the callers pass their own scale
BRENT_XTOL = 2e-12
#: iteration limit (scipy's default): Brent needs at most about log2(bracket / tolerance) bisections plus
#: the interpolation steps, ~60 for a bracket of 1 at 1e-16, so 100 is only reached by a defective f
BRENT_MAXITER = 100


class RootBracketError(ValueError):
    """f(a) and f(b) have the same strict sign (or are not finite): [a, b] brackets no root."""


class RootNotConverged(RuntimeError):
    """The iteration limit was reached before the bracket met the tolerance."""


def brent_root(f: Callable[[float], float], a: float, b: float, *, xtol: float = BRENT_XTOL,
               rtol: float = BRENT_RTOL, maxiter: int = BRENT_MAXITER) -> float:
    """A root of ``f`` in the bracket [a, b] (f(a) and f(b) of opposite signs or one of them zero).

    Returns x with |x - root| <= xtol + rtol |x| (or f(x) == 0).  Raises :class:`RootBracketError` when the
    bracket holds no sign change, :class:`RootNotConverged` after ``maxiter`` steps."""
    if not (xtol > 0.0):
        raise ValueError(f"xtol must be > 0, got {xtol!r}")
    if not (rtol >= BRENT_RTOL):
        raise ValueError(f"rtol must be >= {BRENT_RTOL!r} (4 eps), got {rtol!r}")
    xpre, xcur = float(a), float(b)
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if not (math.isfinite(fpre) and math.isfinite(fcur)) or math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise RootBracketError(f"f(a) and f(b) must have different signs: f({xpre!r}) = {fpre!r}, "
                               f"f({xcur!r}) = {fcur!r}")
    xblk = fblk = spre = scur = 0.0
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre          # the sign change lies between xcur and xblk
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):            # xcur is always the best point
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = 0.5 * (xtol + rtol * abs(xcur))
        sbis = 0.5 * (xblk - xcur)
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:                 # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:                            # inverse quadratic interpolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry      # a good short step
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0.0 else -delta)
        fcur = float(f(xcur))
    raise RootNotConverged(f"Brent's method did not converge in {maxiter} iterations (bracket half-width "
                           f"{abs(0.5 * (xblk - xcur)):.3e} at x = {xcur!r})")
