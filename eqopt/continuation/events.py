"""Active-set events along a trace: the rows' sign quantities, self-contact candidates, labels.

**Sign quantities** (:func:`row_values`): per row of the constraint set a quantity that must stay >= 0, the
multiplier of an active row (units of the largest tension), the gap of an inactive row (units l).  A step's
end with a quantity below minus its margin (the check's compression limit; half the check's stretch or
penetration limit: :data:`LINK_EVENT_RTOL`, :data:`GAP_EVENT_RTOL`) has crossed an event; the event is
located at the bare zero (multiplier 0, gap 0), where the two active sets agree.  After the switch the
new tangent's sense is the one in which the toggled row's quantity grows (:func:`row_slope`): when that
turns the parameter back the event is a corner of the branch (:data:`CORNER`, a non-smooth fold).

**Self-contact rows.** The pairs are not known in advance. After every accepted point (and at the start)
the tracer asks :func:`candidate_pairs` for the pairs the lazy scheme of :mod:`eqopt.solvers.contact`
would constrain at that state - node pairs closer than ``CONTACT_DISTANCE (1 + CONTACT.margin) l`` and
the neighbourhoods of crossing links (:func:`~eqopt.solvers.contact.pairs_to_add`) - and adds the new
ones as INACTIVE rows (:meth:`~eqopt.continuation.bordered.Family.with_pairs`). An inactive row's gap is
then one of the sign conditions of the active-set events: where a pair's distance reaches the contact
distance along the branch the tracer locates the event, activates the row and re-solves at that
parameter; an active pair whose force goes negative is released the same way. Since every pair within
the margin of a point is already a row, a pair that is violated at the end of a step was at least the
contact distance apart at its start (the located event lies inside the step).
"""

from __future__ import annotations

import numpy as np

from .. import tolerances as tol
from ..constraints import RowKind, normalise_pairs
from ..geometry import crossing_link_pairs
from ..result import obstacle_contact_arrays
from ..solvers.contact import pairs_to_add

__all__ = ["closed_loop", "retraces", "candidate_pairs", "event_label", "row_values", "row_slope", "locate_from_zero", "state_of",
           "contact_multipliers",
           "simultaneous_rows", "group_label", "GAP_EVENT_RTOL", "LINK_EVENT_RTOL", "CORNER", "ROW_SLOPE_STEP", "SIMULTANEOUS_RTOL"]

#: an inactive obstacle or self-contact row counts as violated at a step's end past this penetration, in
#: units of l: half the check's limit (a state short of the next event passes the check), far above
#: round-off (a row just toggled, its value ~1e-15, is not violated again at once)
GAP_EVENT_RTOL = 0.5 * tol.CHECK_PENETRATION_RTOL
#: the same for a slack link going taut (stretch, relative to l): half the check's stretch limit
LINK_EVENT_RTOL = 0.5 * tol.CHECK_STRETCH_RTOL
#: arclength step of the central difference that orients the tangent after an event (row values are smooth
#: in u: truncation O(step^2) is far below the O(1) slopes it decides the sign of)
ROW_SLOPE_STEP = 1e-6
#: appended to an event's detail when the admissible continuation turns the parameter back there
CORNER = ": the parameter turns back here (a corner of the branch: non-smooth fold)"


#: rows whose sign quantity (units of the largest tension, or of l) is within this of zero at a located event
#: cross there too: a symmetric scene's mirror rows reach zero together up to round-off (~1e-12), which
#: must not decide which of them switches; distinct events a step apart differ by far more (a located root
#: is bracketed to LOCATE_RTOL of the step, ~1e-11 in these units)
SIMULTANEOUS_RTOL = 1e-7


def simultaneous_rows(values: np.ndarray, violated: np.ndarray, k: int) -> np.ndarray:
    """The rows of one event: ``k`` and every other row violated at the step's end (``violated``) whose bare
    sign quantity at the located event (``values``, :func:`row_values` with ``margin=False``) is within
    :data:`SIMULTANEOUS_RTOL` of zero; sorted."""
    near = np.asarray(violated, int)
    near = near[np.abs(values[near]) <= SIMULTANEOUS_RTOL]
    return np.union1d(near, [k]).astype(int)


def state_of(fam, u, active) -> tuple[np.ndarray, np.ndarray]:
    """(nodes (N+1, 2) scaled, multipliers (M,) in constraint-set order) of a state ``u`` of a Family."""
    sysm = fam.system(u[-1], active)
    nodes = sysm.unpack(u[:-1])[0]
    lam = np.zeros(active.size)
    lam[sysm.rows] = u[sysm.nx:-1]
    return nodes, lam


def contact_multipliers(cons, eq, unit: float, pairs: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(rows of ``cons``, multipliers = force / ``unit``) of a state's contacts: its self-contact pairs (unless
    ``pairs`` is False: a family without pair rows) and its obstacle contact nodes."""
    rows, vals = [np.zeros(0, int)], [np.zeros(0)]
    if pairs and eq.contacts:
        rows.append(cons.pair_rows(np.array([(c.i, c.j) for c in eq.contacts])))
        vals.append(np.array([c.force for c in eq.contacts], dtype=float) / unit)
    node, k, force, _ = obstacle_contact_arrays(eq.obstacle_contacts)
    if node.size:
        rows.append(np.asarray(cons.obstacle_row(node, k), dtype=int))
        vals.append(force / unit)
    return np.concatenate(rows).astype(int), np.concatenate(vals)


def row_values(fam, u, active, margin: bool = True) -> np.ndarray:
    """The rows' sign quantities at ``u`` (see the module docstring), plus their margins unless ``margin=False``."""
    prob, cons = fam.at(u[-1])
    nodes, lam = state_of(fam, u, active)
    tmax = max(float(np.max(np.abs(lam[:cons.N]))), prob.l)
    g = cons.values(nodes)
    if not margin:
        return np.where(active, lam / tmax, g / prob.l)
    act = lam / tmax + tol.CHECK_TENSION_RTOL
    gap = g / prob.l + np.where(cons.kind == RowKind.LINK, LINK_EVENT_RTOL, GAP_EVENT_RTOL)
    return np.where(active, act, gap)


def row_slope(fam, u, t, active, k) -> float:
    """d/ds of row ``k``'s sign quantity along ``t`` at ``u`` (central difference)."""
    e = ROW_SLOPE_STEP
    return float(row_values(fam, u + e * t, active)[k] - row_values(fam, u - e * t, active)[k]) / (2 * e)


def locate_from_zero(locate, f_ev, slope: float, u, t, sign, h, r1):
    """The event of a row in a step that starts at (or just below) the row's zero: a row just toggled (value
    0) that rises first (``slope`` > 0) and comes back inside the step has its root in the interior, found by
    ``locate`` from the first positive of a few interior samples; otherwise the row is at its zero together
    with the last event (simultaneous) and the event is at the step's start.  Returns locate's triple."""
    if slope > 0:
        for s_in in (0.5 * h, 0.25 * h, 0.125 * h, 0.0625 * h):
            o = f_ev(s_in)
            if o is not None and o[0] > 0:
                found = locate(f_ev, s_in, h, o[0], r1)
                if found is not None:
                    return found
    return 0.0, (u, t, sign, 0), 0.0


def candidate_pairs(problem, nodes: np.ndarray, have: np.ndarray) -> np.ndarray:
    """Pairs (K, 2) the lazy scheme would constrain at ``nodes`` (scaled units) that ``have`` lacks."""
    new = normalise_pairs(sorted(pairs_to_add(problem, nodes, crossing_link_pairs(nodes))))
    if not len(new) or not len(have):
        return new
    base = problem.N + 1
    old = np.asarray(have, int)
    return new[~np.isin(new[:, 0] * base + new[:, 1], old[:, 0] * base + old[:, 1])]


#: a special point repeats an earlier one (the branch is a closed loop) when its parameter and nodes agree
#: to this, relative (both are located to ~1e-10; distinct points of a branch differ by far more)
LOOP_RTOL = 1e-8


def closed_loop(special: list, x0: float) -> bool:
    """Whether the last special point repeats an earlier one (same kind, detail, parameter and shape)."""
    last = special[-1]
    return any(sp.kind == last.kind and sp.detail == last.detail and
               abs(sp.value - last.value) <= LOOP_RTOL * max(1.0, abs(last.value)) and
               float(np.max(np.abs(sp.nodes - last.nodes))) <= LOOP_RTOL * x0 for sp in special[:-1])


#: a state retraces a visited point's stretch of branch when its tangent points back along it, the cosine
#: (weighted) below minus this: the branch of one active set is a smooth curve, so a state on it moving the
#: other way is on the same curve
RETRACE_COSINE = 0.5


def retraces(visited, u, active, t, w) -> bool:
    """Whether (u, t) on ``active`` lies on a stretch of the branch already traced (within the step from a
    visited point on the same active set to its neighbour) and points back along it."""
    for j, (uj, tj, aj, sj) in enumerate(visited):
        if aj.size != active.size or uj.size != u.size or not np.array_equal(aj, active):
            continue
        gap = max(abs(visited[k][3] - sj) for k in (j - 1, j + 1) if 0 <= k < len(visited))  \
            if len(visited) > 1 else 0.0
        d = float(np.sqrt(np.dot(w, (u - uj) ** 2)))
        if d <= 1.01 * gap and float(np.dot(w * t, tj)) < -RETRACE_COSINE:
            return True
    return False


def group_label(cons, rows, active) -> str:
    """Words for one event of several rows (:func:`simultaneous_rows`): links that change together are named as
    index ranges ("links 3-16 go slack"), other rows one by one (:func:`event_label`)."""
    rows = [int(k) for k in rows]
    links = {v: [k for k in rows if cons.kind[k] == RowKind.LINK and bool(active[k]) == v] for v in (True, False)}
    words = []
    for was_active, ks in links.items():
        if len(ks) > 2:
            idx = sorted(int(cons.a[k]) for k in ks)
            runs, start = [], idx[0]
            for a, b in zip(idx, idx[1:] + [None]):
                if b != a + 1:
                    runs.append(f"{start}" if start == a else f"{start}-{a}")
                    start = b
            words.append("links " + ", ".join(runs) + " go " + ("slack" if was_active else "taut"))
        else:
            words += [event_label(cons, k, was_active) for k in ks]
    words += [event_label(cons, k, bool(active[k])) for k in rows if cons.kind[k] != RowKind.LINK]
    return " and ".join(words)


def event_label(cons, k: int, was_active: bool) -> str:
    """Words for the event of row ``k`` of a constraint set (``was_active``: the row is dropped)."""
    if cons.kind[k] == RowKind.LINK:
        return f"link {int(cons.a[k])} goes " + ("slack" if was_active else "taut")
    if cons.kind[k] == RowKind.PAIR:
        return f"self-contact ({int(cons.a[k])}, {int(cons.b[k])}) " + ("released" if was_active else "closes")
    return ("release" if was_active else "contact") + f" of node {int(cons.a[k])} on obstacle {int(cons.b[k])}"
