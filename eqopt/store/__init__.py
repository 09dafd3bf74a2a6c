"""One store for result folders: sweeps, traces and grids (the layout is described in docs/folders.md).

* :mod:`eqopt.store.manifest` - ``manifest.json``, one schema for every kind (:class:`Manifest`);
* :mod:`eqopt.store.table` - append-only CSV row tables with a recoverable tail (:class:`RowTable`);
* :mod:`eqopt.store.folder` - the lock, the manifest check and the one resume protocol
  (:class:`ResultFolder`);
* :mod:`eqopt.store.legacy` - folders written by eqopt 0.2.0, read in memory and converted on resume.

The atomic write, the fsynced append and the folder lock themselves are :mod:`eqopt.files` (the bottom
layer: scene files and figures use the atomic write too).  What a row means, and which files commit it,
stays with each kind: :mod:`eqopt.io` (sweeps), :mod:`eqopt.continuation.trace_files` (traces),
:mod:`eqopt.continuation.grids` (grids).
"""

from ..files import LOCK, FolderLock, LockError, append_bytes, atomic_write_bytes, atomic_write_text
from .folder import ResultFolder, stored_manifest
from .manifest import FORMAT_VERSION, MANIFEST, FolderDamaged, Manifest, field_of, read_json, write_manifest
from .table import RowTable, format_value

__all__ = ["Manifest", "FolderDamaged", "ResultFolder", "RowTable", "stored_manifest", "field_of", "read_json",
           "write_manifest", "format_value", "FORMAT_VERSION", "MANIFEST", "LOCK", "FolderLock", "LockError",
           "append_bytes", "atomic_write_bytes", "atomic_write_text"]
