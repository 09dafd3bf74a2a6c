"""What counts as an answer: the limits of the independent check and of the classifications, named once.

Three kinds of numbers, three homes:

* **here** - the limits that decide a verdict: when the independent check accepts a state, when a
  link is slack, a node a kink, a state degenerate or without equilibrium, two sweep branches
  different, a step a branch jump;
* :mod:`eqopt.solvers.settings` - the back-ends' algorithm settings (iteration limits, step rules,
  restart strategies), which change how an answer is found but not what counts as one;
* the numerical settings of the continuum reference solvers, at the top of each module of
  :mod:`eqopt.theory` (quadrature and collocation tolerances, scan resolutions).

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

#: The check's limits are also relative to the problem (issue 9): near the taut
#: limit the slack L - chord is shared by N links, so a link stretch or a
#: "short but tensioned" link of 1e-7 l can exceed the whole slack (at
#: L/x0 = 1 + 1e-8 every link is 1e-8 l short in a wrong answer).  Stretch and
#: complementarity are therefore also limited to this fraction of the relative
#: slack (L - chord) / L: one percent, so an accepted state's link lengths
#: account for the slack to 1 % ...
CHECK_SLACK_FRACTION = 1e-2
#: ... and no limit is below the round-off floor of N links: coordinates of
#: size X carry errors eps X, so a link direction is known to eps X / l and a
#: link force to T eps X / l; in nodal loads q l that is eps T X / (q l^2),
#: which grows like N^2 (6e-7 for gravity at N = 10^5, L/x0 = 1.5, above
#: CHECK_FORCE_RTOL).  Force balance, stretch and complementarity limits are at
#: least this factor times their floor (4x the Newton core's
#: settings.NEWTON.roundoff_factor, so a state Newton calls converged passes).
CHECK_ROUNDOFF_FACTOR = 256.0

#: A link counts as slack (a sub-grid fold carrying no tension) when it is
#: shorter than l by more than this fraction.
SLACK_RTOL = 1e-6

#: A kink is an interior node whose tension is at most this many nodal loads
#: (a smooth string carries O(q * x0) tension, a kink O(q * x0 / N)) ...
KINK_TENSION_NODAL = 8.0
#: ... and whose turning angle is at least this (rad); smooth turning is O(1/N) ...
KINK_MIN_ANGLE = 0.05
#: ... or, on a nearly straight string whose whole turning is below KINK_MIN_ANGLE / this, at least this
#: fraction of the whole turning (the taut wedge at L/x0 = 1 + 1e-8 turns by 2.8e-4 rad, all at its apex;
#: smooth turning spreads over every node, a fraction 1/N each) ...
KINK_MIN_TURN_FRACTION = 0.25
#: ... but never below this (rad): the round-off turning of a straight stretch is no kink
KINK_NOISE_ANGLE = 1e-6

#: Self-contact: two non-adjacent nodes keep at least this distance, in units
#: of the link length l (the string's effective thickness).
CONTACT_DISTANCE = 1.0

#: A link shorter than this fraction of l has collapsed to a point (a lumped fold's slack tip link: Newton leaves its
#: two nodes on one point or ~1e-15 l apart).  The links on either side of it meet there, and which side of each
#: other round-off puts them is no crossing: the self-contact loop does not count it (eqopt.solvers.contact), and
#: the discovery lays such a link again before it starts from it (eqopt.discovery.starts.collapsed).
COLLAPSED_LINK_RTOL = 1e-9

# ---- sweeps: what counts as a branch jump and as hysteresis --------------------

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
#: Largest bisection depth a sweep accepts.  A depth-d sub-step is 2^-d of the sweep step: at d = 30 it is
#: 1e-9 of it (2^-30 = 9.3e-10), the solver tolerance SOLVER_TOL, so a change that survives a sub-step that
#: small is a jump and deeper levels only bisect round-off (by d ~ 52 the mid-point of a step of order the
#: parameter is one of its ends in double precision).  Every level can also double the solves of a step
#: (measured on the tent, --steps 3: depth 35 4 s, 40 31 s, 45 over 200 s; 1000 overflowed Python's stack).
SWEEP_MAX_REFINE_LIMIT = 30
#: Iteration limit of the bisection's sub-step solves (probes).  A sub-step on a
#: continuing branch needs 4-40 IPOPT iterations; one across the end of the branch
#: (a snap, solved from ever closer to the fold) needed 500-3200 at N = 100 (the
#: tent's jumps), only to land where the direct step had already landed.  A
#: probe that hits this limit marks its sub-step as the jump, and the point keeps
#: the direct step's converged state.
SWEEP_PROBE_ITER = 200
#: Depth from which a failed probe is not bisected further: a sub-step of 2^-2 (a quarter) of the sweep step
#: that the branch's own state cannot cross (the probe fails) ends the branch there, and the point is a jump
#: (the direct step's state is kept).  A deeper probe either failed too - it only narrowed where inside the step
#: the branch ends, which no output reports (a jump is quoted at its point: the tent's at 1.84 up and 1.48 down,
#: step 0.04, of which a quarter is the 0.01 they are quoted to) - or it would find the branch continuing past a
#: sub-step its state could not cross in one go (then not a jump): the rule takes a failure over a quarter step
#: as the end.  On the quick start the deeper probes all failed, one per jump (two capped contact rounds, ~0.07 s
#: each; docs/jobcost.md).  A sub-step that converges but moves the shape much is still bisected to
#: SWEEP_MAX_REFINE (or the sweep's max_refine): only a numerical failure stops earlier.
SWEEP_FAILED_PROBE_DEPTH = 2
#: Up and down branches count as different at a value (hysteresis) when their
#: shapes differ by more than this (largest node distance / x0): far above the
#: solver error (~1e-9) and the warm-start path dependence of a unique
#: solution (~1e-7), far below a branch difference (O(0.1)).
SWEEP_BRANCH_DIFF = 1e-3

# ---- regimes, degeneracy, stability and the polish decision -------------------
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
#: ... up to this many links; above it the threshold falls as (STABILITY_NEUTRAL_SEGMENTS / N)^2 (see
#: eqopt.stability.neutral_threshold): a taut string's softest eigenvalue is ~(pi / 2N)^2 of its largest
#: (2.5e-8 at N = 1e4, 25x the fixed threshold; 2.5e-10 at 1e5, below it, so a draped catenary at N = 1e5 read
#: "neutral"), and the scaled threshold keeps that 25x margin at any N
STABILITY_NEUTRAL_SEGMENTS = 10_000

#: NLP back-end: a contact or obstacle multiplier whose force is below this many
#: nodal loads (q * l) is reported as inactive (interior-point multipliers of
#: inactive constraints are ~ mu / slack, far below; dropping them changes the
#: force balance by less than CHECK_FORCE_RTOL).
ACTIVE_FORCE_NODAL = 1e-8
#: A kink is also *sharp*: its turning angle exceeds this many times the mean
#: turning angle of the nodes two and three links away on either side (a
#: smooth curve turns by about the same angle at neighbouring nodes, a kink
#: joins nearly straight pieces).  Without it every node of a low-tension
#: smooth arch at small N would count as a kink.
KINK_SHARPNESS = 3.0

#: A continuum answer (method="continuum") passes the independent check when its nodes lie within this
#: (relative to x0) of the paper's equations integrated afresh from its start, and that curve meets the far
#: support as closely: the collocation solves to ~1e-10 x0, and the far end's sensitivity to the start
#: (up to ~1e2 for the arches) leaves room; a discrete answer at N = 1e4 is still ~1e-8 from the string.
CONTINUUM_CHECK_RTOL = 1e-8

#: solve() skips the Newton polish when a contact-free answer has force balance,
#: stretch and complementarity all below this (relative as in the check): IPOPT without active contacts gives
#: force ~5e-13 and complementarity ~1.5e-10 (links short by ~1e-10 l); answers
#: with contacts (force ~4e-8) or a touchdown on the ground (~5e-9) are polished.
POLISH_SKIP_RTOL = 1e-9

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
#: A smooth, contact-free discrete state whose smallest tension is at least this many nodal loads (twice the
#: kink classifier's KINK_TENSION_NODAL) is a smooth string without a second resolution: a kink's discrete
#: tension is a few nodal loads and falls like 1/N, a smooth minimum tension converges to its positive value
VERDICT_CLEAR_TENSION_NODAL = 2.0 * KINK_TENSION_NODAL
#: A state resting on obstacles decides its verdict at one resolution only where every run of contact nodes is
#: at least this long (with the tension test above): at N/2 the run keeps >= 2 nodes, still a resting run, where
#: a touch of one or two nodes may be a graze that refinement lifts off
VERDICT_CLEAR_CONTACT_NODES = 4
#: Iteration cap of each IPOPT call of the verdict's warm start from a state resampled at another resolution: one
#: on the state's branch converges in tens of iterations (a few hundred with contact rounds); past it the cold
#: solve decides (a heap of slack links on a slope ran 3000 iterations per call at N = 400, minutes)
VERDICT_WARM_MAX_ITER = 400
#: The stacked-strand start (eqopt.pipeline.stacked): two non-adjacent nodes of the zero-thickness cone answer are
#: stacked when closer than l by more than this fraction (the relaxation puts the arms of a doubled strand at
#: distance ~0; nodes merely l apart along one strand are not stacked); the earlier node rests on the ground when its
#: gap is below this fraction of l (the cone solver's contact gaps are ~1e-9 l)
STACKED_CLOSE_RTOL = 1e-3
STACKED_ON_GROUND_RTOL = 1e-4
