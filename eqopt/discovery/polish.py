"""The static state nearest a bead rest, and what a bead run's end says about a discovery's coverage.

The paper's bead model and the static lumped string share their equilibria only approximately: the beads
stretch (tension / EA, ~5e-4 x0 at the default EA = 1000) and their contact is soft and round (repulsion
inside r < l), so a bead of one strand can sit in the groove between two beads of the other, staggered by up
to half a link from the static model's node-to-node contact (docs/discover_coverage.md: 0.024 x0 = 0.48 l at
N = 30).  A bead rest is therefore compared with a discovery's states after polishing it to the static state
nearest it (:func:`polish`): plain Newton on the active set the rest holds (every link taut, the contact pairs
within reach, pairs with a negative force released: :func:`~.starts.probe_newton`) and the root solved again
by the equations back-end (the independent check and the reduced-Hessian stability); where Newton does not
get there, the equations back-end from the rest, then the complementarity NLP (``auto``) warm from the rest.

:func:`classify_rest` turns a run's end into a :class:`Coverage` verdict.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import numpy as np

from ..options import SolveOptions
from ..result import Equilibrium
from ..scene import Scene
from ..solve import solve
from .distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
from .result import Stable, stability_claim
from .starts import BEAD_EA, probe_newton, warm_start

__all__ = ["polish", "Polished", "PolishRoute", "Coverage", "classify_rest", "coverage_of", "static_imbalance",
           "RestBalance", "COVERAGE_TOL", "POLISH_REACH"]

#: the acceptance distance of issue 20 (units x0): a polished rest within it of a discovered state is on it.
#: Two solves of one root agree below 1e-8 x0 and distinct contact states differ by ~l/2 (0.0167 - 0.025 x0
#: at N = 30 - 40), so a polished rest is either ~0 or >= ~l/2 from a state: the threshold only needs to lie
#: between (at N = 30 - 40 the duplicate distance 0.1 l is the sharper test, reported as ``known``)
COVERAGE_TOL = 2e-2

#: a polished state farther than this many link lengths from the bead rest is not the static state nearest it
#: (Newton wandered: measured once, 11 l, at the tent N = 30, h/g = 1.6); the soft contact's stagger and the
#: stretch bias put the nearest one at most 0.82 l away in the coverage study (docs/discover_coverage.md)
POLISH_REACH = 1.5

#: stopping tolerance and iteration cap of the balance fit (:func:`static_imbalance`): a static equilibrium's
#: shape must come out balanced to round-off (measured 1e-15 for discover's states), a bead rest to the
#: force its springs' compression carries (1e-1 for the tent's contact rests at N = 30)
LSQ_TOL, LSQ_ITER = 1e-14, 10_000

#: solver options of a polish: stability on (the polished state's claim), descent / restart / verify off
#: (the polish must stay at the root nearest the rest, not go looking for a lower one)
POLISH_OPTIONS = SolveOptions(stability=True, descend=False, verify=False, restart=False)


class PolishRoute(enum.Enum):
    """Which back-end reached the static state."""

    NEWTON = "newton"            # plain Newton on the rest's active set (then re-solved by the equations back-end)
    EQUATIONS = "equations"      # the equations back-end warm from the rest
    NLP = "nlp"                  # the default cascade (complementarity NLP) warm from the rest
    NONE = "none"                # no back-end reached an equilibrium from the rest


class Coverage(enum.Enum):
    """A bead run's end against a discovery's states."""

    ON_DISCOVERED = "on_discovered"    # polished onto a discovered state (within COVERAGE_TOL)
    MISSED = "missed"                  # polished onto a static state discover did not return (a gap)
    NO_STATIC = "no_static"            # settled, but no static state within reach: a bead-model-only rest
    NOT_SETTLED = "not_settled"        # the beads did not come to rest (flutter, drift, no equilibrium)


@dataclass(frozen=True, eq=False)
class Polished:
    """The polish of one bead rest.

    ``equilibrium``: the static state reached (None when ``route`` is NONE); ``rest_to_static``: its distance
    from the rest (x0); ``known``: the index of the ``known`` state it is (within the duplicate distance
    0.1 l, mirror included), else None; ``known_distance``: its distance to the nearest known state (x0).
    ``stable``: the polished state's claim, as discover's (:func:`~eqopt.discovery.result.stability_claim`).
    ``message``: what the last back-end said (why it failed, when it did); ``residual_force``: the relative
    force imbalance of the last back-end's answer (the polished state's; of the failed attempt when none
    reached an equilibrium: how far the static model is from balancing near the rest)."""

    equilibrium: Equilibrium | None
    route: PolishRoute
    rest_to_static: float
    known: int | None
    known_distance: float
    stable: Stable
    message: str = ""
    residual_force: float = float("nan")


def _nearest(scene: Scene, nodes, known) -> tuple[int | None, float]:
    mirror = scene_is_mirror_symmetric(scene)
    best, dist = None, np.inf
    for k, kn in enumerate(known):
        d = state_distance(scene, np.asarray(getattr(kn, "nodes", kn), dtype=float), nodes, mirror=mirror)
        if d < dist:
            best, dist = k, d
    return best, float(dist)


def polish(scene: Scene, nodes, known=()) -> Polished:
    """The static state nearest the bead rest ``nodes`` ((N+1, 2), physical units; tensions taken from the
    default beads' strain, EA = :data:`~.starts.BEAD_EA`), compared with ``known`` (results or node arrays)."""
    rest = np.asarray(nodes, dtype=float)
    w = warm_start(scene, rest, "bead rest", stiffness=BEAD_EA)
    res, route, msg, last = None, PolishRoute.NONE, "", None
    got = probe_newton(scene, w.nodes, w.tension)
    if got is not None:
        root = warm_start(scene, got[0].nodes, "Newton from the bead rest")
        root = replace(root, tension=got[0].tension)
        r = solve(scene, options=POLISH_OPTIONS.replace(method="equations"), warm_start=root)
        last = r
        res, route, msg = (r, PolishRoute.NEWTON, r.message) if r.success else (None, route, r.message)
    if res is None:
        r = solve(scene, options=POLISH_OPTIONS.replace(method="equations"), warm_start=w)
        last = r
        res, route, msg = (r, PolishRoute.EQUATIONS, r.message) if r.success else (None, route, r.message)
    if res is None:
        r = solve(scene, options=POLISH_OPTIONS, warm_start=w)
        last = r
        res, route, msg = (r, PolishRoute.NLP, r.message) if r.success else (None, route, r.message)
    if res is None:
        force = float("nan") if last is None or last.residuals is None else float(last.residuals.force)
        return Polished(None, PolishRoute.NONE, float("nan"), None, float("nan"), Stable.UNKNOWN, msg, force)
    k, d = _nearest(scene, res.nodes, known)
    return Polished(res, route, state_distance(scene, res.nodes, rest), k if d <= duplicate_distance(scene) else None,
                    d, stability_claim(res).stable, msg, float(res.residuals.force))


@dataclass(frozen=True)
class RestBalance:
    """How the static model balances a shape as it stands (:func:`static_imbalance`).

    ``string``: the smallest largest nodal force imbalance with link tensions >= 0 and contact forces >= 0 on
    the pairs within reach, relative to the largest nodal load (as ``Residuals.force``: 0 for a static
    equilibrium); ``springs``: the same with link forces of either sign (a bead spring can push);
    ``min_tension``: the most compressive link force of that fit, relative to the largest tension (< 0: the
    shape is held up by links in compression, which a string cannot carry)."""

    string: float
    springs: float
    min_tension: float


def static_imbalance(scene: Scene, nodes) -> RestBalance:
    """The static balance of the shape ``nodes`` (a bead rest) as it stands, by bounded linear least squares
    (scipy's ``lsq_linear``) on the interior nodes' force balance: link forces along the links, contact forces
    along the pairs :func:`~.starts.contact_pairs_of` holds (pushing apart), the scene's loads at the shape.
    Obstacle contacts are not included."""
    from scipy.optimize import lsq_linear
    from ..discrete import LoadModel
    from .starts import contact_pairs_of
    X = np.asarray(nodes, dtype=float)
    N = scene.segments
    F = LoadModel.from_load(scene.load, scene.length, N).forces(X)[1:-1].reshape(-1)
    d = np.diff(X, axis=0)
    e = d / np.hypot(*d.T)[:, None]
    pairs = contact_pairs_of(scene, X)
    A = np.zeros((N - 1, 2, N + len(pairs)))
    for j in range(N):   # link j pulls node j towards j+1 and node j+1 back
        if j >= 1:
            A[j - 1, :, j] += e[j]
        if j + 1 <= N - 1:
            A[j, :, j] -= e[j]
    for k, (a, b) in enumerate(pairs):   # a contact pushes its two nodes apart
        n = (X[a] - X[b]) / np.hypot(*(X[a] - X[b]))
        for node, sign in ((a, 1.0), (b, -1.0)):
            if 1 <= node <= N - 1:
                A[node - 1, :, N + k] += sign * n
    A = A.reshape(2 * (N - 1), -1)
    load = float(np.max(np.hypot(*F.reshape(-1, 2).T)))
    out = []
    for lower in (0.0, -np.inf):
        lb = np.r_[np.full(N, lower), np.zeros(len(pairs))]
        fit = lsq_linear(A, -F, bounds=(lb, np.inf), method="bvls", tol=LSQ_TOL, max_iter=LSQ_ITER)
        r = (A @ fit.x + F).reshape(-1, 2)
        out.append((float(np.max(np.hypot(*r.T))) / load, fit.x[:N]))
    T = out[1][1]
    return RestBalance(out[0][0], out[1][0], float(np.min(T) / max(float(np.max(T)), 1e-300)))


def classify_rest(settled: bool, polished: Polished | None, tol: float = COVERAGE_TOL) -> Coverage:
    """The verdict on one bead run: not settled / no static state near (none reached, or Newton went farther
    than :data:`POLISH_REACH` link lengths from the rest: that is not the state nearest it) / a state missed /
    on a discovered one (the polished state within ``tol`` of a known state)."""
    if polished is None or polished.equilibrium is None:
        return coverage_of(settled, None, None, 1.0, tol)
    sc = polished.equilibrium.scene
    return coverage_of(settled, polished.rest_to_static, polished.known_distance, sc.link_length / sc.x0, tol)


def coverage_of(settled: bool, rest_to_static: float | None, known_distance: float | None, link: float,
                tol: float = COVERAGE_TOL) -> Coverage:
    """:func:`classify_rest` from its numbers (distances and the link length in x0; None: no static state
    reached), e.g. for stored results."""
    if not settled:
        return Coverage.NOT_SETTLED
    if rest_to_static is None or not rest_to_static <= POLISH_REACH * link:
        return Coverage.NO_STATIC
    return Coverage.ON_DISCOVERED if known_distance < tol else Coverage.MISSED
