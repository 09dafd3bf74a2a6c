"""Scenes: a string, its supports, its loads and what it may touch.

A :class:`Scene` is immutable and validated on construction: bad input raises
:class:`SceneError` (a ``ValueError``) that names the field and the value,
before any solver runs.  Scenes round-trip through TOML files
(:meth:`Scene.from_toml`, :meth:`Scene.to_toml`); no eval, no pickle.

Geometry: the string runs from the support ``(0, 0)`` to ``span = (x0, y0)``
with ``x0 > 0`` and has length ``length`` strictly greater than the chord (inextensible), or any positive
length with a finite axial stiffness ``ea`` (an elastic line may be stretched between its supports).
"""

from __future__ import annotations

import math
import numbers
import tomllib
from pathlib import Path

import numpy as np

from .constraints.obstacles import (OBSTACLE_KINDS as _OBSTACLE_KINDS, Disk, Ground, HalfPlane, Obstacle,
                                    check_ground, check_obstacle, obstacle_keys)
from .constraints.points import check_points
from .constraints.rows import check_constraints
from .constraints.validation import SceneError, items as _items, point as _point, real as _real
from .loads import Load
from .loads.weight import warn_if_unresolved
from .loads.toml import TOML_TERMS

__all__ = ["Scene", "SceneError", "Ground", "HalfPlane", "Disk", "Obstacle"]

#: Least relative slack L/|span| - 1 accepted (inclusive).  A shorter string either cannot reach both
#: supports or is a taut chord up to round-off: the sag of a string that much longer than its chord is
#: ~sqrt(3/8 slack) = 2e-5 of the span and its tension ~1/(8 sag) = 6e3 times the load scale; a smaller
#: slack is below the solvers' tolerance (SOLVER_TOL = 1e-9) on the link-length equations, so it would be
#: round-off of the solve, not a property of the string.
CHORD_SLACK_MIN = 1e-9
#: Round-off allowed on the slack test, so that a length written as ``chord * (1 + 1e-9)`` or
#: ``1 + 1e-9`` passes the inclusive rule whatever its last bit (a few units of double precision).
_SLACK_ROUNDOFF = 8 * 2.0 ** -52
#: Most segments a scene may ask for (memory and solver time grow with N).
MAX_SEGMENTS = 200_000
#: Largest and smallest |length| and |span| coordinates (in the user's units): the solvers square
#: lengths and build k-d trees on them, which overflow near 1e154; rescale the units beyond this.
MAX_COORDINATE = 1e100
MIN_LENGTH = 1e-100
#: Largest scene file read (a scene is a few lines; a huge file is a mistake or an attack).
MAX_SCENE_FILE_BYTES = 16 * 2**20


# ---------------------------------------------------------------------------
# scene
# ---------------------------------------------------------------------------
class Scene:
    """An immutable, validated equilibrium problem for an inextensible string.

    Parameters
    ----------
    length : float
        Arc length L of the string; must exceed the chord ``hypot(x0, y0)`` by at least
        :data:`CHORD_SLACK_MIN` (1e-9) relative: a slacker string is the taut chord to round-off.
    span : (x0, y0)
        Position of the right support (the left one is at the origin), x0 > 0.
    load : Load
        Any non-zero combination of :func:`~eqopt.Gravity`, :func:`~eqopt.Bridge`,
        :func:`~eqopt.Wind`, :func:`~eqopt.Pressure`, :func:`~eqopt.Weight` and
        :func:`~eqopt.SlopeLoad` (see :mod:`eqopt.loads`).
    segments : int
        Number N of equal links in the discretisation (>= 2).
    ground : Obstacle, optional
        The ground: usually a line (see :func:`Ground`), the string stays above it; any obstacle
        kind may play the ground (it is listed first in :attr:`all_obstacles` and drawn as the
        ground; the continuum method handles a ground line only).
    obstacles : sequence of Obstacle (or one of them)
        Further rigid obstacles: :class:`HalfPlane`, :class:`Disk` or any kind registered with
        :func:`~eqopt.register_obstacle` (see :mod:`eqopt.constraints.obstacle_base`).
    ea : float, optional
        Axial stiffness EA of the line, a force (tension per unit strain), the same for every link;
        None (the default) is an inextensible string.  An elastic link stretches under tension,
        ``|d_j| = l (1 + T_j / EA)``, and goes slack (``T_j = 0``, ``|d_j| <= l``) rather than take
        compression; a line shorter than its chord is then valid.  EA -> infinity recovers the
        inextensible string.
    constraints : sequence of ConstraintRows (or one of them)
        Further constraint rows of user row kinds (:mod:`eqopt.constraints.rows`, registered with
        :func:`~eqopt.constraints.register_row_kind`), e.g. a bound on the sag.
    points : sequence of FreePoint (or one of them)
        Extra unknowns: free points with their own loads (:mod:`eqopt.constraints.points`, e.g.
        :class:`~eqopt.constraints.PointMass`), tied to the string by constraint rows that refer to
        point ``m`` as node ``N + 1 + m`` (:func:`~eqopt.constraints.point_node`).
    self_contact : bool
        Enforce non-penetration of the string with itself.  It is added lazily,
        only for pairs of links that come close, so it costs nothing where no
        contact can occur.  With ``False`` a self-crossing result fails the
        independent check instead.
    name : str
        A label used in outputs.
    """

    __slots__ = ("length", "span", "load", "segments", "ground", "obstacles", "self_contact", "name", "ea",
                 "constraints", "points")

    def __init__(self, length, span=(1.0, 0.0), load=None, *, segments=100, ground=None, obstacles=(),
                 self_contact=True, name="scene", ea=None, constraints=(), points=(), **unknown):
        if unknown:
            key = sorted(unknown)[0]
            raise SceneError(key, unknown[key], "unknown scene option; known options are "
                             "length, span, load, segments, ground, obstacles, self_contact, name, ea, constraints, points")
        length = _real("length", length)
        x0, y0 = _point("span", span)
        if x0 <= 0.0:
            raise SceneError("span[0] (x0)", x0, "the right support must lie to the right of the left one, x0 > 0")
        for label, v in (("length", length), ("span[0] (x0)", x0), ("span[1] (y0)", y0)):
            if abs(v) > MAX_COORDINATE:
                raise SceneError(label, v, f"must be at most {MAX_COORDINATE:g} in magnitude; rescale the units")
        if x0 < MIN_LENGTH:
            raise SceneError("span[0] (x0)", x0, f"must be at least {MIN_LENGTH:g}; rescale the units")
        chord = math.hypot(x0, y0)
        slack = (length - chord) / chord
        if ea is not None:
            ea = _real("ea", ea)
            if not ea > 0.0:
                raise SceneError("ea", ea, "the axial stiffness EA must be a positive force (None: inextensible)")
            if not length > 0.0:
                raise SceneError("length", length, "must be positive")
        if ea is None and not slack >= CHORD_SLACK_MIN - _SLACK_ROUNDOFF:
            what = "not longer than the chord" if slack <= 0 else f"only {slack:.3g} longer, relative"
            least = chord * (1 + CHORD_SLACK_MIN)
            raise SceneError("length", length, f"must be greater than the chord |span| = {chord:.12g} by at least "
                                               f"{CHORD_SLACK_MIN:g} relative, L >= {least:.12g} (this one is "
                                               f"{what}): a slacker string is the taut chord to round-off")
        if not isinstance(load, Load):
            raise SceneError("load", load, "must be an eqopt Load, e.g. Gravity(1) - Pressure(0.8)")
        if load.is_zero:
            raise SceneError("load", load, "is identically zero; a string needs some load to take a shape")
        if isinstance(segments, bool) or not isinstance(segments, numbers.Integral):
            raise SceneError("segments", segments, "must be an integer")
        segments = int(segments)
        if segments < 2:
            raise SceneError("segments", segments, "must be at least 2")
        if segments > MAX_SEGMENTS:
            raise SceneError("segments", segments, f"must be at most {MAX_SEGMENTS}")
        if not load.is_slope_only:
            # the discrete model samples g(s) at the nodes and link midpoints (Simpson): those values
            # must be finite, not only the probe points WeightProfile.make checked
            sigma = np.linspace(0.0, 1.0, 2 * segments + 1)
            with np.errstate(all="ignore"):
                dens = np.asarray(load.weight_density(sigma), dtype=float)
            bad = np.flatnonzero(~np.isfinite(dens))
            if bad.size:
                raise SceneError("load", load, f"weight profile is not finite at s/L = {sigma[bad[0]]:.6g} "
                                               f"(sampled at the {segments}-link discretisation)")
            warn_if_unresolved(load, length, segments)
        if ground is not None:
            check_ground(ground)
        obstacles = _items("obstacles", obstacles, Obstacle,   # one obstacle on its own, or a list
                           "must be an obstacle or a list of obstacles such as [Disk((0.5, -0.3), 0.1)]")
        for i, ob in enumerate(obstacles):
            check_obstacle(f"obstacles[{i}]", ob)
        points = check_points(points)
        constraints = check_constraints(constraints, segments, len(points))
        if not isinstance(self_contact, bool):
            raise SceneError("self_contact", self_contact, "must be true or false")
        if not isinstance(name, str):
            raise SceneError("name", name, "must be a string")
        supports = np.array([[0.0, 0.0], [x0, y0]])
        for label, ob in ([("ground", ground)] if ground is not None else []) + \
                [(f"obstacles[{i}]", ob) for i, ob in enumerate(obstacles)]:
            d = ob.signed_distance(supports)
            if np.any(d < -1e-12 * max(1.0, chord)):
                raise SceneError(label, ob, "a support lies inside the obstacle; the string cannot start there")
        for slot, value in (("length", length), ("span", (x0, y0)), ("load", load), ("segments", segments),
                            ("ground", ground), ("obstacles", obstacles), ("self_contact", self_contact),
                            ("name", name), ("ea", ea), ("constraints", constraints),
                            ("points", points)):
            object.__setattr__(self, slot, value)

    # ---- immutability --------------------------------------------------
    def __setattr__(self, key, value):
        raise AttributeError(f"Scene is immutable; use scene.replace({key}=...) to get a modified copy")

    def __delattr__(self, key):
        raise AttributeError("Scene is immutable")

    def __reduce__(self):
        # pickling (process pools, Dask) goes through the validating constructor
        kwargs = {k: getattr(self, k) for k in self.__slots__ if k not in ("length", "span", "load")}
        return (_rebuild_scene, (self.length, self.span, self.load, kwargs))

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed (validated again)."""
        fields = {k: getattr(self, k) for k in self.__slots__}
        for key in changes:
            if key not in fields:
                raise SceneError(key, changes[key], "unknown scene field")
        fields.update(changes)
        length = fields.pop("length")
        span = fields.pop("span")
        load = fields.pop("load")
        return Scene(length, span, load, **fields)

    def __eq__(self, other) -> bool:
        return isinstance(other, Scene) and all(getattr(self, k) == getattr(other, k) for k in self.__slots__)

    def __hash__(self):
        return hash((self.length, self.span, self.load, self.segments))

    def __repr__(self) -> str:
        extra = ""
        if self.ground is not None:
            extra += f", ground={self.ground}"
        if self.obstacles:
            extra += f", obstacles={self.obstacles}"
        if self.ea is not None:
            extra += f", ea={self.ea:g}"
        if self.constraints:
            extra += f", constraints={self.constraints}"
        if self.points:
            extra += f", points={self.points}"
        return (f"Scene(length={self.length:g}, span=({self.x0:g}, {self.y0:g}), load={self.load!r}, "
                f"segments={self.segments}, self_contact={self.self_contact}{extra})")

    # ---- derived quantities -------------------------------------------
    @property
    def x0(self) -> float:
        return self.span[0]

    @property
    def y0(self) -> float:
        return self.span[1]

    @property
    def chord(self) -> float:
        return math.hypot(*self.span)

    @property
    def length_ratio(self) -> float:
        """L / x0, the paper's length parameter."""
        return self.length / self.x0

    @property
    def boundary_slope(self) -> float:
        """alpha_0 = atan(y0 / x0), eq. (9) of the paper."""
        return math.atan2(self.y0, self.x0)

    @property
    def link_length(self) -> float:
        """l = L / N."""
        return self.length / self.segments

    @property
    def all_obstacles(self) -> tuple:
        """The ground (if any) followed by the other obstacles."""
        return ((self.ground,) if self.ground is not None else ()) + self.obstacles

    @property
    def arc(self) -> np.ndarray:
        """Arc length at the N+1 nodes."""
        return np.linspace(0.0, self.length, self.segments + 1)

    def mirrored(self) -> "Scene":
        """The same problem seen from the other support (x -> x0 - x, reversed arc length).

        Only defined for loads without arc-length dependence that is not symmetric;
        array weight profiles are reversed, callable ones are wrapped.
        """
        load = self.load.mirrored()
        # Mirroring about the vertical through x0/2 and shifting so the new left support is the origin:
        # new point = (x0 - x, y - y0) traversed in reverse.
        obs = []
        for ob in self.obstacles:
            obs.append(ob.mirrored(self.x0, self.y0))
        ground = self.ground.mirrored(self.x0, self.y0) if self.ground is not None else None
        rows = [c.mirrored(self.x0, self.y0, self.segments) for c in self.constraints]
        points = [p.mirrored(self.x0, self.y0) for p in self.points]
        return Scene(self.length, (self.x0, -self.y0), load, segments=self.segments, ground=ground,
                     obstacles=obs, self_contact=self.self_contact, name=self.name + " (mirrored)", ea=self.ea,
                     constraints=rows, points=points)

    def scaled(self, length_factor: float, load_factor: float = 1.0) -> "Scene":
        """The same problem in other units: lengths times ``length_factor``, loads times ``load_factor``."""
        a = _real("length_factor", length_factor)
        b = _real("load_factor", load_factor)
        if a <= 0 or b <= 0:
            raise SceneError("length_factor/load_factor", (a, b), "must be positive")
        obs = [ob.scaled(a) for ob in self.obstacles]
        ground = self.ground.scaled(a) if self.ground is not None else None
        return Scene(a * self.length, (a * self.x0, a * self.y0), b * self.load, segments=self.segments,
                     ground=ground, obstacles=obs, self_contact=self.self_contact, name=self.name,
                     ea=None if self.ea is None else a * b * self.ea,   # a force: load per length x length
                     constraints=[c.scaled(a) for c in self.constraints],
                     points=[p.scaled(a, a * b) for p in self.points])    # a point's force: load x length

    # ---- TOML ----------------------------------------------------------
    @classmethod
    def from_toml(cls, path) -> "Scene":
        """Read a scene file (see README, 'Scene files').  Errors name the key and the file."""
        from .files import read_regular_file
        src = str(path)
        try:
            # utf-8-sig: a byte-order mark (some Windows editors write one) is not part of the TOML text
            data = tomllib.loads(read_regular_file(path, MAX_SCENE_FILE_BYTES).decode("utf-8-sig"))
        except FileNotFoundError:
            raise SceneError("file", src, "scene file not found") from None
        except OSError as exc:  # a folder, a FIFO or device, no permission, too large
            raise SceneError("file", src, f"cannot be read as a scene file: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise SceneError("file", src, f"is not UTF-8 text: {exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise SceneError("file", src, f"is not valid TOML: {exc}") from None
        except RecursionError:
            raise SceneError("file", src, "is not a scene file: arrays or tables nested too deeply") from None
        return cls.from_dict(data, source=src)

    @classmethod
    def from_dict(cls, data: dict, *, source: str | None = None) -> "Scene":
        """Build a scene from the TOML table layout (used by :meth:`from_toml`)."""
        known = {"name", "length", "span", "segments", "self_contact", "load", "ground", "obstacle", "ea"}
        for key in data:
            if key not in known:
                raise SceneError(key, data[key], f"unknown key; known keys are {sorted(known)}", source)
        for key in ("length", "span", "load"):
            if key not in data:
                raise SceneError(key, None, "is required", source)
        load_tab = data["load"]
        if not isinstance(load_tab, dict):
            raise SceneError("load", load_tab, "must be a table such as [load] gravity = 1.0", source)
        terms = []
        for key, value in load_tab.items():
            if key not in TOML_TERMS:
                raise SceneError(f"load.{key}", value, f"unknown load; known loads are {sorted(TOML_TERMS)}", source)
            try:
                terms.append(TOML_TERMS[key].from_toml_value(value, f"load.{key}"))
            except ValueError as exc:
                reason = str(exc).removeprefix(f"load.{key} ")
                raise SceneError(f"load.{key}", value, reason, source) from None
        load = Load(terms=terms)

        ground = None
        if "ground" in data:
            tab = data["ground"]
            if not isinstance(tab, dict):
                raise SceneError("ground", tab, "must be a table with height and optional slope", source)
            if "kind" in tab:   # a ground of any obstacle kind: [ground] kind = "...", its fields
                ground = _obstacle_from_table("ground", tab, source)
            else:
                for key in tab:
                    if key not in ("height", "slope"):
                        raise SceneError(f"ground.{key}", tab[key], "unknown key; known keys are height, slope "
                                         "(or kind and the fields of an obstacle kind)", source)
                ground = Ground(_real("ground.height", tab.get("height", 0.0), source=source),
                                _real("ground.slope", tab.get("slope", 0.0), source=source))
        if not isinstance(data.get("obstacle", []), list):
            raise SceneError("obstacle", data["obstacle"], "must be an array of tables: [[obstacle]] kind = ...",
                             source)
        obstacles = [_obstacle_from_table(f"obstacle[{i}]", tab, source)
                     for i, tab in enumerate(data.get("obstacle", []))]
        try:
            return cls(data["length"], data["span"], load, segments=data.get("segments", 100), ground=ground,
                       obstacles=obstacles, self_contact=data.get("self_contact", True),
                       name=data.get("name", Path(source).stem if source else "scene"), ea=data.get("ea"))
        except SceneError as exc:
            if source and exc.source is None:
                raise SceneError(exc.field, exc.value, exc.reason, source) from None
            raise

    def to_dict(self) -> dict:
        """The TOML table layout of this scene (inverse of :meth:`from_dict`)."""
        load: dict = {}
        for term in self.load.terms:
            try:
                if term.toml_key in load:
                    raise ValueError(f"only a single {term.toml_key} term can be written to TOML; "
                                     f"combine them first")
                load[term.toml_key] = term.toml_value()
            except ValueError as exc:
                raise SceneError("load", self.load, str(exc)) from None
        out: dict = {"name": self.name, "length": self.length, "span": list(self.span),
                     "segments": self.segments, "self_contact": self.self_contact, "load": load}
        if self.ground is not None and not isinstance(self.ground, HalfPlane):
            out["ground"] = self.ground.to_dict()       # [ground] kind = "...", its fields
        elif self.ground is not None:
            nx, ny = self.ground.normal
            if ny <= 0:
                raise SceneError("ground", self.ground, "a ground must have an upward normal to be written to TOML")
            slope = -nx / ny
            out["ground"] = {"height": self.ground.point[1] - slope * self.ground.point[0], "slope": slope}
        if self.obstacles:
            out["obstacle"] = [ob.to_dict() for ob in self.obstacles]
        if self.ea is not None:
            out["ea"] = self.ea
        if self.points:
            raise SceneError("points", self.points, "free points cannot be written to a scene file")
        if self.constraints:
            raise SceneError("constraints", self.constraints, "user row kinds cannot be written to a scene file")
        return out

    def to_toml(self, path=None) -> str:
        """Write the scene as TOML (to ``path`` if given) and return the text."""
        text = _dump_toml(self.to_dict())
        if path is not None:
            from .files import atomic_write_text
            target = Path(path)
            if target.is_dir():
                raise SceneError("path", str(path), f"is a folder; give a file name such as {target / 'scene.toml'}")
            if not target.parent.is_dir():
                raise SceneError("path", str(path), f"cannot be written: the folder {target.parent} does not exist")
            try:
                atomic_write_text(target, text)
            except OSError as exc:
                raise SceneError("path", str(path), f"cannot be written: {exc.strerror or exc}") from None
        return text


def _rebuild_scene(length, span, load, kwargs) -> Scene:
    return Scene(length, span, load, **kwargs)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):
        return repr(float(v))
    if isinstance(v, str):  # a TOML basic string: escape backslash, quote and every control character
        return '"' + "".join(_TOML_ESCAPES.get(c) or (f"\\u{ord(c):04x}" if ord(c) < 32 or ord(c) == 127 else c)
                             for c in v) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table (a load with options: snow = {intensity = 0.3, shedding = [...]})
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {v!r} to TOML")


_TOML_ESCAPES = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\t": "\\t", "\r": "\\r", "\b": "\\b", "\f": "\\f"}


def _dump_toml(data: dict) -> str:
    lines = []
    tables = []
    arrays = []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, tab in tables:
        lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in tab.items()]
    for k, items in arrays:
        for tab in items:
            lines += ["", f"[[{k}]]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in tab.items()]
    return "\n".join(lines) + "\n"


def builtin_scene(name: str = "tent") -> Scene:
    """Built-in example scenes shipped with eqopt (``eqopt/examples/NAME.toml``); ``name`` is a name from
    :func:`builtin_names`, never a path."""
    if not isinstance(name, str) or name not in builtin_names():
        raise SceneError("example", name, f"no such built-in scene (a name, not a path); available: "
                         f"{builtin_names()}")
    path = Path(__file__).parent / "examples" / f"{name}.toml"
    return Scene.from_toml(path)


def builtin_names() -> list[str]:
    return sorted(p.stem for p in (Path(__file__).parent / "examples").glob("*.toml"))


def _obstacle_from_table(label: str, tab, source) -> Obstacle:
    """An obstacle from its TOML table ``kind = "...", <fields>`` (any kind in OBSTACLE_KINDS)."""
    if not isinstance(tab, dict) or tab.get("kind") not in _OBSTACLE_KINDS:
        raise SceneError(f"{label}.kind", tab.get("kind") if isinstance(tab, dict) else tab,
                         f"must be one of {sorted(_OBSTACLE_KINDS)}", source)
    kind = tab["kind"]
    args = {k: v for k, v in tab.items() if k != "kind"}
    allowed = obstacle_keys(kind)
    for key in args:
        if key not in allowed:
            raise SceneError(f"{label}.{key}", args[key], f"unknown key for a {kind}; known keys are {sorted(allowed)}",
                             source)
    try:
        return _OBSTACLE_KINDS[kind](**args)
    except TypeError as exc:
        raise SceneError(label, tab, f"incomplete {kind}: {exc}", source) from None
    except SceneError as exc:
        raise SceneError(f"{label}.{exc.field.split('.')[-1]}", exc.value, exc.reason, source) from None
