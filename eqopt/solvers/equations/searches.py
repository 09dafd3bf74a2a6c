"""Strategies: the constructed zero-tension states and the shooting search, and Newton from a constructed start.

Both searches run at most once per solve, at the first place of the cascade where their cue holds
(:class:`Cue`): before the cold starts where the scene says so (level supports for the zero-tension
construction: it builds states only for 1 < p/g <~ L/x0, where Corollary 1 excludes smooth ones; a
scene the continuum theory excludes smooth states for, for the shooting: the cold starts would
stagnate, ~50 ms at N = 100), else right after the first cold start Newton fails from.
"""

from __future__ import annotations

import enum
import itertools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ...constraints import ConstraintSet, RowKind
from ...geometry import mirror_nodes
from .. import settings as cfg
from ..newton import NewtonOutcome
from ..newton_solves import active_set_solve
from ..zero_tension import zero_tension_applicable
from .outcomes import Failed, Found, NotApplicable, Outcome
from .strategy import Strategy

__all__ = ["Cue", "ZeroTensionStates", "Shooting", "Converged", "newton_from_constructed"]


class Cue(enum.Enum):
    """When a search's turn has come."""

    LEVEL_SUPPORTS = "level supports"                       #: before the cold starts
    NO_SMOOTH_STATE = "the continuum theory excludes a smooth state"  #: before the cold starts
    COLD_START_FAILED = "Newton failed from a cold start"    #: after the first cold start that fails

    def holds(self, context) -> bool:
        if self is Cue.LEVEL_SUPPORTS:
            return context.level
        if self is Cue.NO_SMOOTH_STATE:
            return context.no_smooth_state
        return context.cold_start_failed


class Converged(NamedTuple):
    """Newton's converged outcome from a constructed start and its constraint set (blunting may add pairs)."""

    newton: NewtonOutcome
    cons: ConstraintSet


def _contact_state(problem, nodes) -> tuple[bool, bool]:
    """(crosses itself, has unconstrained node pairs closer than the contact distance) with
    self-contact on; (False, False) without."""
    if not problem.scene.self_contact:
        return False, False
    from ..contact import contact_violations
    cross, close = contact_violations(problem, nodes, set())
    return bool(cross.shape[0]), bool(close)


def newton_from_constructed(problem, cons, label: str, r, T, active, tried: list) -> tuple[Converged | None, int]:
    """Newton from a constructed start (nodes, link tensions, active rows): (the converged state, or None when
    it failed or crosses itself / brings nodes closer than the contact distance and blunting
    (:mod:`eqopt.solvers.blunting`) gives no clean state; iterations)."""
    lam0 = np.zeros(cons.size)
    lam0[:problem.N] = T
    out = active_set_solve(problem, cons, r, lam0, active, max_iter=cfg.SHOOTING.start_newton_max_iter)
    iters = out.iterations
    tried.append(f"Newton from {label}: {out.message} ({out.iterations} it)")
    if not out.converged:
        return None, iters
    crossing, close = _contact_state(problem, out.nodes)
    if close and not crossing:
        from ..blunting import blunted
        got, it = blunted(problem, cons, out, tried)
        if got is not None:
            return Converged(*got), iters + it
    if crossing or close:
        tried.append(f"  ... skipped: it {'crosses itself' if crossing else 'brings nodes closer than the contact distance'}")
        return None, iters
    return Converged(out, cons), iters


@dataclass(frozen=True)
class _Search(Strategy):
    cue: Cue
    once = True

    @property
    def name(self) -> str:
        return f"{type(self).__name__}({self.cue.name})"

    def applies(self, problem, context) -> str | None:
        return None if self.cue.holds(context) else f"not before: {self.cue.value}"


@dataclass(frozen=True)
class ZeroTensionStates(_Search):
    """The constructed H = 0 states of weight against bridge load (:mod:`eqopt.solvers.zero_tension`:
    strands + a zero-tension V with two slack links, a one-parameter family), each handed to Newton with its
    slack links inactive; the first clean one is the answer (its degeneracy measured with the solution)."""

    def applies(self, problem, context) -> str | None:
        return super().applies(problem, context) or zero_tension_applicable(problem, context.contact_pairs)

    def run(self, problem, context) -> Outcome:
        from ..zero_tension import zero_tension_states
        from .theory_gate import closed_form_claim_ahead
        cons, tried = context.cons, context.tried
        if closed_form_claim_ahead(problem, context) is not None:
            # no fold-free chain fits and every folded one violates the contact distance (closed form)
            note = ("no fold-free chain of zero-tension links spans the supports, and every folded chain brings "
                    "nodes closer than the contact distance (closed form, eqopt.solvers.bridge_claim)")
            tried.append("zero-tension (H = 0) construction: " + note)
            context.zero_tension_note = note
            return Failed(note, 0)
        states = zero_tension_states(problem)
        note = (f"{len(states)} constructed (strands + a V with two slack links, up to "
                f"{cfg.ZERO_TENSION.max_folds} folds), none accepted" if states else
                "no chain of zero-tension links spans the supports (strands + a V with two slack links, up to "
                f"{cfg.ZERO_TENSION.max_folds} folds)")
        if not states:
            tried.append("zero-tension (H = 0) construction: " + note)
        iters = 0
        for i, st in enumerate(states):
            active = cons.kind == RowKind.LINK
            active[list(st.slack)] = False
            got, it = newton_from_constructed(problem, cons, f"constructed state {i + 1}: {st.describe()}", st.nodes,
                                              st.tension, active, tried)
            iters += it
            if got is not None:
                return Found(got.newton, got.cons, f"the constructed {st.describe()}", iters)
        context.zero_tension_note = note
        return Failed(note, iters)


def _kink_slope(problem, context) -> float | None:
    """The middle slope of the continuum's kinked V where the theory allows no other state (g - w inside
    (1, cosh z): its sides leave the downward kink at +-theta_w, cos theta_w = g/w; eqopt.families), else None."""
    if not context.no_smooth_state:
        return None
    from ...families import theory_statement
    theory = theory_statement(problem.scene)
    if theory is None or theory.pair != "g-w" or not theory.ratio > 1.0:
        return None
    return float(np.arccos(1.0 / theory.ratio))


def _from_the_theory_v(problem, cons, tried: list) -> tuple[Converged | None, int]:
    """Newton (:func:`newton_from_constructed`) from the theory's own kinked V (:func:`eqopt.families.candidate_starts`:
    two bent legs ending at +-theta_w), taken only when it converges in one active-set round to a mirror-symmetric
    state (within SHOOTING.theory_v_symmetry link lengths) kinked at the middle node alone - the theory's V, and the
    symmetric shooting's (its starts are mirror-symmetric by construction).  Measured where it is not: at
    w/g = 1.090909090909091, N = 400 (a warm solve) a second round to an asymmetric state (a slack link, kinks at 200
    and 204) where 1 ulp lower it lands on the V; at w/g = 1.05, N = 200 a symmetric state kinked at 79, 100, 121
    where the shooting finds the V kinked at 100."""
    from ...families import KINKED_V, candidate_starts
    cand = next((c for c in candidate_starts(problem.scene) if c.name == KINKED_V), None)
    if cand is None:
        return None, 0
    r = np.asarray(cand.nodes, dtype=float) / problem.length_unit
    T = np.asarray(cand.tension, dtype=float) / problem.tension_unit
    got, iters = newton_from_constructed(problem, cons, f"the theory's {cand.name}", r, T, cons.kind == RowKind.LINK,
                                         tried)
    if got is None:
        return None, iters
    from ...regime import detect_kinks
    nodes, N = got.newton.nodes[:problem.N + 1], problem.N
    mirror = mirror_nodes(nodes, problem.start[0], problem.end[0])
    asym = float(np.max(np.abs(nodes - mirror))) / problem.l
    kinks = detect_kinks(problem.scene, nodes * problem.length_unit, got.newton.lam[:N] * problem.tension_unit)
    if got.newton.rounds > 1 or not asym <= cfg.SHOOTING.theory_v_symmetry or list(kinks) != [N // 2]:
        tried.append(f"  ... not taken: {got.newton.rounds} active-set rounds, mirror asymmetry {asym:.2g} links, "
                     f"kinks at {[int(k) for k in kinks]} (the V: one, at node {N // 2})")
        return None, iters
    return got, iters


@dataclass(frozen=True)
class Shooting(_Search):
    """The shooting where the exact recursion holds: the symmetric search
    (:mod:`eqopt.solvers.symmetric_shooting`, each start tried as it is found) for level mirror-symmetric
    scenes, else the 2-D scan's roots and glued single-kink states (:mod:`eqopt.solvers.shooting`), each
    handed to Newton (:func:`newton_from_constructed`: a V sharper than the string's thickness allows is
    blunted, a state that crosses itself is skipped - the contact loop's IPOPT re-solve took 16 s for
    g - w at w/g = 2.145, N = 200).  Inside the g - w critical range the sign change nearest the theory's kinked V
    (:func:`_kink_slope`) is bisected first: at w/g = 2.145, N = 100 the first four starts in the plain order
    were an arch at the boundary (active set cycles) and two loops that cross themselves, and the V came from
    the N/2 solution after the least squares (~3x the time).  Before the search there, Newton from the theory's own V
    (:func:`_from_the_theory_v`, SHOOTING.theory_v_first).  A search in vain leaves its report for the
    certificate."""

    def run(self, problem, context) -> Outcome:
        from ...families import KINKED_V
        from ..shooting import shooting_applicable, shooting_search
        from ..symmetric_shooting import symmetric_search
        cons, tried = context.cons, context.tried
        why = shooting_applicable(problem, context.contact_pairs)
        if why is not None:
            tried.append(f"shooting scan not applicable: {why}")
            return NotApplicable(why)
        found, iters = [], 0

        def newton(label, r, T) -> bool:
            """Newton from a shooting start; True when it gives a clean state (kept in ``found``)."""
            nonlocal iters
            got, it = newton_from_constructed(problem, cons, label, r, T, cons.kind == RowKind.LINK, tried)
            iters += it
            if got is not None:
                found.append((label, got))
            return got is not None

        prefer = _kink_slope(problem, context)
        if prefer is not None and cfg.SHOOTING.theory_v_first:
            got, it = _from_the_theory_v(problem, cons, tried)
            iters += it
            if got is not None:
                return Found(got.newton, got.cons, f"Newton from the theory's {KINKED_V}", iters)
        count = itertools.count(1)
        report = symmetric_search(problem, accept=lambda r, T: newton(f"shooting root {next(count)}", r, T),
                                  prefer=prefer)
        if report is None:
            report = shooting_search(problem)
            labelled = [(f"shooting root {k + 1}", c) for k, c in enumerate(report.roots)]
            labelled += [(f"single-kink state {k + 1} glued from both ends", c) for k, c in enumerate(report.kinks)]
            for label, (r, T) in labelled:
                if newton(label, r, T):
                    break
        if found:
            label, got = found[0]
            return Found(got.newton, got.cons, f"Newton from {label}", iters)
        tried.append(report.describe() + f" ({report.time * 1e3:.0f} ms)")
        context.shooting_report = report
        return Failed("no shooting start converged to a clean state", iters)
