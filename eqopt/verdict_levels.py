"""One resolution's evidence for the verdict (:mod:`eqopt.verdict`): its status, regime, tensions in nodal loads,
kinks and lumping artefacts, and the states whose verdict one resolution decides (smooth or resting on obstacles
with every tension far from zero, or two strands in self-contact where the theory allows only that)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import tolerances as tol
from .discrete import turning_angles
from .result import Equilibrium, Regime, Status

__all__ = ["LevelEvidence", "assess_level", "clearly_smooth", "clearly_grounded", "clearly_self_contact"]


@dataclass(frozen=True)
class LevelEvidence:
    """One resolution: its discrete status and regime, tensions in nodal loads, kinks (arc length,
    tension, turning angle), zero-tension links, artefact (empty if none), no-equilibrium residual."""

    segments: int
    status: str
    regime: str
    min_tension: float
    nodal_load: float
    kinks: tuple[tuple[float, float, float], ...]
    zero_tension_links: int
    artefact: str
    residual: float | None
    start: str = "cold"

    @property
    def min_tension_nodal(self) -> float:
        return self.min_tension / self.nodal_load


def _effective_regime(result: Equilibrium, zero_links: int) -> Regime:
    """The discrete regime, with DEGENERATE kept only when zero-tension links exist."""
    if result.discrete_regime is Regime.DEGENERATE and zero_links == 0:
        return Regime.KINKED if len(result.discrete_kinks) else Regime.SMOOTH
    return result.discrete_regime


def _artefact(result: Equilibrium, regime: Regime, nodal: float, zero_links: int) -> str:
    scene, l = result.scene, result.scene.link_length
    ev = result.regime_evidence
    if ev.get("zigzag_kinks", 0) > 0 and regime in (Regime.SMOOTH, Regime.KINKED):
        return f"zigzag of {ev['zigzag_kinks']} adjacent opposite kinks (a sub-grid sawtooth of lumped loads)"
    if regime in (Regime.SMOOTH, Regime.KINKED) and zero_links > 1:
        return (f"{zero_links} zero-tension links outside a degenerate family (a kink carries one nodal load, "
                "or sits inside one zero-tension link for odd N)")
    x0, y0 = scene.span
    u = np.array([x0, y0]) / np.hypot(x0, y0)
    along = result.nodes @ u
    outside = (along < -tol.VERDICT_CURL_LINKS * l) | (along > np.hypot(x0, y0) + tol.VERDICT_CURL_LINKS * l)
    T = result.tension
    t_node = np.concatenate([[T[0]], np.minimum(T[:-1], T[1:]), [T[-1]]])
    curl = outside & (t_node <= nodal)
    # a node resting on an obstacle (a seabed line grounded beyond a sloped chord's end) is no curl, nor
    # is a node next to one (the low tension of the grounded stretch)
    curl &= ~_resting(result)
    if np.any(curl):
        return (f"curl of {int(np.sum(curl))} low-tension nodes outside the span (lumped slope loads; "
                "not a state of the string)")
    return ""


def _resting(result: Equilibrium) -> np.ndarray:
    """(N+1,) True at the nodes resting on an obstacle, or pressed by self-contact onto a node that rests on one (the
    upper arm of a strand doubled on a sloping seabed, its fold at zero tension beyond the anchor), and their
    neighbours."""
    from .result import obstacle_contact_arrays
    on = np.zeros(result.scene.segments + 1, dtype=bool)
    on[obstacle_contact_arrays(result.obstacle_contacts)[0]] = True
    stacked = [(c.i, c.j) for c in result.contacts if c.force > 0.0]
    for i, j in stacked:
        if on[i] or on[j]:
            on[[i, j]] = True
    out = on.copy()
    out[1:] |= on[:-1]
    out[:-1] |= on[1:]
    return out


def assess_level(result: Equilibrium) -> LevelEvidence:
    """The evidence one resolution gives (see :class:`LevelEvidence`)."""
    scene = result.scene
    nodal = float(scene.load.scale * scene.link_length)
    N = scene.segments
    residual = None
    if result.status is Status.NO_EQUILIBRIUM and result.evidence.no_equilibrium is not None:
        residual = float(result.evidence.no_equilibrium.best_force_residual)
    if not result.success:
        return LevelEvidence(N, result.status.value, result.discrete_regime.value, float("nan"), nodal, (), 0, "", residual,
                             result.evidence.start or "cold")
    T = np.asarray(result.tension, dtype=float)
    # zero tension relative to the nodal load, or to the string's own largest tension when even that is
    # below one nodal load (the taut wedge at L/x0 = 1 + 1e-8: gravity and pressure cancel to 1e-4 of
    # either, every link carries < 0.01 nodal loads, and only its apex is at zero tension)
    zero = int(np.sum(T <= tol.VERDICT_ZERO_TENSION_NODAL * min(nodal, float(np.max(T)))))
    regime = _effective_regime(result, zero)
    turn = turning_angles(result.nodes)
    l = scene.link_length
    kinks = tuple((float(k * l), float(min(T[k - 1], T[k])), float(turn[k - 1])) for k in result.discrete_kinks)
    return LevelEvidence(N, result.status.value, regime.value, float(np.min(T)), nodal, kinks, zero,
                         _artefact(result, regime, nodal, zero), residual, result.evidence.start or "cold")


def clearly_smooth(result: Equilibrium, theory) -> LevelEvidence | None:
    """The level evidence of a result whose string is smooth without a second resolution, else None: a
    solved, contact-free, smooth discrete state, no artefact, no zero-tension link, where the theory allows a
    smooth state, and either its smallest tension is at least VERDICT_CLEAR_TENSION_NODAL nodal loads (a
    kink's discrete tension falls to a few nodal loads; a tension that far from zero stays positive under
    refinement) or the theory allows the smooth state only (no kinked, contact or zero-tension state exists
    for the string: a second resolution cannot change the regime)."""
    if not (result.success and result.discrete_regime is Regime.SMOOTH and not result.contacts
            and not result.obstacle_contacts and result.method in ("socp", "nlp", "equations")):
        return None
    if theory is not None and Regime.SMOOTH not in theory.allowed:
        return None
    lv = assess_level(result)
    if lv.artefact or lv.kinks or lv.zero_tension_links or not lv.min_tension > 0:
        return None
    if lv.min_tension_nodal < tol.VERDICT_CLEAR_TENSION_NODAL and not (theory is not None
                                                                       and theory.allowed == (Regime.SMOOTH,)):
        return None
    return lv


def clearly_grounded(result: Equilibrium, theory) -> LevelEvidence | None:
    """The level evidence of a result resting on obstacles whose string does so without a second resolution,
    else None: a solved state without self-contact, discrete regime ground contact, no artefact, no zero-tension
    link, its smallest tension at least VERDICT_CLEAR_TENSION_NODAL nodal loads (as :func:`clearly_smooth`: no
    kink forms there under refinement), no kink except at a touchdown (the obstacles are smooth curves: the
    touchdown kink carries the lumped contact force and vanishes under refinement, see
    :func:`eqopt.verdict.physical_kink_nodes`), and every run of contact nodes at least VERDICT_CLEAR_CONTACT_NODES long (a
    run that long keeps half as many nodes at N/2: a grazing touch of a node or two might not)."""
    if not (result.success and result.discrete_regime is Regime.GROUND_CONTACT and not result.contacts
            and result.obstacle_contacts and result.method in ("socp", "nlp", "equations")):
        return None
    if theory is not None and Regime.GROUND_CONTACT not in theory.allowed:
        return None
    from .result import obstacle_contact_arrays
    node, obstacle, force, _ = obstacle_contact_arrays(result.obstacle_contacts)
    for k in np.unique(obstacle):
        idx = np.sort(node[obstacle == k])
        runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
        if min(len(run) for run in runs) < tol.VERDICT_CLEAR_CONTACT_NODES:
            return None
    lv = assess_level(result)
    if lv.artefact or lv.zero_tension_links or not lv.min_tension_nodal >= tol.VERDICT_CLEAR_TENSION_NODAL:
        return None
    if np.any(~_resting(result)[np.asarray(result.discrete_kinks, dtype=int)]):
        return None
    return lv


def clearly_self_contact(result: Equilibrium, theory, near_links: int) -> LevelEvidence | None:
    """The level evidence of a self-contact result whose string is in self-contact without a second resolution,
    else None: the theory decides the self-contact state (g - h inside its exact range: no smooth and no kinked
    state of the string exists there, :func:`eqopt.families.theory_statement`), and the result is a solved,
    obstacle-free, artefact-free discrete state pressing two strands together - at least
    VERDICT_CLEAR_CONTACT_NODES pairs of nodes more than ``near_links`` links apart carry a contact force (pairs
    of near neighbours only are a kink sharper than the contact distance, which the verdict re-solves without
    self-contact at two resolutions).  A second resolution could only confirm what the theory states (as
    :func:`clearly_smooth` where the theory allows the smooth state only)."""
    if not (result.success and result.discrete_regime is Regime.SELF_CONTACT and result.contacts
            and not result.obstacle_contacts and result.method in ("socp", "nlp", "equations")):
        return None
    if theory is None or theory.allowed != (Regime.SELF_CONTACT,):
        return None
    strands = [c for c in result.contacts if c.force > 0.0 and abs(c.i - c.j) > near_links]
    if len(strands) < tol.VERDICT_CLEAR_CONTACT_NODES:
        return None
    lv = assess_level(result)
    return None if lv.artefact else lv
