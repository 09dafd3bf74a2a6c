"""The paper's bead model (Section 4): damped velocity-Verlet dynamics of N + 1 beads.

Beads sit at the N + 1 nodes of the scene's discretisation; the two end beads
are fixed at the supports.  Forces on the interior beads (non-dimensional
units, see :mod:`eqopt.dynamics.options`):

* springs between neighbours, energy ``k (r - l)^2`` with ``k = EA / (2 l)``;
* the steep repulsion ``eps (0.8 l / r)^5`` between beads ``|i - j| >= 2``
  closer than the contact distance (force-shifted to vanish there), found
  with a k-d tree neighbour list rebuilt only when beads have moved more than
  half the skin, never an O(N^2) loop (:mod:`eqopt.dynamics.repulsion`);
* the scene's loads through :meth:`eqopt.discrete.LoadModel.forces` (weight
  lumped at the nodes, slope-dependent loads from the adjacent links,
  pressure normal to them), evaluated at the current, slightly stretched
  configuration;
* obstacles as stiff penalties ``kappa * depth`` along the obstacle normal
  (the obstacle's ``signed_distance`` and ``normal_at``);
* artificial damping ``-gamma m v``, integrated exactly (``v *= exp(-gamma dt / 2)``
  around the Verlet kick-drift-kick), which keeps the scheme stable for any gamma.

:func:`simulate` runs one scene from an initial shape; the load protocol in
:mod:`eqopt.dynamics.protocol` drives the same :class:`BeadState` through a
sequence of loads.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ..discrete import LoadModel
from ..scene import Scene
from .options import DynamicsError, DynamicsOptions
from .repulsion import Repulsion, as_complex
from .spectrum import linearise_state

__all__ = ["simulate", "DynamicsResult", "BeadState", "initial_arc", "circular_arc", "load_scale"]

#: the repulsion's reference distance is this fraction of l (the paper's 0.8)
_REPULSION_CORE = 0.8
#: the time-step bound assumes contacts no closer than this fraction of the contact distance
_STIFFEST_CONTACT = 0.8
#: a resting state counts as stable when no small motion of the bead model's linearisation grows faster than
#: this (1/time): a mode growing slower e-folds in more than 1000 time units (16 default runs), which no run
#: can tell from rest; the finite-difference linearisation determines max Re s to ~1e-7 (its ``sensitivity``),
#: and the unstable rests met in practice grow at 0.03 .. 1 (double strands and curled arches of g - h)
REST_GROWTH_TOL = 1e-3


def load_scale(scene: Scene) -> float:
    """The force-per-length unit q: ``|g|`` when the scene has gravity (load cycles keep it fixed), else the
    largest load intensity."""
    g = scene.load.intensity("g")
    return abs(g) if g != 0.0 else scene.load.scale


def circular_arc(a, b, length: float, links: int, side: float = -1.0) -> np.ndarray:
    """``links + 1`` points equally spaced along the circular arc of ``length`` from ``a`` to ``b`` (its ends
    exactly ``a`` and ``b``), bulging to the left of a -> b for ``side`` > 0, to the right for ``side`` < 0; the
    straight segment when the chord is not shorter than ``length``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = b - a
    chord = math.hypot(*d)
    if chord >= length * (1.0 - 1e-12):
        return a + np.linspace(0.0, 1.0, links + 1)[:, None] * d
    # arc of opening angle theta on a circle of radius R: L = R theta, chord = 2 R sin(theta / 2)
    theta = brentq(lambda t: (t / 2.0) / math.sin(t / 2.0) - length / chord, 1e-9, 2.0 * math.pi - 1e-12)
    radius = length / theta
    ang = np.linspace(-theta / 2.0, theta / 2.0, links + 1)
    u = radius * np.sin(ang)  # along the chord, from its midpoint
    v = radius * (np.cos(ang) - math.cos(theta / 2.0))  # off the chord, >= 0
    ex = d / chord
    ey = np.array([-ex[1], ex[0]])
    pts = a + 0.5 * d + u[:, None] * ex + (math.copysign(1.0, side) * v)[:, None] * ey
    pts[0], pts[-1] = a, b
    return pts


def initial_arc(scene: Scene, side: float = -1.0) -> np.ndarray:
    """A circular arc of the string's length through both supports (physical units), bulging below the chord
    (``side=-1``) or above it (``side=+1``), beads equally spaced along it."""
    return circular_arc((0.0, 0.0), scene.span, scene.length, scene.segments, side)


@dataclass(frozen=True, eq=False)
class DynamicsResult:
    """One bead-model run.  Shapes in the scene's (physical) units, times in ``sqrt(rho x0 / q)``.

    ``times``/``trajectory``: decimated frames (K,), (K, N+1, 2), the first one the initial shape.
    ``history_time``/``kinetic_energy``/``max_velocity``/``depth_history``: sampled every
    ``options.check_every`` steps (kinetic energy in q x0^2, velocity in sqrt(q x0 / rho), and the depth of
    the middle bead below the chord, signed, in x0).
    ``settled`` says whether the paper's rule was met (``settle_time`` when) at a state whose small motions
    decay (``rest_growth``: max Re s of the bead model's linearisation there, None when not assessed), else
    the run stopped at ``time`` = the cap, or rests on a saddle it was kicked off ``options.max_escapes``
    times (``escapes``: (time, growth rate) of each kick off an unstable rest).  ``max_strain``: largest link strain at the end (the stretch bias);
    ``contacts``: bead pairs inside the contact distance at the end; ``penetration``: deepest obstacle
    penetration at the end, in x0.
    """

    scene: Scene
    options: DynamicsOptions
    nodes: np.ndarray
    velocities: np.ndarray
    settled: bool
    settle_time: float | None
    time: float
    steps: int
    wall_time: float
    dt: float
    times: np.ndarray
    trajectory: np.ndarray
    history_time: np.ndarray
    kinetic_energy: np.ndarray
    max_velocity: np.ndarray
    depth_history: np.ndarray
    max_strain: float
    contacts: int
    penetration: float
    extra: dict = field(default_factory=dict)
    rest_growth: float | None = None
    escapes: tuple = ()

    @property
    def sag(self) -> float:
        """Largest depth below the chord, measured vertically (as :attr:`eqopt.Equilibrium.sag`)."""
        return _sag(self.nodes, self.scene.span)

    @property
    def status(self) -> str:
        return "settled" if self.settled else "not_settled"

    def summary(self) -> str:
        if self.settled:
            st = f"settled at t = {self.settle_time:.4g}"
        elif self.rest_growth is not None and self.rest_growth > REST_GROWTH_TOL:
            st = f"NOT settled: at rest on an unstable equilibrium (growth rate {self.rest_growth:.3g})"
        else:
            st = f"NOT settled within t = {self.time:.4g} (max velocity {self.max_velocity[-1]:.3g})"
        if self.escapes:
            st += f"; kicked off {len(self.escapes)} unstable rest(s) at t = " + \
                ", ".join(f"{t:.3g}" for t, _ in self.escapes)
        return "\n".join([
            f"dynamics  : {st}",
            f"steps     : {self.steps} (dt {self.dt:.3g}), wall {self.wall_time:.3g} s",
            f"sag       : {self.sag:.6g}",
            f"strain    : max {self.max_strain:.3g} (stretch bias), contacts {self.contacts}, "
            f"penetration {self.penetration:.3g}"])


def _sag(nodes: np.ndarray, span) -> float:
    x0, y0 = span
    return float(np.max(nodes[:, 0] * (y0 / x0) - nodes[:, 1]))


class BeadState:
    """Positions and velocities of the beads (non-dimensional) and the force model of a scene.

    :meth:`set_scene` swaps the loads (same string, same supports) without touching the state, which is
    how a load cycle changes the load level.
    """

    def __init__(self, scene: Scene, options: DynamicsOptions, initial=None):
        if not isinstance(scene, Scene):
            raise DynamicsError("scene", scene, "must be an eqopt.Scene")
        if not isinstance(options, DynamicsOptions):
            raise DynamicsError("options", options, "must be a DynamicsOptions")
        self.opt = options
        self.x0 = scene.x0
        self._string = (scene.segments, scene.length, scene.span)
        n = scene.segments
        self.l = scene.length / (n * self.x0)
        self.mass = self.l  # unit line density: each bead carries one link's mass
        self.k = options.axial_stiffness / (2.0 * self.l)
        self._2k = 2.0 * self.k
        self._2kl = self._2k * self.l
        self.rc = options.contact_distance * self.l
        self.eps = options.repulsion * self.k * self.l ** 2
        self._rep_c = 5.0 * self.eps * (_REPULSION_CORE * self.l) ** 5
        self.kappa = options.obstacle_stiffness * 2.0 * self.k
        self.set_scene(scene)
        self.X = self._initial(scene, initial)
        self.V = np.zeros_like(self.X)
        self.t = 0.0
        self.steps = 0
        # the stiffest mode: the chain's highest spring mode (4 * 2k / m), a few compressed contacts, a penalty
        r_min = _STIFFEST_CONTACT * self.rc
        k_rep = 30.0 * self.eps * (_REPULSION_CORE * self.l) ** 5 / r_min ** 7 if self.eps else 0.0
        k_obs = self.kappa if self.obstacles else 0.0
        omega = math.sqrt((8.0 * self.k + 4.0 * k_rep + k_obs) / self.mass)
        self.dt_stable = options.dt_safety * 2.0 / omega
        self.dt = self.dt_stable
        self._rep = Repulsion(self.rc, self._rep_c, options.skin, self.l)
        self._dt_c = (None, 1.0, None)   # (dt, exp(-damping dt / 2), options) of the last step
        self._kick_cache = (None, None, None)
        self.A = self._accel(self.X)
        self.last_rest_growth = None

    # ---- set-up ----------------------------------------------------------
    def set_scene(self, scene: Scene) -> None:
        if (scene.segments, scene.length, scene.span) != self._string:
            raise DynamicsError("scene", scene, "a bead state keeps its string: same length, span and segments")
        self.scene = scene
        self.q = load_scale(scene)
        self.loads = LoadModel.from_load(scene.load, scene.length / self.x0, scene.segments, self.q * self.x0)
        self.obstacles = scene.all_obstacles
        self.repulsive = bool(scene.self_contact and self.eps > 0.0)
        # the loads' parts for the step (:meth:`_chain_forces`): the dead nodal weight once; the live terms whose
        # link force is a fixed complex factor times the link vector (pressure: -i h) folded into the springs as
        # half that factor; the other live terms (wind, bridge) evaluated from the link vectors every step
        n = scene.segments + 1
        self._F_dead = np.zeros((n, 2))   # positional loads: all in LoadModel.forces (forces())
        if not self.loads.is_positional:
            self._F_dead[:, 1] -= self.loads.nodal_weight()
        live = sorted((t for t in self.loads.terms if not t.is_dead), key=lambda t: t.lump_rank)
        factors = [] if self.loads.is_positional else [t.link_factor() for t in live]
        self._P = 0.5 * sum((c for c in factors if c is not None), 0j)
        self._live = tuple(t for t, c in zip(live, factors) if c is None)
        self._bufs = {}

    def _initial(self, scene: Scene, initial) -> np.ndarray:
        if initial is None:
            return self._outside_obstacles(initial_arc(scene) / self.x0)
        else:
            nodes = getattr(initial, "nodes", initial)  # an Equilibrium or DynamicsResult, or an array
            try:
                nodes = np.array(nodes, dtype=float)
            except (TypeError, ValueError):
                raise DynamicsError("initial", initial, "must be an (N+1, 2) array of nodes or a result") from None
            if nodes.shape != (scene.segments + 1, 2):
                raise DynamicsError("initial", nodes.shape, f"must have shape ({scene.segments + 1}, 2)")
            if not np.all(np.isfinite(nodes)):
                raise DynamicsError("initial", "non-finite values", "must be finite")
            ends = np.array([[0.0, 0.0], list(scene.span)])
            if np.max(np.abs(nodes[[0, -1]] - ends)) > 1e-9 * scene.chord:
                raise DynamicsError("initial", nodes[[0, -1]].tolist(), f"must start at (0, 0) and end at "
                                    f"the span {scene.span}")
        return nodes / self.x0

    def _outside_obstacles(self, X: np.ndarray) -> np.ndarray:
        """The default start moved out of the obstacles along their normals (links then start a little
        compressed; a start deep inside a stiff penalty would fling the beads)."""
        for ob in self.obstacles:
            dist = np.asarray(ob.signed_distance(X * self.x0), dtype=float) / self.x0
            inside = np.flatnonzero(dist < 0.0)
            if inside.size:
                X[inside] -= dist[inside][:, None] * self._normals(ob, X[inside])
        return X

    def _normals(self, ob, X: np.ndarray) -> np.ndarray:
        """The obstacle's outward unit normals at the beads X (its kind's, see :meth:`Obstacle.normal_at`)."""
        return ob.normal_at(X * self.x0)

    # ---- forces ----------------------------------------------------------
    def _obstacles(self, X: np.ndarray, F: np.ndarray) -> float:
        deepest = 0.0
        for ob in self.obstacles:
            dist = np.asarray(ob.signed_distance(X * self.x0), dtype=float) / self.x0
            inside = np.flatnonzero(dist < 0.0)
            if not inside.size:
                continue
            F[inside] += (self.kappa * -dist[inside])[:, None] * self._normals(ob, X[inside])
            deepest = max(deepest, float(-dist[inside].min()))
        return deepest

    def forces(self, X: np.ndarray) -> np.ndarray:
        """All forces on the beads at X (non-dimensional), the fixed ends included."""
        X = np.ascontiguousarray(X, dtype=np.float64)
        F = self._chain_forces(X)
        if self.loads.is_positional:
            F += self.loads.forces(X)
        self._rep_r = self._rep.add(X, as_complex(X), F) if self.repulsive else None
        self.penetration = self._obstacles(X, F) if self.obstacles else 0.0
        return F

    @property
    def n_contacts(self) -> int:
        """Bead pairs inside the contact distance at the last force evaluation."""
        return 0 if self._rep_r is None else int(np.count_nonzero(self._rep_r < self.rc))

    def _chain_forces(self, X: np.ndarray) -> np.ndarray:
        """Springs and the non-positional loads on the beads X (..., N+1, 2): one run or a batch's runs, the same
        elementwise operations on each.  Links as complex numbers ``dz_j``, ``a_j = 2k (1 - l / r_j)`` and ``P``
        half the complex link factors: bead j gets ``(a_j + P) dz_j - (a_{j-1} - P) dz_{j-1}``, then the weight."""
        lead = X.shape[:-2]
        n = X.shape[-2]
        buf = self._bufs.get(lead)
        if buf is None:
            up, vp = np.zeros(lead + (n,), np.complex128), np.zeros(lead + (n,), np.complex128)
            b1, b2 = np.full(lead + (n - 1,), self._P), np.full(lead + (n - 1,), -self._P)
            buf = self._bufs[lead] = (up[..., :-1], vp[..., 1:], up, vp, b1, b2, b1.real, b2.real)
        u, v, up, vp, b1, b2, b1r, b2r = buf
        D = X[..., 1:, :] - X[..., :-1, :]
        dz = D.view(np.complex128)[..., 0]
        a = np.abs(dz)
        np.divide(self._2kl, a, out=a)
        np.subtract(self._2k + self._P.real, a, out=b1r)
        np.subtract(self._2k - self._P.real, a, out=b2r)
        np.multiply(b1, dz, out=u)
        np.multiply(b2, dz, out=v)
        F = np.empty(X.shape)
        np.subtract(up, vp, out=F.view(np.complex128)[..., 0])
        F += self._F_dead
        if self._live:
            l = self.loads.link_length
            d = D.reshape(-1, 2)
            link = self._live[0].link_forces(d, l)
            for t in self._live[1:]:
                link = link + t.link_forces(d, l)
            half = (0.5 * link).reshape(D.shape)
            F[..., :-1, :] += half
            F[..., 1:, :] += half
        return F

    def _accel(self, X: np.ndarray) -> np.ndarray:
        A = self.forces(X)
        A /= self.mass
        A[::A.shape[0] - 1] = 0.0   # the fixed end beads
        return A

    # ---- integration -----------------------------------------------------
    def step(self) -> None:
        dt = self.dt
        if self._dt_c[0] != dt or self._dt_c[2] is not self.opt:
            self._dt_c = (dt, math.exp(-0.5 * self.opt.damping * dt), self.opt)
        c = self._dt_c[1]
        h = 0.5 * dt
        V = self.V
        V *= c
        kick = self._kick_cache   # (h, A, h A) of the last step: its second half-kick is this one's first
        V += kick[2] if kick[0] == h and kick[1] is self.A else h * self.A
        X = self.X
        X += dt * V
        self.A = A = self._accel(X)
        hA = h * A
        V += hA
        V *= c
        self._kick_cache = (h, A, hA)
        self.t += dt
        self.steps += 1
        if self.steps % self.opt.dt_adjust_every == 0:
            vmax = float(np.max(np.abs(V)))
            limit = self.opt.max_displacement * self.l / vmax if vmax > 0.0 else math.inf
            self.dt = min(self.dt_stable, limit)

    def kinetic_energy(self) -> float:
        return 0.5 * self.mass * float(np.sum(self.V ** 2))

    def max_velocity(self) -> float:
        return float(np.max(np.abs(self.V)))

    def max_strain(self) -> float:
        d = np.diff(self.X, axis=0)
        return float(np.max(np.hypot(d[:, 0], d[:, 1]) / self.l - 1.0))

    def mid_depth(self) -> float:
        """Depth of the middle bead below the chord, measured vertically (signed; non-dimensional)."""
        x, y = self.X[self.X.shape[0] // 2]
        return float(x * self.scene.y0 / self.x0 - y)

    def nodes(self) -> np.ndarray:
        return self.X * self.x0

    def run(self, max_time: float, *, record: bool = True, stop_when_settled: bool = True,
            monitor=None) -> dict:
        """Integrate for at most ``max_time`` (from now), applying the settling rule; returns the histories.

        ``monitor(state)`` is called at every check (e.g. to measure the error against a reference).
        """
        opt = self.opt
        t_start = self.t
        t_end = t_start + max_time
        hist_t, hist_ke, hist_v, hist_sag = [self.t], [self.kinetic_energy()], [self.max_velocity()], \
            [self.mid_depth()]
        frames_t, frames = [self.t], [self.nodes()]
        next_frame = self.t + opt.record_interval
        quiet_since = None
        settled_at = None
        t_kick = -math.inf
        escapes: list[tuple[float, float]] = []
        unstable_rest = None
        while self.t < t_end:
            for _ in range(opt.check_every):
                self.step()
            vmax = self.max_velocity()
            if not math.isfinite(vmax):
                raise FloatingPointError(f"bead model diverged at t = {self.t:.6g} (dt = {self.dt:.3g}); "
                                         "lower dt_safety or raise damping")
            hist_t.append(self.t)
            hist_ke.append(self.kinetic_energy())
            hist_v.append(vmax)
            hist_sag.append(self.mid_depth())
            if record and self.t >= next_frame:
                frames_t.append(self.t)
                frames.append(self.nodes())
                while next_frame <= self.t:
                    next_frame += opt.record_interval
            if monitor is not None:
                monitor(self)
            if self.t - t_start >= opt.min_time and self.t - t_kick >= opt.min_time and vmax < opt.velocity_tol:
                quiet_since = self.t if quiet_since is None else quiet_since
                if self.t - quiet_since >= opt.settle_window and settled_at is None:
                    rest = self._rest_growth() if opt.rest_check else None
                    if rest is not None and rest[0] > REST_GROWTH_TOL:
                        if len(escapes) == opt.max_escapes:
                            unstable_rest = rest[0]   # kicked off max_escapes times: report it, not settled
                            break
                        escapes.append((self.t, rest[0]))
                        self._kick(rest[1], rest[2])
                        t_kick, quiet_since = self.t, None
                        continue
                    settled_at = self.t
                    if stop_when_settled:
                        break
            else:
                quiet_since = None
                settled_at = None
        if record and frames_t[-1] != self.t:
            frames_t.append(self.t)
            frames.append(self.nodes())
        return {"history_time": np.array(hist_t), "kinetic_energy": np.array(hist_ke),
                "max_velocity": np.array(hist_v), "depth_history": np.array(hist_sag) * self.x0,
                "times": np.array(frames_t), "trajectory": np.array(frames),
                "settled": settled_at is not None, "settle_time": settled_at,
                "rest_growth": self.last_rest_growth if (settled_at is not None or unstable_rest is not None)
                else None, "escapes": tuple(escapes)}

    def _rest_growth(self):
        """(max Re s, the bead equilibrium, its growing mode) of the bead model linearised at its equilibrium
        near the current state; None when Newton finds no bead equilibrium there (the beads creep)."""
        try:
            lin, eq = linearise_state(self, self.opt.damping)
        except RuntimeError:
            self.last_rest_growth = None
            return None
        growth, mode = lin.fastest_mode()
        self.last_rest_growth = growth
        return growth, eq, mode

    def _kick(self, rest: np.ndarray, mode: np.ndarray) -> None:
        """Place the beads, at rest, at ``rest`` displaced by ``saddle_kick`` along ``mode``.  The sign makes
        positive the first component (in node order) larger than half the largest: the largest itself would
        do, but an antisymmetric mode has it twice, in mirror positions, and round-off would pick one."""
        big = np.abs(mode.ravel()) > 0.5 * float(np.max(np.abs(mode)))
        sign = 1.0 if mode.ravel()[int(np.argmax(big))] >= 0 else -1.0
        X = rest.copy()
        X[1:-1] += sign * self.opt.saddle_kick * mode / max(float(np.max(np.abs(mode))), 1e-300)
        self.X = X
        self.V = np.zeros_like(X)
        self._rep.reset()
        self.A = self._accel(self.X)


def simulate(scene: Scene, *, initial=None, options: DynamicsOptions | None = None, max_time: float | None = None,
             record: bool = True, monitor=None) -> DynamicsResult:
    """Run the paper's bead model on ``scene`` until the beads settle or ``max_time`` passes.

    Parameters
    ----------
    scene : the string, its supports, loads and obstacles; one bead per node (``scene.segments + 1``).
    initial : starting shape: None (a circular arc of the string's length below the chord), an
        ``(N+1, 2)`` array in the scene's units, or a result with ``.nodes`` (an :class:`~eqopt.Equilibrium`
        or :class:`DynamicsResult`).  The beads start at rest.
    options : :class:`~eqopt.dynamics.DynamicsOptions` (default options if None).
    max_time : time cap (non-dimensional); default ``options.max_time``.
    record : keep the decimated trajectory (every ``options.record_interval``).
    monitor : optional callable ``monitor(state)`` called at every check with the :class:`BeadState`.
    """
    options, cap = options_and_cap(options, max_time, "max_time")
    wall = time.perf_counter()
    state = BeadState(scene, options, initial)
    out = state.run(cap, record=record, monitor=monitor)
    return _result(state, out, time.perf_counter() - wall)


def options_and_cap(options, cap, name: str) -> tuple[DynamicsOptions, float]:
    """Validated options (default if None) and time cap (default ``options.max_time``); ``name`` is the
    caller's name of the cap, for the error message."""
    options = DynamicsOptions() if options is None else options
    if not isinstance(options, DynamicsOptions):
        raise DynamicsError("options", options, "must be a DynamicsOptions")
    value = options.max_time if cap is None else cap
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise DynamicsError(name, cap, "must be a positive finite number")
    return options, float(value)


def _result(state: BeadState, out: dict, wall: float, **extra) -> DynamicsResult:
    return DynamicsResult(scene=state.scene, options=state.opt, nodes=state.nodes(), velocities=state.V.copy(),
                          settled=out["settled"], settle_time=out["settle_time"], time=state.t, steps=state.steps,
                          wall_time=wall, dt=state.dt, times=out["times"], trajectory=out["trajectory"],
                          history_time=out["history_time"], kinetic_energy=out["kinetic_energy"],
                          max_velocity=out["max_velocity"], depth_history=out["depth_history"],
                          max_strain=state.max_strain(), contacts=state.n_contacts,
                          penetration=state.penetration * state.x0, extra=dict(extra),
                          rest_growth=out.get("rest_growth"), escapes=tuple(out.get("escapes", ())))
