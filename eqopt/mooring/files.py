"""Mooring files (TOML, a ``[mooring]`` table; the format is in docs/mooring.md, "Mooring files") and the
engineer's report of a solved system as plain data.

Reading validates everything before any solve: errors name the key as it is written in the file
(``mooring.lines[0].segments[1].EA``) and the value.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np

from ..files import read_regular_file
from .segments import check_keys
from .system import SystemResult, make_system, solve_system

__all__ = ["read_mooring", "is_mooring_file", "MooringFile", "solve_file", "report"]

#: a mooring file is small; anything larger is not one
MAX_MOORING_FILE_BYTES = 4 * 2**20

_TOP = {"name", "nodes", "seabed", "points", "lines"}
_SEABED = {"depth", "slope", "friction", "friction_convention"}
_POINT = {"name", "position", "fixed", "weight", "buoyancy"}
_LINE = {"name", "start", "end", "segments", "points"}


class MooringFile:
    """A read mooring file: the validated system, its name and the number of profile nodes to report."""

    def __init__(self, system, name: str, nodes: int, source: str):
        self.system, self.name, self.nodes, self.source = system, name, nodes, source


def _load(path) -> dict:
    src = str(path)
    try:
        return tomllib.loads(read_regular_file(path, MAX_MOORING_FILE_BYTES).decode("utf-8-sig"))
    except FileNotFoundError:
        raise ValueError(f"file {src!r}: not found") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"file {src!r}: is not UTF-8 text: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"file {src!r}: is not valid TOML: {exc}") from None


def is_mooring_file(path) -> bool:
    """Whether ``path`` is a TOML file with a ``[mooring]`` table (False for anything unreadable)."""
    try:
        return isinstance(_load(path).get("mooring"), dict)
    except (ValueError, OSError, RecursionError):
        return False


def _array(field: str, value):
    if not isinstance(value, list):
        raise ValueError(f"{field} must be an array of tables ([[{field}]]), got {value!r}")
    return value


def read_mooring(path) -> MooringFile:
    """Read and validate a mooring file (no solve)."""
    data = _load(path)
    if "mooring" not in data:
        raise ValueError(f"file {str(path)!r}: no [mooring] table (a mooring file starts with [mooring])")
    extra = sorted(set(data) - {"mooring"})
    if extra:
        raise ValueError(f"file {str(path)!r}: unknown top-level key(s) {extra} beside [mooring]")
    m = data["mooring"]
    check_keys("mooring", m, _TOP)
    for key in ("points", "lines"):
        if key not in m:
            raise ValueError(f"mooring.{key} is missing: a mooring file needs [[mooring.points]] and "
                             "[[mooring.lines]]")
    points = _array("mooring.points", m["points"])
    lines = _array("mooring.lines", m["lines"])
    for i, p in enumerate(points):
        check_keys(f"mooring.points[{i}]", p, _POINT)
    for k, ln in enumerate(lines):
        check_keys(f"mooring.lines[{k}]", ln, _LINE)
        _array(f"mooring.lines[{k}].segments", ln.get("segments", []))
        _array(f"mooring.lines[{k}].points", ln.get("points", []))
    seabed = m.get("seabed")
    kw = {}
    if seabed is not None:
        check_keys("mooring.seabed", seabed, _SEABED)
        if "depth" not in seabed:
            raise ValueError("mooring.seabed.depth is missing (the seabed lies at z = -depth under x = 0)")
        kw = dict(depth=seabed["depth"], slope=seabed.get("slope", 0.0), friction=seabed.get("friction", 0.0),
                  convention=seabed.get("friction_convention", "toward_anchor"))
    nodes = m.get("nodes", 50)
    if isinstance(nodes, bool) or not isinstance(nodes, int) or nodes < 2:
        raise ValueError(f"mooring.nodes must be an integer >= 2, got {nodes!r}")
    name = m.get("name", "mooring")
    if not isinstance(name, str):
        raise ValueError(f"mooring.name must be a string, got {name!r}")
    system = make_system(points, lines, field="mooring", **kw)
    return MooringFile(system, name, nodes, str(path))


def solve_file(path) -> tuple[MooringFile, SystemResult]:
    mf = read_mooring(path)
    return mf, solve_system(mf.system, nodes=mf.nodes)


def _f(v):
    v = float(v)
    return v if math.isfinite(v) else None


def report(mf: MooringFile, res: SystemResult) -> dict:
    """The engineer's outputs as plain data: per line the end forces in the global frame and MoorPy's line-frame
    HF, VF, HA, VA (tension components at end B and end A), LBot, touchdown, largest tension, fairlead stiffness
    d(HF, VF)/d(XF, ZF), per-segment length, grounded length, stretch and end tensions, the friction range;
    the free points' positions; the fixed points' loads and, for those off the seabed, the system's stiffness
    there (the free points re-balancing)."""
    sysm = res.system
    out = {"name": mf.name, "source": mf.source, "iterations": res.iterations, "imbalance_N": res.residual,
           "seabed": None if sysm.depth is None else {"depth": sysm.depth, "slope_deg": sysm.slope,
                                                       "friction": sysm.friction,
                                                       "friction_convention": sysm.convention},
           "points": [], "lines": []}
    for p in sysm.points:
        x, z = res.positions[p.name]
        row = {"name": p.name, "fixed": p.fixed, "x": x, "z": z, "weight": p.weight, "buoyancy": p.buoyancy}
        if p.fixed:
            f = res.point_forces.get(p.name, np.zeros(2))
            row.update(force_x=_f(f[0]), force_z=_f(f[1]))
            if p.name in res.stiffness:
                row["stiffness"] = [[_f(v) for v in r] for r in res.stiffness[p.name]]
        out["points"].append(row)
    for ln in sysm.lines:
        st = res.lines[ln.name]
        info = st.info
        start, end = (ln.end, ln.start) if st.reversed else (ln.start, ln.end)
        prof = info["profile"]
        s = np.linspace(0.0, ln.spec.length, 401)
        T = prof.tension_at(s)
        row = {"name": ln.name, "start": ln.start, "end": ln.end, "solved_from": start, "solved_to": end,
               "force_on_start": [_f(v) for v in st.fA], "force_on_end": [_f(v) for v in st.fB],
               "HF": _f(info["HF"]), "VF": _f(info["VF"]), "HA": _f(info["HA"]), "VA": _f(info["VA"]),
               "LBot": _f(info["LBot"]), "max_tension": _f(T.max()), "max_tension_s": _f(s[int(T.argmax())]),
               "fairlead_angle_deg": _f(prof.angle_at(ln.spec.length)),     # at the solved end B
               "stiffnessB": [[_f(v) for v in r] for r in np.asarray(info["stiffnessB"])],
               "stretch": _f(info.get("stretch", prof.stretch)),
               "segments": info.get("segments") or _one_segment(ln, info, prof)}
        if "range" in info:
            row["friction_range"] = {k: [_f(a), _f(b)] for k, (a, b) in info["range"].items()}
        out["lines"].append(row)
    return out


def _one_segment(ln, info, prof):
    s = ln.spec.segments[0]
    T = prof.tension_at(np.array([0.0, s.length]))
    return [dict(name=s.name or "segment 1", length=s.length, weight=s.weight, EA=s.EA,
                 grounded=float(info["LBot"]), stretch=float(prof.stretch), tension_A=float(T[0]),
                 tension_B=float(T[1]))]
