"""Writing a traced branch to a folder, point by point (append-only), and resuming it.

A trace folder is a result folder of the store (:mod:`eqopt.store`, docs/folders.md): ``manifest.json``
(kind "trace": scene, parameter, options ``start`` / ``stop``, completed) is written when the trace
starts and when it ends, and the folder is locked (``.eqopt.lock``) while a trace writes it.  A
finished trace folder also holds ``points.csv`` (the table, columns of
:data:`~eqopt.continuation.branches.COLUMNS`), ``special.json`` (the trace's scene, parameter and
range, how it ended, the folds / branch points / events with their parameter, accuracy and detail),
``shapes.npz`` (nodes (P, N+1, 2), tensions (P, N), the special points' nodes, modes and continuation
states) and ``state.npz`` (the continuation state after the last point: unknowns, tangent, active set,
determinant sign, arclength, step).

While a trace runs, the cost of a save does not grow with the trace: each new point is APPENDED to
``points.csv`` (one row) and to ``shapes.bin`` (raw float64: the point's nodes then its tensions, one
fixed-size record per point); ``special.json`` and ``special.npz`` (the special points' arrays) are
rewritten atomically only when a special point was added; ``state.npz`` is rewritten atomically after
every point and records how many points and special points are committed.  Files are written in that
order, so an interrupt at any moment leaves a folder whose ``state.npz`` describes a consistent
prefix: rows, records or special points beyond its counts (a save cut short) are ignored and cut off
when ``trace(..., out=DIR, resume=True)`` continues from the last committed point.  When the trace
ends, ``shapes.npz`` is written, ``state.npz`` marked done, the running files are removed and the
manifest marked completed.  A 0.2.0 trace folder (no manifest: its scene and range are in
``special.json``) resumes too; the manifest is then added (:mod:`eqopt.store.legacy`).

:func:`save_trace` writes a finished result; :class:`TraceWriter` is what :func:`trace` uses.
"""

from __future__ import annotations

import functools
import io
import json
import threading
import warnings
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..files import append_bytes as _append
from ..files import atomic_write_bytes
from ..store import MANIFEST, FolderDamaged, Manifest, ResultFolder, RowTable
from .branches import PointRow, SpecialPoint, TracePoint, TraceResult

__all__ = ["save_trace", "TraceWriter", "TraceDamaged", "clear_trace", "closes_trace_folders", "FILES",
           "RUNNING_FILES"]

FILES = ("points.csv", "special.json", "shapes.npz", "state.npz", MANIFEST)
#: the append-only shapes and the special points' arrays of a running trace (removed when it ends)
RUNNING_FILES = ("shapes.bin", "special.npz")
_DTYPE = np.dtype("<f8")
#: the trace table's codec (the store's row table typed by PointRow)
CODEC = RowTable(PointRow)
#: the keys every stored continuation state holds
_STATE_KEYS = ("u", "t", "active", "sign", "s", "h", "fresh", "done", "status", "message", "elapsed")


class TraceDamaged(FolderDamaged):
    """A stored trace cannot be continued: its state (or a file the state needs) is unreadable.

    ``eqopt trace --resume`` then starts the trace again with a warning (:func:`clear_trace`); damage that
    only cuts the table of a running trace short (a partial or unreadable row) is repaired on resume
    instead (rows dropped with a warning, the trace continues from its committed state)."""


def clear_trace(folder) -> None:
    """Remove the trace files of ``folder`` (finished and running), so that a new trace can be written."""
    folder = Path(folder)
    for name in FILES + RUNNING_FILES + ("trace.png",):
        (folder / name).unlink(missing_ok=True)


def _read_npz(path: Path, what: str) -> dict:
    try:
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise TraceDamaged(f"resume: {path} is missing ({what})") from None
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise TraceDamaged(f"resume: {path} is damaged ({what}; {type(exc).__name__}: {exc})") from None


def _npz_bytes(arrays: dict) -> bytes:
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()


def _csv_rows(points, header: bool) -> bytes:
    return CODEC.encode([p.row for p in points], header)


def _meta(scene, parameter, start, stop, special, status, message, elapsed) -> bytes:
    meta = {"parameter": parameter, "start": start, "stop": stop, "status": status, "message": message,
            "elapsed": elapsed, "scene": scene.to_dict(), "special": [s.as_dict() for s in special]}
    return json.dumps(meta, indent=1, default=float).encode()


def _special_arrays(special) -> dict:
    arrays = {}
    for k, s in enumerate(special):
        arrays[f"special_{k}_nodes"] = s.nodes
        if s.mode is not None:
            arrays[f"special_{k}_mode"] = s.mode
        if s.state is not None:
            for name, a in zip(("u", "t", "active"), s.state):
                arrays[f"special_{k}_{name}"] = a
        if getattr(s, "pairs", None) is not None:
            arrays[f"special_{k}_pairs"] = s.pairs
    return arrays


def _write(folder: Path, scene, parameter, start, stop, points, special, status, message, elapsed) -> list[Path]:
    """The finished format (whole files, each atomic)."""
    paths = [folder / n for n in FILES[:3]]
    atomic_write_bytes(paths[0], _csv_rows(points, True))
    atomic_write_bytes(paths[1], _meta(scene, parameter, start, stop, special, status, message, elapsed))
    arrays = {"nodes": np.array([p.nodes for p in points]), "tension": np.array([p.tension for p in points])}
    arrays.update(_special_arrays(special))
    atomic_write_bytes(paths[2], _npz_bytes(arrays))
    return paths


def save_trace(result: TraceResult, folder) -> list[Path]:
    """Write the table, special points and shapes of a finished ``result`` into ``folder`` (created)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return _write(folder, result.scene, result.parameter, result.start, result.stop, result.points,
                  result.special, result.status, result.message, result.elapsed)


_OPEN = threading.local()   # the TraceWriters opened by the running trace() call of this thread


def closes_trace_folders(fn):
    """Decorate :func:`~eqopt.continuation.trace`: a :class:`TraceWriter` opened during the call is closed
    (its folder lock released) when the call returns or raises, also on an interrupt.  A resume of a folder
    that cannot be continued (:class:`TraceDamaged`: an unreadable state, lost rows of a finished trace) starts
    the trace again with a warning that says why, as a sweep does with a damaged folder."""
    @functools.wraps(fn)
    def wrapped(*args, **kwargs):
        stack = _OPEN.__dict__.setdefault("writers", [])
        depth = len(stack)
        try:
            return fn(*args, **kwargs)
        except TraceDamaged as exc:
            if not kwargs.get("resume") or kwargs.get("out") is None:
                raise
            while len(stack) > depth:
                stack.pop().close()
            warnings.warn(f"{exc}; the stored trace cannot be continued, so it is started again (its files "
                          "in the folder are replaced)", RuntimeWarning, stacklevel=2)
            clear_trace(kwargs["out"])
            return fn(*args, **dict(kwargs, resume=False))
        finally:
            while len(stack) > depth:
                stack.pop().close()
    return wrapped


class TraceWriter:
    """The folder of one running trace: refuses to overwrite a trace unless resuming it (see the module).

    Opening locks the folder until :meth:`close`; :func:`~eqopt.continuation.trace` closes the writers it
    opens (:func:`closes_trace_folders`), a caller that opens one itself closes it."""

    def __init__(self, folder, resume: bool, scene, parameter: str, start: float, stop: float):
        self.folder = Path(folder)
        self.scene, self.parameter, self.start, self.stop = scene, parameter, float(start), float(stop)
        if resume and not (self.folder / "state.npz").exists():
            raise ValueError(f"resume: {self.folder} holds no trace to continue (no state.npz)")
        self.written, self.specials = 0, 0     # points and special points committed to the folder

        def leftovers(d):   # of a run cut short before its first state
            for name in FILES + RUNNING_FILES:
                (d / name).unlink(missing_ok=True)
        try:
            text = scene.to_toml()
        except ValueError as exc:
            raise ValueError(f"cannot store this scene for out=: {exc}") from None
        try:
            self.store = ResultFolder(self.folder, Manifest("trace", text, parameter,
                                                            {"start": self.start, "stop": self.stop}),
                                      resume=resume, holds=lambda d: (d / "state.npz").exists(), start=leftovers,
                                      overwrite_hint=False)
        except FolderDamaged as exc:   # the manifest (or a 0.2.0 folder's special.json) is unreadable
            raise TraceDamaged(f"resume: {exc}") from None
        _OPEN.__dict__.setdefault("writers", []).append(self)

    def close(self) -> None:
        """Release the folder (its lock)."""
        self.store.close()

    def load(self):
        """(points, special, state dict) of the stored trace (its manifest was checked on opening).

        Cuts off rows and shape records beyond the committed count, so the trace appends after them.  In a
        running trace, a committed row that is partial or unreadable (the table cut short or edited) is
        dropped with the rows after it, with a warning: the trace continues from its committed state (the
        state after its last point), without those rows.  An unreadable state (or special points or shapes
        it needs), or lost rows of a finished trace (nothing to recompute them from), raise
        :class:`TraceDamaged`."""
        try:
            meta = json.loads((self.folder / "special.json").read_text(encoding="utf-8"))
            meta["special"]   # noqa: B018
        except FileNotFoundError:
            raise TraceDamaged(f"resume: {self.folder / 'special.json'} is missing") from None
        except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as exc:
            raise TraceDamaged(f"resume: {self.folder / 'special.json'} is damaged ({type(exc).__name__}: "
                               f"{exc})") from None
        state = _read_npz(self.folder / "state.npz", "the continuation state")
        missing = [k for k in _STATE_KEYS if k not in state]
        if missing:
            raise TraceDamaged(f"resume: {self.folder / 'state.npz'} is damaged (it lacks {missing})")
        table = self.folder / "points.csv"
        try:
            lines, _, partial = CODEC.complete_lines(table)   # a row cut short: its last field may look whole
        except (OSError, ValueError):
            lines, partial = [], False
        stored = max(len(lines) - 1, 0)
        n = int(state.get("points", stored))
        n_sp = int(state.get("specials", len(meta["special"])))
        if len(meta["special"]) < n_sp:
            raise TraceDamaged(f"resume: {self.folder} is inconsistent: state.npz commits {n_sp} special points, "
                               f"special.json holds {len(meta['special'])}")
        running = (self.folder / "shapes.bin").exists() and not bool(state.get("done", False))
        if running:
            nodes, tension = self._records(n)
            arrays = _read_npz(self.folder / "special.npz", "the special points' shapes") \
                if (self.folder / "special.npz").exists() else {}
        else:
            sh = _read_npz(self.folder / "shapes.npz", "the shapes")
            if "nodes" not in sh or "tension" not in sh:
                raise TraceDamaged(f"resume: {self.folder / 'shapes.npz'} is damaged (no nodes or tension)")
            nodes, tension, arrays = sh["nodes"], sh["tension"], sh
        # the leading rows that parse completely (a partial or edited row ends them), each with its shape
        good = [r for _, r in CODEC.rows(table, strict=False)][:n][:min(len(nodes), len(tension))]
        if n and not good:
            raise TraceDamaged(f"resume: {self.folder / 'points.csv'} holds no readable row of the {n} committed")
        if len(good) < n and not running:
            # a finished trace has no state to continue from before its end: its lost rows cannot be recomputed
            raise TraceDamaged(f"resume: {self.folder / 'points.csv'} of the finished trace is damaged: rows from "
                               f"point {len(good)} on (of {n}) are partial, unreadable or without their shape")
        if len(good) < n:
            warnings.warn(f"{self.folder / 'points.csv'}: rows from point {len(good)} on are partial, unreadable "
                          f"or without their shape; dropping {n - len(good)} of the {n} committed row(s), the "
                          "trace continues from its last committed state without them", stacklevel=3)
        points = [TracePoint(row, nodes[i], tension[i]) for i, row in enumerate(good)]
        special = []
        try:
            for k, s in enumerate(meta["special"][:n_sp]):
                st = tuple(arrays[f"special_{k}_{m}"] for m in ("u", "t", "active")) \
                    if f"special_{k}_u" in arrays else None
                sp = SpecialPoint(s["kind"], s["value"], s["arclength"], s["accuracy"], arrays[f"special_{k}_nodes"],
                                  arrays.get(f"special_{k}_mode"), s["detail"], s["sag"], s["rise"], s.get("check_ok"),
                                  st)
                if f"special_{k}_pairs" in arrays:   # the self-contact rows its state refers to
                    sp = replace(sp, pairs=arrays[f"special_{k}_pairs"])
                special.append(sp)
        except (KeyError, TypeError) as exc:
            raise TraceDamaged(f"resume: the special points of {self.folder} are damaged (missing {exc})") from None
        if stored > len(good) or partial or self.store.converted:   # continue after the committed prefix
            # (a 0.2.0 table, spelling booleans True/False and ending lines in CR LF, is rewritten as today's)
            atomic_write_bytes(self.folder / "points.csv", _csv_rows(points, True))
        if running:
            with (self.folder / "shapes.bin").open("r+b") as fh:
                fh.truncate(len(points) * self._record_size())
        if len(points) < n:   # the state commits what the folder now holds
            atomic_write_bytes(self.folder / "state.npz", _npz_bytes(dict(state, points=len(points))))
        self.written, self.specials = len(points), n_sp
        return points, special, state

    def _record_size(self) -> int:
        N = self.scene.segments
        return (2 * (N + 1) + N) * _DTYPE.itemsize

    def _records(self, n: int):
        N = self.scene.segments
        raw = np.fromfile(self.folder / "shapes.bin", dtype=_DTYPE, count=n * (3 * N + 2))
        n = raw.size // (3 * N + 2)   # fewer than committed: the rows without a shape are dropped (see load)
        rec = raw[:n * (3 * N + 2)].reshape(n, 3 * N + 2)
        return rec[:, :2 * (N + 1)].reshape(n, N + 1, 2), rec[:, 2 * (N + 1):]

    def write(self, points, special, state: dict, status: str, message: str, elapsed: float) -> None:
        """Commit the points and special points not yet in the folder, then the state (see the module)."""
        done = bool(state.get("done", False))
        new = points[self.written:]
        if new:
            _append(self.folder / "points.csv", _csv_rows(new, self.written == 0))
            rec = np.concatenate([np.concatenate([np.ravel(p.nodes), np.ravel(p.tension)]) for p in new])
            _append(self.folder / "shapes.bin", rec.astype(_DTYPE).tobytes())
        if done:
            _write(self.folder, self.scene, self.parameter, self.start, self.stop, points, special, status,
                   message, elapsed)
        elif len(special) != self.specials or self.written == 0:
            atomic_write_bytes(self.folder / "special.npz", _npz_bytes(_special_arrays(special)))
            atomic_write_bytes(self.folder / "special.json", _meta(self.scene, self.parameter, self.start,
                                                                   self.stop, special, status, message, elapsed))
        atomic_write_bytes(self.folder / "state.npz", _npz_bytes(dict(state, points=len(points),
                                                                      specials=len(special))))
        self.written, self.specials = len(points), len(special)
        if done:
            for name in RUNNING_FILES:
                (self.folder / name).unlink(missing_ok=True)
            self.store.complete()
