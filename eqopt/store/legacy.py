"""Folders written by eqopt 0.2.0 (before the one manifest schema): read in memory, converted on resume.

0.2.0 wrote

* sweeps and grids: a flat ``manifest.json`` (format 3: every setting at the top level, no ``options``,
  ``updated`` or ``completed``), the same tables and shape files as today;
* traces: no manifest; the scene (as a dict), parameter and range were in ``special.json``.

:func:`upgrade` turns either into a :class:`~eqopt.store.manifest.Manifest` (its ``format_version`` still
says what is on disk).  Reading (``load_sweep``, ``load_grid``) never writes; a run that resumes such a
folder rewrites its manifest in format 4 (:class:`~eqopt.store.folder.ResultFolder`, with a warning that
says so), which is the whole conversion: rows and shapes are unchanged.
"""

from __future__ import annotations

from pathlib import Path

from .manifest import MANIFEST, FolderDamaged, Manifest, field_of, read_json

__all__ = ["upgrade", "COMMON", "OLDEST_RESUMABLE", "TRACE_META"]

#: the top-level fields of a format-4 manifest; everything else of a flat 0.2.0 manifest is an option
COMMON = ("kind", "format_version", "scene", "parameter", "options", "created", "updated", "eqopt_version",
          "completed")
#: the oldest format a run may continue (older sweep tables lack columns; reading them still works)
OLDEST_RESUMABLE = 3
#: where a 0.2.0 trace kept its scene, parameter and range
TRACE_META = "special.json"


def flat(data: dict, path) -> Manifest:
    """A 0.2.0 sweep or grid manifest (format <= 3, all settings at the top level)."""
    kind = data.get("kind", "sweep")
    if kind not in ("sweep", "grid"):
        raise FolderDamaged(f"{path}: field 'kind' must be 'sweep' or 'grid' in a format-3 manifest, got {kind!r}")
    version = data.get("format_version", 1)
    return Manifest(kind=kind, scene=field_of(path, data, "scene", str),
                    parameter=field_of(path, data, "parameter", str),
                    options={k: v for k, v in data.items() if k not in COMMON},
                    created=str(data.get("created", "")), updated=str(data.get("created", "")),
                    eqopt_version=str(data.get("eqopt_version", "")), completed=False,
                    format_version=version if isinstance(version, int) else 1)


def trace(folder: Path) -> Manifest | None:
    """The manifest of a 0.2.0 trace folder, from its ``special.json`` (None: no trace there)."""
    path = folder / TRACE_META
    if not path.exists():
        return None
    meta = read_json(path, "trace record")
    try:
        from ..scene import Scene
        scene = Scene.from_dict(field_of(path, meta, "scene", dict)).to_toml()
        start, stop = float(meta["start"]), float(meta["stop"])
    except (KeyError, TypeError, ValueError) as exc:
        raise FolderDamaged(f"{path}: damaged ({type(exc).__name__}: {exc})") from None
    return Manifest(kind="trace", scene=scene, parameter=field_of(path, meta, "parameter", str),
                    options={"start": start, "stop": stop}, created="", updated="", eqopt_version="",
                    completed=meta.get("status") not in (None, "running"), format_version=3)


def upgrade(folder: Path, data: dict | None) -> Manifest | None:
    """The manifest of ``folder`` from its stored ``manifest.json`` object (None: there is none)."""
    if data is None:
        return trace(folder)
    version = data.get("format_version")
    if not isinstance(version, int) or isinstance(version, bool) or version <= 3:
        return flat(data, folder / MANIFEST)
    return Manifest.from_dict(data, folder / MANIFEST)
