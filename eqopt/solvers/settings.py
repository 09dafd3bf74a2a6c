"""Algorithm settings of the back-ends: how hard and in which way they search, not what counts as an answer.

What counts as an answer - the limits of the independent check and of the regime classification -
lives in :mod:`eqopt.tolerances`.  What is here only changes how a back-end gets there (iteration
limits, step rules, restart strategies); each group is a frozen dataclass with its defaults,
documented field by field with the measurement that chose it, and one module-level instance the
back-end reads (``NEWTON.tol``, ``CONTACT.lookahead``, ...).  Units are those of
:mod:`eqopt.tolerances` (lengths by x0, loads by the load scale).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["NewtonSettings", "PolishSettings", "EquationsSettings", "ContactSettings", "NLPSettings",
           "ConicSettings", "DescentSettings", "ShootingSettings", "SHOOTING", "DESCENT", "NEWTON", "POLISH", "EQUATIONS", "CONTACT", "NLP", "CONIC"]



@dataclass(frozen=True)
class NewtonSettings:
    """Settings of the active-set Newton core (eqopt.solvers.newton): every Newton solve."""


    #: Polishing Newton on the active set stops at this relative residual.
    tol: float = 1e-12

    max_iter: int = 30

    #: Roundoff floor of the Newton residual: a position rounded by eps changes a
    #: link force by ~eps * T_max / l, i.e. eps * T_max / l^2 nodal loads (l = L/(N x0)
    #: is the scaled link length), so the Newton iteration counts as converged at
    #: max(NEWTON.tol, this factor * eps * max(1, T_max) / l^2): 6e-11 at N = 100,
    #: 1e-7 at N = 4000 for L/x0 = 1.5 -- still 10x below CHECK_FORCE_RTOL.
    roundoff_factor: float = 64.0

    #: Regularisation mu (relative to the largest diagonal of J^T J) of the
    #: Levenberg-Marquardt step used when the Newton matrix is singular (slack
    #: regions, zero-tension families): (J^T J + mu I) dz = -J^T R.
    lm_reg: float = 1e-12

    #: Backtracking line search: at most this many halvings of the step.
    max_halvings: int = 30

    #: Active-set Newton core (eqopt.solvers.newton): an LU step longer than this
    #: many times (1 + |residual|) comes from a numerically singular Newton matrix
    #: (a degenerate family) and is replaced by the regularised least-squares step
    #: (the threshold the equations back-end used for its least-squares step).
    singular_step_ratio: float = 1e8

    #: Active-set Newton core: the iteration stops as stagnating when the residual
    #: 2-norm has not halved over this many accepted steps (as the equations
    #: back-end did with its 60-step limit; the SOCP warm path stops at 8 steps
    #: anyway, polish at NEWTON.max_iter = 30, so only its last steps can be cut).
    stagnation_steps: int = 25

    #: Self-contact pairs at most this many places apart in the node order keep the Newton matrix banded
    #: (the pair's force ordered midway between its nodes: bandwidth ~ 1.5 x the span + 6); the order is the
    #: string's, or folded at a fold's tip where that brings the pairs closer (two strands side by side:
    #: ActiveSystem.band_order); farther pairs use the sparse LU.  The folds of a zero-tension state and the
    #: blunted V's (N/2 - 1, N/2 + 1) pair are 2 apart; SuperLU with its scipy set-up cost 3 ms a step
    #: at N = 100, the banded LU 0.2 ms.
    band_pair_span: int = 16


@dataclass(frozen=True)
class PolishSettings:
    """Settings of the Newton polish every method ends with (eqopt.solvers.newton.polish)."""


    #: Polish: a link is taut when its tension exceeds this fraction of the largest
    #: tension, or its length is within SLACK_RTOL of l.  Interior-point tensions of
    #: slack links are O(duality gap) ~ 1e-9, taut ones O(1).
    taut_tension_rtol: float = 1e-6

    #: Polish: a contact / obstacle multiplier is active when it exceeds this
    #: fraction of the largest nodal load (interior-point multipliers of inactive
    #: contacts are O(duality gap / distance)).
    active_force_rtol: float = 1e-5

    #: Polish: at most this many active-set corrections (drop negative
    #: multipliers, add stretched links / penetrating nodes) before giving up.
    max_rounds: int = 4


@dataclass(frozen=True)
class EquationsSettings:
    """Settings of the equations back-end (eqopt.solvers.equations, .complementarity)."""


    #: Newton on the active set (equations back-end) stops when the force residual
    #: and the active-constraint residual, both relative to one link length / one
    #: nodal load, are below this (a little above NEWTON.tol: the bridge/wind
    #: Jacobian is assembled in double precision from N link terms).
    newton_tol: float = 1e-11

    #: At most this many damped Newton steps per active set ...
    newton_max_iter: int = 60

    #: ... and at most this many active-set changes (drop links with T < 0, add
    #: links that would stretch, add obstacle contacts).
    max_rounds: int = 80

    #: A multiplier (tension, contact force) counts as negative, and its constraint
    #: is dropped from the active set, below -EQUATIONS.multiplier_rtol times one
    #: nodal load (tensions are O(1) in scaled units, nodal loads O(1/N)).
    multiplier_rtol: float = 1e-9

    #: An inactive constraint is violated (and added) when it is violated by more
    #: than this fraction of a link length.
    violation_rtol: float = 1e-10

    #: A Newton step of the equations back-end changes no link vector (relative position of its
    #: two ends) by more than twice this many link lengths (longer steps are scaled down; prevents
    #: link flips) ...
    max_step_links: float = 1.0
    #: ... and no node by more than max(max_step_links link lengths, this many spans x0): at
    #: N <= 30 (L/x0 = 1.5) the link length is the larger, as before; at N = 10^4 a cap of one
    #: link length made the 0.1 x0 change from the dead-load start to g - 0.5p take 88 steps.
    max_node_step_span: float = 0.05

    #: The equations back-end starts with every obstacle / self-contact row active
    #: whose gap is below this many link lengths (interior-point starts sit ~1e-6 l
    #: off their obstacles; a wider margin can pin nodes that cannot reach it).
    start_contact_margin: float = 1e-3

    #: Relaxed complementarity T_j g_j / l <= this in the IPOPT fallback of the
    #: equations back-end (the active set is then settled exactly by Newton).
    complementarity_relax: float = 1e-10

    #: After a shooting search (eqopt.solvers.shooting, .symmetric_shooting) gave no state, the IPOPT
    #: fallback gets at most this many iterations.  Measured at L/x0 = 1.5: uncapped, it reached the
    #: kinked g - p state at p/g = 1.536, N = 100 (tension ~ 1.6 nodal loads on every link, out of the
    #: 2-D scan's reach; the symmetric shooting now finds it) in 109 iterations, while its
    #: no-equilibrium optima took 160-1000 (g - p at 1.07 ran into 1000); caps of 100 and 150 gave
    #: identical statuses on 39 critical-range scenes (g - p at p/g = 1.05 ... 1.45, g - w at
    #: w/g = 1.1 ... 2.5, N = 50, 100, 200).  A capped run that has not reached a zero residual is the
    #: no-equilibrium evidence.
    ipopt_max_iter_after_scan: int = 100

    #: Wall-time cap (s) of one IPOPT complementarity least-squares fallback solve
    #: (a limit on effort, not a numerical threshold; hitting it gives ITERATION_LIMIT).
    ipopt_wall_time: float = 30.0


@dataclass(frozen=True)
class ContactSettings:
    """Settings of the lazy self-contact loop (eqopt.solvers.contact)."""


    #: Pairs closer than CONTACT_DISTANCE * (1 + CONTACT.margin) * l are added to
    #: the active contact set before the re-solve.
    margin: float = 0.25

    #: At most this many detect-add-resolve rounds.
    max_rounds: int = 8

    #: Self-contact loop: for a crossing of links (j, k), constrain the node pairs of
    #: both links and of this many nodes either side (the crossing region of the
    #: next solve is then usually already covered).
    crossing_halo: int = 3

    #: Self-contact loop: a constrained pair farther apart than this many contact
    #: distances that carries no force is dropped when a round re-solves anyway.
    drop_distance: float = 3.0

    #: Self-contact loop: when the direct solve keeps crossing itself, the pressure
    #: is ramped from 0 (a dead load cannot self-contact) in steps of at most
    #: 1/CONTACT.continuation_steps of its value (halved when a step crosses
    #: itself, regrown x1.5 after a success; a cold re-solve with contact pairs
    #: from the arc took up to ~900 IPOPT iterations at N = 100, a step ~10) ...
    continuation_steps: int = 10

    #: ... and the continuation gives up below this step.
    continuation_min_step: float = 1e-3

    #: Self-contact loop: barrier start of a re-solve from the last non-crossing
    #: state with newly added pairs ("cold": IPOPT's default mu_init; "warm": the
    #: warm-start settings).  Measured at N = 100, h/g = 0.9..1.1: "cold" let the
    #: strands pass through each other again and two of three cases ran out of
    #: rounds; "warm" keeps the start's shape and solved all.
    restart_barrier: str = "warm"

    #: Self-contact loop: a round whose state penetrates unconstrained pairs (no
    #: crossing) re-solves with those pairs from "self" (that state) or "start"
    #: (the round's own start, which does not penetrate them).
    penetrated_restart: str = "start"

    #: Self-contact continuation: after an accepted step, also constrain node pairs
    #: at least 3 apart along the string that are closer than this many contact
    #: distances (the next to touch as the double strand grows).  Measured at
    #: N = 100, h/g = 0.9..1.2: 1.5 -> 164..256 IPOPT iterations in all, 2.5 -> 110..187.
    lookahead: float = 2.5

    #: Self-contact loop: a warm start (a sweep) whose re-solve crosses itself is
    #: re-solved from itself with the added pairs at most this many times before
    #: the pressure continuation from 0 takes over (measured: when the warm start's
    #: branch has ended, e.g. the upward arch below h/g ~ 1.5 at L/x0 = 1.5, each
    #: further restart costs hundreds of IPOPT iterations and does not help).
    warm_restarts: int = 2

    #: Self-contact loop: a cold g - h solve inside the self-contact range first starts from the continuum
    #: double strand laid on the links (eqopt.solvers.strand_start; one solve of ~10 IPOPT iterations where
    #: the direct solve + the ramp took ~15 solves, measured N = 100 - 400).  False: the direct solve and the
    #: ramp only (at even N the ramp can stop on the symmetric double strand, a saddle the descent leaves).
    strand_start: bool = True

    #: Self-contact loop: IPOPT iteration limit of each direct round from a warm start
    #: when the pressure continuation can take over; a crossing round that needed more
    #: ends the direct rounds (the start's branch has ended).  Measured at N = 100 (the
    #: tent's down-jump at h/g = 1.48, warm from the arch): the three direct rounds took
    #: 1959, 205 and 527 iterations and still crossed; the continuation then took ~180.
    #: A round that continues its branch took at most 30 iterations along the quick-start
    #: sweep (tent, h/g 0 -> 2 -> 0): 300 -> 60 cut its IPOPT iterations 4175 -> 2288 with
    #: every point's shape unchanged (bit for bit; studies/bench_main.py); at L/x0 = 2 (h/g
    #: 0 -> 2.4 -> 0) likewise.  At L/x0 = 1.2 a round at h/g = 0.96 up that had converged,
    #: crossing, after 208 iterations (then re-solved cleanly) now ends at the limit and the
    #: continuation takes over: the up branch at 0.96-1.32 is another self-contact state
    #: (<= 0.008 x0 away, the one the down branch has); jumps and regimes unchanged.
    warm_round_iter: int = 60

    #: Self-contact loop: the warm IPOPT run of such a capped round (direct and look-ahead rounds of a warm start
    #: with the continuation to fall back on) ends when IPOPT enters its feasibility restoration (IPOPT
    #: ``max_resto_iter`` 0 on the warm instance; the back-end then goes to its cold retry at once, as after the
    #: cap).  From a converged warm start IPOPT needs the restoration only when its filter line search accepts no
    #: step at the warm barrier (mu 1e-8): the iterate has left the start's branch.  Measured over five sweeps (the
    #: main job; the tent at L/x0 = 1.2 and 2, h/g 0 -> 2.4 -> 0; N = 60 and 200): of 632 such warm runs none that
    #: converged (in up to 53 iterations) entered the restoration; of the 43 that ran to the cap 20 entered it, at
    #: iterations 34 - 57 (the main job: 6 of its 9, saving 80 of their 540 iterations).  False: run to the cap.
    stop_at_restoration: bool = True

    #: Self-contact continuation: IPOPT iteration limit of a warm step; a step that reaches it is run again from
    #: the same start at IPOPT's default barrier (full limit).  Measured on cold g - h points (L/x0 = 1.5,
    #: h/g = 0.7 .. 1.4, N = 100 and 400): every step took at most 115 iterations except one, h/g = 0.8 at
    #: N = 400, whose step at tau = 0.85 (64 new pairs, warm barrier mu = 1e-8) crept for 1144 (10 s).
    step_iter: int = 300


@dataclass(frozen=True)
class NLPSettings:
    """Settings of the NLP back-end (eqopt.solvers.nlp, IPOPT)."""


    #: IPOPT's bound_relax_factor for the NLP back-end (default 1e-8 relaxes every
    #: inequality, |d|^2/l^2 <= 1 + 1e-8: links came out 4.9e-9 l too long, enough to
    #: force a Newton polish on every answer).  1e-12 keeps the stretch ~1e-12.
    bound_relax: float = 1e-12

    #: A warm solve that ends Solved_To_Acceptable_Level is retried from the cold start (as any warm solve that
    #: did not solve); True keeps the acceptable warm answer unless the retry solves (False: the retry's output
    #: whatever it is, before round 6).  Measured on the main job (docs/jobcost.md, round 6): at h/g = 0.80 up the
    #: retry ran to its cap and its failure replaced the acceptable answer; kept, the sweep reaches at 0.84 up the
    #: stable asymmetric 4-pair state a bead run from the 0.80 state lands on, where the retry's path recorded the
    #: symmetric 3-pair saddle.
    keep_acceptable: bool = True


@dataclass(frozen=True)
class ConicSettings:
    """Settings of the SOCP back-end (eqopt.solvers.conic)."""


    #: SOCP warm start: Newton steps allowed on the previous active set before the
    #: back-end falls back to Clarabel (a converged, sign-feasible Newton state is a
    #: KKT point of the convex SOCP, hence its optimum).  A nearby scene converges
    #: in 3-5 steps; more means the active set changed.
    warm_newton_max_iter: int = 8


@dataclass(frozen=True)
class DescentSettings:
    """Settings of ``solve(..., stability=True, descend=True)``: leaving an unstable conservative state."""

    #: an unstable conservative state is perturbed along its unstable mode by this many link lengths
    #: (largest node move) in both senses and re-minimised ...
    step: float = 0.2
    #: ... a trial counts only if its energy is lower by at least this fraction (far above IPOPT's 1e-9
    #: tolerance, so returning to the saddle is not "lower") ...
    energy_rtol: float = 1e-9
    #: ... and at most this many descents are made (each may end on another saddle).
    max_steps: int = 3


@dataclass(frozen=True)
class ShootingSettings:
    """Settings of the shooting scan of the equations back-end (eqopt.solvers.shooting)."""

    #: The scan runs for at most this many links (its cost is N x samples; above, the shooting map's
    #: sensitivity to (T_0, a_0) grows and the back-end keeps its IPOPT fallback).
    max_segments: int = 2000
    #: Grid of the scan: log-spaced first-link tensions from tension_min_nodal nodal loads ...
    tension_min_nodal: float = 1e-3
    #: ... to tension_max_length x (scaled length L / x0) (a near-taut string at L/x0 = 1 + 1e-6
    #: carries ~ 1e2 load units x0; above 1e3 L the first link is the chord to round-off) ...
    tension_max_length: float = 1e4
    #: ... in this many steps (x 2.7 per step over the default range at N = 100: the refinement, not
    #: the grid, finds the roots; the grid only has to put a cell in each root's basin) ...
    tension_samples: int = 24
    #: ... times this many first-link angles, uniform over (-pi, pi] (7.5 degrees).
    angle_samples: int = 48
    #: Scalar Newton on each link's angle equation: at most this many steps, each at most
    #: angle_max_step rad; converged when a step is below angle_tol rad (quadratic convergence: the
    #: angle is then right to ~1e-16) and the equation's residual below angle_residual_rtol x (1 + T)
    #: (the tension is the equation's scale).
    angle_newton_iter: int = 12
    angle_max_step: float = 0.5
    angle_tol: float = 1e-8
    angle_residual_rtol: float = 1e-10
    #: At most this many grid cells over which the miss can vanish (smallest corner miss first) are
    #: refined ...
    refine_cells: int = 4
    #: ... by at most this many Levenberg-Marquardt steps on (log T_0, a_0), each at most
    #: refine_max_step, with forward differences of step fd_step ...
    refine_iter: int = 6
    refine_max_step: float = 0.5
    fd_step: float = 1e-7
    #: ... and a refined shot whose right end misses the support by at most this many link lengths is
    #: a root: a start for the active-set Newton (which decides; the shooting never makes an answer).
    root_miss: float = 1e-6
    #: Single-kink candidates (a kink is where the continuing root of the angle equation is the wrong
    #: one): shots from both supports whose links either side of a node k carry at most this many
    #: nodal loads (a discrete kink carries about one) ...
    kink_tension_nodal: float = 2.0
    #: ... and reach node k within this many link lengths of each other are glued there ...
    kink_match_links: float = 2.0
    #: ... and at most this many of them (closest first) are Newton starts.
    kink_candidates: int = 2
    #: Newton from a shooting start gets at most this many steps (a root converges in 2-5, a glued
    #: kink in ~10; a failing one stagnates after NEWTON.stagnation_steps anyway).
    start_newton_max_iter: int = 30
    #: The blunting Newton (eqopt.solvers.blunting: contact pairs added to a converged sharp state) counts
    #: as stagnating when its residual has not halved in this many steps (NEWTON.stagnation_steps = 25
    #: elsewhere).  Measured over the default test suite and studies/bench_critical.py: every blunting
    #: that converged did so in 3-4 steps, the slowest in 12 (g - w at w/g = 1.882, N = 400: 6 flat steps,
    #: then quadratic); every one that failed sat on a plateau (the zero-tension folds of g - p at
    #: p/g = 1.073 and 1.13: 25 steps each, 16 of them per solve, 40 % of its time).
    blunt_stagnation_steps: int = 10
    #: Symmetric shooting (level supports, mirror-symmetric load): the one parameter (middle slope, or
    #: the middle link's log tension for odd N) on this many grid points ...
    symmetric_samples: int = 720
    #: ... at most this many sign changes (smallest end values first; a jump of the map where shots
    #: die or curl also changes sign) ...
    symmetric_brackets: int = 12
    #: ... bisected at most this many times ...
    symmetric_bisect_iter: int = 40
    #: ... the midpoints of the next halvings of every bracket shot together, up to this many shots at once
    #: (the shooting's per-link loop costs about as much for one shot as for a few hundred: N = 400, 24 ms
    #: for 1, 53 ms for 720; 256 lets 12 brackets look 4 halvings ahead, one bracket 8) ...
    symmetric_lookahead_samples: int = 256
    #: ... a bracket is dropped when its smallest |miss| has not fallen below symmetric_fall x its
    #: previous best for symmetric_stall halvings (a jump, not a root: measured at N = 200, the roots'
    #: brackets closed within 5-8 halvings, the jumps' end values stayed constant over 40) ...
    symmetric_fall: float = 0.75
    symmetric_stall: int = 6
    #: ... until the half chain spans x0/2 within this many link lengths (Newton closes the rest) ...
    symmetric_close_links: float = 0.25
    #: ... at most this many starts.
    symmetric_candidates: int = 4
    #: Without a start from the grid, up to symmetric_zoom_levels times: symmetric_zoom_windows windows
    #: of two grid steps around the smallest |miss| sampled symmetric_zoom_samples times each (x 32
    #: finer per level at the defaults; measured: finds the kinked V of g - w at w/g = 1.355 at
    #: N = 400 and 1000, which 720 uniform samples miss and 5000 find).
    symmetric_zoom_levels: int = 2
    symmetric_zoom_windows: int = 6
    symmetric_zoom_samples: int = 64
    #: With the theory's middle slope (``prefer``: the kinked V's theta_w, N even), first a window of
    #: +-symmetric_theory_halfwidth / N rad around it on symmetric_theory_samples points (0 or 1: no window;
    #: step 9.5e-4 / 2.4e-4 at N = 100 / 400, against the grid's 8.7e-3): measured on g - w at L/x0 = 1.5,
    #: the discrete V's middle slope is within 1.26 / N of theta_w (w/g = 1.091; 0.1-0.34 / N at w/g = 1.355
    #: ... 2.409), so 3 / N keeps it inside with margin; a window without an accepted start falls back to the
    #: grid and zoom above (the search as without the window).
    symmetric_theory_halfwidth: float = 3.0
    symmetric_theory_samples: int = 64
    #: ... its sign changes (the nearest theta_w first, alone, then the others, as on the grid) bisected with
    #: one look-ahead shoot for all of them first, up to this many midpoints: a shoot's cost grows with its
    #: size (measured at N = 400: 1 / 32 / 128 / 255 shots cost 1 / 1.3 / 1.8 / 2.5 x), and the window's
    #: root closed within 4 halvings at every g - w critical point, a jump's bracket is dropped after
    #: symmetric_stall = 6 (2 brackets x 6 halvings = 126 midpoints)
    symmetric_theory_lookahead: int = 128
    #: Before the symmetric search, inside the g - w critical range: Newton from the theory's own kinked V
    #: (eqopt.families; measured: the shooting's state to 5e-13 at 11 of the 12 bench points, 6-9 steps), taken
    #: when it converges in one active-set round to a state mirror-symmetric within this many link lengths
    #: (converged states are symmetric to ~1e-12; the one asymmetric state measured was 1e-2 off).
    theory_v_first: bool = True
    theory_v_symmetry: float = 1e-8
    #: Gauss-Newton steps closing a glued chain onto the support.
    close_iter: int = 8


NEWTON = NewtonSettings()
POLISH = PolishSettings()
EQUATIONS = EquationsSettings()
CONTACT = ContactSettings()
NLP = NLPSettings()
CONIC = ConicSettings()
DESCENT = DescentSettings()
SHOOTING = ShootingSettings()


@dataclass(frozen=True)
class ZeroTensionSettings:
    """Settings of the constructed H = 0 states of weight against bridge load (eqopt.solvers.zero_tension)."""

    #: Chains are tried with at most this many folded links (dx < 0): the span condition on the fold-free
    #: chain is an integer condition that most p/g miss; one to three folds make it fit (measured: N = 100,
    #: p/g = 1.073 and 1.227 at L/x0 = 1.5 have no fold-free chain; at 1.227 one fold fits, at 1.073 the
    #: folded chains bring nodes closer than the self-contact distance).
    max_folds: int = 3
    #: The alternating projection u stays this far (link lengths) inside its band, so no chain link is
    #: vertical or horizontal to round-off (both are where the bridge load or the angle is singular).
    band_margin: float = 1e-3
    #: The two slack links take at most this fraction of their taut rise (strictly slack: a state
    #: inside the family, not at its edge where a slack link becomes taut).
    slack_fill: float = 0.9
    #: Constructed states handed to Newton (best first).
    candidates: int = 8
    #: A chain of n = X0 / rho links (even n, no folds) spans the supports whatever u is, when
    #: |X0 - n rho| <= this x X0 (p/g = 1.2, N = 50, L/x0 = 1.5: 40 links, exact in real arithmetic and
    #: to ~1e-15 in floating point): round-off, far below one link's projection change.
    exact_fit_rtol: float = 1e-12
    #: Where the closed form of eqopt.solvers.bridge_claim excludes every H = 0 state and every taut state with
    #: H >= |q| l / (3 sqrt 3) and Newton from the theory's starts failed, claim no equilibrium without the
    #: shooting, least squares and N/2 seed (they never found a state there: 96 grid and 60 random points
    #: measured, see that module); False runs the whole cascade first.
    closed_form_claim: bool = True
    #: The closed form is used only where every fold-free chain misses the span by more than this (link lengths)
    #: and the fold gap 2 sin theta_p is below 1 - this: X0 = x0 / l and n rho carry round-off of ~1e-16 N
    #: relative (N <= 1e5: ~1e-11 link lengths); a near-fit is left to the construction and the searches.
    claim_fit_slack: float = 1e-8
    #: Newton from the theory's strands + V starts (equations.newton_starts.TheoryStarts) stops after this many
    #: steps without halving its residual (NEWTON.stagnation_steps = 25 elsewhere).  Measured: every theory start
    #: that converged (p/g = 1.02 - 1.16 at N = 60 - 400, L/x0 = 1.5) did so in 4-7 steps; every one that failed sat
    #: on a plateau from its first steps (25 steps, 3 active-set rounds for the downward V: 0.55 s at N = 100).
    theory_start_stagnation: int = 10
    #: ... and after this many active-set rounds (EQUATIONS.max_rounds elsewhere).  Measured: every theory start
    #: that converged did so in its first round; the downward V's failures took 3 rounds of 10 flat steps each.
    theory_start_rounds: int = 1


ZERO_TENSION = ZeroTensionSettings()


@dataclass(frozen=True)
class FBCertificateSettings:
    """Levenberg-Marquardt on the Fischer-Burmeister equations (eqopt.solvers.fb_certificate): the
    no-equilibrium certificate of link-only scenes, in place of the IPOPT least squares."""

    #: Steps per start: a limit on effort; the merit stalls (below) in 10-40 steps on the critical-range
    #: scenes of studies/bench_grid.py.
    max_iter: int = 60
    #: A start ends at a local minimum when the merit fell by less than stall_rtol over stall_steps steps.
    stall_rtol: float = 1e-3
    stall_steps: int = 5
    #: A residual (nodal loads / link lengths) below this is a zero: the state is an equilibrium to be
    #: polished by the active-set Newton (far below NO_EQUILIBRIUM_FORCE_RTOL, far above round-off).
    zero_tol: float = 1e-8
    #: A later start is abandoned when after abandon_steps steps its merit is still abandon_factor times
    #: above the best earlier start's (measured, g - p at p/g = 1.073, N = 100: the arching start descends
    #: from 0.64 to 0.23 in 120 steps, 60 times the sagging start's 3.9e-3 minimum).
    abandon_steps: int = 10
    abandon_factor: float = 10.0
    #: Every start first gets this many steps; the starts then continue best first (the same example:
    #: the sagging start leads after 10 steps, 0.2 against 3.0 for the arching one).
    pilot_steps: int = 10
    #: Damping: initial, bounds, and the factors on rejection / acceptance (the classical 10 / 3) ...
    mu0: float = 1e-3
    mu_min: float = 1e-12
    mu_max: float = 1e10
    mu_up: float = 10.0
    mu_down: float = 3.0
    #: ... scaled by diag(J^T J), floored at this fraction of its largest entry (rows of a zero tension
    #: at a slack link have a vanishing diagonal).
    diag_floor: float = 1e-12


FB_CERTIFICATE = FBCertificateSettings()
