r"""Small motions of the bead model about an equilibrium: ``m q'' + gamma m q' + K q = 0``.

Every bead carries the same mass ``m = l`` (one link, unit line density) and the damping is ``-gamma m v``
(mass-proportional, :class:`~eqopt.dynamics.options.DynamicsOptions` ``damping``), so the quadratic
eigenproblem decouples exactly in the eigenvectors of ``K / m``: each eigenvalue ``nu`` of ``K / m`` gives the
two motions ``s^2 + gamma s + nu = 0``.  Real positive ``nu``: an oscillation of frequency ``sqrt(nu)``
(undamped) decaying at ``gamma / 2``; a complex pair: flutter (one ``s`` of the pair has Re s > 0 undamped,
and for ``gamma > 0`` once ``(Im nu)^2 > gamma^2 Re nu``).

Two stiffness operators are used (:class:`Linearisation` holds either):

* the inextensible limit (:func:`eqopt.continuation.hopf.linearise`): the reduced stiffness ``Z^T K Z`` on the
  tangent space of the active constraints (the EA -> infinity limit of the springs);
* the bead model itself (:func:`bead_linearisation`): ``K = -dF/dX`` of :meth:`BeadState.forces` (springs of
  the options' ``axial_stiffness``, the scene's loads, repulsion, penalties) at the bead model's own
  equilibrium near a given shape (Newton with a central-difference Jacobian), all 2 (N - 1) coordinates free.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..solvers.base import DiscreteProblem
from .model import BeadState, load_scale
from .options import DynamicsOptions
from .spectrum import (BEAD_FD_STEP, BEAD_NEWTON_RTOL, COMPLEX_RTOL, PERTURBATION_RTOL,
                       Linearisation, linearise_state)

__all__ = ["Linearisation", "bead_linearisation", "simulated_growth", "stiffness_to_nu", "link_mass",
           "BEAD_FD_STEP", "BEAD_NEWTON_RTOL", "COMPLEX_RTOL", "PERTURBATION_RTOL"]


def bead_linearisation(scene, nodes, options: DynamicsOptions | None = None, damping: float | None = None
                       ) -> tuple[Linearisation, np.ndarray]:
    """(the bead model's linearisation, its equilibrium nodes in the scene's units) near ``nodes``.

    ``damping``: the rate used (default: the options' own).  Raises ``RuntimeError`` when Newton on the bead
    forces does not converge (no bead equilibrium near ``nodes``)."""
    opt = DynamicsOptions() if options is None else options
    st = BeadState(scene, opt, nodes)
    lin, X = linearise_state(st, opt.damping if damping is None else float(damping))
    return lin, X * st.x0


def link_mass(scene) -> float:
    """One bead's mass in the bead model's units: one link of unit line density, l = L / (N x0)."""
    return scene.length / (scene.segments * scene.x0)


def stiffness_to_nu(scene) -> float:
    """The factor from eqopt.stability's reduced stiffness (in its load unit) to ``K / m`` of the bead model's
    linearisation (force per length in the load scale q, one link's mass): eigenvalues of the first times it are
    the ``nu`` of :class:`Linearisation` (:func:`eqopt.continuation.hopf.linearise`'s scaling)."""
    q_s = DiscreteProblem.from_scene(scene).load_unit    # eqopt.stability.reduced_stiffness's load unit
    return q_s / (load_scale(scene) * link_mass(scene))


#: the growth check reads the envelope of the deviation as its maximum over windows of this length (time
#: units; the critical oscillations have periods ~1.3-3, so a window holds about half a period or more)
GROWTH_WINDOW = 0.5
#: ... and fits its logarithm where it is below this (x0 units): the linear regime of a 1e-4 start
GROWTH_LINEAR_LIMIT = 1e-2


def simulated_growth(scene, nodes, options: DynamicsOptions | None = None, duration: float = 6.0,
                     amplitude: float = 1e-4) -> tuple[float, float]:
    """(max Re s of the bead model's linearisation, the growth rate a direct bead simulation measures).

    The bead run starts at the bead equilibrium near ``nodes`` displaced by ``amplitude`` x0 along the real
    part of the critical mode (the eigenvector of the eigenvalue with the largest Re s); the measured rate is
    the slope of log(max deviation from the bead equilibrium) over windows of GROWTH_WINDOW, fitted while the
    deviation stays below GROWTH_LINEAR_LIMIT."""
    from .model import simulate
    opt = DynamicsOptions() if options is None else options
    lin, Xb = bead_linearisation(scene, nodes, opt)
    rate, mode = lin.fastest_mode()
    X0 = Xb.copy()
    X0[1:-1] += amplitude * mode
    dev = []
    run_opt = replace(opt, max_time=duration, min_time=duration)
    simulate(scene, initial=X0, options=run_opt, max_time=duration, record=False,
             monitor=lambda st: dev.append((st.t, float(np.max(np.abs(st.X * st.x0 - Xb))))))
    dev = np.array(dev)
    starts = np.arange(0.0, duration, GROWTH_WINDOW)
    env = np.array([dev[(dev[:, 0] >= a) & (dev[:, 0] < a + GROWTH_WINDOW), 1].max() for a in starts])
    ok = (env < GROWTH_LINEAR_LIMIT) & (env > 0)
    return rate, float(np.polyfit(starts[ok] + 0.5 * GROWTH_WINDOW, np.log(env[ok]), 1)[0])
