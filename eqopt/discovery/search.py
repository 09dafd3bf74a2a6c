"""``eqopt.discover``: the distinct equilibria of a scene at one parameter, with their stability and verdicts.

The search runs in rounds.  Round 0 takes the starts that need no known state: ``eqopt.solve``'s own answer
(descent on and off: the stable state and the saddle an interior-point run stops on), the theory's non-smooth
states (:func:`eqopt.families.candidate_starts`), the contact-pattern seeds (arcs, tilted arcs, the V, the
support curls of :mod:`.curls`; each relaxed by a short bead run, :mod:`.starts`) and the caller's starts.  Every later round expands the states
found in the round before: each is moved along its softest modes (symmetric and antisymmetric parts on a
mirror-symmetric scene) and relaxed by the beads, and ``bead_runs`` random perturbations of the known states
are run by the beads to rest.  After the rounds, each contact block of each stable state is shifted by whole
links along the string (:mod:`.shifts`: Newton on the re-indexed contact pairs; the lumped string's
neighbouring contact states).  Each relaxed shape goes to the equations back-end (Newton on the active set,
the contact pairs the beads hold); where that lands on a state already known, deflated Newton from the same
shape (:mod:`.deflation`) looks for another root.  A state is new if it lies farther than
:func:`~.distance.duplicate_distance` from every known state and its mirror image.

The search is *exhausted* when :data:`SATURATION_ROUNDS` consecutive rounds found nothing new; it stops
unexhausted at ``max_rounds`` or ``time_budget`` (the result says which).  Every reported state passed the
independent check (status SOLVED) and carries the reduced-Hessian stability (``stability=True``) and, with
``verify`` (the default), the string's verdict from a second resolution.
"""

from __future__ import annotations

import time

import numpy as np

from ..families import candidate_starts
from ..options import SolveOptions
from ..result import Equilibrium, Status
from ..scene import Scene
from ..solve import solve
from .deflation import deflated_newton
from .carried import Carried, finish_carried, settle_carried
from .distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
from .hairpins import offer_support_hairpins
from .relaxation import Suspended, relax_jobs
from .replay import MEMO
from .report import report_states
from .result import DiscoveryResult, SearchRecord, Source, Stable
from .shifts import expand_by_shifts
from .starts import (PROBE_DISTANCE, RELAX_EA, RELAX_OPTIONS, SAME_ROOT, SOFT_AMPLITUDE, contact_pairs_of,
                     contact_seeds, pairs_start, perturbed, probe_newton, root_start, soft_mode_shapes, warm_start)

__all__ = ["discover", "SATURATION_ROUNDS", "MAX_ROUNDS", "BEAD_RUNS", "PERTURBATION", "MAX_SHIFT"]

#: consecutive rounds without a new state after which the search counts as exhausted
SATURATION_ROUNDS = 1
#: rounds of expansion at most (round 0 not counted)
MAX_ROUNDS = 3
#: random bead runs per round (perturbations of the known states, round-robin)
BEAD_RUNS = 4
#: largest node move of a random perturbation (units x0): the coverage study's amplitude range's middle
PERTURBATION = 0.1
#: largest node move (link lengths) along a stable state's softest mode: far enough to leave its basin toward
#: a neighbouring contact state (they differ by ~1 link), Newton then decides where it lands
STABLE_AMPLITUDE = 3.0
#: bead steps of one relaxation at most (RELAX_OPTIONS: t = 25 takes ~12 000 steps at N = 50, ~25 000 at N = 100;
#: a run with beads pressed into each other shrinks the step and is cut here)
RELAX_STEPS = 60_000
#: a soft-mode start with non-adjacent nodes closer than this (link lengths: the bead repulsion's core, 0.8) ...
JAM_DISTANCE = 0.8
#: ... has its move halved up to this many times
UNJAM_HALVINGS = 3
#: deflated Newton iterations of a search's deflation (the module's default 80 is for a caller who wants a
#: root at any cost): measured (tent h/g = 1.2, N = 50), the one deflated run of a search that reached a root
#: took 5 steps, the 7 others ran to 80 (0.05 - 0.18 s CPU each, 5 % of the search) and found none
DEFLATION_ITER = 30
#: shift steps of one contact block in one direction at most (the ``SHIFT`` pass after the rounds, :mod:`.shifts`;
#: 0 turns it off; None, the default: no cap, a direction runs until a shift fails, repeats a known state or
#: reaches a saddle - a block cannot move more than N links).  Why no cap: with 8 (the default before) the
#: chains at N = 100 were cut where they entered a family, and *where* they entered it is a bead or Newton path
#: that round-off picks - the capped state set changed with a 1-ulp change of the bead step's damping factor, a
#: 1e-15 relative perturbation of the Newton starts (77 of 84 states at h/g 1.6) or a rewritten bead step (28
#: of 33 at h/g 1.2); run to their ends the chains give the same set (docs/discovery.md "The cap on a shift
#: chain", studies/shift_chain_robustness.py).  A pass after the rounds,
#: not a source of each round: the states it adds are not expanded by soft modes and bead runs (measured, tent
#: h/g = 1.2, N = 30 - 40, as a source of each round: the next round's soft-mode starts from the shifted states,
#: 28 - 36 starts and 14 - 20 s, found nothing new, and re-shifting them only repeated known states)
MAX_SHIFT: int | None = None
#: bead steps a run may take alone in its batch before it is suspended and carried on with the next batch
#: (.relaxation.relax_jobs ``tail``, .carried; None: stepped alone to its end).  A run alone costs ~27 us a step at
#: N = 100, one more run in a batch ~3 us (docs/discovery.md "Speed")
SOLO_TAIL: int | None = 0


def _check_inputs(scene, parameter, value, max_rounds, bead_runs, time_budget):
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt.Scene, got {type(scene).__name__}")
    if (parameter is None) != (value is None):
        raise ValueError("parameter and value go together: discover(scene, parameter='h', value=1.2), or neither")
    if parameter is not None:
        from ..continuation.sweeps import PARAMETERS, scene_at
        if parameter not in PARAMETERS:
            raise ValueError(f"parameter: must be one of {sorted(PARAMETERS)} (a load ratio against gravity, or "
                             f"L), got {parameter!r}")
        scene = scene_at(scene, parameter, value)
    for name, v, lo in (("max_rounds", max_rounds, 0), ("bead_runs", bead_runs, 0)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"{name}: must be an integer >= {lo}, got {v!r}")
    if time_budget is not None and not (isinstance(time_budget, (int, float)) and time_budget > 0):
        raise ValueError(f"time_budget: must be a positive number of seconds or None, got {time_budget!r}")
    return scene


class _Search:
    """The state of one search: known states, the records of each source, the clock."""

    def __init__(self, scene: Scene, options: SolveOptions, budget: float | None, log=None):
        self.log = log
        self.scene = scene
        self.options = options
        self.symmetric = scene_is_mirror_symmetric(scene)
        self.tol = duplicate_distance(scene)
        self.found: list[tuple[Equilibrium, Source, str]] = []
        self.records: list[SearchRecord] = []
        self.t0 = time.perf_counter()
        self.budget = budget
        self._open = None
        self.bead_steps = 0     # bead steps of all relaxations (the search's main cost)
        self.replayed = 0       # ... of which replayed from an earlier search's recordings (.replay), not taken
        self._replays = set()   # ids of the replayed runs' Relaxed
        self.reused = 0         # Newton roots recognised as known states without a full solve
        self.solved = []        # (Newton root, its full solve) of the roots :meth:`newton` solved
        self.root_starts = [0, 0]   # full solves of roots on their own active set (:meth:`solve_root`): ok, fell back
        self.carried: list[Carried] = []   # the runs suspended in their batch, carried on with the next (.carried)

    def out_of_time(self) -> bool:
        return self.budget is not None and time.perf_counter() - self.t0 > self.budget

    def known(self, nodes) -> int | None:
        for k, (res, _src, _how) in enumerate(self.found):
            if state_distance(self.scene, res.nodes, nodes, mirror=self.symmetric) <= self.tol:
                return k
        return None

    def begin(self, source: Source):
        self._open = [source, 0, 0, 0, time.perf_counter(), []]
        self.deflations = [0, 0.0]
        self._steps0 = self.bead_steps
        self._replayed0 = self.replayed

    def end(self, note: str = ""):
        src, starts, solved, new, t, notes = self._open
        if self.bead_steps > self._steps0:
            replayed = self.replayed - self._replayed0
            notes.append(f"{self.bead_steps - self._steps0} bead steps" + (f" ({replayed} replayed from an earlier "
                                                                          f"search)" if replayed else ""))
        if self.deflations[0]:
            notes.append(f"{self.deflations[0]} deflated Newton run(s), {self.deflations[1]:.2g} s")
        self.records.append(SearchRecord(src, starts, solved, new, time.perf_counter() - t,
                                         "; ".join(x for x in [note] + notes if x)))
        self._open = None

    def offer(self, res: Equilibrium, how: str, *, deflate_from=None) -> bool:
        """Count a start's outcome; keep ``res`` if it is a new equilibrium.  ``deflate_from`` (nodes,
        tension, pairs of the start): when ``res`` is a known state, deflated Newton from that start."""
        rec = self._open
        rec[1] += 1
        if res is not None and res.success:
            rec[2] += 1
            if self.known(res.nodes) is None:
                self.found.append((res, rec[0], how))
                rec[3] += 1
                self._say(f"new state {len(self.found) - 1} from {rec[0].value}: {how}")
                return True
        self._say(f"{rec[0].value}: {how} -> " + ("no equilibrium" if res is None or not res.success
                                                   else f"known state {self.known(res.nodes)}"))
        if deflate_from is not None and res is not None and res.success:   # it led back to a known state
            return self._deflate(how, *deflate_from)
        return False

    def without_mirror_images(self, shapes):
        """``shapes`` (name, nodes) without those that are the mirror image of an earlier one (within the
        duplicate distance): on a mirror-symmetric scene the two senses of a symmetric state's antisymmetric
        mode are mirror images, and the beads and Newton carry a start and its image to mirror states, which
        are one state here.  Measured (tent h/g = 1.2): one relaxation in four of the soft-mode source."""
        if not self.symmetric:
            return shapes
        from .distance import mirror_nodes
        out = []
        for name, nodes in shapes:
            image = mirror_nodes(self.scene, nodes)
            if all(state_distance(self.scene, image, kept) > self.tol for _n, kept in out):
                out.append((name, nodes))
        return out

    def _say(self, text: str) -> None:
        if self.log is not None:
            self.log(f"[{time.perf_counter() - self.t0:7.1f} s] {text}")

    def _deflate(self, how, nodes, tension, pairs) -> bool:
        t = time.perf_counter()
        try:
            return self._deflate_from(how, nodes, tension, pairs)
        finally:
            self.deflations[0] += 1
            self.deflations[1] += time.perf_counter() - t

    def _deflate_from(self, how, nodes, tension, pairs) -> bool:
        known = [r.nodes for r, _s, _h in self.found]
        if self.symmetric:
            from .distance import mirror_nodes
            known += [mirror_nodes(self.scene, k) for k in known]
        d = deflated_newton(self.scene, nodes, tension, pairs, known, max_iter=DEFLATION_ITER)
        if not d.converged or self.known(d.nodes) is not None:
            return False
        res = self.solve_from(d.nodes, d.tension, f"deflated root from {how}")
        if res is not None and res.success and self.known(res.nodes) is None:
            self.found.append((res, Source.DEFLATION, f"deflated Newton from {how} ({d.message})"))
            self._open[5].append(f"deflation found a state from {how}")
            self._say(f"new state {len(self.found) - 1} by deflation from {how}")
            return True
        return False

    def solve_from(self, nodes, tension, name, fallback: bool = True) -> Equilibrium | None:
        """The equations back-end from a shape (contact pairs from the shape), then (``fallback``) ``auto``.
        None for a shape that crosses itself: the back-end would drop it and start cold, repeating the
        SOLVE source's own solves (measured: a third of a search's time went to such cold cascades)."""
        from ..geometry import crossing_link_pairs
        if crossing_link_pairs(np.asarray(nodes, dtype=float)).size:
            return None
        start = pairs_start(self.scene, nodes, tension, name, contact_pairs_of(self.scene, nodes))
        res = solve(self.scene, options=self.options.replace(method="equations"), warm_start=start)
        if fallback and not res.success:
            res = solve(self.scene, options=self.options, warm_start=start)
        return res

    def newton(self, nodes, tension, how: str, *, near: float | None = None) -> Equilibrium | None:
        """Plain Newton on the active set the shape holds (every link taut, the pairs within reach; deflated
        Newton with nothing deflated: a few banded solves), pairs with a negative force and links with a
        negative tension released and Newton repeated (at most :data:`NEWTON_PROBE_PASSES` times); if it ends
        on admissible multipliers (within ``near`` x0 of the shape when given), the state it reached: a known
        state as it is, a new one through the full solve (independent check).  None when Newton did not get
        there."""
        got = probe_newton(self.scene, nodes, tension)
        if got is None:
            return None
        d = got[0]
        if near is not None and state_distance(self.scene, d.nodes, nodes) > near:
            return None
        k = self.known(d.nodes)
        if k is not None:
            self.reused += 1
            return self.found[k][0]
        res = next((r for X, r in self.solved if np.max(np.abs(X - d.nodes)) <= SAME_ROOT * self.scene.x0), False)
        if res is False:   # not a root solved before (a saddle the creeping beads pass is probed again and again)
            res = self.solve_root(d, how)
            self.solved.append((d.nodes, res))
        return res if res is not None and res.success else None

    def solve_root(self, root, how: str) -> Equilibrium | None:
        """The full solve (independent check, reduced-Hessian stability) of a Newton root with admissible
        multipliers: the equations back-end started on the root's own active set and multipliers
        (:func:`~.starts.root_start`, as the shift pass does), so its Newton only confirms the root; where that
        fails, the back-end from the root's shape with the pairs it holds (:meth:`solve_from`, the route before).
        Measured (tent h/g = 1.2, N = 100, the 31 roots of one search): 14 ms a state against 32 ms from the shape's
        pairs, whose active-set loop re-decided the pairs the probe had released (3 rounds, 11 Jacobians a state).
        None for a root that crosses itself."""
        from ..geometry import crossing_link_pairs
        if crossing_link_pairs(np.asarray(root.nodes, dtype=float)).size:
            return None
        res = solve(self.scene, options=self.options.replace(method="equations"),
                    warm_start=root_start(self.scene, root, how))
        if res.success:
            self.root_starts[0] += 1
            return res
        self.root_starts[1] += 1
        return self.solve_from(root.nodes, root.tension, how, fallback=False)

    def probe(self, nodes, tension, how: str, passed: list) -> Equilibrium | None:
        """The relaxation's probe: Newton from the creeping beads' shape.  A stable state there stops the run
        (returned); an unstable one (the beads pass a saddle) goes to the run's ``passed`` (kept as found when
        the run's outcome is offered, :meth:`settle`: the runs of a batch keep their saddles in run order, each
        run its own solve of it, as one after another) and the beads go on."""
        res = self.newton(nodes, tension, how, near=PROBE_DISTANCE)
        if res is None:
            return None
        if Stable.of(res) is Stable.STABLE:
            return res
        if self.known(res.nodes) is None and all(self._other(res, r) for r, _h in passed):
            passed.append((res, how))
        return None

    def _other(self, a: Equilibrium, b: Equilibrium) -> bool:
        return state_distance(self.scene, a.nodes, b.nodes, mirror=self.symmetric) > self.tol

    def relax_and_solve(self, nodes, how, deflate=True) -> bool:
        """Beads from ``nodes`` (the discovery's relaxation options), stopped early when Newton from their shape
        reaches the state they settle on (:func:`~.starts.relax`'s probe); else Newton from where they stopped,
        else the equations back-end from there."""
        return self.relax_and_solve_many([(nodes, how)], deflate)[0]

    def relax_and_solve_many(self, jobs, deflate=True, carry: bool = False) -> list[bool]:
        """:meth:`relax_and_solve` of every (nodes, how) in ``jobs``: the relaxations integrated together
        (:func:`~.relaxation.relax_many`, each run's trajectory its own), then each run's outcome offered in
        order, as if they had run one after another (``carry``: as :meth:`relax_all`'s)."""
        return [self.settle(done, deflate) for done in self.relax_all(jobs, carry=carry)]

    def relax_all(self, jobs, carry: bool = False, where: str = "", sources=None) -> list:
        """The relaxations of ``jobs`` ((nodes, how) each) batched with the runs carried on (which end here
        unless ``carry``; one that ends is offered at once, .carried); (how, Relaxed, saddles passed) per job for
        :meth:`settle`, None for one suspended (``carry``: alone for :data:`SOLO_TAIL` steps; offered later,
        counted to its job's entry of ``sources``, default the open record's)."""
        passed = [[] for _ in jobs]
        probes = [(lambda X, T, how=how, keep=keep: self.probe(X, T, how, keep))
                  for (_n, how), keep in zip(jobs, passed)]
        pending, self.carried = self.carried, []
        hits = MEMO.hits
        beads = relax_jobs(self.scene, [c.job for c in pending] + [n for n, _h in jobs], options=RELAX_OPTIONS,
                           max_steps=RELAX_STEPS, probes=[None] * len(pending) + probes, memo=MEMO,
                           tail=SOLO_TAIL if carry else None)
        if MEMO.hits > hits:   # replayed (.replay): the same outcomes, no bead steps taken
            self._replays.update(id(b) for b in beads)
        for c, bead in zip(pending, beads):
            if isinstance(bead, Suspended):
                self.carried.append(c.moved(bead))
            else:
                settle_carried(self, c, bead, where)
        sources = sources or [self._open and self._open[0]] * len(jobs)
        for (_n, how), bead, keep, src in zip(jobs, beads[len(pending):], passed, sources):
            if isinstance(bead, Suspended):
                self.carried.append(Carried(bead, how, keep, src, bead.steps))
                self._say(f"{src.value}: {how} suspended at bead step {bead.steps}, alone in its batch")
        return [None if isinstance(b, Suspended) else (how, b, keep)
                for (_n, how), b, keep in zip(jobs, beads[len(pending):], passed)]

    def settle(self, done, deflate=True) -> bool:
        """One relaxation's outcome (from :meth:`relax_all`): the saddles its probes passed kept as found, then
        its stopping state (a probe's root, else Newton, else the equations back-end from where it stopped)
        offered."""
        if done is None:   # suspended (relax_all): offered where it ends
            return False
        how, bead, passed = done
        for res, note in passed:
            if self.known(res.nodes) is None:
                self.found.append((res, self._open[0], f"{note} (a saddle the beads passed)"))
                self._open[3] += 1
                self._say(f"new state {len(self.found) - 1} from {self._open[0].value}: {note}, passed by the beads")
        self.bead_steps += bead.steps
        if id(bead) in self._replays:
            self.replayed += bead.steps
        w = warm_start(self.scene, bead.nodes, how, stiffness=RELAX_EA)
        res = bead.found
        if res is None:
            res = self.newton(w.nodes, w.tension, how)
        if res is None:
            res = self.solve_from(w.nodes, w.tension, how, fallback=False)
        return self.offer(res, how, deflate_from=(w.nodes, w.tension, w.warm.pairs()) if deflate else None)


def unjammed(scene: Scene, base: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """``moved`` = ``base`` + a move, the move halved (at most :data:`UNJAM_HALVINGS` times) while two
    non-adjacent nodes lie closer than :data:`JAM_DISTANCE` link lengths (beads started inside each other's
    repulsion core jam the relaxation: see :data:`~.starts.JAM_STEPS`)."""
    from ..geometry import pairs_within
    if not scene.self_contact:
        return moved
    move = moved - base
    for _ in range(UNJAM_HALVINGS):
        P = np.asarray(pairs_within(base + move, JAM_DISTANCE * scene.link_length), dtype=int).reshape(-1, 2)
        if not np.any(np.abs(P[:, 0] - P[:, 1]) >= 2):
            break
        move = 0.5 * move
    return base + move


def discover(scene: Scene, *, parameter: str | None = None, value: float | None = None, starts=(),
             max_rounds: int = MAX_ROUNDS, bead_runs: int = BEAD_RUNS, soft_modes: int = 1, shifts: bool = True,
             time_budget: float | None = None, verify: bool = True, seed: int = 0, log=None) -> DiscoveryResult:
    """The distinct equilibria of ``scene`` (at ``parameter`` = ``value`` when given: a load ratio "h", "p",
    "w" or "L", as in :func:`eqopt.sweep`) found by the sources of the module docstring.

    ``starts``: extra start shapes ((N+1, 2) arrays or results), relaxed and solved like the seeds.
    ``max_rounds``, ``bead_runs``, ``soft_modes``, ``shifts`` (the SHIFT pass): the expansion; ``time_budget`` (s) stops it.
    ``verify``: each reported state's verdict about the string (a second resolution).  ``seed`` seeds the
    random perturbations; ``log(text)`` is called with a line per start (e.g. ``print``).  Returns a :class:`~eqopt.discovery.DiscoveryResult` (stable states first).
    """
    scene = _check_inputs(scene, parameter, value, max_rounds, bead_runs, time_budget)
    options = SolveOptions(stability=True, descend=False, verify=False, restart=False)
    S = _Search(scene, options, time_budget, log)
    rng = np.random.default_rng(seed)

    S.begin(Source.SOLVE)
    first = solve(scene, options=options.replace(descend=True, restart=True))
    S.offer(first, "eqopt.solve (descent on)")
    if first.status is Status.INFEASIBLE:   # decided by the constraints themselves: no start can help
        S.end(first.message)
        return DiscoveryResult(scene=scene, states=(), searched=tuple(S.records),
                               seconds=time.perf_counter() - S.t0, exhausted=True,
                               reason=f"the scene has no admissible state ({first.status.value}: {first.message})",
                               duplicate_distance=S.tol)
    S.offer(solve(scene, options=options.replace(restart=True)), "eqopt.solve (descent off)")
    S.end()
    cands = candidate_starts(scene)
    if cands:
        S.begin(Source.FAMILY)
        for c in cands:
            S.offer(S.solve_from(c.nodes, c.tension, c.name), c.name)
        S.end()
    S.begin(Source.CONTACT_SEED)
    S.relax_and_solve_many([(nodes, name) for name, nodes in contact_seeds(scene, symmetric=S.symmetric)], carry=True)
    offer_support_hairpins(S)   # the tightest support curls, built and solved by Newton (.hairpins)
    S.end()
    if len(starts):
        S.begin(Source.GIVEN)
        S.relax_and_solve_many([(np.asarray(getattr(s, "nodes", s), dtype=float), f"given start {k}")
                                for k, s in enumerate(starts)])
        S.end()

    expanded = 0
    quiet, rounds, reason = 0, 0, ""
    while True:
        if rounds >= max_rounds:
            reason = f"stopped at max_rounds = {max_rounds} ({quiet} quiet round(s) before)"
            break
        if S.out_of_time():
            reason = f"stopped by time_budget = {time_budget:g} s after {rounds} round(s)"
            break
        rounds += 1
        before = len(S.found)
        fresh = S.found[expanded:]
        expanded = len(S.found)
        S.begin(Source.SOFT_MODE)
        plan = []
        for res, _src, how in fresh:
            if S.out_of_time():
                break
            unstable = Stable.of(res) is Stable.UNSTABLE
            plan.append((res, how, unstable, S.without_mirror_images(soft_mode_shapes(
                res, modes=soft_modes, symmetric_scene=S.symmetric,
                amplitude=SOFT_AMPLITUDE if unstable else STABLE_AMPLITUDE, negative_only=unstable))))
        soft = [(unjammed(scene, res.nodes, nodes), f"{name} of [{how}]")
                for res, how, unstable, shapes in plan if unstable for name, nodes in shapes]
        runs = bead_runs if S.found and not S.out_of_time() else 0

        def bead_jobs(k0):
            """The round's random bead runs from the k0-th on whose starts are fixed already: run k perturbs known
            state k mod (states known when it starts), which for k < len(S.found) the runs before it cannot
            change; a later one waits for them (one after another, as before)."""
            jobs = []
            for k in range(k0, runs):
                if k >= len(S.found) and jobs:
                    break
                res, _src, how = S.found[k % len(S.found)]
                amp = PERTURBATION * (0.5 + rng.random())
                jobs.append((perturbed(scene, res.nodes, rng, amp), f"beads from [{how}] perturbed by {amp:.3g} x0"))
            return jobs
        beads = bead_jobs(0) if runs <= len(S.found) else []
        # the unstable states' moves and the bead runs relaxed together, their outcomes offered in the order of
        # the sources (soft modes state by state, then the bead runs)
        relaxed = S.relax_all(soft + beads, carry=True, where=f"in round {rounds}'s batch",
                              sources=[Source.SOFT_MODE] * len(soft) + [Source.BEADS] * len(beads))
        soft_done = iter(relaxed[:len(soft)])
        for res, how, unstable, shapes in plan:
            for name, nodes in shapes:
                if unstable:   # follow the unstable mode downhill: the beads carry the state off the saddle
                    S.settle(next(soft_done))
                else:          # a stable state's soft direction: Newton (and deflation) straight from the shape
                    w = warm_start(scene, nodes, name)
                    S.offer(S.newton(w.nodes, res.tension, name), f"{name} of [{how}]",
                            deflate_from=(w.nodes, res.tension, w.warm.pairs()))
        S.end(f"round {rounds}: {len(fresh)} state(s) expanded" + (f" (relaxed with the round's {len(beads)} bead "
                                                                  f"runs)" if soft and beads else ""))
        S.begin(Source.BEADS)
        for done in relaxed[len(soft):]:
            S.settle(done)
        while len(beads) < runs:   # fewer known states than bead runs: the starts wait for the runs before
            more = bead_jobs(len(beads))
            S.relax_and_solve_many(more)
            beads += more
        S.end(f"round {rounds}")
        quiet = quiet + 1 if len(S.found) == before else 0
        if quiet >= SATURATION_ROUNDS and len(S.found) == expanded and S.carried:   # not quiet before they end
            finish_carried(S, f"in round {rounds}'s end (the round found nothing new)")
            quiet = 0 if len(S.found) > expanded else quiet
        if quiet >= SATURATION_ROUNDS and len(S.found) == expanded:
            reason = (f"{quiet} round(s) of soft-mode and bead starts from every known state found no new state "
                      f"(after {rounds} round(s))")
            break
    finish_carried(S, "after the rounds")   # runs still carried when the rounds stopped (max_rounds, time_budget)
    exhausted = quiet >= SATURATION_ROUNDS and len(S.found) == expanded
    if shifts and MAX_SHIFT != 0 and not S.out_of_time():   # every stable state's contact blocks, shifted (one pass)
        S.begin(Source.SHIFT)
        before = len(S.found)
        expand_by_shifts(S, list(S.found), MAX_SHIFT)
        S.end("after the rounds")
        reason += f"; the shift pass after the rounds added {len(S.found) - before} state(s)"
    if S.replayed:
        reason += (f"; {S.replayed} of the {S.bead_steps} bead steps replayed from an earlier search of this scene "
                   f"(eqopt.discovery.replay: the same outcomes, not stepped again)")
    if not S.found:
        reason = "no start reached an equilibrium (no equilibrium found at this parameter); " + reason
    states = report_states(scene, S.found, S.options, S.tol, S.symmetric, verify)
    return DiscoveryResult(scene=scene, states=states, searched=tuple(S.records),
                           seconds=time.perf_counter() - S.t0, exhausted=exhausted, reason=reason,
                           duplicate_distance=S.tol, bead_steps=S.bead_steps, known_by_newton=S.reused)
