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

#: A converged solver answer whose only defects are force balance up to this
#: many nodal loads and stretch up to CHECK_STRETCH_LOOSE_RTOL (an un-polished
#: interior-point answer: ~1e-3 nodal loads at tol 1e-9) is reported as
#: INACCURATE ("reduced accuracy, enable polish") rather than CHECK_FAILED.
CHECK_FORCE_LOOSE_RTOL = 1e-2
CHECK_STRETCH_LOOSE_RTOL = 1e-4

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

# ---- active-set Newton polish (eqopt.solvers.newton) ----------------------
#: Roundoff floor of the Newton residual: a position rounded by eps changes a
#: link force by ~eps * T_max / l, i.e. eps * T_max / l^2 nodal loads (l = L/(N x0)
#: is the scaled link length), so the Newton iteration counts as converged at
#: max(NEWTON_TOL, this factor * eps * max(1, T_max) / l^2): 6e-11 at N = 100,
#: 1e-7 at N = 4000 for L/x0 = 1.5 -- still 10x below CHECK_FORCE_RTOL.
NEWTON_ROUNDOFF_FACTOR = 64.0
#: Regularisation mu (relative to the largest diagonal of J^T J) of the
#: Levenberg-Marquardt step used when the Newton matrix is singular (slack
#: regions, zero-tension families): (J^T J + mu I) dz = -J^T R.
NEWTON_LM_REG = 1e-12
#: Backtracking line search: at most this many halvings of the step.
NEWTON_MAX_HALVINGS = 30
#: Polish: a link is taut when its tension exceeds this fraction of the largest
#: tension, or its length is within SLACK_RTOL of l.  Interior-point tensions of
#: slack links are O(duality gap) ~ 1e-9, taut ones O(1).
POLISH_TAUT_TENSION_RTOL = 1e-6
#: Polish: a contact / obstacle multiplier is active when it exceeds this
#: fraction of the largest nodal load (interior-point multipliers of inactive
#: contacts are O(duality gap / distance)).
POLISH_ACTIVE_FORCE_RTOL = 1e-5
#: Polish: at most this many active-set corrections (drop negative
#: multipliers, add stretched links / penetrating nodes) before giving up.
POLISH_MAX_ROUNDS = 4

#: Sweeps (eqopt.sweep): a step whose largest node displacement exceeds this
#: (in units of x0) is refined by bisection; if the finest sub-step still moves
#: the shape this much, the point is marked as a branch jump (snap-through).
#: Smooth continuation with 60 steps over a load-ratio range moves nodes by
#: ~0.01-0.03 x0 per step, a snap-through by O(0.1-1) x0.
SWEEP_REFINE_SHAPE = 0.08
#: ... and likewise for the energy, relative to q * L * x0 (q = load scale).
SWEEP_REFINE_ENERGY = 0.05
#: Largest bisection depth of one sweep step (a step costs at most 2^(d+1) - 1 solves).
SWEEP_MAX_REFINE = 3
#: Up and down branches count as different at a value (hysteresis) when their
#: shapes differ by more than this (largest node distance / x0): far above the
#: solver error (~1e-9) and the warm-start path dependence of a unique
#: solution (~1e-7), far below a branch difference (O(0.1)).
SWEEP_BRANCH_DIFF = 1e-3

# ---- equations back-end, regimes, stability (issue 4) ----------------------
#: Newton on the active set (equations back-end) stops when the force residual
#: and the active-constraint residual, both relative to one link length / one
#: nodal load, are below this (a little above NEWTON_TOL: the bridge/wind
#: Jacobian is assembled in double precision from N link terms).
EQUATIONS_NEWTON_TOL = 1e-11
#: At most this many damped Newton steps per active set ...
EQUATIONS_NEWTON_MAX_ITER = 60
#: ... and at most this many active-set changes (drop links with T < 0, add
#: links that would stretch, add obstacle contacts).
EQUATIONS_MAX_ROUNDS = 80
#: A multiplier (tension, contact force) counts as negative, and its constraint
#: is dropped from the active set, below -EQUATIONS_MULTIPLIER_RTOL times one
#: nodal load (tensions are O(1) in scaled units, nodal loads O(1/N)).
EQUATIONS_MULTIPLIER_RTOL = 1e-9
#: An inactive constraint is violated (and added) when it is violated by more
#: than this fraction of a link length.
EQUATIONS_VIOLATION_RTOL = 1e-10
#: NO_EQUILIBRIUM is reported when the smallest force residual reachable with
#: T >= 0 (relative to a nodal load, IPOPT least squares) stays above this:
#: a hundred times the check's force tolerance, so a slow solver cannot be
#: mistaken for a proof of non-existence.
NO_EQUILIBRIUM_FORCE_RTOL = 1e-4
#: A link carries "zero tension" when T is below this many nodal loads
#: (a mathematical kink carries O(1) nodal loads; a degenerate family ~0).
ZERO_TENSION_NODAL = 1e-6
#: Singular values of the active-set Jacobian below this fraction of the
#: largest count towards the null space (the dimension of a degenerate family).
DEGENERACY_SVD_RTOL = 1e-9
#: Stability: eigenvalues of the reduced Hessian / reduced force Jacobian with
#: |lambda| below this fraction of the largest |lambda| are "neutral" (zero
#: modes); imaginary parts above it mark flutter (non-conservative loads).
STABILITY_NEUTRAL_RTOL = 1e-9

#: NLP back-end: a contact or obstacle multiplier whose force is below this many
#: nodal loads (q * l) is reported as inactive (interior-point multipliers of
#: inactive constraints are ~ mu / slack, far below; dropping them changes the
#: force balance by less than CHECK_FORCE_RTOL).
ACTIVE_FORCE_NODAL = 1e-8
#: Self-contact loop: for a crossing of links (j, k), constrain the node pairs of
#: both links and of this many nodes either side (the crossing region of the
#: next solve is then usually already covered).
CONTACT_CROSSING_HALO = 3
#: Self-contact loop: a constrained pair farther apart than this many contact
#: distances that carries no force is dropped when a round re-solves anyway.
CONTACT_DROP_DISTANCE = 3.0
#: Relaxed complementarity T_j g_j / l <= this in the IPOPT fallback of the
#: equations back-end (the active set is then settled exactly by Newton).
EQUATIONS_COMPLEMENTARITY_RELAX = 1e-10
#: Self-contact loop: when the direct solve keeps crossing itself, the pressure
#: is ramped from 0 (a dead load cannot self-contact) in steps of at most
#: 1/CONTACT_CONTINUATION_STEPS of its value (halved when a step crosses
#: itself, regrown x1.5 after a success; a cold re-solve with contact pairs
#: from the arc took up to ~900 IPOPT iterations at N = 100, a step ~10) ...
CONTACT_CONTINUATION_STEPS = 10
#: ... and the continuation gives up below this step.
CONTACT_CONTINUATION_MIN_STEP = 1e-3
#: Self-contact loop: barrier start of a re-solve from the last non-crossing
#: state with newly added pairs ("cold": IPOPT's default mu_init; "warm": the
#: warm-start settings).  Measured at N = 100, h/g = 0.9..1.1: "cold" let the
#: strands pass through each other again and two of three cases ran out of
#: rounds; "warm" keeps the start's shape and solved all.
CONTACT_RESTART_BARRIER = "warm"
#: A kink is also *sharp*: its turning angle exceeds this many times the mean
#: turning angle of the nodes two and three links away on either side (a
#: smooth curve turns by about the same angle at neighbouring nodes, a kink
#: joins nearly straight pieces).  Without it every node of a low-tension
#: smooth arch at small N would count as a kink.
KINK_SHARPNESS = 3.0
#: Self-contact loop: a round whose state penetrates unconstrained pairs (no
#: crossing) re-solves with those pairs from "self" (that state) or "start"
#: (the round's own start, which does not penetrate them).
CONTACT_PENETRATED_RESTART = "start"
#: A Newton step of the equations back-end moves no node by more than this
#: many link lengths (longer steps are scaled down; prevents link flips).
EQUATIONS_MAX_STEP_LINKS = 1.0
#: The equations back-end starts with every obstacle / self-contact row active
#: whose gap is below this many link lengths (interior-point starts sit ~1e-6 l
#: off their obstacles; a wider margin can pin nodes that cannot reach it).
EQUATIONS_START_CONTACT_MARGIN = 1e-3

#: SOCP warm start: Newton steps allowed on the previous active set before the
#: back-end falls back to Clarabel (a converged, sign-feasible Newton state is a
#: KKT point of the convex SOCP, hence its optimum).  A nearby scene converges
#: in 3-5 steps; more means the active set changed.
SOCP_WARM_NEWTON_MAX_ITER = 8
#: Self-contact continuation: after an accepted step, also constrain node pairs
#: at least 3 apart along the string that are closer than this many contact
#: distances (the next to touch as the double strand grows).  Measured at
#: N = 100, h/g = 0.9..1.2: 1.5 -> 164..256 IPOPT iterations in all, 2.5 -> 110..187.
CONTACT_LOOKAHEAD = 2.5
#: Wall-time cap (s) of one IPOPT complementarity least-squares fallback solve
#: (a limit on effort, not a numerical threshold; hitting it gives ITERATION_LIMIT).
EQUATIONS_IPOPT_WALL_TIME = 30.0
#: Self-contact loop: a warm start (a sweep) whose re-solve crosses itself is
#: re-solved from itself with the added pairs at most this many times before
#: the pressure continuation from 0 takes over (measured: when the warm start's
#: branch has ended, e.g. the upward arch below h/g ~ 1.5 at L/x0 = 1.5, each
#: further restart costs hundreds of IPOPT iterations and does not help).
CONTACT_WARM_RESTARTS = 2
#: Active-set Newton core (eqopt.solvers.newton): an LU step longer than this
#: many times (1 + |residual|) comes from a numerically singular Newton matrix
#: (a degenerate family) and is replaced by the regularised least-squares step
#: (the threshold the equations back-end used for its least-squares step).
NEWTON_SINGULAR_STEP_RATIO = 1e8
#: Active-set Newton core: the iteration stops as stagnating when the residual
#: 2-norm has not halved over this many accepted steps (as the equations
#: back-end did with its 60-step limit; the SOCP warm path stops at 8 steps
#: anyway, polish at NEWTON_MAX_ITER = 30, so only its last steps can be cut).
NEWTON_STAGNATION_STEPS = 25
#: solve() skips the Newton polish when a contact-free answer has force balance,
#: stretch and complementarity all below this (relative as in the check): IPOPT without active contacts gives
#: force ~5e-13 and complementarity ~1.5e-10 (links short by ~1e-10 l); answers
#: with contacts (force ~4e-8) or a touchdown on the ground (~5e-9) are polished.
POLISH_SKIP_RTOL = 1e-9
#: IPOPT's bound_relax_factor for the NLP back-end (default 1e-8 relaxes every
#: inequality, |d|^2/l^2 <= 1 + 1e-8: links came out 4.9e-9 l too long, enough to
#: force a Newton polish on every answer).  1e-12 keeps the stretch ~1e-12.
NLP_BOUND_RELAX = 1e-12
#: solve(..., stability=True, descend=True): an unstable conservative state is
#: perturbed along its unstable mode by this many link lengths (largest node
#: move) in both senses and re-minimised ...
SADDLE_ESCAPE_STEP = 0.2
#: ... a trial counts only if its energy is lower by at least this fraction
#: (far above IPOPT's 1e-9 tolerance, so returning to the saddle is not "lower") ...
SADDLE_ESCAPE_ENERGY_RTOL = 1e-9
#: ... and at most this many descents are made (each may end on another saddle).
SADDLE_ESCAPE_MAX_STEPS = 3

# ---------------------------------------------------------------------------
# Resolution-robust verdicts (eqopt.verdict): a statement about the string from two resolutions N, N/2
# ---------------------------------------------------------------------------
#: A discrete kink is a kink of the string only if its tension at N is at most this fraction of
#: its tension at N/2: a true kink carries about one nodal load (ratio 1/2), a smooth minimum
#: tension converges (ratio -> 1); 0.7 sits between with room for the O(1/N^2) drift.
VERDICT_KINK_FALL_MAX = 0.7
#: ... and its turning angle at N is at least this fraction of the angle at N/2: a true kink keeps
#: its angle, the discrete turning of a smooth bend halves with the link length (ratio 1/2).
VERDICT_KINK_ANGLE_PERSIST = 0.75
#: A coarse and a fine kink are the same when their arc lengths differ by at most this many
#: coarse links (the kink node moves by O(l) between resolutions).
VERDICT_KINK_MATCH_LINKS = 3.0
#: no_equilibrium holds for the string only if the best force residual reachable with T >= 0 is at
#: least this many nodal loads at both resolutions (the equations back-end's own limit is 1e-3;
#: the issue found certificates resting on 0.004 nodal loads) ...
VERDICT_NO_EQ_RESIDUAL_MIN = 1e-2
#: ... and the residual at N is at least this fraction of the one at N/2 (a residual falling like
#: 1/N^2, ratio 1/4, is a lumping effect that vanishes under refinement; 1/N, ratio 1/2, still
#: leaves an O(1) force per unit length).
VERDICT_NO_EQ_PERSIST = 0.4
#: A node farther than this many link lengths outside the span [0, x0] with the tension of its
#: links below a nodal load is a curl outside the span (a lumping artefact of slope loads).
VERDICT_CURL_LINKS = 1.0
#: A link tension below this many nodal loads counts as zero tension for the verdict (a taut
#: string near L/x0 = 1 carries 10-300 nodal loads; a zero-tension leg carries round-off).
VERDICT_ZERO_TENSION_NODAL = 1e-3
#: A discrete state agrees with the continuum smooth solution when its largest node distance from
#: it (same arc length) is at most this many link lengths at both resolutions (the O(l^2) error
#: of a near-kink is a few l^2 / (T_min / g) per node, which stays below l for T_min >~ l g).
VERDICT_SMOOTH_MATCH_LINKS = 2.0
