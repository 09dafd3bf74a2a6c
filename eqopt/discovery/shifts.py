"""Starts of a discovery from a known contact state with its contact block shifted by whole links.

The lumped string's contact states come in families: a double strand (or a curled end) held by the discrete
node-to-node contact can sit with its fold at one node or the next, and each position the contact holds is
another equilibrium, often stable (docs/discover_coverage.md: at N = 30 the bead runs found 5 such states that
the other sources missed, each one double strand moved by whole links along the chord).  They differ from the
state they come from by a re-indexing of its contact pairs, so they are built rather than searched for:

* the state's self-contact pairs are split into **blocks** (:func:`contact_blocks`: node ranges [a, b]
  spanned by overlapping pairs: a double strand, a curl);
* a block is **shifted** by ``s`` links (:func:`shifted_start`): its pairs become (i + s, j + s), the block
  moves rigidly so that the free arcs on either side (to the neighbouring block or the support), with ``s``
  links more on one side and ``s`` fewer on the other, keep their chords the same fraction of their lengths,
  and the arcs are re-laid with their new numbers of links, so the string stays inextensible (each arc's
  bulge scaled until its length is its new number of links, then re-spaced evenly);
* Newton on the shifted pairs and the pairs the shifted shape holds within reach (pairs and links of negative
  multiplier released: :func:`~.starts.probe_newton`), the links slack in the state kept slack (:func:`_shift_root`),
  moves the block to where the new pattern balances; a root that is a new state goes to the equations back-end
  on the root's own active set (:func:`~.starts.root_start`: independent check, reduced-Hessian stability) like
  every start.  (The lumped string's folds hold their tip link slack at zero length: with it taut Newton's
  matrix is singular, and a fold shifted next to a support closes on a tip pair the state did not hold -
  measured, tent h/g = 1.6, N = 30: the curl at the right support the coverage study's one missed run reached,
  10 links from the double strand, was reached by neither before; docs/discover_coverage.md.  Such a tip link
  is laid :data:`~.starts.TIP_LINK` long in the shifted start and in the root's start,
  :func:`~.starts.relaid_collapsed`: on one point, a crossing test of the links on either side read round-off
  or a perturbation of the start - under the robustness check's 1e-10 the chain stopped two states short);
* only stable states are shifted (under a live load: states whose stiffness spectrum has positive real
  parts, :func:`_followed`), and a direction goes on only through such states (a saddle it reaches is kept
  and ends the direction): the bead runs end on stable states, and shifting the saddles too added chains
  of up to 8 saddles a block (the symmetric double strand's shifts, tent h/g = 1.6, N = 30), each a full
  solve and a verdict, and, while the source ran in every round, the next round's bead relaxations down
  their unstable modes (84 s and 122 000 bead steps for 11 saddles, against a whole search of 17 s before);
* each block is shifted one link at a time in both directions, from the last new state reached (its block
  the one nearest the shifted one), and a direction stops when a shift fails (no arc of that length, a
  crossing shape, Newton not converging, the back-end rejecting the root), when it repeats a known state,
  or after ``max_shift`` steps (:data:`eqopt.discovery.search.MAX_SHIFT`, by default no cap: a cap cuts the
  longer families where the pass entered them, a place round-off picks - measured, tent N = 100, uncapped
  chains run to 15 and 27 steps and add 8 and 20 states at h/g = 1.2 and 1.6; docs/discovery.md,
  studies/bench_shift_cap.py, studies/shift_chain_robustness.py).  (A retry of a failed shift by
  two links found no state in six searches, tent h/g = 1.2 and 1.6, N = 30 - 40: dropped.)
* a state without contact and with one kink is shifted too, its kink node a one-node block (:func:`_blocks`);
  its start is :func:`_kink_shifted_start` (the g - w single-kink states: one per kink node, the coverage
  study's two missed states at N = 40 among them; docs/discover_coverage.md).
"""

from __future__ import annotations

import numpy as np

from ..geometry import crossing_link_pairs
from ..result import Equilibrium
from ..scene import Scene
from ..solve import solve
from ..theory.limiting import polyline_nodes
from .result import Stable, contact_blocks
from .starts import (ROOT_SOLVE_ITER, collapsed, contact_pairs_of, probe_newton, relaid_collapsed,
                     root_start)

__all__ = ["contact_blocks", "shifted_start", "relaid_arc", "expand_by_shifts"]

#: an arc's shape is scaled from its chord by a factor found to this relative length (the re-spacing and
#: Newton absorb far more: the start's links are re-spaced to 1e-3 of a link anyway)
ARC_LENGTH_RTOL = 1e-10
#: scale iterations at most (safeguarded Newton; bisection alone needs ~35 to reach ARC_LENGTH_RTOL)
ARC_SCALE_ITER = 100
#: an arc whose bulge is below this fraction of its chord is given a sine bulge on the gravity side (a
#: straight arc cannot be lengthened by scaling it)
STRAIGHT_FRACTION = 1e-6
#: an arc that loses links and is then too short for its chord gets its block moved towards its end until the
#: chord is this fraction of the arc's new length (some slack for Newton; a straight arc is a taut line)
SHORT_ARC_CHORD = 0.9
#: an arc whose chord exceeds its length by this relative round-off is still taut (3 * 0.3 < 0.9 in floats)
TAUT_RTOL = 1e-12
#: points of the fine polyline an arc is scaled on, per link of the re-laid arc
FINE_PER_LINK = 8


def relaid_arc(arc: np.ndarray, links: int, link_length: float) -> np.ndarray | None:
    """``links`` + 1 nodes from ``arc[0]`` to ``arc[-1]`` along ``arc`` (a polyline) with its bulge off the
    chord scaled until its length is ``links`` link lengths, evenly spaced; None when the ends lie farther
    apart than that (no inextensible arc of that many links joins them)."""
    arc = np.asarray(arc, dtype=float)
    A, B = arc[0], arc[-1]
    chord = float(np.hypot(*(B - A)))
    target = links * link_length
    if links < 1 or chord > target * (1.0 + TAUT_RTOL):
        return None
    fine = polyline_nodes(arc, FINE_PER_LINK * max(links, len(arc) - 1))
    t = np.linspace(0.0, 1.0, len(fine))[:, None]
    line = A + t * (B - A)
    bulge = fine - line
    if float(np.max(np.hypot(*bulge.T))) <= STRAIGHT_FRACTION * max(chord, link_length):
        e = (B - A) / max(chord, 1e-300)
        n = np.array([e[1], -e[0]]) if e[0] >= 0 else np.array([-e[1], e[0]])   # the side below the chord
        bulge = np.sin(np.pi * t) * n * max(chord, link_length)

    D0, D1 = np.diff(line, axis=0), np.diff(bulge, axis=0)

    def length(alpha):
        """The arc's length at scale ``alpha`` and its slope dL/dalpha (a sum of norms of affine functions of
        alpha: convex and, from alpha = 0 on, non-decreasing)."""
        d = D0 + alpha * D1
        r = np.hypot(d[:, 0], d[:, 1])
        return float(np.sum(r)), float(np.sum((d[:, 0] * D1[:, 0] + d[:, 1] * D1[:, 1]) / np.maximum(r, 1e-300)))

    lo, hi = 0.0, 1.0
    L, slope = length(hi)
    while L < target:
        lo, hi = hi, 2.0 * hi
        if hi > 1e6:
            return None
        L, slope = length(hi)
    # Newton from the bracket's upper end: on a convex non-decreasing length it stays above the root and
    # converges monotonically (typically 3 - 6 steps where bisection took ~35); a step out of the bracket
    # (a flat slope) bisects instead
    alpha = hi
    for _ in range(ARC_SCALE_ITER):
        if abs(L - target) <= ARC_LENGTH_RTOL * target or hi - lo <= ARC_LENGTH_RTOL * hi:
            break
        lo, hi = (alpha, hi) if L < target else (lo, alpha)
        step = alpha - (L - target) / slope if slope > 0.0 else -1.0
        alpha = step if lo < step < hi else 0.5 * (lo + hi)
        L, slope = length(alpha)
    return polyline_nodes(line + alpha * bulge, links)


def shifted_start(scene: Scene, nodes: np.ndarray, tension: np.ndarray, pairs, block: tuple[int, int],
                  shift: int):
    """A start with the contact ``block`` [a, b] of a state (``nodes``, link ``tension``, its self-contact
    ``pairs``) shifted by ``shift`` links along the string: ``(nodes, tension, pairs)`` (the block's nodes
    in place and indexed a + shift ... b + shift, its pairs shifted with it, the free arcs to the neighbouring
    blocks or supports re-laid with ``shift`` links more before it and fewer after it; tensions carried along
    the same index map), or None when the shift leaves no arc of at least one link (but for one onto a support:
    the block translated so that its end node is the support's), no arc of the new length joins the ends, or the
    shape crosses itself."""
    # a fold's collapsed slack tip link laid again (TIP_LINK long): on one point, or ~1e-15 l apart as the
    # back-end's Newton leaves it, the crossing test below read its two links as crossing by round-off (measured:
    # tent h/g = 1.6, N = 30, the 7-pair curl re-solved from a 1e-10 perturbed start: its shift failed here)
    X = relaid_collapsed(scene, nodes, np.asarray(tension, dtype=float) <= 0.0)
    N = scene.segments
    P = np.asarray(pairs, dtype=int).reshape(-1, 2)
    a, b = block
    if a == b and not P.size:
        return _kink_shifted_start(X, tension, a, shift, scene.link_length)
    blocks = contact_blocks(P)
    before = max([q for _p, q in blocks if q < a], default=0)     # where the free arc before the block starts
    after = min([p for p, _q in blocks if p > b], default=N)      # ... and the arc after it ends
    a2, b2 = a + shift, b + shift
    # onto a support: the arc between them loses its last link and the block's end node becomes the support's
    # (a curl the support holds: measured, tent h/g = 1.6, N = 30, a left curl's -1 shift, pairs (0, 6) ...)
    onto = (a2 == before == 0 < a) or (b2 == after == N > b)
    if min(a - before, after - b, (1 if onto and a2 == 0 else a2 - before), (1 if onto and b2 == N else
                                                                               after - b2)) < 1:
        return None   # a block held by a support stays, and none is shifted past one
    l = scene.link_length
    move = _block_move(X, before, a, b, after, shift, l) if not onto else (X[0] - X[a] if a2 == 0 else X[N] - X[b])
    if move is None:
        # no rigid move keeps both arcs as taut as they were: the arc that loses links, if too short for its
        # chord, pulls the block towards its end until the chord is SHORT_ARC_CHORD of its new length
        move = np.zeros(2)
        for end, start, links in ((X[before], X[a], a2 - before), (X[after], X[b], after - b2)):
            gap = end - start
            chord = float(np.hypot(*gap))
            if chord > SHORT_ARC_CHORD * links * l:
                move = (chord - SHORT_ARC_CHORD * links * l) * gap / chord
    Xb = X[a:b + 1] + move
    left = Xb[:1] if a2 == before == 0 else relaid_arc(np.vstack([X[before:a], Xb[:1]]), a2 - before, l)
    right = Xb[-1:] if b2 == after == N else relaid_arc(np.vstack([Xb[-1:], X[b + 1:after + 1]]), after - b2, l)
    if left is None or right is None:
        return None
    Y = np.concatenate([X[:before], left, Xb[1:-1], right, X[after + 1:]])
    if Y.shape != X.shape or crossing_link_pairs(Y).size:
        return None
    inside = (P >= a) & (P <= b)
    moved = np.all(inside, axis=1)
    Pn = np.where(moved[:, None], P + shift, P)
    # link midpoints of the new shape -> the old string's continuous index (piecewise linear through the knots)
    knots_new, knots_old = [0, before, a2, b2, after, N], [0, before, a, b, after, N]
    mids = np.interp(np.arange(N) + 0.5, knots_new, knots_old)
    T = np.interp(mids, np.arange(N) + 0.5, np.asarray(tension, dtype=float))
    return Y, T, Pn


def _straight_v(X: np.ndarray, k: int, l: float) -> np.ndarray | None:
    """The nodes of two straight legs from support to support with the kink at node ``k`` (legs of k and
    N - k links), on the side of the chord where ``X[k]`` lies; None when no such triangle exists."""
    N = len(X) - 1
    A, B = X[0], X[N]
    r1, r2 = k * l, (N - k) * l
    d = float(np.hypot(*(B - A)))
    if k < 1 or k > N - 1 or d == 0.0 or d > r1 + r2 or d < abs(r1 - r2):
        return None
    e = (B - A) / d
    n = np.array([-e[1], e[0]])
    along = (r1 ** 2 - r2 ** 2 + d ** 2) / (2.0 * d)
    h = np.sqrt(max(r1 ** 2 - along ** 2, 0.0))
    side = 1.0 if float(np.dot(X[k] - A, n)) >= 0.0 else -1.0
    return polyline_nodes([A, A + along * e + side * h * n, B], N)   # legs of k l and (N - k) l: node k at the kink


def _kink_shifted_start(X: np.ndarray, tension, k: int, shift: int, l: float):
    """A kinked state (``X``, no contact) with its kink moved from node ``k`` to ``k + shift``: the state's
    nodes moved as the straight two-leg V moves when its kink does (``X + V(k + shift) - V(k)``: the legs keep
    the state's bends).  Measured (g - w, w/g = 1.5, N = 40): from each single-kink state k = 10 - 28 Newton
    lands on the one at k + 1 (start 0.011 - 0.028 x0 from it); the contact blocks' re-laid arcs
    (:func:`relaid_arc`) land from k = 25 on on a three-kink saddle (start 0.05 - 0.06 x0 off).  None when
    either V does not exist.  Tensions as the state's, pairs none."""
    v0, v1 = _straight_v(X, k, l), _straight_v(X, k + shift, l)
    if v0 is None or v1 is None:
        return None
    Y = X + v1 - v0
    if crossing_link_pairs(Y).size:
        return None
    return Y, np.asarray(tension, dtype=float).copy(), np.zeros((0, 2), dtype=int)


def _block_move(X, before, a, b, after, shift, l):
    """The rigid move of the block [a, b] that keeps each free arc's chord the same fraction of its length
    after the shift (an arc's tautness: a double strand hanging from two legs slides to where the legs, one
    link longer and one shorter, hold it), the smaller of the two such moves (two circles' intersection); None
    when the circles do not meet."""
    c1, c2 = X[before] - X[a], X[after] - X[b]      # the arcs' far ends, seen from the block's ends
    r1 = float(np.hypot(*c1)) / (a - before) * (a + shift - before)
    r2 = float(np.hypot(*c2)) / (after - b) * (after - b - shift)
    gap = c2 - c1
    d = float(np.hypot(*gap))
    if d == 0.0 or d > r1 + r2 or d < abs(r1 - r2):
        return None
    along = (r1 ** 2 - r2 ** 2 + d ** 2) / (2.0 * d)
    h = np.sqrt(max(r1 ** 2 - along ** 2, 0.0))
    e = gap / d
    p = c1 + along * e
    moves = [p + h * np.array([-e[1], e[0]]), p - h * np.array([-e[1], e[0]])]
    return min(moves, key=lambda m: float(np.hypot(*m)))


def _followed(res: Equilibrium) -> bool:
    """A state the pass shifts and follows: stable, or under a live load (p, w) with a stiffness spectrum of
    positive real parts (the claim there comes from the undamped linearisation, a flutter pair makes it
    unstable, while the damped beads settle on it: measured, g - w at w/g = 1.5, N = 30, 17 of 18 states claimed
    unstable, 16 of 21 bead runs ending on them)."""
    if Stable.of(res) is Stable.STABLE:
        return True
    st = res.stability
    return (st is not None and not res.scene.load.is_conservative and np.size(st.eigenvalues) > 0
            and float(np.min(np.real(st.eigenvalues))) > 0.0)


def _pairs_of(res: Equilibrium) -> np.ndarray:
    return np.array([(c.i, c.j) for c in res.contacts], dtype=int).reshape(-1, 2)


def _blocks(res: Equilibrium) -> list[tuple[int, int]]:
    """The blocks the pass shifts: the state's contact blocks; for a state without contact and with one kink,
    the kink node as a one-node block (k, k) (the lumped string's kinked states come in the same families, a
    kink at one node or the next: measured, g - w at w/g = 1.5, N = 40, kinks at nodes 12, 13, 17 - 23 and 29
    found by the rounds, the bead runs of the coverage study ending on two more, at nodes 24 and 26, that no
    source reached; docs/discover_coverage.md)."""
    P = _pairs_of(res)
    if P.size:
        return contact_blocks(P)
    kinks = np.asarray(res.discrete_kinks if res.discrete_kinks is not None else res.kinks, dtype=int)
    return [(int(kinks[0]), int(kinks[0]))] if kinks.size == 1 else []


def _nearest_block(res: Equilibrium, centre: float) -> tuple[int, int] | None:
    blocks = _blocks(res)
    return min(blocks, key=lambda ab: abs(0.5 * (ab[0] + ab[1]) - centre)) if blocks else None


def expand_by_shifts(search, fresh, max_shift: int | None) -> None:
    """The shift pass of a discovery: every contact block of every stable state in ``fresh`` ((result,
    source, how) rows of ``search.found``) shifted one link at a time both ways, each shape solved by Newton
    on its shifted pairs and offered to ``search`` (a :class:`~.search._Search`: ``offer``, ``known``,
    ``scene``, ``options``, ``without_mirror_images``, ``out_of_time``), a direction stopped as the module says
    (after ``max_shift`` steps at most; None: N, which no block can exceed - the chain runs to its end)."""
    scene = search.scene
    if max_shift is None:
        max_shift = scene.segments
    for res, _src, _how in fresh:
        P = _pairs_of(res)
        blocks = _blocks(res)
        if not blocks or not _followed(res):
            continue
        k0 = next((k for k, row in enumerate(search.found) if row[0] is res), None)
        firsts = []
        for block in blocks:
            for d in (1, -1):
                got = shifted_start(scene, res.nodes, res.tension, P, block, d)
                if got is not None:
                    firsts.append((f"block {block[0]}-{block[1]} of state {k0} shifted {d:+d}", got[0], block, d))
        kept = {name for name, _x in search.without_mirror_images([(f[0], f[1]) for f in firsts])}
        for name, _x, block, d in firsts:
            if name in kept and not search.out_of_time():
                _follow(search, res, block, d, max_shift, name)


def _follow(search, res: Equilibrium, block, d: int, max_shift: int, name: str) -> None:
    """Shift ``block`` of ``res`` by ``d`` links, again from each new state reached, until a shift fails or
    repeats a known state (or ``max_shift`` links, or the search's time budget is spent: an uncapped chain is
    O(N) solves)."""
    scene = search.scene
    for step in range(1, max_shift + 1):
        if step > 1 and search.out_of_time():
            return
        how = name if step == 1 else f"{name}, then {step - 1} more"
        got = shifted_start(scene, res.nodes, res.tension, _pairs_of(res), block, d)
        root = None if got is None else _shift_root(scene, *got)
        if root is None:
            search.offer(None, how)
            return
        k = search.known(root[0].nodes)
        if k is not None:      # a repeat: the known state's own shifts go on from there
            search.offer(search.found[k][0], how)
            return
        new = _solve_root(search, root[0], how)
        if not search.offer(new, how) or not _followed(new):   # a saddle is kept, not followed
            return
        centre = 0.5 * (block[0] + block[1]) + d
        res, block = new, _nearest_block(new, centre)
        if block is None:
            return


def _shift_root(scene: Scene, nodes, tension, pairs):
    """Newton from a shifted start (:func:`~.starts.probe_newton`, pairs released by their sign) with the links
    slack in the state kept slack (a fold's tip link, of zero length: taut, its row has a zero gradient and
    Newton's matrix is singular; the shifted start carries its tension 0): on the shifted pairs, and where that
    fails or its root crosses itself, on them and the pairs the shifted shape holds within reach (a fold moved
    next to a support closes on a tip pair the state did not hold: without it the root passes a node through the
    fold).  Not the second set first: its extra pairs stop Newton on some plain shifts (measured, tent h/g = 1.2,
    N = 100: a double strand's 6th shift, which the shifted pairs alone reach).  None when neither gets there."""
    taut = np.asarray(tension) > 0.0
    shifted = np.asarray(pairs, dtype=int).reshape(-1, 2)
    root = probe_newton(scene, nodes, tension, pairs=shifted, taut=taut)
    if root is not None and not _crosses(scene, root[0]):
        return root
    both = np.unique(np.sort(np.vstack([shifted, contact_pairs_of(scene, nodes)]), axis=1), axis=0)
    if len(both) == len(np.unique(np.sort(shifted, axis=1), axis=0)):
        return root
    return probe_newton(scene, nodes, tension, pairs=both, taut=taut) or root


def _crosses(scene: Scene, root) -> bool:
    return bool(crossing_link_pairs(collapsed(scene, root)).size)


def _solve_root(search, root, how: str) -> Equilibrium | None:
    """The equations back-end (the independent check, stability) from a shifted start's Newton root, on the
    root's own active set (:func:`~.starts.root_start`); None for a root that crosses itself."""
    if _crosses(search.scene, root):
        return None
    return solve_root_start(search.scene, search.options, root, how)


def solve_root_start(scene: Scene, options, root, name: str) -> Equilibrium:
    """The equations back-end (``options`` otherwise) from a Newton root on its own active set
    (:func:`~.starts.root_start`), capped at :data:`~.starts.ROOT_SOLVE_ITER` iterations: the certifying solve of
    the shift pass and the support hairpins."""
    return solve(scene, options=options.replace(method="equations", max_iter=ROOT_SOLVE_ITER),
                 warm_start=root_start(scene, root, name))
