"""Every numerical threshold eqopt uses, named once, with its reason.

All values are in non-dimensional units: lengths divided by the span x0,
forces per length divided by the load scale q (the largest load intensity),
so tensions are in units of q * x0 and nodal loads in units of q * x0 / N.
"""

#: Default solver tolerance (IPOPT ``tol``; Clarabel gap/feasibility tolerances).
#: The discretisation error is O(1/N^2) ~ 1e-4..1e-8 for N = 100..10000, so
#: 1e-9 keeps the solver error far below it.
SOLVER_TOL = 1e-9

#: The independent check accepts a result when the force-balance residual,
#: relative to the largest nodal load, is below this.  Newton-polished results
#: reach ~1e-12; an un-polished interior-point result ~ sqrt(tolerance).
CHECK_FORCE_RTOL = 1e-6

#: Links may be stretched by at most this fraction of l (interior-point
#: iterates sit slightly outside the feasible set).
CHECK_STRETCH_RTOL = 1e-7

#: Compression allowed by the check, relative to the largest tension.
CHECK_TENSION_RTOL = 1e-7

#: Complementarity T_j * (l - |d_j|) allowed, relative to T_max * l.
CHECK_COMPLEMENTARITY_RTOL = 1e-6

#: Penetration of obstacles / self-contact distance allowed, relative to l.
CHECK_PENETRATION_RTOL = 1e-6

#: A link counts as slack (a sub-grid fold carrying no tension) when it is
#: shorter than l by more than this fraction.
SLACK_RTOL = 1e-6

#: A kink is an interior node whose tension is at most this many nodal loads
#: (a smooth string carries O(q * x0) tension, a kink O(q * x0 / N)) ...
KINK_TENSION_NODAL = 8.0
#: ... and whose turning angle is at least this (rad); smooth turning is O(1/N).
KINK_MIN_ANGLE = 0.05

#: Self-contact: two non-adjacent nodes keep at least this distance, in units
#: of the link length l (the string's effective thickness).
CONTACT_DISTANCE = 1.0
#: Pairs closer than CONTACT_DISTANCE * (1 + CONTACT_MARGIN) * l are added to
#: the active contact set before the re-solve.
CONTACT_MARGIN = 0.25
#: At most this many detect-add-resolve rounds.
CONTACT_MAX_ROUNDS = 8

#: Polishing Newton on the active set stops at this relative residual.
NEWTON_TOL = 1e-12
NEWTON_MAX_ITER = 30
