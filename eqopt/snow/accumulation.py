"""The accumulation protocol: weight and pressure fixed, snow raised until the roof collapses.

Parameter: the snow ratio s/g (``"s"``, snow acting with gravity: at value v the load is the scene's weight
and pressure plus ``Snow(v g)`` with the scene's snow shape: shedding, drift, shadow).

* :func:`accumulate`: arclength continuation (:func:`eqopt.continuation.arclength.trace`) from s = 0 with
  stability at every point, in chunks of the parameter (the trace of a chunk ends at its stop or at its first
  fold); the first point that is not stable ends the protocol.  The collapse load s_c is the special point
  the trace located between the last stable and the first unstable point: a **fold** (the branch turns back:
  a saddle-node, the roof jumps), or a **branch point** (the symmetric roof meets an asymmetric mode).  At a
  branch point the asymmetric branch is traced a few steps (``branch_from``): if it lies at s < s_c the
  bifurcation is **subcritical** (no nearby stable state beyond s_c: a jump, a collapse), if at s > s_c it is
  **supercritical** (the roof leans over gradually, no collapse there).  A trace that ends while stable (the
  corrector fails, no equilibrium continues the branch) is an **end of branch**.
* :func:`collapse_load`: s_c by a converged bisection on "the state continued from the last stable state is
  stable and stayed close" (no trace; one warm-started Newton solve and a stability assessment per probe).
  A fold shows as a failed or jumping continuation, a branch point as a loss of stability.  The collapse
  boundary and the convergence in N use it; tests compare it with :func:`accumulate`'s located point.
* A roof that stays stable while its crown sinks through the chord fails **gradually** (``INVERTED``, at the
  snow where the rise above the chord reaches 0): no jump, but no roof either.  Both functions stop there.
* :func:`post_collapse`: what the roof goes to, by the bead dynamics (:func:`eqopt.dynamics.simulate`) from
  the last stable state nudged along the critical mode, just below and just above s_c.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..continuation.arclength import trace
from ..continuation.branches import BRANCH_POINT, FOLD, TraceResult
from ..continuation.sweeps import scene_at
from ..loads import Load
from ..loads.snow import Drift, Shedding, SnowTerm
from ..scene import Scene
from ..solve import solve

__all__ = ["CollapseKind", "Collapse", "Accumulation", "accumulate", "collapse_load", "naive_collapse_load",
           "base_scene", "post_collapse", "rise", "BISECTION_TOL", "JUMP"]

#: bisection of s_c stops when the bracket is this narrow in s/g (far below the O(1/N^2) discretisation
#: differences, 1e-3 between N = 50 and 100, that the convergence study measures)
BISECTION_TOL = 1e-5
#: a continued state that moved more than this (x0) from the last stable one within one probe left the
#: branch (jumped to another state past a fold); steps near s_c are < 0.02 s/g, where the roof moves ~1e-2 x0
JUMP = 0.1


class CollapseKind(str, Enum):
    FOLD = "fold"
    BRANCH_POINT = "branch point"
    END = "end of branch"       # the continuation ended while stable: no equilibrium continues the branch
    FLUTTER = "flutter"         # stability lost by a complex pair (the load is not conservative): no fold, no BP
    INVERTED = "inverted"       # stable all along, but the crown sank to the chord: a gradual (not sudden) failure
    NONE = "none"               # stable up to s_max


@dataclass(frozen=True, eq=False)
class Collapse:
    """The end of the stable states along the accumulation path.

    ``s_c`` (s/g) is where the last stable roof loses stability or ceases to exist, ``kind`` what happens
    there.  ``first`` and ``first_kind``: where the symmetric roof first lost stability; they differ from
    ``s_c`` only after a *supercritical* branch point, where the roof leans over onto the stable asymmetric
    branch and collapses later, at that branch's own fold (``s_c``).
    """

    s_c: float                       # s/g there
    kind: CollapseKind
    accuracy: float                  # bracket width in s/g
    nodes: np.ndarray | None = field(default=None, repr=False)
    mode: np.ndarray | None = field(default=None, repr=False)
    criticality: str | None = None   # branch points: "subcritical" / "supercritical"; folds: "saddle-node"
    detail: str = ""
    first: float | None = None       # the first loss of stability (None: = s_c)
    first_kind: CollapseKind | None = None

    @property
    def onset(self) -> float:
        """The first loss of stability of the roof on the path (the branch point of a supercritical one)."""
        return self.s_c if self.first is None else self.first

    @property
    def onset_kind(self) -> CollapseKind:
        return self.kind if self.first_kind is None else self.first_kind


@dataclass(frozen=True, eq=False)
class Accumulation:
    """One accumulation path: the traced points up to just past the collapse, and the collapse."""

    scene: Scene                     # the roof with its snow at 0 (the shape kept)
    points: tuple                    # TracePoints in arclength order, the last one past s_c
    special: tuple                   # SpecialPoints located on the way
    collapse: Collapse
    elapsed: float
    traces: tuple = field(default=(), repr=False)

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(p.row, name) for p in self.points])

    @property
    def stable_points(self) -> tuple:
        return tuple(p for p in self.points if p.row.stability == "stable" and p.value <= self.collapse.s_c)

    @property
    def onset_points(self) -> tuple:
        """The stable points of the roof before its first loss of stability (the symmetric roof's, where a
        supercritical branch point comes first): the warnings are read on these."""
        return tuple(p for p in self.stable_points if p.value <= self.collapse.onset)


def base_scene(scene: Scene, *, shedding: Shedding | bool | None = None, drift=None,
               shadow: bool | None = None) -> Scene:
    """``scene`` with its snow at 0, keeping the snow's shape (or the one given: ``shedding=True`` is EN's)."""
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt Scene, got {type(scene).__name__}")
    if scene.load.intensity("g") <= 0.0:
        raise ValueError(f"scene.load.g must be positive (the snow ratio s/g needs weight), got "
                         f"{scene.load.intensity('g')!r}")
    old = [t for t in scene.load.terms if t.kind == "s"]
    shape = old[0] if old else SnowTerm(0.0)
    sh = shape.shedding if shedding is None else (Shedding() if shedding is True else (shedding or None))
    dr = shape.drift if drift is None else Drift.make(drift)
    sd = shape.shadow if shadow is None else shadow
    rest = tuple(t for t in scene.load.terms if t.kind != "s")
    return scene.replace(load=Load(terms=rest + (SnowTerm(0.0, sh, dr, sd),)))


def _snow(scene: Scene) -> SnowTerm:
    terms = [t for t in scene.load.terms if t.kind == "s"]
    return terms[0] if terms else SnowTerm(0.0)


def naive_collapse_load(scene: Scene) -> float:
    """s/g from the vertical balance of resultants, s x0 mean(phi) + g L = h x0 (pressure h acting up; the
    shedding is left out, as an engineer's hand check would)."""
    g, h = scene.load.intensity("g"), -scene.load.intensity("h")
    term = _snow(scene)
    mean = 1.0 if term.drift is None else float(np.trapezoid(term.drift(np.linspace(0, 1, 2001)),
                                                              np.linspace(0, 1, 2001)))
    return (h * scene.x0 - g * scene.length) / (g * scene.x0 * mean)


def rise(nodes: np.ndarray, scene: Scene) -> float:
    """Height of the highest interior node above the chord (x0 units of the scene; <= 0: the roof hangs)."""
    r = np.asarray(nodes, dtype=float)
    chord = r[0, 1] + (r[1:-1, 0] - r[0, 0]) * scene.y0 / scene.x0
    return float(np.max(r[1:-1, 1] - chord))


def _stable(p) -> bool:
    return p.row.stability == "stable"


def _standing(p, scene) -> bool:
    return rise(p.nodes, scene) > 0.0


def _check_start(start, base) -> None:
    if start.stability is None or start.stability.verdict != "stable":
        verdict = None if start.stability is None else start.stability.verdict
        raise ValueError(f"the roof without snow is not a stable equilibrium ({start.status.value}, stability "
                         f"{verdict}): nothing to accumulate on")
    if rise(start.nodes, base) <= 0.0 or start.regime.value == "self_contact":
        raise ValueError(f"the stable state without snow is not a standing roof (rise {rise(start.nodes, base):.3g} "
                         f"x0, regime {start.regime.value}): the pressure does not hold this string up")


def _other_branch(base, sp, ds, max_points):
    """Trace the other branch from branch point ``sp`` (fine steps) until its first state that is not stable:
    (criticality, points, special, the trace)."""
    width = max(0.5, 4 * abs(sp.value))
    tr = trace(base, "s", max(sp.value - width, 0.0), sp.value + width, ds=ds / 20, ds_max=ds, branch_from=sp,
               sense=1.0, max_points=max_points, max_folds=1)
    pts = list(tr.points)
    off = [p.value - sp.value for p in pts[1:] if abs(p.value - sp.value) > 1e-9 * max(1.0, abs(sp.value))]
    if not off:
        return "unknown", pts, list(tr.special), tr
    return ("subcritical" if off[0] < 0 else "supercritical"), pts, list(tr.special), tr


def accumulate(scene: Scene, *, s_max: float | None = None, ds: float = 0.02, chunk: float | None = None,
               max_points: int = 200, criticality: bool = True, progress=None) -> Accumulation:
    """Raise the snow on ``scene`` (its weight, pressure and snow shape) from 0 until the first loss of stability.

    ``s_max`` (s/g) defaults to twice the naive estimate (at least 1); ``chunk`` (s/g) to a quarter of it;
    ``ds`` is the trace's first arclength step.  ``progress``: a callable ``progress(s)`` after each chunk.
    """
    t0 = time.perf_counter()
    base = base_scene(scene)
    if s_max is None:
        s_max = max(2.0 * naive_collapse_load(base), 1.0)
    s_max = float(s_max)
    if not s_max > 0.0:
        raise ValueError(f"s_max must be positive, got {s_max!r}")
    chunk = s_max / 4 if chunk is None else float(chunk)
    if not chunk > 0.0:
        raise ValueError(f"chunk must be positive, got {chunk!r}")
    start = solve(base, stability=True, verify=False)
    _check_start(start, base)
    points, special, traces = [], [], []
    lo, initial = 0.0, start
    collapse = None
    while collapse is None:
        hi = min(lo + chunk, s_max)
        tr: TraceResult = trace(base, "s", lo, hi, ds=ds, max_folds=1, initial=initial, max_points=max_points)
        traces.append(tr)
        new = list(tr.points if not points else tr.points[1:])
        points += new
        special += list(tr.special)
        first = next((i for i, p in enumerate(points) if not _stable(p) or not _standing(p, base)), None)
        if first is not None and _stable(points[first]):
            a, b = points[first - 1], points[first]
            ra, rb = rise(a.nodes, base), rise(b.nodes, base)
            s_inv = a.value + (b.value - a.value) * ra / (ra - rb)
            collapse = Collapse(s_inv, CollapseKind.INVERTED, abs(b.value - a.value), b.nodes,
                                detail=(f"stable all along: the crown sinks through the chord between s/g "
                                        f"{a.value:.6g} and {b.value:.6g} (a gradual inversion, no jump)"))
            points = points[:first + 1]
        elif first is not None:
            collapse, leaning = _located(base, points, special, first, ds, criticality, max_points)
            # the path: the symmetric roof up to its first unstable point, then the leaning branch (if any)
            points = points[:first] + leaning if leaning else points[:first + 1]
        elif tr.status == "stop" and hi < s_max:
            lo, initial = hi, points[-1].equilibrium
        elif tr.status == "stop":
            collapse = Collapse(s_max, CollapseKind.NONE, 0.0, detail=f"stable up to s/g = {s_max:g}")
        else:
            last = points[-1]
            collapse = Collapse(last.value, CollapseKind.END, ds, last.nodes,
                                detail=f"the branch ends while stable: {tr.status} ({tr.message})")
        if progress is not None:
            progress(points[-1].value)
    return Accumulation(base, tuple(points), tuple(special), collapse, time.perf_counter() - t0, tuple(traces))


def _located(base, points, special, first, ds, criticality, max_points=200):
    a, b = points[first - 1], points[first]
    cands = [sp for sp in special if sp.kind in (FOLD, BRANCH_POINT)
             and a.row.arclength - 1e-12 <= sp.arclength <= b.row.arclength + 1e-12]
    if not cands and b.row.stability == "unstable" and b.row.smallest_eigenvalue > 0:
        return Collapse(0.5 * (a.value + b.value), CollapseKind.FLUTTER, abs(b.value - a.value), b.nodes,
                        detail=(f"stability lost between s/g {a.value:.6g} and {b.value:.6g} by a complex pair of "
                                f"eigenvalues (every real part positive: flutter-type, the load is not "
                                f"conservative); the bisection (collapse_load) locates it")), []
    if not cands:
        return Collapse(0.5 * (a.value + b.value), CollapseKind.END, abs(b.value - a.value), b.nodes,
                        detail=(f"stability lost between s/g {a.value:.6g} and {b.value:.6g} without a located "
                                f"fold or branch point ({b.row.stability}, regime {b.row.regime})")), []
    sp = cands[0]
    if sp.kind == FOLD:
        return Collapse(sp.value, CollapseKind.FOLD, sp.accuracy, sp.nodes, sp.mode, "saddle-node",
                        "the branch turns back: no nearby equilibrium beyond s_c"), []
    if not criticality:
        return Collapse(sp.value, CollapseKind.BRANCH_POINT, sp.accuracy, sp.nodes, sp.mode, None,
                        "criticality not assessed"), []
    crit, pts, spec, tr = _other_branch(base, sp, ds, max_points)
    bp = Collapse(sp.value, CollapseKind.BRANCH_POINT, sp.accuracy, sp.nodes, sp.mode, crit,
                  f"the other branch leaves s/g {sp.value:.6g} towards {'lower' if crit == 'subcritical' else 'higher'}"
                  f" snow")
    if crit != "supercritical":
        return bp, []
    # the roof leans over onto the asymmetric branch: its first state that is not stable ends the path
    bad = next((i for i, p in enumerate(pts) if i > 0 and not _stable(p)), None)
    if bad is None:
        return Collapse(pts[-1].value, CollapseKind.END, ds, pts[-1].nodes, None, crit,
                        f"the leaning branch stays stable to s/g {pts[-1].value:.6g} ({tr.status}: {tr.message})",
                        sp.value, CollapseKind.BRANCH_POINT), pts[1:]
    inner, _ = _located(base, pts, spec, bad, ds, False)
    kind = inner.kind
    return Collapse(inner.s_c, kind, inner.accuracy, inner.nodes, inner.mode, crit,
                    (f"supercritical branch point at s/g {sp.value:.6g}: the roof leans over, then its leaning "
                     f"branch ends ({kind.value}) at s/g {inner.s_c:.6g}"), sp.value, CollapseKind.BRANCH_POINT), \
        pts[1:bad + 1]


def _probe(scene, value, warm):
    """The state continued to s/g = value from ``warm`` (one warm-started Newton run), or None."""
    res = solve(scene_at(scene, "s", value), warm_start=warm, stability=True, verify=False, restart=False,
                estimate_error=False)
    if not res.success or res.stability is None:
        return None, "failed"
    if np.max(np.abs(res.nodes - warm.nodes)) > JUMP * scene.x0:
        return None, "jumped"
    if res.stability.verdict == "stable" and rise(res.nodes, scene) <= 0.0:
        return res, "inverted"
    if res.stability.verdict == "unstable" and np.min(np.real(res.stability.eigenvalues)) > 0.0:
        return res, "flutter"
    return res, res.stability.verdict


def collapse_load(scene: Scene, *, s_max: float | None = None, step: float | None = None,
                  tol: float = BISECTION_TOL) -> Collapse:
    """s_c by stepping the snow up from 0 (warm starts) and bisecting the first step that loses the stable state.

    ``step`` (s/g) defaults to 1/20 of the naive estimate (at least 0.01); the bracket is bisected to ``tol``.
    The kind is FOLD when the continuation fails or jumps (no nearby state), BRANCH_POINT when it arrives at
    an unstable state (the symmetric branch continues, unstable).
    """
    base = base_scene(scene)
    naive = naive_collapse_load(base)
    s_max = max(2.0 * naive, 1.0) if s_max is None else float(s_max)
    step = max(naive / 20.0, 0.01) if step is None else float(step)
    warm = solve(base, stability=True, verify=False)
    _check_start(warm, base)
    lo, why = 0.0, None
    while lo < s_max:
        hi = min(lo + step, s_max)
        res, verdict = _probe(base, hi, warm)
        if verdict == "stable":
            lo, warm = hi, res
            continue
        why = verdict
        break
    if why is None:
        return Collapse(s_max, CollapseKind.NONE, 0.0, warm.nodes, detail=f"stable up to s/g = {s_max:g}")
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        res, verdict = _probe(base, mid, warm)
        if verdict == "stable":
            lo, warm = mid, res
        else:
            hi, why = mid, verdict
    # the probe's reason: the continued state unstable (the symmetric branch goes on: a branch point), no
    # continued state nearby (a fold), or stable but no longer standing (a gradual inversion)
    kind = {"unstable": CollapseKind.BRANCH_POINT, "inverted": CollapseKind.INVERTED,
            "flutter": CollapseKind.FLUTTER}.get(why, CollapseKind.FOLD)
    return Collapse(0.5 * (lo + hi), kind, hi - lo, warm.nodes,
                    detail=f"bisection: stable at {lo:.8g}, {why} at {hi:.8g}")


def post_collapse(acc: Accumulation, *, delta: float = 0.05, amplitude: float = 0.02, max_time: float = 60.0,
                  options=None) -> dict:
    """Bead dynamics from the last stable state nudged along the critical mode (``amplitude`` x0), at
    s_c (1 - delta) and s_c (1 + delta): {"below": DynamicsResult, "above": DynamicsResult}."""
    from ..dynamics import simulate
    c = acc.collapse
    if c.kind in (CollapseKind.NONE,):
        raise ValueError("no collapse on this path: nothing to check")
    stable = acc.stable_points
    start = np.array(stable[-1].nodes, dtype=float)
    if c.mode is not None:
        start[1:-1] += amplitude * acc.scene.x0 * np.asarray(c.mode)
    out = {}
    for name, f in (("below", 1.0 - delta), ("above", 1.0 + delta)):
        out[name] = simulate(scene_at(acc.scene, "s", f * c.s_c), initial=start, options=options,
                             max_time=max_time, record=False)
    return out
