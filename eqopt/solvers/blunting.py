"""A V sharper than the string's thickness allows, re-solved as the V blunted by self-contact at its apex.

The shooting starts of the equations back-end (:mod:`eqopt.solvers.shooting`) know no contact rows: under
gravity against wind inside the critical range they find the kinked V with nodes N/2 - 1 and N/2 + 1
closer than the contact distance (a turn sharper than 120 degrees).  With self-contact on, that state is
not an equilibrium of the thick string, but the one next to it is: the same V with the pair(s) that are
too close held at the contact distance (the paper's physical kink, stabilised by self-contact).
:func:`blunted` finds it by Newton on the active set from the sharp V, with only the closest pair active at
first (the active-set rounds add the others if they stay too close once the apex has opened).  Measured:
g - w at w/g = 2.145 and 2.3 (L/x0 = 1.5) at N = 50 and 200, where the cold solve answered NO_EQUILIBRIUM
although a sweep from w/g = 2.0 follows that self-contact branch; the same states as the sweep's.
"""

from __future__ import annotations

import numpy as np

from ..constraints import ConstraintSet, RowKind
from . import settings as cfg

__all__ = ["blunted"]


def blunted(problem, cons: ConstraintSet, out, tried: list):
    """((Newton's outcome, the constraint set with the added pairs), iterations) from the converged state
    ``out`` of ``cons`` whose nodes come closer than the contact distance; None instead of the pair when no
    pair is too close or Newton gives no state clear of crossings and of other pairs that are too close."""
    from .contact import contact_violations
    from .newton_solves import active_set_solve
    _, near = contact_violations(problem, out.nodes, set())  # only the pairs actually too close
    if not near:
        return None, 0
    N = problem.N
    old = np.column_stack([cons.a, cons.b])[cons.kind == RowKind.PAIR]
    pairs = np.vstack([old, np.array(sorted(near), dtype=int).reshape(-1, 2)])
    blunt = ConstraintSet.build(problem, pairs)
    lam = np.zeros(blunt.size)
    lam[:N] = out.lam[:N]
    active = np.zeros(blunt.size, dtype=bool)
    active[:N] = out.active[:N]
    g = blunt.values(out.nodes)
    active[int(np.argmin(np.where(blunt.kind == RowKind.PAIR, g, np.inf)))] = True  # the closest pair first
    res = active_set_solve(problem, blunt, out.nodes, lam, active, max_iter=cfg.SHOOTING.start_newton_max_iter,
                           stagnation=cfg.SHOOTING.blunt_stagnation_steps)
    tried.append(f"  ... nodes closer than the contact distance: Newton with {len(near)} contact pair(s) from it: "
                 f"{res.message} ({res.iterations} it)")
    if not res.converged:
        return None, res.iterations
    cross, close = contact_violations(problem, res.nodes, {tuple(map(int, p)) for p in pairs})
    return ((res, blunt) if cross.shape[0] == 0 and not close else None), res.iterations
