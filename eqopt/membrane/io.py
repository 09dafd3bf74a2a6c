"""TOML scenes for membranes and JSON results (no eval, no pickle).

A scene file (everything in a ``[membrane]`` table - that table is how ``eqopt solve`` tells a membrane
scene from a string scene; the same keys at the top level are also read by :func:`load_scene`)::

    [membrane]
    name = "mylar balloon"
    segments = 100                 # N, optional (default 100)
    ground = 0.0                   # optional: a rigid floor z >= ground

    [membrane.pattern]
    kind = "disc"                  # disc (a) | annulus (inner, outer) | sphere (R) | spherical_cap (R, angle)
    a = 1.0                        # | capsule (R, length) | table (s = [...], R0 = [...], piecewise linear)
                                   # | sewn: [membrane.pattern.top], [membrane.pattern.bottom], each a pattern
    [membrane.start]               # node 0, the top
    support = "pole"               # pole (z optional) | clamped (r, z) | free | seam (z)
    [membrane.end]
    support = "seam"
    z = 0.0

    [membrane.load]                # all optional, default 0 [N/m^2]
    pressure = 1.0
    weight = 0.0
    snow = 0.0

Every error is a ValueError naming the file, the table and the key.  Built-in scenes live in
``eqopt/membrane/examples/`` (``load_scene("mylar")``).
"""

from __future__ import annotations

import json
import math
import os
import tomllib

import numpy as np

from .scene import Clamped, Free, Membrane, Pattern, Pole, Seam

__all__ = ["load_scene", "scene_from_dict", "result_to_dict", "write_result", "EXAMPLES", "is_membrane_scene"]

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "examples")
_PATTERN_KEYS = {"disc": ("a",), "annulus": ("inner", "outer"), "sphere": ("R",), "spherical_cap": ("R", "angle"),
                 "capsule": ("R", "length"), "table": ("s", "R0"), "sewn": ("top", "bottom")}
_SUPPORT_KEYS = {"pole": ("z",), "clamped": ("r", "z"), "free": (), "seam": ("z",)}
MAX_BYTES = 1 << 20


def _keys(where: str, table: dict, allowed) -> None:
    extra = sorted(set(table) - set(allowed))
    if extra:
        raise ValueError(f"{where}: unknown key(s) {extra}; allowed: {sorted(allowed)}")


def _pattern(where: str, t) -> Pattern:
    if not isinstance(t, dict) or "kind" not in t:
        raise ValueError(f"{where}[pattern]: a table with kind = one of {sorted(_PATTERN_KEYS)} is required")
    kind = t["kind"]
    if kind not in _PATTERN_KEYS:
        raise ValueError(f"{where}[pattern].kind = {kind!r}: expected one of {sorted(_PATTERN_KEYS)}")
    _keys(f"{where}[pattern]", t, ("kind",) + _PATTERN_KEYS[kind])
    missing = [k for k in _PATTERN_KEYS[kind] if k not in t]
    if missing:
        raise ValueError(f"{where}[pattern] ({kind}): missing {missing}")
    if kind == "sewn":
        return Pattern.sewn(_pattern(f"{where}[pattern.top]", t["top"]), _pattern(f"{where}[pattern.bottom]", t["bottom"]))
    if kind == "table":
        try:
            s, R = np.asarray(t["s"], dtype=float), np.asarray(t["R0"], dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{where}[pattern]: s and R0 must be arrays of numbers") from None
        if s.ndim != 1 or s.shape != R.shape or s.size < 2 or not np.all(np.isfinite(s)) or s[0] != 0.0 \
                or np.any(np.diff(s) <= 0):
            raise ValueError(f"{where}[pattern]: s must start at 0 and increase, with one R0 per s")
        if not np.all(np.isfinite(R)) or np.any(R < 0):
            k = int(np.flatnonzero(~(np.isfinite(R) & (R >= 0)))[0])
            raise ValueError(f"{where}[pattern].R0[{k}] = {float(R[k])!r} at s = {s[k]:g}: must be finite and >= 0")
        return Pattern(float(s[-1]), lambda x, s=s, R=R: np.interp(x, s, R), name="table")
    args = [t[k] for k in _PATTERN_KEYS[kind]]
    return getattr(Pattern, kind)(*args)


def _support(where: str, name: str, t):
    if not isinstance(t, dict) or "support" not in t:
        raise ValueError(f"{where}[{name}]: a table with support = one of {sorted(_SUPPORT_KEYS)} is required")
    kind = t["support"]
    if kind not in _SUPPORT_KEYS:
        raise ValueError(f"{where}[{name}].support = {kind!r}: expected one of {sorted(_SUPPORT_KEYS)}")
    _keys(f"{where}[{name}]", t, ("support",) + _SUPPORT_KEYS[kind])
    if kind == "pole":
        return Pole(t.get("z"))
    if kind == "clamped":
        if "r" not in t:
            raise ValueError(f"{where}[{name}] (clamped): missing r")
        return Clamped(t["r"], t.get("z", 0.0))
    if kind == "free":
        return Free()
    return Seam(t.get("z", 0.0))


def scene_from_dict(data: dict, where: str = "scene") -> tuple[Membrane, int]:
    """(Membrane, segments) from a parsed TOML table (see the module docstring)."""
    if "membrane" in data:
        _keys(where, data, ("membrane",))
        if not isinstance(data["membrane"], dict):
            raise ValueError(f"{where}: membrane must be a table ([membrane])")
        data, where = data["membrane"], f"{where}[membrane]"
    _keys(where, data, ("name", "segments", "pattern", "start", "end", "load", "ground"))
    load = data.get("load", {})
    if not isinstance(load, dict):
        raise ValueError(f"{where}[load] must be a table")
    _keys(f"{where}[load]", load, ("pressure", "weight", "snow"))
    N = data.get("segments", 100)
    if not isinstance(N, int) or isinstance(N, bool) or N < 2:
        raise ValueError(f"{where}: segments must be an integer >= 2, got {N!r}")
    try:
        m = Membrane(_pattern(where, data.get("pattern")), _support(where, "start", data.get("start")),
                     _support(where, "end", data.get("end")), pressure=load.get("pressure", 0.0),
                     weight=load.get("weight", 0.0), snow=load.get("snow", 0.0),
                     name=str(data.get("name", "membrane")), ground=data.get("ground"))
    except ValueError as exc:
        msg = str(exc)
        raise ValueError(msg if msg.startswith(where) else f"{where}: {msg}") from None
    return m, N


def load_scene(path_or_name) -> tuple[Membrane, int]:
    """(Membrane, segments) from a TOML file, or from a built-in example by name (``"mylar"``, ``"dome"``)."""
    p = os.fspath(path_or_name)
    if not os.path.exists(p) and os.path.exists(os.path.join(EXAMPLES, f"{p}.toml")):
        p = os.path.join(EXAMPLES, f"{p}.toml")
    if not os.path.isfile(p):
        raise ValueError(f"no membrane scene file {p!r} (built-in: {sorted(_builtin())})")
    if os.path.getsize(p) > MAX_BYTES:
        raise ValueError(f"{p}: larger than {MAX_BYTES} bytes")
    with open(p, "rb") as fh:
        try:
            data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{p}: not valid TOML: {exc}") from None
    return scene_from_dict(data, where=p)


def is_membrane_scene(path) -> bool:
    """True when ``path`` is a TOML file with a ``[membrane]`` table (how ``eqopt solve`` routes it here)."""
    p = os.fspath(path)
    if not (p.endswith(".toml") and os.path.isfile(p)) or os.path.getsize(p) > MAX_BYTES:
        return False
    try:
        with open(p, "rb") as fh:
            raw = fh.read()
        if b"membrane" not in raw:   # most string scenes: no parse here
            return False
        return isinstance(tomllib.loads(raw.decode("utf-8")).get("membrane"), dict)
    except (OSError, ValueError, RecursionError):   # TOMLDecodeError and UnicodeDecodeError are ValueErrors
        return False   # the string scene reader reports the file's problem (nesting, encoding, syntax)


def _builtin():
    return [f[:-5] for f in os.listdir(EXAMPLES) if f.endswith(".toml")] if os.path.isdir(EXAMPLES) else []


def _clean(a):
    a = np.asarray(a, dtype=float)
    return [None if not math.isfinite(x) else float(x) for x in a.ravel()]


def result_to_dict(res) -> dict:
    """A JSON-ready dict of a :class:`~eqopt.membrane.MembraneResult` (NaN -> null)."""
    return {"name": res.membrane.name, "N": res.N, "status": res.status.value, "message": res.message,
            "radius": res.radius, "height": res.height, "volume": res.volume,
            "wrinkled_fraction": res.wrinkled_fraction, "kinks": [int(k) for k in res.kinks],
            "check": {"passed": bool(res.check.passed), "max_residual": res.check.max_residual,
                      "max_overlength": res.check.max_overlength, "message": res.check.message},
            "nodes": {"s": _clean(res.s), "r": _clean(res.r), "z": _clean(res.z), "R0": _clean(res.R0),
                      "T2": _clean(res.T2), "wrinkled": [bool(w) for w in res.wrinkled],
                      "ground_force": _clean(res.ground_force)},
            "links": {"T": _clean(res.T), "T1": _clean(res.T1), "slack": [bool(x) for x in res.slack]},
            "units": {"length": "m", "T": "N (around the circle)", "T1": "N/m", "T2": "N/m", "volume": "m^3"}}


def write_result(res, path, extra: dict | None = None) -> str:
    """Write :func:`result_to_dict` (plus the ``extra`` entries) as JSON (atomically) and return the path."""
    path = os.fspath(path)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as fh:
        json.dump({**result_to_dict(res), **(extra or {})}, fh, indent=1, allow_nan=False)
    os.replace(tmp, path)
    return path
