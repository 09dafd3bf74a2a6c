"""Continuation along a load ratio or the length ratio: :func:`sweep`.

``sweep(scene, "h", values)`` solves the scene at every value of the ratio of
a load to gravity, acting *against* gravity: at value lambda the load is
``Gravity(g) - lambda * g * Kind`` (Kind = Pressure for "h", Bridge for "p",
Wind for "w", any registered kind for its parameter: :mod:`eqopt.loads.registry`;
``g`` and any other load terms are kept from the scene).
``sweep(scene, "L", values)`` varies L/x0 instead.

Each point is warm-started (primal and dual) from the previous one.  A step
that fails numerically or moves the shape or energy abruptly is bisected (at
most :data:`~eqopt.tolerances.SWEEP_MAX_REFINE` levels); if the shape still
jumps on the finest sub-step the point is marked as a branch jump
(snap-through).  Contact appearing or vanishing and regime changes are marked
as events.  ``directions="up-down"`` runs the values up and back down (the
turning point is shared), which is how the hysteresis loops of gravity
against pressure show.

With ``out=DIR`` every finished point is written at once (see
:mod:`eqopt.io`); ``resume=True`` continues an interrupted sweep from its last
finished point.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from .. import io as eio
from .. import tolerances as tol
from ..loads.registry import LiveMapping, parameter_kind, parameter_sense, parameters
from ..options import SolveOptions
from ..pipeline.stages import verdict_stage
from .stepper import CoarseShadow, Stepper, change, contacts_array, events, record
from ..progress import progress_bar
from ..result import Equilibrium, Status
from ..scene import Scene
from ..store.manifest import running_version as _version

__all__ = ["sweep", "SweepResult", "SweepPoint", "scene_at", "schedule", "PARAMETERS", "DIRECTIONS"]

#: sweep parameters: the load ratios against gravity of the registered kinds (live) and the length ratio L/x0
PARAMETERS = LiveMapping(lambda: {**parameters(), "L": "length ratio L/x0"})
DIRECTIONS = ("up", "down", "up-down", "down-up")
#: physical failures are answers, not numerical trouble: never refined


def scene_at(scene: Scene, parameter: str, value: float) -> Scene:
    """The scene at one parameter value (see the module docstring)."""
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {sorted(PARAMETERS)}, got {parameter!r}")
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"sweep value must be finite, got {value!r}")
    if parameter == "L":
        return scene.replace(length=value * scene.x0)
    load = scene.load
    g = load.intensity("g")
    if g == 0.0:
        raise ValueError(f"scene.load.g is 0: a load-ratio sweep over {parameter}/g needs gravity in the scene")
    return scene.replace(load=load.with_intensity(parameter_kind(parameter).letter,
                                                  parameter_sense(parameter) * value * g))


def parameter_value(scene: Scene, parameter: str) -> float:
    """The current value of a sweep parameter in a scene (inverse of :func:`scene_at`)."""
    if parameter == "L":
        return scene.length_ratio
    g = scene.load.intensity("g")
    if g == 0.0:
        raise ValueError("scene.load.g is 0: load ratios to gravity are undefined")
    return parameter_sense(parameter) * scene.load.intensity(parameter_kind(parameter).letter) / g


def schedule(values: Iterable[float], directions: str) -> list[tuple[float, str]]:
    """The ordered (value, direction) points of a sweep; "up-down" shares its turning point."""
    if isinstance(values, (str, bytes)) or np.ndim(values) != 1:
        raise ValueError(f"values must be a 1-D sequence of numbers, got {values!r}")
    try:
        vals = [float(v) for v in values]
    except (TypeError, ValueError):
        raise ValueError(f"values must be a 1-D sequence of numbers, got {values!r}") from None
    if len(vals) < 1:
        raise ValueError("values must hold at least one value")
    if not all(np.isfinite(vals)):
        raise ValueError(f"values must be finite, got {vals}")
    if any(b <= a for a, b in zip(vals, vals[1:])):
        # "up" is the given order and the hysteresis pairs up and down points by value
        raise ValueError(f"values must be strictly increasing (the 'up' order), got {vals}")
    if directions not in DIRECTIONS:
        raise ValueError(f"directions must be one of {list(DIRECTIONS)}, got {directions!r}")
    up = [(v, "up") for v in vals]
    down = [(v, "down") for v in reversed(vals)]
    if directions == "up":
        return up
    if directions == "down":
        return down
    if directions == "up-down":
        return up + down[1:]
    return down + up[1:]


@dataclass(frozen=True, eq=False)
class SweepPoint:
    """A finished sweep point: its table row and its shape (physical units)."""

    record: eio.PointRecord
    nodes: np.ndarray
    tension: np.ndarray
    contacts: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    kinks: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def value(self) -> float:
        return self.record.value

    @property
    def direction(self) -> str:
        return self.record.direction

    @property
    def ok(self) -> bool:
        return self.record.ok

    @property
    def slopes(self) -> np.ndarray:
        d = np.diff(self.nodes, axis=0)
        return np.arctan2(d[:, 1], d[:, 0])


@dataclass(frozen=True, eq=False)
class SweepResult:
    """All points of a sweep, in schedule order, with helpers for branches and hysteresis."""

    scene: Scene
    parameter: str
    values: tuple[float, ...]
    directions: str
    method: str
    points: tuple[SweepPoint, ...]
    elapsed: float = 0.0
    out: str | None = None
    #: where each jump landed (:class:`eqopt.discovery.landing.Landing`; empty for a sweep read from a folder)
    landings: tuple = ()

    def __len__(self) -> int:
        return len(self.points)

    @property
    def records(self) -> list[eio.PointRecord]:
        return [p.record for p in self.points]

    def table(self) -> list[dict]:
        """The table rows as dicts (the CSV columns)."""
        return [p.record.as_dict() for p in self.points]

    def branch(self, direction: str, *, include_turn: bool = True) -> list[SweepPoint]:
        """The points of one direction in sweep order; the shared turning point is included by default."""
        pts = [p for p in self.points if p.direction == direction]
        if include_turn and pts:
            k = self.points.index(pts[0])
            if k > 0 and self.points[k - 1].direction != direction:
                pts.insert(0, self.points[k - 1])
        return pts

    def column(self, name: str, direction: str | None = None) -> np.ndarray:
        pts = self.points if direction is None else self.branch(direction)
        return np.array([getattr(p.record, name) for p in pts])

    @property
    def branch_jumps(self) -> list[SweepPoint]:
        return [p for p in self.points if p.record.branch_jump]

    def hysteresis(self, threshold: float = tol.SWEEP_BRANCH_DIFF) -> dict:
        """Where the up and down branches differ (both solved at the same value).

        Returns ``{"values": [...], "shape_diff": [...], "sag_diff": [...],
        "loop": (lo, hi) or None, "max_shape_diff": d, "at": value}``; shape
        difference = largest node distance / x0, sag difference = |sag_up -
        sag_down| (physical units); ``loop`` spans the values where the shapes
        differ by more than ``threshold``; ``loops`` lists each run of
        consecutive values where they do as (first, last, largest difference).
        """
        up = {p.value: p for p in self.points if p.direction == "up" and p.ok}
        down = {p.value: p for p in self.points if p.direction == "down" and p.ok}
        common = sorted(set(up) & set(down))
        x0 = self.scene.x0
        sd = [float(np.max(np.hypot(*(up[v].nodes - down[v].nodes).T))) / x0 for v in common]
        gd = [abs(up[v].record.sag - down[v].record.sag) for v in common]
        differ = [v for v, d in zip(common, sd) if d > threshold]
        k = int(np.argmax(sd)) if sd else None
        # a loop is a maximal run of consecutive common values where the branches differ, closed where either
        # branch jumps: two loops that touch (the tent's self-contact states differing by 0.01 x0 below the
        # down branch's snap at 1.48, the arch/contact loop above it) are two loops, not one
        jumps = self.branch_jumps
        down_jump = {p.value for p in jumps if p.direction == "down"}
        up_jump = {p.value for p in jumps if p.direction == "up"}
        loops, run = [], []
        for i, (v, d) in enumerate(list(zip(common, sd)) + [(None, 0.0)]):
            split = bool(run) and v is not None and (run[-1][0] in down_jump or v in up_jump)
            if split or d <= threshold:
                loops += [(run[0][0], run[-1][0], max(x[1] for x in run))] if run else []
                run = []
            if d > threshold:
                run.append((v, d))
        return {"values": common, "shape_diff": sd, "sag_diff": gd, "loops": loops,
                "loop": (min(differ), max(differ)) if differ else None,
                "max_shape_diff": sd[k] if sd else 0.0, "max_sag_diff": max(gd) if gd else 0.0,
                "at": common[k] if sd else None}

    def _closing(self, lo: float, hi: float) -> str:
        """The jumps that close the loop [lo, hi]: the down branch's just below lo, the up branch's just above hi."""
        values = sorted({p.value for p in self.points})
        below = max((v for v in values if v < lo), default=None)
        above = min((v for v in values if v > hi), default=None)
        down = any(p.direction == "down" and p.value == below for p in self.branch_jumps)
        up = any(p.direction == "up" and p.value == above for p in self.branch_jumps)
        ends = ([f"down jump at {below:.6g}"] if down else []) + ([f"up jump at {above:.6g}"] if up else [])
        return "; closed by the " + " and the ".join(ends) if ends else ""

    def summary_dict(self) -> dict:
        statuses: dict[str, int] = {}
        regimes: dict[str, int] = {}
        for r in self.records:
            statuses[r.status] = statuses.get(r.status, 0) + 1
            regimes[r.regime] = regimes.get(r.regime, 0) + 1
        out = {"scene": self.scene.name, "parameter": self.parameter, "directions": self.directions,
               "method": self.method, "points": len(self.points), "statuses": statuses, "regimes": regimes,
               "branch_jumps": [{"index": p.record.index, "value": p.value, "direction": p.direction,
                                 "events": p.record.events, "shape_change": p.record.shape_change}
                                for p in self.branch_jumps],
               "substeps": int(sum(r.substeps for r in self.records)),
               "solve_time": float(sum(r.solve_time for r in self.records)), "elapsed": self.elapsed, "out": self.out,
               "landings": [la.as_dict() for la in self.landings]}
        if any(p.direction == "up" for p in self.points) and any(p.direction == "down" for p in self.points):
            h = self.hysteresis()
            out["hysteresis"] = {"loop": h["loop"], "loops": h["loops"], "max_shape_diff": h["max_shape_diff"],
                                 "at": h["at"], "max_sag_diff": h["max_sag_diff"]}
        return out

    def summary(self) -> str:
        s = self.summary_dict()
        lines = [f"sweep {s['parameter']} ({PARAMETERS[self.parameter]}), {s['directions']}, scene {s['scene']}: "
                 f"{s['points']} points, {s['substeps']} solves, {s['solve_time']:.3f} s solving, "
                 f"{s['elapsed']:.3f} s total",
                 "statuses  : " + ", ".join(f"{k} {v}" for k, v in s["statuses"].items()),
                 "regimes   : " + ", ".join(f"{k} {v}" for k, v in s["regimes"].items()),
                 f"jumps     : {len(s['branch_jumps'])}" + "".join(
                     f"\n  - {j['direction']} at {self.parameter} = {j['value']:.6g}: {j['events']} "
                     f"(shape moved {j['shape_change']:.3g} x0)" for j in s["branch_jumps"])] + [
                 f"  lands   : {la['direction']} at {self.parameter} = {la['value']:.6g} on {la['state']}: {la['why']}"
                 for la in s["landings"]]
        if "hysteresis" in s:
            h = s["hysteresis"]
            if h["loop"]:
                loops = sorted(h["loops"], key=lambda t: -t[2])
                lines.append(f"hysteresis: up and down branches differ (by more than {tol.SWEEP_BRANCH_DIFF:g} x0) "
                             f"for {self.parameter} in " + ", ".join(
                                 f"[{a:.6g}, {b:.6g}] (up to {d:.3g} x0{self._closing(a, b)})"
                                 for a, b, d in loops) +
                             f"; largest shape difference {h['max_shape_diff']:.3g} x0 at {h['at']:.6g}, "
                             f"largest sag difference {h['max_sag_diff']:.3g}")
            else:
                lines.append(f"hysteresis: none (branches agree within {tol.SWEEP_BRANCH_DIFF:g} x0)")
        if self.out:
            lines.append(f"output    : {self.out}")
        return "\n".join(lines)


# ---------------------------------------------------------------------------
# the continuation
# ---------------------------------------------------------------------------
def _stored_point(out, rec: eio.PointRecord, expected: int, n_plan: int) -> SweepPoint:
    if rec.index != expected or rec.index >= n_plan:
        raise ValueError(f"{out}: stored point {rec.index} does not continue the schedule "
                         f"(expected {expected}); use a new output folder")
    shape = eio.read_shape(out, rec.index)
    return SweepPoint(rec, shape["nodes"], shape["tension"], shape["contacts"], shape["kinks"])


#: sweep(land=...): the accepted values and the mode each means (True / False: the API before "auto")
LAND_MODES = {"auto": "auto", "on": "on", "off": "off", True: "on", False: "off"}


def sweep(scene: Scene, parameter: str, values, *, directions: str = "up-down", method: str = "auto",
          warm: bool = True, max_refine: int = tol.SWEEP_MAX_REFINE, warm_start: Equilibrium | None = None,
          out=None, resume: bool = False, overwrite: bool = False, progress: bool = True,
          tol_solver: float | None = None, polish: bool = True, max_iter: int = 3000, rtol=None,
          verify: bool = True, land: bool | str = "auto") -> SweepResult:
    """Continuation of ``scene`` along ``parameter`` over ``values``.

    Parameters
    ----------
    parameter : "h" | "p" | "w" | "L" (or the parameter of a registered load kind)
        Load ratio to gravity acting against gravity (value lambda: load =
        Gravity(g) - lambda g Kind), or "L" for L/x0.
    values : increasing sequence of parameter values (the "up" order).
    directions : "up", "down", "up-down" (up then back down; the turning point
        is solved once) or "down-up".
    method : passed to :func:`eqopt.solve` for every point ("auto" may switch
        formulation along the sweep, e.g. socp at h = 0, nlp beyond).
    warm : warm-start every point from the previous one and refine steps
        (default); ``False`` solves every point cold and independently.
    max_refine : largest bisection depth of one step (0 disables refinement; at most
        :data:`eqopt.tolerances.SWEEP_MAX_REFINE_LIMIT`, 30: deeper sub-steps are below round-off).  A sub-step
        probe that fails over a quarter of the step or less ends the branch there (a jump) without deeper
        probes (:data:`eqopt.tolerances.SWEEP_FAILED_PROBE_DEPTH`).
    warm_start : an Equilibrium to warm-start the first point from.
    out : folder for the table, shapes and manifest (see :mod:`eqopt.io`), written as points
        finish; locked while the sweep runs (a second writer gets an :class:`eqopt.io.LockError`).
    resume : continue the sweep stored in ``out`` from its last finished point (a folder without a
        stored sweep is refused: nothing to resume).
    overwrite : replace a sweep already stored in ``out`` (otherwise refused).
    progress : show a tqdm progress bar.
    tol_solver, polish, max_iter, rtol : passed to :func:`eqopt.solve` (with rtol, N found at a point is reused).
    verify : label every point with the verdict about the string (:mod:`eqopt.verdict`, as ``solve`` does by
        default): its regime, kinks and existence claim.  The continuation itself steps from the discrete
        states (the verdict never changes the branch followed); ``False`` keeps the N-link labels.
    land : "auto" (default), "on" (or True), "off" (or False).  "on": at a jump, continue on the state the structure
        reaches (:func:`eqopt.discovery.landing.land`: the lost state moved along its unstable mode, the energy's
        gradient flow on a conservative scene or a short damped bead run, Newton), not on the solver's; the landed
        contact state is then followed (its pairs and forces carried into the NLP's warm start); ~2x the CPU of
        "off" on the main job.  "auto": the landing runs only where cheap rigorous tests reject the solver's
        state (:func:`eqopt.discovery.landing.screen`: not stable, or not below the start's energy), else the
        solver's state is kept and the summary says no flow confirmed it (docs/landing.md, "land='auto'").
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt.Scene, got {type(scene).__name__}")
    if isinstance(max_refine, bool) or not isinstance(max_refine, int) or max_refine < 0:
        raise ValueError(f"max_refine must be a non-negative integer, got {max_refine!r}")
    if max_refine > tol.SWEEP_MAX_REFINE_LIMIT:
        raise ValueError(f"max_refine must be at most {tol.SWEEP_MAX_REFINE_LIMIT}, got {max_refine}: a sub-step at "
                         f"that depth is 2^-{tol.SWEEP_MAX_REFINE_LIMIT} of the step, below the solver tolerance, "
                         "so deeper bisection only resolves round-off (and each level can double the solves)")
    plan = schedule(values, directions)
    vals = tuple(float(v) for v in values)
    for v in vals:
        scene_at(scene, parameter, v)  # validate every value before solving anything
    if resume and out is None:
        raise ValueError("resume=True needs out= (the folder of the sweep to continue)")
    if resume and not (Path(out) / eio.MANIFEST).is_file():
        raise ValueError(f"resume: {out} holds no sweep to continue (no {eio.MANIFEST}); start the sweep "
                         "without resume=True (--resume) to write one there")
    if not isinstance(verify, bool):
        raise ValueError(f"verify must be True or False, got {verify!r}")
    mode = LAND_MODES.get(land) if isinstance(land, (bool, str)) else None
    if mode is None:
        raise ValueError(f"land must be 'auto', 'on', 'off', True or False, got {land!r}")
    land = mode
    # the steps follow the discrete branch: no verdict, no stability (the recorded points get the verdict below)
    solve_kw = {"tol": tol_solver, "polish": polish, "max_iter": max_iter, "rtol": rtol, "verify": False,
                "stability": False, "descend": False}
    options = SolveOptions(**{k: v for k, v in solve_kw.items() if v is not None})  # bad options fail before any solve

    writer = None
    done: list[SweepPoint] = []
    if out is not None:
        try:
            scene_text = scene.to_toml()
        except ValueError as exc:
            raise ValueError(f"cannot store this scene for out=: {exc}") from None
        manifest = {"kind": "sweep", "scene": scene_text, "parameter": parameter, "values": list(vals),
                    "directions": directions, "method": method, "segments": scene.segments, "warm": warm, "rtol": rtol,
                    "max_refine": max_refine, "tol_solver": tol_solver, "polish": polish, "max_iter": max_iter,
                    "eqopt_version": _version(), "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        writer = eio.SweepWriter(out, manifest, resume=resume, overwrite=overwrite)
        try:
            done = [_stored_point(out, rec, k, len(plan)) for k, rec in enumerate(writer.finished())]
        except BaseException:  # a refused resume (damaged or edited files) must not keep the folder locked
            writer.close()
            raise

    t_start = time.perf_counter()
    stepper = Stepper(scene, lambda v: scene_at(scene, parameter, v), method, solve_kw, max_refine, warm)
    shadow = CoarseShadow()
    points = list(done)
    landings = []
    prev_eq: Equilibrium | None = warm_start
    prev_val: float | None = parameter_value(warm_start.scene, parameter) if warm_start is not None else None
    ok_done = [p for p in done if p.ok]
    if ok_done:  # resume: warm-start from the last finished successful point
        last = ok_done[-1]
        shape = eio.read_shape(out, last.record.index)
        prev_eq = eio.stored_equilibrium(scene_at(scene, parameter, last.value), last.record, shape)
        prev_val = last.value
    prev_pt = points[-1] if points else None

    bar = progress_bar(len(plan), len(points), progress, f"sweep {parameter}")
    try:
        for index in range(len(points), len(plan)):
            value, direction = plan[index]
            s0, i0 = stepper.solves, stepper.iterations
            t0 = time.perf_counter()
            # after a gap (the previous point not solved, e.g. no equilibrium inside a critical range) the
            # shape is expected to differ from the last solved one: no refinement, no jump test
            gap = prev_pt is not None and not prev_pt.ok
            step, jump, d = stepper.advance(prev_eq if warm else None, prev_val if warm and not gap else None, value)
            if gap:
                jump = False
            landing = None
            if land != "off" and jump and warm and step.success and prev_eq is not None and prev_eq.success:
                # the state the structure reaches, not the solver's (eqopt.discovery.landing): may replace step
                from ..discovery.landing import land as land_at
                landing = land_at(step.scene, prev_eq, step, value=value, direction=direction, options=options,
                                  screen_first=land == "auto")
                landings.append(landing)
                step, jump = landing.state, not landing.continued
            # what is recorded: the step's state with the verdict's labels (a failed step stays a failure)
            labelled = verify and (step.success or step.status is Status.NO_EQUILIBRIUM)
            r = step
            if labelled:
                r = verdict_stage(step, options.replace(verify=True), keep_state=True,
                                  coarse=shadow.follow(step, options, value, jump,
                                                       landed=landing is not None and landing.changed))
                shadow.keep(r.verdict, step, value)
            seconds = time.perf_counter() - t0
            if not warm and prev_pt is not None and prev_pt.ok and r.success:
                d = change(prev_pt.nodes, None, r, scene.x0, 1.0)[0]
            ev = events(prev_pt, r.status, r.regime.value, len(r.contacts), jump) + \
                (["landed"] if landing is not None and landing.changed else [])
            rec = record(index, parameter, value, direction, r, seconds, stepper.iterations - i0,
                          stepper.solves - s0, jump, ev, d)
            pt = SweepPoint(rec, r.nodes, r.tension, contacts_array(r), np.asarray(r.kinks, dtype=int))
            if writer is not None:
                writer.write(rec, r.nodes, r.tension, pt.contacts, pt.kinks, step.warm)
            points.append(pt)
            prev_pt = pt
            if step.success:
                prev_eq, prev_val = step, value
            bar.update(1)
        if writer is not None:
            writer.complete()
    finally:
        bar.close()
        if writer is not None:
            writer.close()
    elapsed = time.perf_counter() - t_start
    return SweepResult(scene=scene, parameter=parameter, values=vals, directions=directions, method=method,
                       points=tuple(points), elapsed=elapsed, out=None if out is None else str(out),
                       landings=tuple(landings))


def load_sweep(directory) -> SweepResult:
    """Read a sweep folder back into a :class:`SweepResult` (no solving)."""
    import tomllib

    directory = Path(directory)
    stored = eio.load_manifest(directory, "sweep")   # (a 0.2.0 folder's converted in memory)
    man = dict(stored.options, scene=stored.scene, parameter=stored.parameter)
    for key, kind in (("values", list), ("directions", str)):
        eio.manifest_field(directory, man, key, kind)
    try:
        scene = Scene.from_dict(tomllib.loads(man["scene"]), source=str(directory / eio.MANIFEST))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{directory / eio.MANIFEST}: field 'scene' is not valid TOML: {exc}") from None
    pts = []
    for rec in eio.read_points(directory):
        shape = eio.read_shape(directory, rec.index)
        pts.append(SweepPoint(rec, shape["nodes"], shape["tension"], shape["contacts"], shape["kinks"]))
    return SweepResult(scene=scene, parameter=man["parameter"], values=tuple(man["values"]),
                       directions=man["directions"], method=man.get("method", "auto"), points=tuple(pts),
                       out=str(directory))

