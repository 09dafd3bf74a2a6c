"""The paper's load protocol (Section 4): :func:`load_cycle`, and the character of motion that does not settle.

Gravity is kept fixed; the other load (``"h"``, ``"p"``, ``"w"`` or a registered kind's parameter: the ratio
to gravity of that load acting against gravity, as in :func:`eqopt.sweep`) is
raised through the given, constantly spaced values and back down.  The beads
carry their state from level to level; each level is held until the largest
velocity component stays below the threshold (the paper's rule, see
:class:`~eqopt.dynamics.DynamicsOptions`) or ``hold_time`` has passed since
the load last changed.  A level that never settles is reported as such, with
the motion measured over its last part: whether the kinetic energy decays,
and the period (autocorrelation of the middle bead's depth below the chord) or its absence.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..loads.registry import LiveMapping, parameters
from ..scene import Scene
from ..continuation.sweeps import schedule, scene_at
from ..progress import progress_bar
from .model import REST_GROWTH_TOL, BeadState, DynamicsResult, _result, _sag, options_and_cap
from .options import DynamicsError, DynamicsOptions

__all__ = ["load_cycle", "CycleResult", "Level", "motion_character", "CYCLE_PARAMETERS"]

#: load-ratio parameters of a load cycle: the registered kinds' (live; gravity stays fixed, so L is not one)
CYCLE_PARAMETERS = LiveMapping(parameters)
#: the motion is measured on the last this fraction of an unsettled level (the transient after the load
#: change is left out)
_TAIL = 0.5
#: kinetic energy counts as "not decaying" when the mean over the last quarter of the tail is at least this
#: fraction of the mean over its first quarter (a damped transient with rate gamma loses e^-(gamma t) there)
_KE_SUSTAINED = 0.1
#: an autocorrelation peak at least this high (after its first zero) is a period; lower peaks: aperiodic
_PERIODIC_PEAK = 0.8


def motion_character(t: np.ndarray, kinetic_energy: np.ndarray, depth: np.ndarray) -> dict:
    """How an unsettled run moves, from its sampled histories (the last :data:`_TAIL` part of them).

    ``depth`` is the middle bead's depth below the chord (the shape's signature in time).
    Returns ``ke_ratio`` (late / early mean kinetic energy), ``ke_decaying``, ``ke_mean``, ``depth_mean``,
    ``depth_std``, ``period`` (time of the first autocorrelation peak of the depth after its first zero, or
    None), ``autocorrelation_peak`` and ``kind``: "decaying" (kinetic energy still falling: a slow
    approach, the cap was too short), "periodic" or "aperiodic" (sustained motion).
    """
    t, ke, sag = (np.asarray(a, dtype=float) for a in (t, kinetic_energy, depth))
    keep = t >= t[0] + (1.0 - _TAIL) * (t[-1] - t[0])
    t, ke, sag = t[keep], ke[keep], sag[keep]
    out = {"ke_ratio": math.nan, "ke_decaying": False, "ke_mean": float(np.mean(ke)) if ke.size else math.nan,
           "depth_mean": float(np.mean(sag)) if sag.size else math.nan,
           "depth_std": float(np.std(sag)) if sag.size else math.nan,
           "period": None, "autocorrelation_peak": math.nan, "kind": "unknown"}
    if t.size < 16:
        return out
    q = t.size // 4
    early, late = float(np.mean(ke[:q])), float(np.mean(ke[-q:]))
    out["ke_ratio"] = late / early if early > 0 else math.inf
    out["ke_decaying"] = out["ke_ratio"] < _KE_SUSTAINED
    # resample the sag uniformly in time (the step can change) and autocorrelate it
    tu = np.linspace(t[0], t[-1], t.size)
    s = np.interp(tu, t, sag)
    s = s - s.mean()
    if np.allclose(s, 0.0):
        ac = np.ones(1)
    else:
        ac = np.correlate(s, s, mode="full")[s.size - 1:]
        ac = ac / ac[0]
    neg = np.flatnonzero(ac < 0.0)
    if neg.size and neg[0] < ac.size - 2:
        j = neg[0] + int(np.argmax(ac[neg[0]:ac.size // 2 + 1])) if neg[0] < ac.size // 2 else None
        if j is not None:
            # the raw autocorrelation of a finite record falls off like (1 - lag / length): undo that bias
            peak = float(ac[j] / max(1.0 - j / ac.size, 1e-12))
            out["autocorrelation_peak"] = peak
            if peak >= _PERIODIC_PEAK:
                out["period"] = float(j * (tu[1] - tu[0]))
    if out["ke_decaying"]:
        out["kind"] = "decaying"
    else:
        out["kind"] = "periodic" if out["period"] is not None else "aperiodic"
    return out


@dataclass(frozen=True, eq=False)
class Level:
    """One held load level of a cycle.  ``nodes`` is the shape at the end of the hold (scene units)."""

    index: int
    value: float
    direction: str
    settled: bool
    hold_time: float
    steps: int
    nodes: np.ndarray
    sag: float
    max_velocity: float
    kinetic_energy: float
    contacts: int
    max_strain: float
    character: dict = field(default_factory=dict)
    #: max Re s of the bead model's linearisation at the level's final rest (None: not at rest, or not checked)
    rest_growth: float | None = None
    escapes: int = 0

    def as_dict(self) -> dict:
        return {"index": self.index, "value": self.value, "direction": self.direction, "settled": self.settled,
                "hold_time": self.hold_time, "steps": self.steps, "sag": self.sag,
                "max_velocity": self.max_velocity, "kinetic_energy": self.kinetic_energy,
                "contacts": self.contacts, "max_strain": self.max_strain, "rest_growth": self.rest_growth,
                "escapes": self.escapes, **{f"motion_{k}": v for k, v in self.character.items()}}


@dataclass(frozen=True, eq=False)
class CycleResult:
    """All levels of a load cycle in schedule order, and the whole run's histories (as in DynamicsResult)."""

    scene: Scene
    parameter: str
    options: DynamicsOptions
    levels: tuple[Level, ...]
    hold_time: float
    wall_time: float
    run: DynamicsResult

    def branch(self, direction: str) -> list[Level]:
        return [lv for lv in self.levels if lv.direction == direction]

    def unsettled(self) -> list[Level]:
        return [lv for lv in self.levels if not lv.settled]

    def table(self) -> list[dict]:
        return [lv.as_dict() for lv in self.levels]

    def summary(self) -> str:
        lines = [f"load cycle {self.parameter}/g on {self.scene.name}: {len(self.levels)} levels, "
                 f"hold <= {self.hold_time:g}, wall {self.wall_time:.3g} s, {self.run.steps} steps"]
        for lv in self.levels:
            if lv.settled:
                what = "settled"
            elif lv.rest_growth is not None and lv.rest_growth > REST_GROWTH_TOL:
                what = f"NOT settled (at rest on a saddle, growth rate {lv.rest_growth:.3g})"
            else:
                what = f"NOT settled ({lv.character.get('kind')}, period {lv.character.get('period')})"
            if lv.escapes:
                what += f", kicked off {lv.escapes} saddle(s)"
            lines.append(f"  {lv.direction:>4} {self.parameter}/g = {lv.value:8.4g}: {what}, sag {lv.sag:.4g}, "
                         f"contacts {lv.contacts}, t {lv.hold_time:.3g}")
        return "\n".join(lines)


def load_cycle(scene: Scene, parameter: str, values, *, directions: str = "up-down",
               options: DynamicsOptions | None = None, hold_time: float | None = None, initial=None,
               record: bool = False, progress: bool | None = None, on_level=None) -> CycleResult:
    """The paper's protocol: hold each load level of ``values`` (strictly increasing) up and back down.

    ``parameter`` is "h", "p" or "w" (the ratio to gravity of that load acting against gravity, the scene
    built by :func:`eqopt.continuation.scene_at`); ``directions`` as in :func:`eqopt.sweep` ("up-down" shares the
    turning level).  Each level is held until the beads settle or ``hold_time`` (default
    ``options.max_time``) has passed since the load changed.  ``initial`` is the starting shape (as in
    :func:`~eqopt.dynamics.simulate`); ``record`` keeps the decimated trajectory of the whole cycle in
    ``result.run``; ``progress`` shows a tqdm bar (default: on for more than 10 levels);
    ``on_level(level)`` is called after every finished level.
    """
    if parameter not in CYCLE_PARAMETERS:
        raise DynamicsError("parameter", parameter, f"must be one of {list(CYCLE_PARAMETERS)} (gravity stays "
                            "fixed: a load ratio against gravity)")
    if not isinstance(scene, Scene):
        raise DynamicsError("scene", scene, "must be an eqopt.Scene")
    if scene.load.intensity("g") == 0.0:
        raise DynamicsError("scene.load.g", 0.0, "a load cycle keeps gravity fixed: the scene needs gravity")
    options, hold = options_and_cap(options, hold_time, "hold_time")
    try:
        points = schedule(values, directions)
    except ValueError as exc:
        raise DynamicsError("values", values, str(exc)) from None
    wall = time.perf_counter()
    state = BeadState(scene_at(scene, parameter, points[0][0]), options, initial)
    hist = {k: [] for k in ("history_time", "kinetic_energy", "max_velocity", "depth_history", "times",
                            "trajectory")}
    levels = []
    bar = progress_bar(len(points), 0, len(points) > 10 if progress is None else bool(progress),
                       f"dynamics {parameter}/g")
    try:
        for index, (value, direction) in enumerate(points):
            state.set_scene(scene_at(scene, parameter, value))
            t0, n0 = state.t, state.steps
            out = state.run(float(hold), record=record)
            for k in hist:
                if k in out and (record or k not in ("times", "trajectory")):
                    hist[k].append(out[k])
            character = {} if out["settled"] else motion_character(out["history_time"], out["kinetic_energy"],
                                                                    out["depth_history"])
            level = Level(index=index, value=value, direction=direction, settled=out["settled"],
                          hold_time=state.t - t0, steps=state.steps - n0, nodes=state.nodes(),
                          sag=_sag(state.nodes(), scene.span), max_velocity=state.max_velocity(),
                          kinetic_energy=state.kinetic_energy(), contacts=state.n_contacts,
                          max_strain=state.max_strain(), character=character,
                          rest_growth=out["rest_growth"], escapes=len(out["escapes"]))
            levels.append(level)
            if on_level is not None:
                on_level(level)
            bar.update(1)
    finally:
        bar.close()
    joined = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in hist.items()}
    if not record:
        joined["times"], joined["trajectory"] = np.array([state.t]), state.nodes()[None]
    joined["settled"] = levels[-1].settled
    joined["settle_time"] = state.t if levels[-1].settled else None
    elapsed = time.perf_counter() - wall
    run = _result(state, joined, elapsed)
    return CycleResult(scene=scene, parameter=parameter, options=options, levels=tuple(levels),
                       hold_time=float(hold), wall_time=elapsed, run=run)
