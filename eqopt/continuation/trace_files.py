"""Writing a traced branch to a folder (not incremental: written once the trace has finished).

``save_trace(result, folder)`` writes ``points.csv`` (the table, columns of
:data:`~eqopt.continuation.branches.COLUMNS`), ``special.json`` (folds, branch points, events with their
parameter, accuracy and detail; the modes are in the npz) and ``shapes.npz`` (nodes (P, N+1, 2),
tensions (P, N), special-point nodes and modes).  Each file is written atomically.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from ..files import atomic_write_bytes
from .branches import COLUMNS, TraceResult

__all__ = ["save_trace"]


def save_trace(result: TraceResult, folder) -> list[Path]:
    """Write the table, special points and shapes of ``result`` into ``folder`` (created); the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(COLUMNS))
    w.writeheader()
    for row in result.table():
        w.writerow(row)
    paths = [folder / "points.csv", folder / "special.json", folder / "shapes.npz"]
    atomic_write_bytes(paths[0], buf.getvalue().encode())
    meta = {"parameter": result.parameter, "start": result.start, "stop": result.stop, "status": result.status,
            "message": result.message, "elapsed": result.elapsed, "scene": result.scene.to_dict(),
            "special": [s.as_dict() for s in result.special]}
    atomic_write_bytes(paths[1], json.dumps(meta, indent=1, default=float).encode())
    out = io.BytesIO()
    arrays = {"nodes": np.array([p.nodes for p in result.points]),
              "tension": np.array([p.tension for p in result.points])}
    for k, s in enumerate(result.special):
        arrays[f"special_{k}_nodes"] = s.nodes
        if s.mode is not None:
            arrays[f"special_{k}_mode"] = s.mode
    np.savez_compressed(out, **arrays)
    atomic_write_bytes(paths[2], out.getvalue())
    return paths
