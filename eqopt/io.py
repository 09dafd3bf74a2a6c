"""Fault-tolerant sweep outputs: a CSV table, one NPZ shape per point, a JSON manifest.

Layout of a sweep directory::

    DIR/manifest.json        scene (TOML text), parameter, values, directions, method, eqopt version
    DIR/points.csv           one row per finished point, appended and flushed (fsync) as points finish
    DIR/shapes/NNNNN.npz     nodes, tension, contact pairs and warm-start data of point NNNNN

Write order per point: the NPZ is written to a temporary file and renamed into
place (atomic on POSIX), *then* the CSV row is appended and flushed.  The CSV
row is the commit mark: a point counts as finished only when its row is
complete (a row cut short by a kill has no trailing newline and is dropped on
resume) and its shape file exists.  So an interrupted sweep loses no finished
point and never reports a point twice.

Readers: :func:`read_points` (the table as :class:`PointRecord` objects),
:func:`read_shape`, :func:`read_manifest`, and :func:`load_sweep` (a whole
:class:`~eqopt.sweep.SweepResult`).  No pickle anywhere.
"""

from __future__ import annotations

import csv
import io as _io
import json
import os
import tempfile
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "COLUMNS", "PointRecord", "SweepWriter", "read_points", "read_shape", "read_manifest", "write_manifest",
    "atomic_write_bytes", "atomic_write_text", "MANIFEST", "TABLE", "SHAPES",
]

MANIFEST = "manifest.json"
TABLE = "points.csv"
SHAPES = "shapes"
#: version of the on-disk layout (bump on incompatible changes)
FORMAT_VERSION = 2  # 2: rise column after sag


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
_TYPES = {f.name: f.type for f in fields(PointRecord)}


def _format(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)  # shortest round-trip representation ("nan" for NaN)
    return str(value)


def _parse(name: str, text: str):
    kind = _TYPES[name]
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    if kind == "bool":
        if text not in ("0", "1"):
            raise ValueError(f"column {name}: expected 0 or 1, got {text!r}")
        return text == "1"
    return text


# ---------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------
def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


# ---------------------------------------------------------------------------
# manifest
# ---------------------------------------------------------------------------
def write_manifest(directory, manifest: dict) -> Path:
    """Write ``manifest.json`` atomically (adds the format version)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = dict(manifest)
    data.setdefault("format_version", FORMAT_VERSION)
    path = directory / MANIFEST
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")
    return path


def read_manifest(directory) -> dict:
    path = Path(directory) / MANIFEST
    if not path.exists():
        raise ValueError(f"{path}: no sweep manifest here (not a sweep output folder?)")
    return json.loads(path.read_text())


# ---------------------------------------------------------------------------
# table
# ---------------------------------------------------------------------------
def _complete_lines(path: Path) -> tuple[list[str], int]:
    """The complete (newline-terminated) lines of a file and the byte length they occupy."""
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    return data[:end].decode("utf-8").splitlines(), end


def read_points(directory_or_csv) -> list[PointRecord]:
    """The finished points of a sweep table, in file order.

    A trailing row cut short by a kill (no newline) is ignored.  With a sweep
    folder, rows whose shape file is missing are ignored too (cannot happen
    with :class:`SweepWriter`'s write order, but a user may delete files).
    """
    path = Path(directory_or_csv)
    folder = None
    if path.is_dir():
        folder, path = path, path / TABLE
    if not path.exists():
        return []
    lines, _ = _complete_lines(path)
    if not lines:
        return []
    reader = csv.reader(lines)
    header = next(reader)
    if tuple(header) != COLUMNS:
        raise ValueError(f"{path}: unexpected columns {header}; expected {list(COLUMNS)}")
    out = []
    for lineno, row in enumerate(reader, start=2):
        if len(row) != len(COLUMNS):
            raise ValueError(f"{path}:{lineno}: expected {len(COLUMNS)} fields, got {len(row)}")
        rec = PointRecord(**{name: _parse(name, text) for name, text in zip(COLUMNS, row)})
        if folder is not None and not shape_path(folder, rec.index).exists():
            continue
        out.append(rec)
    return out


def shape_path(directory, index: int) -> Path:
    return Path(directory) / SHAPES / f"{int(index):05d}.npz"


def _warm_arrays(warm: dict) -> dict[str, np.ndarray]:
    """A solver's warm dict as NPZ entries without pickle: numeric arrays as ``warm__KEY`` arrays, the
    JSON-representable rest (lists, strings, numbers) in one ``warm_json`` text entry; anything else is
    simply not persisted (warm data only speeds a re-solve up)."""
    out, rest = {}, {}
    for key, val in (warm or {}).items():
        if isinstance(val, np.ndarray):
            if val.dtype.kind in "biufc":
                out["warm__" + str(key)] = val
            continue
        try:
            json.dumps(val, allow_nan=True)
        except (TypeError, ValueError):
            continue
        rest[str(key)] = val
    out["warm_json"] = np.array(json.dumps(rest))
    return out


def read_shape(directory, index: int) -> dict[str, Any]:
    """The stored shape of point ``index``: ``nodes``, ``tension``, ``contacts`` (K,3), ``kinks``, ``warm``."""
    path = shape_path(directory, index)
    if not path.exists():
        raise ValueError(f"{path}: no shape stored for point {index}")
    with np.load(path, allow_pickle=False) as data:
        out = {k: data[k] for k in data.files if not k.startswith("warm")}
        warm = json.loads(str(data["warm_json"])) if "warm_json" in data.files else {}
        for k in data.files:
            if k.startswith("warm__"):
                warm[k[6:]] = data[k]
        out["warm"] = warm
    return out


class SweepWriter:
    """Appends finished points to a sweep folder (see the module docstring for the layout).

    ``SweepWriter(dir, manifest, resume=False)``: a new sweep refuses a folder
    that already holds points (pass ``resume=True`` to continue, or use a new
    folder); resuming checks that the manifest matches the one on disk.
    """

    def __init__(self, directory, manifest: dict, *, resume: bool = False):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        (self.directory / SHAPES).mkdir(exist_ok=True)
        self.table = self.directory / TABLE
        existing = self.directory / MANIFEST
        if existing.exists():
            old = read_manifest(self.directory)
            if resume:
                if old.get("format_version") != FORMAT_VERSION:
                    raise ValueError(f"{self.directory}: cannot resume, written in file format "
                                     f"{old.get('format_version')!r}, this eqopt writes {FORMAT_VERSION}; "
                                     "use a new output folder")
                keys = ("scene", "parameter", "values", "directions", "method", "segments", "warm",
                        "max_refine", "tol_solver", "polish", "max_iter")
                diff = [k for k in keys if old.get(k) != manifest.get(k)]
                if diff:
                    raise ValueError(f"{self.directory}: cannot resume, the stored sweep differs in {diff}; "
                                     "use a new output folder")
            elif read_points(self.directory):
                raise ValueError(f"{self.directory}: already holds a sweep; pass resume=True (--resume) to "
                                 "continue it or choose a new output folder")
        if not resume or not existing.exists():
            write_manifest(self.directory, manifest)
        self._repair_table()
        self._fh = open(self.table, "a", newline="", encoding="utf-8")

    def _repair_table(self) -> None:
        """Drop a trailing partial row (killed mid-write) and write the header if the table is new."""
        if self.table.exists():
            lines, end = _complete_lines(self.table)
            if end != self.table.stat().st_size:
                with open(self.table, "r+b") as fh:
                    fh.truncate(end)
            if lines:
                return
        with open(self.table, "w", newline="", encoding="utf-8") as fh:
            fh.write(",".join(COLUMNS) + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def finished(self) -> list[PointRecord]:
        return read_points(self.directory)

    def write(self, record: PointRecord, nodes: np.ndarray, tension: np.ndarray,
              contacts: np.ndarray | None = None, kinks: np.ndarray | None = None,
              warm: dict | None = None) -> None:
        """Persist one finished point: shape first (atomic), then its CSV row (flushed and fsynced)."""
        buf = _io.BytesIO()
        np.savez(buf, nodes=np.asarray(nodes, dtype=float), tension=np.asarray(tension, dtype=float),
                 contacts=np.zeros((0, 3)) if contacts is None else np.asarray(contacts, dtype=float).reshape(-1, 3),
                 kinks=np.zeros(0, dtype=int) if kinks is None else np.asarray(kinks, dtype=int),
                 **_warm_arrays(warm))
        atomic_write_bytes(shape_path(self.directory, record.index), buf.getvalue())
        line = _io.StringIO()
        csv.writer(line, lineterminator="\n").writerow([_format(getattr(record, c)) for c in COLUMNS])
        self._fh.write(line.getvalue())
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
