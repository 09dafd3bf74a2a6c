"""The manifest every result folder holds: ``DIR/manifest.json``, one schema for sweeps, traces and grids.

Fields (format 4)::

    kind            "sweep" | "trace" | "grid"
    format_version  4 (FORMAT_VERSION; 0.2.0 wrote flat manifests of format 3, or none for traces)
    scene           the scene as TOML text (what Scene.from_dict(tomllib.loads(...)) reads back)
    parameter       the swept or traced parameter ("h", "p", "w", "L", a registered kind's name)
    options         the kind's settings that decide its rows (a sweep's values, directions and solver
                    settings; a trace's range; a grid's values and lengths): a resume must match them
    created         UTC time the folder's first run started (ISO 8601, "...Z")
    updated         UTC time of the last manifest write (a run started, resumed or completed)
    eqopt_version   the eqopt that last wrote the folder
    completed       True once the run wrote its last row (a resume then has nothing to compute)

The manifest is rewritten atomically (:func:`eqopt.files.atomic_write_text`), never edited in place.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from ..files import atomic_write_text

__all__ = ["Manifest", "FolderDamaged", "MANIFEST", "FORMAT_VERSION", "KINDS", "read_json",
           "write_manifest", "now", "field_of", "running_version"]

MANIFEST = "manifest.json"
#: version of the folder layout (bump on incompatible changes).  3: eqopt 0.2.0's sweep and grid manifests
#: (flat: every setting at the top level); 4: this schema, also for traces (which had none)
FORMAT_VERSION = 4
KINDS = ("sweep", "trace", "grid")


class FolderDamaged(ValueError):
    """A result folder's manifest (or a file it needs) cannot be read; the message names the file."""


def now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def running_version() -> str:
    """The version of the running eqopt (its installed metadata; the source tree's when not installed)."""
    from importlib import metadata
    try:
        return metadata.version("eqopt")
    except metadata.PackageNotFoundError:  # running from a source tree
        from .. import __version__
        return __version__


@dataclass(frozen=True)
class Manifest:
    """The contents of ``manifest.json`` (see the module docstring)."""

    kind: str
    scene: str
    parameter: str
    options: dict = field(default_factory=dict)
    created: str = field(default_factory=now)
    updated: str = field(default_factory=now)
    eqopt_version: str = field(default_factory=running_version)
    completed: bool = False
    format_version: int = FORMAT_VERSION

    def as_dict(self) -> dict:
        d = asdict(self)
        return {"kind": d.pop("kind"), "format_version": d.pop("format_version"), **d}

    def mismatch(self, other: "Manifest") -> list[str]:
        """The fields (scene, parameter, option names) in which ``other`` asks for different rows."""
        diff = [k for k in ("kind", "scene", "parameter") if getattr(self, k) != getattr(other, k)]
        keys = list(self.options) + [k for k in other.options if k not in self.options]
        return diff + [k for k in keys if _plain(self.options.get(k)) != _plain(other.options.get(k))]

    def renewed(self, **changes) -> "Manifest":
        """This manifest as rewritten now by this eqopt (``updated``, ``eqopt_version``, format 4)."""
        return replace(self, updated=now(), eqopt_version=running_version(), format_version=FORMAT_VERSION, **changes)

    @classmethod
    def from_dict(cls, data: dict, path) -> "Manifest":
        """A format-4 manifest from its JSON object; a missing or malformed field names ``path``."""
        version = field_of(path, data, "format_version", int)
        if version > FORMAT_VERSION:
            raise FolderDamaged(f"{path}: written by a newer eqopt (folder format {version}; this eqopt reads up "
                                f"to {FORMAT_VERSION}): upgrade eqopt to read it")
        kind = field_of(path, data, "kind", str)
        if kind not in KINDS:
            raise FolderDamaged(f"{path}: field 'kind' must be one of {list(KINDS)}, got {kind!r}")
        return cls(kind=kind, scene=field_of(path, data, "scene", str),
                   parameter=field_of(path, data, "parameter", str), options=field_of(path, data, "options", dict),
                   created=str(data.get("created", "")), updated=str(data.get("updated", "")),
                   eqopt_version=str(data.get("eqopt_version", "")), completed=bool(data.get("completed", False)),
                   format_version=version)


def _plain(value):
    """A value as it reads back from JSON (tuples as lists, numbers as JSON numbers)."""
    return json.loads(json.dumps(value, default=float))


def field_of(path, data: dict, key: str, kind):
    """``data[key]`` checked to be of ``kind``; a missing or wrong field names the manifest file."""
    value = data.get(key)
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise FolderDamaged(f"{path}: field {key!r} is missing or malformed (got {value!r})")
    return value


def read_json(path: Path, what: str = "manifest") -> dict:
    """The JSON object in ``path``; every error names the file."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FolderDamaged(f"{path}: not a valid {what} ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict):
        raise FolderDamaged(f"{path}: not a valid {what} (expected a JSON object, got {type(data).__name__})")
    return data


def write_manifest(directory, data: dict) -> Path:
    """Write ``DIR/manifest.json`` atomically from a JSON object (a :meth:`Manifest.as_dict`)."""
    path = Path(directory) / MANIFEST
    atomic_write_text(path, json.dumps(data, indent=2, default=float) + "\n")
    return path
