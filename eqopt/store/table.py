"""Append-only row tables: one CSV line per finished point or step, with a recoverable tail.

A :class:`RowTable` is the codec of one table, typed by a frozen dataclass (its fields are the columns,
in order; ``int``, ``float``, ``bool`` and ``str`` fields).  Rows are appended as whole lines
(:func:`eqopt.files.append_bytes`); a line counts only once its newline is on disk, so a process killed in
the middle of an append leaves a partial last line that every reader ignores and :meth:`RowTable.keep`
cuts off.  Cells: floats as the shortest round-trip ``repr`` ("nan", "inf"), booleans as 0/1 (tables
written by eqopt 0.2.0's traces spell them True/False: read too), integers and text as they are.
"""

from __future__ import annotations

import csv
import io
from dataclasses import fields
from pathlib import Path

from ..files import atomic_write_bytes

__all__ = ["RowTable", "format_value"]

_TRUE, _FALSE = ("1", "True"), ("0", "False")


def format_value(value) -> str:
    """One CSV cell: booleans as 0/1, floats with the shortest round-trip ``repr`` ("nan" for NaN)."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(float(value))  # shortest round-trip representation (also for numpy floats)
    return str(value)


class RowTable:
    """The CSV codec and tail recovery of a table whose rows are ``row_type`` instances."""

    def __init__(self, row_type):
        self.row_type = row_type
        # (a field's type is its name under ``from __future__ import annotations``, else the type itself)
        self.types = {f.name: f.type if isinstance(f.type, str) else f.type.__name__ for f in fields(row_type)}
        self.columns = tuple(self.types)

    # -- writing ---------------------------------------------------------------------------------------
    def cell(self, name: str, value) -> str:
        """One cell of column ``name``, written by the column's type."""
        kind = self.types[name]
        if kind == "bool":
            return "1" if value else "0"
        if kind == "float":
            return repr(float(value))
        if kind == "int":
            return str(int(value))
        return str(value)

    def encode(self, rows, header: bool = False) -> bytes:
        """The lines of ``rows`` (each with its newline), after the header line if ``header``."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        if header:
            w.writerow(self.columns)
        for r in rows:
            w.writerow([self.cell(c, getattr(r, c)) for c in self.columns])
        return buf.getvalue().encode("utf-8")

    # -- reading ---------------------------------------------------------------------------------------
    def parse(self, name: str, text: str):
        """One cell back to its field's type; a ValueError names the column."""
        kind = self.types[name]
        try:
            if kind == "int":
                return int(text)
            if kind == "float":
                return float(text)
        except ValueError:
            raise ValueError(f"column {name}: expected a{'n integer' if kind == 'int' else ' number'}, "
                             f"got {text!r}") from None
        if kind == "bool":
            if text not in _TRUE + _FALSE:
                raise ValueError(f"column {name}: expected 0 or 1, got {text!r}")
            return text in _TRUE
        return text

    @staticmethod
    def complete_lines(path: Path) -> tuple[list[str], int, bool]:
        """(complete lines, the bytes they occupy, whether a partial line follows) of a table file."""
        data = Path(path).read_bytes()
        end = data.rfind(b"\n") + 1
        try:
            return data[:end].decode("utf-8").splitlines(), end, end != len(data)
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not a table (not UTF-8 text: {exc})") from None

    def rows(self, path, strict: bool = True) -> list[tuple[int, object]]:
        """(line number, row) of the complete rows of ``path`` (none if it does not exist).

        ``strict``: a malformed header or row raises a ValueError naming the file and line; otherwise the
        rows end at the first that does not parse (a table cut short or edited: the caller recomputes)."""
        path = Path(path)
        if not path.exists():
            return []
        try:
            lines = self.complete_lines(path)[0]
        except ValueError:
            if strict:
                raise
            return []
        if not lines:
            return []
        reader = csv.reader(lines)
        header = next(reader)
        if tuple(header) != self.columns:
            if strict:
                raise ValueError(f"{path}: unexpected columns {header}; expected {list(self.columns)}")
            return []
        out = []
        for lineno, cells in enumerate(reader, start=2):
            try:
                if len(cells) != len(self.columns):
                    raise ValueError(f"expected {len(self.columns)} fields, got {len(cells)}")
                out.append((lineno, self.row_type(**{c: self.parse(c, t) for c, t in zip(self.columns, cells)})))
            except (ValueError, TypeError) as exc:
                if strict:
                    raise ValueError(f"{path}:{lineno}: {exc}") from None
                break
        return out

    def keep(self, path, rows, write=atomic_write_bytes) -> None:
        """Rewrite ``path`` atomically (``write``) to hold the header and ``rows`` (a prefix of its rows kept
        on resume): rows are never edited in place."""
        write(Path(path), self.encode(rows, header=True))

    @classmethod
    def cut_tail(cls, path) -> None:
        """Cut a partial last line (an append cut short) off ``path``, in place."""
        _, end, partial = cls.complete_lines(path)
        if partial:
            with open(path, "r+b") as fh:
                fh.truncate(end)
