"""Air-supported roofs under accumulating snow (issue 22): the accumulation protocol, collapse loads, their
boundary over h/g and L/x0, early-warning indicators.  The snow load itself is :mod:`eqopt.loads.snow`.

:func:`accumulate` raises the snow at fixed weight and pressure by arclength continuation
(:func:`eqopt.continuation.arclength.trace`) with stability at every point and stops at the first loss of
stability or existence (the collapse load s_c: a fold or a branch point, :class:`Collapse`);
:func:`collapse_load` finds s_c by a converged bisection on the stability of the continued state (cheaper:
the collapse boundary and the convergence in N use it); :mod:`eqopt.snow.indicators` reads the warnings
along the path.  See ``docs/snow.md``.
"""

from .accumulation import (Accumulation, Collapse, CollapseKind, accumulate, base_scene, collapse_load,
                           naive_collapse_load, post_collapse)
from .indicators import Indicators, indicators, remaining_snow

__all__ = ["accumulate", "Accumulation", "Collapse", "CollapseKind", "collapse_load", "naive_collapse_load",
           "base_scene", "post_collapse", "indicators", "Indicators", "remaining_snow"]
