"""Writing a traced branch to a folder, point by point, and resuming it.

A trace folder holds ``points.csv`` (the table, columns of :data:`~eqopt.continuation.branches.COLUMNS`),
``special.json`` (the trace's scene, parameter and range, how it ended, the folds / branch points /
events with their parameter, accuracy and detail), ``shapes.npz`` (nodes (P, N+1, 2), tensions (P, N),
the special points' nodes, modes and continuation states) and ``state.npz`` (the continuation state
after the last point: unknowns, tangent, active set, determinant sign, arclength, step).  Every file
is written atomically after each point, so an interrupted trace leaves a consistent folder;
``trace(..., out=DIR, resume=True)`` continues it from its last point.

:func:`save_trace` writes a finished result; :class:`TraceWriter` is what :func:`trace` uses.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..files import atomic_write_bytes
from .branches import COLUMNS, PointRow, SpecialPoint, TracePoint, TraceResult

__all__ = ["save_trace", "TraceWriter", "FILES"]

FILES = ("points.csv", "special.json", "shapes.npz", "state.npz")


def _npz_bytes(arrays: dict) -> bytes:
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()


def _write(folder: Path, scene, parameter, start, stop, points, special, status, message, elapsed) -> list[Path]:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(COLUMNS))
    w.writeheader()
    for p in points:
        w.writerow({f.name: getattr(p.row, f.name) for f in fields(PointRow)})
    paths = [folder / n for n in FILES[:3]]
    atomic_write_bytes(paths[0], buf.getvalue().encode())
    meta = {"parameter": parameter, "start": start, "stop": stop, "status": status, "message": message,
            "elapsed": elapsed, "scene": scene.to_dict(), "special": [s.as_dict() for s in special]}
    atomic_write_bytes(paths[1], json.dumps(meta, indent=1, default=float).encode())
    arrays = {"nodes": np.array([p.nodes for p in points]), "tension": np.array([p.tension for p in points])}
    for k, s in enumerate(special):
        arrays[f"special_{k}_nodes"] = s.nodes
        if s.mode is not None:
            arrays[f"special_{k}_mode"] = s.mode
        if s.state is not None:
            for name, a in zip(("u", "t", "active"), s.state):
                arrays[f"special_{k}_{name}"] = a
    atomic_write_bytes(paths[2], _npz_bytes(arrays))
    return paths


def save_trace(result: TraceResult, folder) -> list[Path]:
    """Write the table, special points and shapes of a finished ``result`` into ``folder`` (created)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return _write(folder, result.scene, result.parameter, result.start, result.stop, result.points,
                  result.special, result.status, result.message, result.elapsed)


class TraceWriter:
    """The folder of one running trace: refuses to overwrite a trace unless resuming it."""

    def __init__(self, folder, resume: bool, scene, parameter: str, start: float, stop: float):
        self.folder = Path(folder)
        self.scene, self.parameter, self.start, self.stop = scene, parameter, float(start), float(stop)
        have = (self.folder / "state.npz").exists()
        if resume and not have:
            raise ValueError(f"resume: {self.folder} holds no trace to continue (no state.npz)")
        if not resume and have:
            raise ValueError(f"out: {self.folder} already holds a trace; pass resume=True or another folder")
        self.folder.mkdir(parents=True, exist_ok=True)

    def load(self):
        """(points, special, state dict) of the stored trace; checks it is the same scene, parameter, range."""
        meta = json.loads((self.folder / "special.json").read_text())
        same = (meta["parameter"], float(meta["start"]), float(meta["stop"])) == \
            (self.parameter, self.start, self.stop) and meta["scene"] == json.loads(
                json.dumps(self.scene.to_dict(), default=float))
        if not same:
            raise ValueError(f"resume: {self.folder} holds a trace of another scene, parameter or range "
                             f"({meta['parameter']} from {meta['start']} to {meta['stop']})")
        with (self.folder / "points.csv").open() as f:
            rows = list(csv.DictReader(f))
        sh = np.load(self.folder / "shapes.npz")
        types = {f.name: f.type for f in fields(PointRow)}
        conv = {"int": int, "float": float, "str": str, "bool": lambda v: v == "True"}
        points = [TracePoint(PointRow(**{k: conv[types[k]](v) for k, v in r.items()}), sh["nodes"][i],
                             sh["tension"][i]) for i, r in enumerate(rows)]
        special = []
        for k, s in enumerate(meta["special"]):
            st = tuple(sh[f"special_{k}_{n}"] for n in ("u", "t", "active")) \
                if f"special_{k}_u" in sh else None
            special.append(SpecialPoint(s["kind"], s["value"], s["arclength"], s["accuracy"],
                                        sh[f"special_{k}_nodes"], sh.get(f"special_{k}_mode"), s["detail"],
                                        s["sag"], s["rise"], s.get("check_ok"), st))
        state = dict(np.load(self.folder / "state.npz"))
        return points, special, state

    def write(self, points, special, state: dict, status: str, message: str, elapsed: float) -> None:
        _write(self.folder, self.scene, self.parameter, self.start, self.stop, points, special, status, message,
               elapsed)
        atomic_write_bytes(self.folder / "state.npz", _npz_bytes(state))
