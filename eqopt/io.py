"""Fault-tolerant sweep outputs: a CSV table, one NPZ shape per point, a JSON manifest.

Layout of a sweep directory (the folder store, :mod:`eqopt.store`; docs/folders.md)::

    DIR/manifest.json        the store's manifest (kind "sweep"): scene (TOML text), parameter, options
                             (values, directions, method and solver settings), eqopt version, completed
    DIR/points.csv           one row per finished point, appended and flushed as points finish (fsync at
                             most every TABLE_SYNC_SECONDS and on close)
    DIR/shapes/NNNNN.npz     nodes, tension, contact pairs and warm-start data of point NNNNN, a copy of
                             its table row and a SHA-256 digest (edits and damage are detected on read)
    DIR/.eqopt.lock          while a writer runs: its pid (a second writer is refused)

Write order per point: the NPZ is written to a temporary file and renamed into
place (atomic on POSIX), *then* the CSV row is appended and flushed.  The CSV
row is the commit mark: a point counts as finished only when its row is
complete (a row cut short by a kill has no trailing newline and is dropped on
resume) and its shape file exists.  So an interrupted sweep loses no finished
point and never reports a point twice.  The writing runs on a background thread
(:class:`~eqopt.files.BackgroundWriter`, in order; the fsync waits overlap the next
solve): :meth:`SweepWriter.close`, also on an interrupt, waits for it, and a process
killed outright loses at most the two points still queued, which resume recomputes.
Every shape file is fsynced before its
rename (a power cut cannot leave a renamed but empty file); the table, whose rows
survive a killed process as soon as they are flushed, is fsynced at most every
:data:`TABLE_SYNC_SECONDS` and on close (a power cut loses at most the rows of
that last interval, which resume recomputes).  ``overwrite`` moves the old
shape files out of the way with one rename and deletes them in a background
thread (:func:`clear_sweep`).

The lock, the manifest check on resume and the row table's codec and tail recovery are the store's
(:class:`~eqopt.store.ResultFolder`, :class:`~eqopt.store.RowTable`); a 0.2.0 sweep folder (format 3) is
read as it is and converted (its manifest rewritten) when a sweep resumes it.

Readers: :func:`read_points` (the table as :class:`PointRecord` objects),
:func:`read_shape`, :func:`read_manifest`, and :func:`load_sweep` (a whole
:class:`~eqopt.continuation.SweepResult`).  No pickle anywhere.
"""

from __future__ import annotations

import hashlib
import io as _io
import json
import os
import threading
import time
import warnings
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from .files import LOCK, BackgroundWriter, FolderLock, LockError, append_bytes, atomic_write_bytes, atomic_write_text
from .store import FORMAT_VERSION, MANIFEST, Manifest, ResultFolder, RowTable, format_value, stored_manifest
from .store import field_of as _field_of
from .store import read_json
from .store import write_manifest as _write_manifest
from .store.legacy import COMMON
from .warm import WarmState

__all__ = [
    "COLUMNS", "PointRecord", "SweepWriter", "read_points", "read_shape", "read_manifest", "write_manifest",
    "atomic_write_bytes", "atomic_write_text", "format_value", "FolderLock", "LockError", "clear_sweep",
    "manifest_field", "load_manifest", "sweep_manifest", "MANIFEST", "TABLE", "SHAPES", "LOCK", "FORMAT_VERSION",
]

TABLE = "points.csv"
SHAPES = "shapes"
# FORMAT_VERSION (the store's): 2 rise column after sag; 3 each shape file holds its row and a SHA-256
# digest; 4 the store's manifest (settings under "options", created/updated/completed)
#: the table is fsynced at most this often (and on close): a flushed row already survives a killed
#: process; fsync only guards against a power cut, and one per point cost 4 ms of wall time each
#: (the quick start's 101 points: 0.4 s)
TABLE_SYNC_SECONDS = 1.0
#: prefix of the hidden folder that old shape files are moved to by ``overwrite`` before deletion
TRASH_PREFIX = ".shapes-old-"
_SHAPE_GLOB = "[0-9][0-9][0-9][0-9][0-9].npz"


@dataclass(frozen=True)
class PointRecord:
    """One row of a sweep table (the CSV columns, in order).

    ``index`` is the position in the sweep schedule (0, 1, ...); ``value`` the
    parameter value (a load ratio lambda or L/x0); ``direction`` "up" or
    "down"; ``status`` / ``regime`` the :class:`~eqopt.Status` /
    :class:`~eqopt.Regime` values; ``kinks``, ``contacts``,
    ``obstacle_contacts`` counts; ``solve_time`` the wall time of the point in
    seconds including refinement sub-steps; ``iterations`` solver iterations
    summed over sub-steps; ``substeps`` the number of solves the point took
    (1 = no refinement); ``branch_jump`` True where the shape or energy jumped
    even at the finest step (snap-through, jump to another branch);
    ``events`` a ``+``-joined list such as ``snap+contact_on+regime:smooth>self_contact``.
    """

    index: int
    parameter: str
    value: float
    direction: str
    status: str
    regime: str
    sag: float
    rise: float
    min_tension: float
    max_tension: float
    kinks: int
    contacts: int
    obstacle_contacts: int
    energy: float
    solve_time: float
    iterations: int
    substeps: int
    branch_jump: bool
    events: str
    shape_change: float
    method: str

    @property
    def ok(self) -> bool:
        return self.status == "solved"

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


COLUMNS = tuple(f.name for f in fields(PointRecord))
#: the sweep table's codec (the store's row table typed by PointRecord)
CODEC = RowTable(PointRecord)


# ---------------------------------------------------------------------------
# manifest
# ---------------------------------------------------------------------------
def sweep_manifest(manifest: dict) -> Manifest:
    """The store's manifest of a sweep (or grid) from the flat settings dict a caller passes: ``kind``,
    ``scene``, ``parameter`` (and ``created``, ``eqopt_version``) at the top, every other key an option."""
    kw = {k: manifest[k] for k in ("created", "eqopt_version") if k in manifest}
    return Manifest(kind=manifest.get("kind", "sweep"), scene=manifest.get("scene"), parameter=manifest.get("parameter"),
                    options={k: v for k, v in manifest.items() if k not in COMMON}, **kw)


def write_manifest(directory, manifest: dict) -> Path:
    """Write ``manifest.json`` atomically in the store's format from a flat settings dict (see
    :func:`sweep_manifest`)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return _write_manifest(directory, sweep_manifest(manifest).as_dict())


def read_manifest(directory) -> dict:
    """The stored manifest object of a sweep or grid folder (as written, any format); errors name the file."""
    path = Path(directory) / MANIFEST
    if not path.exists():
        raise ValueError(f"{path}: no sweep manifest here (not a sweep output folder?)")
    return read_json(path)


def load_manifest(directory, kind: str) -> Manifest:
    """The manifest of a ``kind`` folder in the store's format (a 0.2.0 one converted in memory)."""
    read_manifest(directory)  # a clear error where there is none
    man = stored_manifest(directory)
    if man.kind != kind:
        raise ValueError(f"{directory}: holds a {man.kind!r}, not a {kind}")
    return man


def manifest_field(directory, manifest: dict, key: str, kind):
    """``manifest[key]`` checked to be of ``kind``; a missing or wrong field names the manifest file."""
    return _field_of(Path(directory) / MANIFEST, manifest, key, kind)


# ---------------------------------------------------------------------------
# table
# ---------------------------------------------------------------------------
def _table_rows(path: Path) -> list[tuple[int, PointRecord]]:
    """(line number, record) of every complete row; malformed rows raise naming the file and line."""
    return CODEC.rows(path, strict=True)


def read_points(directory_or_csv) -> list[PointRecord]:
    """The finished points of a sweep table, in file order.

    A trailing row cut short by a kill (no newline) is ignored.  With a sweep
    folder, rows whose shape file is missing are ignored too (cannot happen
    with :class:`SweepWriter`'s write order, but a user may delete files), and
    every row is checked against the copy stored in its shape file: an edited
    value or a damaged file raises a ValueError naming the file.
    """
    path = Path(directory_or_csv)
    folder = None
    if path.is_dir():
        folder, path = path, path / TABLE
    if not path.exists():
        return []
    out = []
    for lineno, rec in _table_rows(path):
        if folder is not None:
            if not shape_path(folder, rec.index).exists():
                continue
            _verify_row(folder, path, lineno, rec)
        out.append(rec)
    return out


def _verify_row(folder: Path, table: Path, lineno: int, rec: PointRecord) -> None:
    stored = read_shape(folder, rec.index).get("record")
    if stored is None:  # written before format 3: nothing to compare with
        return
    try:
        ref = PointRecord(**stored)
    except TypeError:
        raise ValueError(f"{shape_path(folder, rec.index)}: malformed stored row {stored!r}") from None
    diff = [c for c in COLUMNS if CODEC.cell(c, getattr(ref, c)) != CODEC.cell(c, getattr(rec, c))]
    if diff:
        raise ValueError(f"{table}:{lineno}: point {rec.index} differs from the row stored in "
                         f"{shape_path(folder, rec.index)} in {diff} (the table was edited, or the files come "
                         "from different runs)")


def shape_path(directory, index: int) -> Path:
    return Path(directory) / SHAPES / f"{int(index):05d}.npz"


def _digest(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over every entry (name, dtype, shape, bytes) except the digest itself."""
    h = hashlib.sha256()
    for key in sorted(arrays):
        if key == "digest":
            continue
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def read_shape(directory, index: int) -> dict[str, Any]:
    """The stored shape of point ``index``: ``nodes``, ``tension``, ``contacts`` (K,3), ``kinks``, ``warm``
    and (format 3) ``record``, its table row.  A truncated or altered file raises a ValueError naming it."""
    path = shape_path(directory, index)
    if not path.exists():
        raise ValueError(f"{path}: no shape stored for point {index}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
        raise ValueError(f"{path}: damaged shape file ({type(exc).__name__}: {exc}); delete it and resume "
                         "the sweep to recompute the point") from None
    if "digest" in arrays and str(arrays["digest"]) != _digest(arrays):
        raise ValueError(f"{path}: contents do not match their SHA-256 digest (the file changed after it was "
                         "written); delete it and resume the sweep to recompute the point")
    for key in ("nodes", "tension"):
        if key not in arrays:
            raise ValueError(f"{path}: damaged shape file (no {key!r} entry)")
    out = {k: v for k, v in arrays.items() if not k.startswith("warm") and k not in ("digest", "record")}
    try:
        out["warm"] = WarmState.from_arrays(arrays)
        if "record" in arrays:
            out["record"] = json.loads(str(arrays["record"]))
    except (json.JSONDecodeError, TypeError) as exc:
        raise ValueError(f"{path}: damaged shape file (JSON entry: {exc})") from None
    return out


def _remove_trash(trash: Path) -> None:
    for f in trash.glob(_SHAPE_GLOB):
        f.unlink(missing_ok=True)
    try:
        trash.rmdir()
    except OSError:  # something else was put there meanwhile: leave it
        pass


def clear_sweep(directory, background: bool = False) -> threading.Thread | None:
    """Remove a sweep's files from ``directory`` (manifest, table, shape files); nothing else is touched.

    With ``background=True`` a shapes folder that holds only shape files is renamed to a hidden
    ``TRASH_PREFIX`` folder (one rename) and emptied by a daemon thread, which is returned (join it before
    the process ends); leftovers of an interrupted deletion are removed by the next call.
    """
    directory = Path(directory)
    for name in (MANIFEST, TABLE):
        (directory / name).unlink(missing_ok=True)
    for old in directory.glob(TRASH_PREFIX + "*"):
        if old.is_dir():
            _remove_trash(old)
    shapes = directory / SHAPES
    if not shapes.is_dir():
        return None
    if background and not shapes.is_symlink():  # (a linked folder: its files are deleted one by one below)
        with os.scandir(shapes) as it:
            only_shapes = all(e.is_file(follow_symlinks=False) and Path(e.name).match(_SHAPE_GLOB) for e in it)
        if only_shapes:
            trash = directory / f"{TRASH_PREFIX}{os.getpid()}-{time.monotonic_ns()}"
            os.replace(shapes, trash)
            thread = threading.Thread(target=_remove_trash, args=(trash,), name="eqopt-clear-shapes", daemon=True)
            thread.start()
            return thread
    for f in shapes.glob(_SHAPE_GLOB):
        f.unlink()
    return None


class SweepWriter:
    """Appends finished points to a sweep folder (see the module docstring for the layout).

    ``SweepWriter(dir, manifest, resume=False, overwrite=False)``: the folder is opened by the store
    (:class:`~eqopt.store.ResultFolder`: locked until :meth:`close`, manifest checked and written).  A new
    sweep refuses a folder that already holds points (pass ``resume=True`` to continue it,
    ``overwrite=True`` to replace it, or use a new folder); resuming checks that the manifest matches the
    one on disk and continues after the last point whose row and shape file are both present (a row whose
    shape file was deleted is dropped from the table and recomputed).  ``manifest`` is a flat settings
    dict (:func:`sweep_manifest`).
    """

    def __init__(self, directory, manifest: dict, *, resume: bool = False, overwrite: bool = False):
        self._jobs: BackgroundWriter | None = None
        self._clearing: threading.Thread | None = None
        self._synced = time.monotonic()

        def start(folder):   # a new run: overwrite moves the old shape files away at once
            if overwrite:
                self._clearing = clear_sweep(folder, background=True)

        self.folder = ResultFolder(directory, sweep_manifest(manifest), resume=resume, overwrite=overwrite,
                                   holds=lambda d: bool(read_points(d)), start=start)
        self.directory = self.folder.directory
        self.table = self.directory / TABLE
        try:
            (self.directory / SHAPES).mkdir(exist_ok=True)
            self._repair_table()
            self._jobs = BackgroundWriter("eqopt-sweep-writer")
        except BaseException:
            self.folder.close()
            raise

    def _repair_table(self) -> None:
        """Keep the consistent prefix of the table: complete rows, in schedule order, each with its shape
        file (a trailing partial row from a kill, or rows from a deleted shape file on, are dropped and
        recomputed); write the header if the table is new."""
        if not self.table.exists() or not CODEC.complete_lines(self.table)[0]:
            atomic_write_bytes(self.table, CODEC.encode([], header=True))
            return
        rows = _table_rows(self.table)
        keep = []
        for _, rec in rows:
            if rec.index != len(keep) or not shape_path(self.directory, rec.index).exists():
                break
            keep.append(rec)
        if len(keep) == len(rows):
            CODEC.cut_tail(self.table)
            return
        warnings.warn(f"{self.table}: rows from point {len(keep)} on have no shape file or are out "
                      f"of order; dropping {len(rows) - len(keep)} row(s), they are recomputed", stacklevel=3)
        CODEC.keep(self.table, keep)

    def finished(self) -> list[PointRecord]:
        return read_points(self.directory)

    def write(self, record: PointRecord, nodes: np.ndarray, tension: np.ndarray,
              contacts: np.ndarray | None = None, kinks: np.ndarray | None = None,
              warm: WarmState | None = None) -> None:
        """Persist one finished point: shape first (atomic, fsynced), then its CSV row (flushed; fsynced at most
        every TABLE_SYNC_SECONDS), on the writer thread; :meth:`flush` waits for it."""
        arrays = dict(nodes=np.asarray(nodes, dtype=float), tension=np.asarray(tension, dtype=float),
                      contacts=np.zeros((0, 3)) if contacts is None else
                      np.asarray(contacts, dtype=float).reshape(-1, 3),
                      kinks=np.zeros(0, dtype=int) if kinks is None else np.asarray(kinks, dtype=int),
                      record=np.array(json.dumps(record.as_dict())), **(warm or WarmState()).to_arrays())
        arrays["digest"] = np.array(_digest(arrays))
        buf = _io.BytesIO()
        np.savez(buf, **arrays)
        self._jobs.submit(self._persist, shape_path(self.directory, record.index), buf.getvalue(),
                          CODEC.encode([record]))

    def _persist(self, path: Path, shape: bytes, row: bytes) -> None:
        atomic_write_bytes(path, shape)
        sync = time.monotonic() - self._synced >= TABLE_SYNC_SECONDS
        append_bytes(self.table, row, sync=sync)
        if sync:
            self._synced = time.monotonic()

    def flush(self) -> None:
        """Wait until every point passed to :meth:`write` is on disk (raises the writer's error, if any)."""
        if self._jobs is not None:
            self._jobs.flush()

    def complete(self) -> None:
        """Every point of the schedule is written: wait for them, then mark the manifest completed."""
        self.flush()
        self.folder.complete()

    def close(self) -> None:
        try:
            jobs, self._jobs, error = self._jobs, None, None
            if jobs is not None:
                try:
                    jobs.close()  # the queued points first (also on an interrupt)
                except BaseException as exc:  # noqa: BLE001 - raised below, after the table is synced
                    error = exc
            if self.table.exists():
                append_bytes(self.table, b"")   # fsync the rows of the last TABLE_SYNC_SECONDS
            if self._clearing is not None:
                self._clearing.join()
                self._clearing = None
            if error is not None:
                raise error
        finally:
            self.folder.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def stored_equilibrium(scene, rec: PointRecord, shape: dict):
    """A minimal Equilibrium rebuilt from a stored sweep point, good for warm starts only."""
    from .result import Equilibrium, Regime, Residuals, SolverStats, Status
    res = Residuals(0.0, 0.0, 0.0, 0.0, 0.0, 0, True)
    stats = SolverStats(solver="stored", native_status="stored", iterations=0, solve_time=0.0)
    return Equilibrium(scene=scene, nodes=np.asarray(shape["nodes"], dtype=float),
                       tension=np.asarray(shape["tension"], dtype=float), status=Status(rec.status),
                       method=rec.method, method_reason="stored sweep point", stats=stats, residuals=res,
                       energy=rec.energy if np.isfinite(rec.energy) else None, regime=Regime(rec.regime),
                       warm=shape.get("warm", WarmState()))
