"""A planar mooring system: points (fixed anchors and fairleads, free connection points with clump weights or
buoys) joined by multi-segment lines; the free points' positions are found by Newton on their force balance.

Coordinates: x horizontal, z up (the sea surface at z = 0 by convention only; nothing here depends on it);
the seabed (optional) is the line z = -depth + tan(slope) x.  A line runs from its ``start`` point (its end A:
the anchor end, where it may rest on the seabed) to its ``end`` point (end B); each is solved in its own frame
by :func:`eqopt.mooring.catenary` (one segment without point loads: every profile kind) or
:func:`eqopt.mooring.multisegment`.  The Jacobian of the free points' force balance is assembled from the lines'
exact end stiffness matrices (MoorPy's 4x4 ``K``), so the Newton iteration converges quadratically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._solve import CatenaryError
from .catenary import catenary
from .multiline import FRICTION_CONVENTIONS, ON_SEABED_RTOL, check_friction, multisegment
from .segments import LineSpec, line_spec
from ..constraints.validation import number

__all__ = ["MooringPoint", "MooringLine", "MooringSystem", "SystemResult", "make_system", "solve_system"]

#: force balance accepted at this fraction of the largest line tension (round-off of the line solves)
BALANCE_RTOL = 1e-9
#: largest move of a free point per Newton step, as a fraction of the shortest line attached to it
STEP_FRACTION = 0.2


@dataclass(frozen=True)
class MooringPoint:
    name: str
    position: tuple            # (x, z) [m]; the start of the iteration for a free point
    fixed: bool = True
    weight: float = 0.0        # clump weight in water [N]
    buoyancy: float = 0.0      # buoy's net lift [N]


@dataclass(frozen=True)
class MooringLine:
    name: str
    start: str                 # point name at end A
    end: str                   # point name at end B
    spec: LineSpec


@dataclass(frozen=True)
class MooringSystem:
    points: tuple
    lines: tuple
    depth: float | None = None     # seabed z = -depth + tan(slope) x; None: no seabed
    slope: float = 0.0             # degrees
    friction: float = 0.0          # Coulomb CB on the seabed
    convention: str = "toward_anchor"
    prefix: str = field(default="", compare=False)     # prefix of the names in error messages

    def __post_init__(self):
        pre = f"{self.prefix}." if self.prefix else ""
        names = [p.name for p in self.points]
        for i, n in enumerate(names):
            if names.index(n) != i:
                raise ValueError(f"{pre}points[{i}].name={n!r} is used twice")
        if self.depth is None and self.friction != 0.0:
            raise ValueError(f"{pre}seabed.friction={self.friction!r} given without a seabed ({pre}seabed.depth): "
                             "friction without a seabed")
        if self.depth is None and self.slope != 0.0:
            raise ValueError(f"{pre}seabed.slope={self.slope!r} given without a seabed ({pre}seabed.depth)")
        if self.convention not in FRICTION_CONVENTIONS:
            raise ValueError(f"{pre}seabed.friction_convention must be one of {FRICTION_CONVENTIONS}, got "
                             f"{self.convention!r}")
        attached = {n: [] for n in names}
        for k, ln in enumerate(self.lines):
            for role in ("start", "end"):
                n = getattr(ln, role)
                if n not in attached:
                    raise ValueError(f"{pre}lines[{k}].{role}={n!r} is not a point (points: {names}): the line does "
                                     "not connect")
                attached[n].append(k)
            if ln.start == ln.end:
                raise ValueError(f"{pre}lines[{k}]: start and end are both {ln.start!r}")
        for i, p in enumerate(self.points):
            if not attached[p.name]:
                raise ValueError(f"{pre}points[{i}] ({p.name!r}) is not attached to any line")
            if not p.fixed and len(attached[p.name]) < 2:
                raise ValueError(f"{pre}points[{i}] ({p.name!r}) is free but attached to one line only: a dangling "
                                 "end has no determinate position (fix it, or attach a second line)")
        # every group of free points must hang from a fixed point
        reach = {p.name for p in self.points if p.fixed}
        changed = True
        while changed:
            changed = False
            for ln in self.lines:
                if (ln.start in reach) != (ln.end in reach):
                    reach |= {ln.start, ln.end}
                    changed = True
        lost = [p.name for p in self.points if p.name not in reach]
        if lost:
            raise ValueError(f"{pre}points {lost} do not connect to any fixed point through the lines")
        if self.depth is not None:
            for i, p in enumerate(self.points):
                if p.position[1] < self.seabed_z(p.position[0]) - 1e-9 * max(1.0, abs(self.depth)):
                    raise ValueError(f"{pre}points[{i}].position={list(p.position)} lies below the seabed")
            if self.friction > 0.0:
                for ln in self.lines:
                    on = [_on_seabed(self, self.point(n).position, ln.spec.length) for n in (ln.start, ln.end)]
                    if on[0] or on[1]:
                        check_friction(ln.spec, self.friction, at_end=not on[0])

    def seabed_z(self, x: float) -> float:
        return -self.depth + math.tan(math.radians(self.slope)) * x

    def point(self, name: str) -> MooringPoint:
        return next(p for p in self.points if p.name == name)


@dataclass
class LineState:
    """One solved line in the global frame: forces of the line on its ends and its 4x4 stiffness
    -d(fA, fB)/d(rA, rB) (columns xA, zA, xB, zB)."""
    fA: np.ndarray
    fB: np.ndarray
    K: np.ndarray
    info: dict
    sign: float        # +1 if the line runs towards +x from the end it was solved from, else -1
    origin: tuple = (0.0, 0.0)   # position of the end it was solved from (its frame's end A)
    spec: LineSpec | None = None  # the line as solved (reversed if solved from its end point)
    reversed: bool = False        # solved from its end point (it rests on the seabed there)


@dataclass
class SystemResult:
    system: MooringSystem
    positions: dict                      # point name -> (x, z)
    lines: dict                          # line name -> LineState
    iterations: int
    residual: float                      # largest force imbalance at a free point [N]
    point_forces: dict = field(default_factory=dict)   # fixed point name -> force of the lines on it (x, z)
    #: fixed point name -> 2x2 stiffness -d(force of the lines on it)/d(its position) with the free points
    #: re-balancing (condensed); for every fixed point not resting on the seabed
    stiffness: dict = field(default_factory=dict)


def _on_seabed(system: MooringSystem, r, L: float) -> bool:
    return system.depth is not None and r[1] - system.seabed_z(r[0]) <= ON_SEABED_RTOL * L


def _reversed(spec: LineSpec) -> LineSpec:
    n = len(spec.segments)
    pts = [dict(joint=n - p.joint, weight=p.weight, buoyancy=p.buoyancy, name=p.name) for p in spec.points]
    return line_spec(spec.segments[::-1], pts, field=spec.field)


def _solve_line(system: MooringSystem, line: MooringLine, rA, rB, guess, nodes):
    """One line between positions rA (its start) and rB; a line resting on the seabed at its end only is solved
    from that end (its anchor end) and mapped back."""
    L = line.spec.length
    if _on_seabed(system, rB, L) and not _on_seabed(system, rA, L):
        st = _solve_frame(system, _reversed(line.spec), rB, rA, guess, nodes)
        swap = [2, 3, 0, 1]     # (elementwise: the blocks of a line resting on the seabed are NaN)
        return LineState(st.fB, st.fA, st.K[np.ix_(swap, swap)], st.info, st.sign, st.origin, st.spec,
                         reversed=True)
    return _solve_frame(system, line.spec, rA, rB, guess, nodes)


def _solve_frame(system: MooringSystem, spec: LineSpec, rA, rB, guess, nodes):
    dx, dz = rB[0] - rA[0], rB[1] - rA[1]
    sgn = 1.0 if dx >= 0.0 else -1.0
    XF = abs(dx)
    kw = dict(HF0=guess[0], VF0=guess[1], nNodes=nodes, friction=system.convention)
    simple = system.depth is not None and len(spec.segments) == 1 and not spec.points
    if system.depth is None:
        out = multisegment(XF, dz, spec.segments, spec.points, seabed=False, **kw)
    else:
        alpha = math.degrees(math.atan(sgn * math.tan(math.radians(system.slope))))
        CB = system.friction if _on_seabed(system, rA, spec.length) else -(rA[1] - system.seabed_z(rA[0]))
        if simple:
            s = spec.segments[0]
            out = catenary(XF, dz, s.length, s.EA, s.weight, CB=CB, alpha=alpha, **kw)
        else:
            out = multisegment(XF, dz, spec.segments, spec.points, CB=CB, alpha=alpha, **kw)
    fAH, fAV, fBH, fBV, info = out
    if simple:
        K = np.array(info["K"], dtype=float)
    else:
        KB = info["stiffnessB"]
        if info["touchdown"] is None:
            K = np.block([[KB, -KB], [-KB, KB]])
        else:       # resting on the seabed at A: only B's stiffness (A is an anchor)
            K = np.full((4, 4), np.nan)
            K[2:, 2:] = KB
    S = np.array([sgn, 1.0, sgn, 1.0])
    return LineState(np.array([sgn * fAH, fAV]), np.array([sgn * fBH, fBV]), K * np.outer(S, S), info, sgn,
                     (float(rA[0]), float(rA[1])), spec)


def solve_system(system: MooringSystem, *, max_iter: int = 50, nodes: int = 0) -> SystemResult:
    """Positions of the free points where every free point is in balance: the lines' end forces plus its own
    net weight sum to zero.  Damped Newton from the given positions, each step at most STEP_FRACTION of the
    shortest line at the point; raises :class:`CatenaryError` if it does not converge."""
    free = [p for p in system.points if not p.fixed]
    index = {p.name: i for i, p in enumerate(free)}
    pos = {p.name: np.array(p.position, dtype=float) for p in system.points}
    guesses = {ln.name: (0.0, 0.0) for ln in system.lines}
    shortest = {p.name: min(ln.spec.length for ln in system.lines if p.name in (ln.start, ln.end)) for p in free}

    def assemble(pos):
        states = {}
        R = np.zeros(2 * len(free))
        J = np.zeros((2 * len(free), 2 * len(free)))
        for p in free:
            R[2 * index[p.name] + 1] -= p.weight - p.buoyancy
        for ln in system.lines:
            try:
                st = _solve_line(system, ln, pos[ln.start], pos[ln.end], guesses[ln.name], 0)
            except (CatenaryError, ValueError) as exc:
                where = (f"line {ln.name!r} from {ln.start!r} at ({pos[ln.start][0]:.6g}, {pos[ln.start][1]:.6g}) "
                         f"to {ln.end!r} at ({pos[ln.end][0]:.6g}, {pos[ln.end][1]:.6g})")
                raise type(exc)(f"{where}: {exc}") from None
            states[ln.name] = st
            ends = [(ln.start, st.fA, 0), (ln.end, st.fB, 2)]
            for name, f, row in ends:
                if name not in index:
                    continue
                i = 2 * index[name]
                R[i:i + 2] += f
                for other, _, col in ends:
                    if other in index:
                        j = 2 * index[other]
                        block = -st.K[row:row + 2, col:col + 2]
                        if not np.all(np.isfinite(block)):
                            raise CatenaryError(f"line {ln.name!r}: its end at the free point {name!r} rests on "
                                                "the seabed; a free point on the seabed is not modelled")
                        J[i:i + 2, j:j + 2] += block
        return R, J, states

    def scale_of(states):
        return max(max(np.hypot(*s.fA), np.hypot(*s.fB)) for s in states.values())

    R, J, states = assemble(pos)
    it = 0
    for it in range(1, max_iter + 1):
        scale = scale_of(states)
        if np.max(np.abs(R), initial=0.0) <= BALANCE_RTOL * scale:
            break
        try:
            d = -np.linalg.solve(J, R)
        except np.linalg.LinAlgError:
            where = ", ".join(f"{p.name} at ({pos[p.name][0]:.6g}, {pos[p.name][1]:.6g})" for p in free)
            raise CatenaryError(f"the free points' stiffness matrix is singular at Newton step {it} ({where}): a "
                                "point with no stiffness in some direction - lines gone slack, or a point pulled "
                                "onto the seabed (not modelled); check the loads or start closer") from None
        cap = min(STEP_FRACTION * shortest[p.name] / max(np.hypot(*d[2 * index[p.name]:2 * index[p.name] + 2]),
                                                          1e-300) for p in free)
        t = min(1.0, cap)
        f0 = np.linalg.norm(R)
        for _ in range(30):
            trial = dict(pos)
            for p in free:
                i = 2 * index[p.name]
                trial[p.name] = pos[p.name] + t * d[i:i + 2]
            try:
                Rn, Jn, sn = assemble(trial)
            except (CatenaryError, ValueError):
                t *= 0.5
                continue
            if np.linalg.norm(Rn) < (1.0 - 1e-4 * t) * f0 or np.linalg.norm(Rn) <= BALANCE_RTOL * scale_of(sn):
                break
            t *= 0.5
        else:
            raise CatenaryError(f"the free points' Newton iteration stalled after {it} steps (force imbalance "
                                f"{f0:.3e} N); give starting positions closer to the equilibrium")
        pos, R, J, states = trial, Rn, Jn, sn
        for ln in system.lines:
            guesses[ln.name] = (states[ln.name].info["HF"], states[ln.name].info["VF"])
    res = float(np.max(np.abs(R), initial=0.0))
    if res > BALANCE_RTOL * scale_of(states):
        raise CatenaryError(f"the free points are not in balance after {max_iter} Newton steps (imbalance "
                            f"{res:.3e} N)")
    if nodes:
        states = {ln.name: _solve_line(system, ln, pos[ln.start], pos[ln.end], guesses[ln.name], nodes)
                  for ln in system.lines}
    forces = {}
    for ln in system.lines:
        st = states[ln.name]
        for name, f in ((ln.start, st.fA), (ln.end, st.fB)):
            if system.point(name).fixed:
                forces[name] = forces.get(name, np.zeros(2)) + f
    stiff = _condensed_stiffness(system, states, pos)
    return SystemResult(system, {k: tuple(map(float, v)) for k, v in pos.items()}, states, it, res, forces, stiff)


def _condensed_stiffness(system: MooringSystem, states, pos):
    """K_ff - K_fu K_uu^-1 K_uf per fixed point f (u: the free points), from the lines' 4x4 blocks: the
    stiffness a fairlead feels when the free points move to stay in balance."""
    names = [p.name for p in system.points]
    at = {n: 2 * i for i, n in enumerate(names)}
    K = np.zeros((2 * len(names), 2 * len(names)))
    for ln in system.lines:
        K4 = states[ln.name].K
        for a, ra in ((ln.start, 0), (ln.end, 2)):
            for b, rb in ((ln.start, 0), (ln.end, 2)):
                K[at[a]:at[a] + 2, at[b]:at[b] + 2] += K4[ra:ra + 2, rb:rb + 2]
    u = [i for p in system.points if not p.fixed for i in (at[p.name], at[p.name] + 1)]
    out = {}
    for p in system.points:
        if not p.fixed or _on_seabed(system, pos[p.name], 1.0):
            continue
        f = [at[p.name], at[p.name] + 1]
        Kff = K[np.ix_(f, f)]
        if u:
            Kfu, Kuf, Kuu = K[np.ix_(f, u)], K[np.ix_(u, f)], K[np.ix_(u, u)]
            if not (np.all(np.isfinite(Kfu)) and np.all(np.isfinite(Kuu))):
                continue
            Kff = Kff - Kfu @ np.linalg.solve(Kuu, Kuf)
        if np.all(np.isfinite(Kff)):
            out[p.name] = Kff
    return out


def make_system(points, lines, *, depth=None, slope=0.0, friction=0.0, convention="toward_anchor",
                field: str = "") -> MooringSystem:
    """Build and validate a system from plain data: ``points`` dicts (name, position [x, z], fixed, weight,
    buoyancy), ``lines`` dicts (name, start, end, segments, points); names in errors are prefixed by
    ``field``."""
    pre = f"{field}." if field else ""
    pts = []
    for i, p in enumerate(points):
        f = f"{pre}points[{i}]"
        if "name" not in p or "position" not in p:
            raise ValueError(f"{f}: needs a name and a position [x, z]")
        pos = p["position"]
        if len(pos) != 2:
            raise ValueError(f"{f}.position must be [x, z], got {pos!r}")
        fixed = p.get("fixed", True)
        if not isinstance(fixed, bool):
            raise ValueError(f"{f}.fixed must be true or false, got {fixed!r}")
        pts.append(MooringPoint(str(p["name"]), (number(f"{f}.position[0]", pos[0]),
                                                 number(f"{f}.position[1]", pos[1])), fixed,
                                number(f"{f}.weight", p.get("weight", 0.0), nonneg=True),
                                number(f"{f}.buoyancy", p.get("buoyancy", 0.0), nonneg=True)))
    lns = []
    for k, ln in enumerate(lines):
        f = f"{pre}lines[{k}]"
        for key in ("start", "end", "segments"):
            if key not in ln:
                raise ValueError(f"{f}.{key} is missing")
        lns.append(MooringLine(str(ln.get("name", f"line {k + 1}")), ln["start"], ln["end"],
                               line_spec(ln["segments"], ln.get("points", ()), field=f)))
    if depth is not None:
        depth = number(f"{pre}seabed.depth", depth)
    return MooringSystem(tuple(pts), tuple(lns), depth, number(f"{pre}seabed.slope", slope),
                         number(f"{pre}seabed.friction", friction, nonneg=True), convention, prefix=field)
