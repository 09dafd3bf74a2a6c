"""Following equilibria along a parameter: load-ratio sweeps with continuation, and regime grids.

* :func:`sweep` (module :mod:`eqopt.continuation.sweeps`): continuation along a load ratio or L/x0
  in both directions, branch jumps, hysteresis, resumable files;
* :func:`grid` (module :mod:`eqopt.continuation.grids`): regimes over (L/x0, load ratio), lines in
  parallel on local processes or a Dask cluster.

Both are application layers on top of :func:`eqopt.solve`; nothing below them imports them.
"""

from .grids import GridResult, grid, load_grid
from .sweeps import PARAMETERS, SweepPoint, SweepResult, load_sweep, scene_at, sweep
from .arclength import TraceResult, trace
from .fold_continuation import FoldCurve, fold_curve
from .branch_point_curve import branch_point_curve

__all__ = ["sweep", "SweepResult", "SweepPoint", "load_sweep", "scene_at", "PARAMETERS", "grid", "GridResult",
           "load_grid", "fold_curve", "FoldCurve", "branch_point_curve"]
