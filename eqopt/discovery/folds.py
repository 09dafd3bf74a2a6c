"""Contact blocks and support-hairpin depth steps: the pure geometry of contact patterns behind
:func:`~.result.shift_families` and the string's claim of a hairpin's *depth family* (issue 20).

A support hairpin (:mod:`.hairpins`) of depth k hangs k links from a support, folds at node k and climbs beside
itself past the support: its contact block is [0, 2k] (pairs :func:`~.hairpins.hairpin_pairs`), its tip pair
(k - 1, k + 1).  The depth family is one hairpin at successive depths: the fold node a link along, each strand a
link longer, two pairs more.  Past the deepest depth the support holds, the support releases the fold (node 0
leaves the second strand; the block starts at node 1, the tip one link deeper still).

Measured (studies/hairpin_depths.py, studies/output/hairpin_depths.json: Newton from the built hairpin of each
depth, then the equations back-end; the tent L/x0 = 1.5, g - h), energy by fold depth, every one stable:

* N = 40, h/g 1.45: 3 -0.084287, 4 -0.085467, 5 -0.087337 (node 0 holds one pair), 6 -0.089130 (released);
  2 and 7 fail;
* N = 60, h/g 1.45: 4 -0.086125, 5 -0.086650, 6 -0.087744, 7 -0.088994 (released); 2, 3 and 8 - 10 fail;
* N = 100, h/g 1.45: 5 -0.087855 (node 1 holds one pair), 6 -0.087678, 7 -0.087835, 8 -0.088258, 9 -0.088876,
  10 -0.089605, 11 -0.090355 (released); 2 - 4 and 12 - 17 fail;
* N = 50, h/g 1.6: 5 -0.117730 (node 0 holds one pair), 6 -0.114776 (released); 3, 4, 7, 8 fail (built depth
  2 returns the arch).

No interior minimum at any of them: at h/g 1.45 the energy falls with depth to the released fold, the deepest
held (one link deeper Newton fails), and at N = 100 it rises from depth 6 to 5, the shallowest held (a maximum
at 6, not a minimum); at h/g 1.6 it rises with depth from the one hairpin held, the shallowest.  Each least
energy lies at an end of its family, where the energy's slope points off the family: a continuous string slides
past it (the bead model slid off the N = 40 depth-4 hairpin in 12 of 12 perturbed runs).  So the string's claim
(:func:`depth_candidates`) keeps of the hairpin members only a strict interior minimum, which none of these has.
Where the released fold's shifts join the family to a double strand walking away from the support (discover at
N = 60, h/g 1.45: 21 members, the hairpins the family's highest energies, a mid-span double strand its lowest,
-0.099258), that least member keeps the shift family's claim.
"""

from __future__ import annotations

import numpy as np

__all__ = ["contact_blocks", "fold_node", "hairpin_blocks", "depth_step", "depth_candidates"]


def contact_blocks(pairs) -> list[tuple[int, int]]:
    """The node ranges [a, b] (a < b) spanned by the self-contact ``pairs`` ((k, 2) node indices), pairs
    whose ranges overlap merged into one block: a double strand or a curled end each, sorted along the string."""
    spans = sorted((min(int(i), int(j)), max(int(i), int(j))) for i, j in np.asarray(pairs, dtype=int).reshape(-1, 2))
    out: list[list[int]] = []
    for a, b in spans:
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def fold_node(pairs, block) -> int | None:
    """The fold node of the contact ``block`` (a, b) of ``pairs``: the middle node of its tightest pair when
    that is a tip pair (i, i + 2); None when it spans more (a loop curl, not two strands folded on each other)."""
    P = [(min(int(i), int(j)), max(int(i), int(j))) for i, j in pairs]
    P = [p for p in P if block[0] <= p[0] and p[1] <= block[1]]
    i, j = min(P, key=lambda p: (p[1] - p[0], p[0]))
    return i + 1 if j - i == 2 else None


def hairpin_blocks(pairs, N: int) -> list[tuple[str, int] | None]:
    """For each block of ``pairs`` (:func:`contact_blocks`) that hangs folded from a support - its first node
    0 or 1 (left) or its last N or N - 1 (right), a fold node (:func:`fold_node`) - (support, depth in links
    from it); None for the others."""
    out = []
    for blk in contact_blocks(pairs):
        f = fold_node(pairs, blk)
        end = None if f is None else "left" if blk[0] <= 1 else "right" if blk[1] >= N - 1 else None
        out.append(None if end is None else (end, f if end == "left" else N - f))
    return out


def depth_step(pairs_a, pairs_b, N: int) -> int:
    """+1 / -1 when the contact ``pairs_b`` are ``pairs_a`` with one support hairpin a link deeper / shallower
    (the same blocks but one, which hangs from the same support in both with its fold node a link along, the
    pair count within 3: two more per link, a pair at the tip or the support released or not), else 0."""
    if not len(pairs_a) or not len(pairs_b) or abs(len(pairs_a) - len(pairs_b)) > 3:
        return 0
    ba, bb = contact_blocks(pairs_a), contact_blocks(pairs_b)
    if len(ba) != len(bb) or sum(x != y for x, y in zip(ba, bb)) != 1:
        return 0
    k = next(n for n, (x, y) in enumerate(zip(ba, bb)) if x != y)
    ha, hb = hairpin_blocks(pairs_a, N)[k], hairpin_blocks(pairs_b, N)[k]
    if ha is None or hb is None or ha[0] != hb[0] or abs(ha[1] - hb[1]) != 1:
        return 0
    return hb[1] - ha[1]


def depth_candidates(members, N: int, linked) -> frozenset[int]:
    """The indices of the ``members`` (states with ``index``, ``contacts``, ``energy``, least energy first: one
    family with a depth step) that are candidate states of the string; ``linked(a, b)`` says whether two are
    neighbours (a shift or a depth step between stable states).

    * The family's least energy when it has no depth neighbour (:func:`depth_step`): a double strand the
      hairpin's release and shifts lead to, the shift family's rule (:func:`~.result.shift_families`);
    * a strict local minimum of the energy over its neighbours with a depth neighbour on both sides (an
      interior minimum along depth).

    A hairpin member of least energy at an end of the depth chain is none: past it the support holds no hairpin
    and the continuous string, its energy falling toward that end, slides past it off the family (module
    docstring).  Empty under a live load (no energy: every member slides, as in a shift family)."""
    if not members or any(m.energy is None for m in members):
        return frozenset()
    out = set()
    for n, m in enumerate(members):
        nb = [o for o in members if o is not m and linked(m, o)]
        sides = {depth_step(m.contacts, o.contacts, N) for o in nb} - {0}
        if (n == 0 and not sides) or (sides == {-1, 1} and all(o.energy > m.energy for o in nb)):
            out.add(m.index)
    return frozenset(out)


def mirrored_pattern(state, segments: int):
    """A view of ``state`` (a found state: ``contacts``, ``obstacle_nodes``, ``stable``, ``regime``, ``energy``,
    ``index``) with its contact pattern mirrored, node i -> N - i: on a mirror-symmetric scene discover reports
    either image of an asymmetric state (round-off picks), so two neighbours of one shift family may come as
    each other's images (tent h/g 1.2, N = 30: a double strand one link from another only mirrored)."""
    from types import SimpleNamespace
    N = int(segments)
    pairs = tuple(sorted((N - int(j), N - int(i)) for i, j in state.contacts))
    return SimpleNamespace(contacts=pairs, obstacle_nodes=tuple(sorted(N - int(k) for k in state.obstacle_nodes)),
                           stable=state.stable, regime=state.regime, energy=state.energy, index=state.index)
