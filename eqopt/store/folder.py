"""One result folder being written: the lock, the manifest check and the one resume protocol.

``ResultFolder(dir, manifest, resume=..., overwrite=..., holds=..., start=...)``:

1. ``dir`` is created if needed (a path that is a file is refused) and locked
   (:class:`eqopt.files.FolderLock`: a second writer gets a LockError naming the owner; a stale lock
   left by a process that no longer runs is removed with a warning);
2. the stored manifest is read (a 0.2.0 folder's through :mod:`eqopt.store.legacy`);
3. ``resume``: the stored manifest must be of the same kind, a resumable format, the same scene,
   parameter and options (otherwise a ValueError names the fields that differ); the run continues
   after the rows the kind's own reader finds finished.  Not resuming: a folder that ``holds`` rows is
   refused unless ``overwrite`` (``holds`` may return the words naming what is there); ``start(dir)`` then clears what a new run replaces;
4. the manifest is written (format 4; on resume with its first ``created``), so a resumed 0.2.0
   folder is converted, with a warning that says so.

Every failure after the lock releases it.  :meth:`ResultFolder.complete` marks the manifest completed,
:meth:`ResultFolder.close` releases the lock.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Callable

from ..files import FolderLock, output_folder
from . import legacy
from .manifest import MANIFEST, FolderDamaged, Manifest, read_json, write_manifest

__all__ = ["ResultFolder", "stored_manifest"]


def stored_manifest(directory) -> Manifest | None:
    """The manifest of ``directory`` in format 4 (converted in memory from a 0.2.0 folder), None if it holds
    no result; a damaged manifest raises :class:`~eqopt.store.manifest.FolderDamaged` naming the file."""
    directory = Path(directory)
    path = directory / MANIFEST
    return legacy.upgrade(directory, read_json(path) if path.exists() else None)


class ResultFolder:
    """A locked result folder with a checked manifest (see the module docstring)."""

    def __init__(self, directory, manifest: Manifest, *, resume: bool = False, overwrite: bool = False,
                 holds: Callable[[Path], bool | str] = lambda d: False, start: Callable[[Path], None] | None = None,
                 overwrite_hint: bool = True):
        if resume and overwrite:
            raise ValueError("resume and overwrite exclude each other")
        self.directory = output_folder(directory)
        self._lock = FolderLock(self.directory).acquire()
        try:
            self.manifest = self._open(manifest, resume, overwrite, holds, start, overwrite_hint)
        except BaseException:
            self._lock.release()
            raise

    def _open(self, wanted: Manifest, resume, overwrite, holds, start, overwrite_hint) -> Manifest:
        d, kind = self.directory, wanted.kind
        stored = stored_manifest(d) if resume else None
        self.resumed = bool(resume and stored is not None)
        self.converted = self.resumed and stored.format_version < wanted.format_version   # a 0.2.0 folder
        if self.resumed:
            if stored.kind != kind:
                raise ValueError(f"{d}: cannot resume, it holds a {stored.kind}, not a {kind}; use a new output folder")
            if stored.format_version < legacy.OLDEST_RESUMABLE:
                raise ValueError(f"{d}: cannot resume, written in file format {stored.format_version}, this eqopt "
                                 f"continues formats {legacy.OLDEST_RESUMABLE} and up; use a new output folder")
            diff = stored.mismatch(wanted)
            if diff:
                raise ValueError(f"{d}: cannot resume, the stored {kind} differs in {diff}; use a new output folder")
            if stored.format_version < wanted.format_version:
                warnings.warn(f"{d}: a {kind} folder of format {stored.format_version} (eqopt 0.2.0); its manifest "
                              f"is rewritten in format {wanted.format_version} to continue it (rows and shapes "
                              "are unchanged)", stacklevel=4)
            out = stored.renewed(created=stored.created or wanted.created)
        else:
            held = False if overwrite or resume else holds(d)
            if held:
                again = "overwrite=True (--overwrite) to replace it, " if overwrite_hint else ""
                what = held if isinstance(held, str) else f"a {kind}"
                raise ValueError(f"{d}: already holds {what}; pass resume=True (--resume) to continue it, "
                                 f"{again}or choose a new output folder")
            if start is not None and not resume:
                start(d)
            out = wanted.renewed(created=wanted.created)
        write_manifest(d, out.as_dict())
        return out

    def complete(self) -> None:
        """Mark the manifest completed (the run wrote its last row)."""
        self.manifest = self.manifest.renewed(completed=True)
        write_manifest(self.directory, self.manifest.as_dict())

    def close(self) -> None:
        self._lock.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


__all__ += ["FolderDamaged"]
