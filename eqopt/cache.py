"""One bounded cache type for the package's per-process memories (compiled NLPs, sparsity patterns, scaled
problems, recent geometry queries, ...).

:class:`BoundedCache` keeps at most ``maxsize`` entries and drops the least recently used first (a hit or a store
makes an entry the most recent).  Every cache in eqopt is meant to hold what a rebuild would give (the same
numbers), so that what it keeps changes the time of a run, not its answers; checked for the main job and eight
other workloads (bit-identical with and without the move onto this type), but an open measurement says something
kept in a process does change discover's state set (docs/discover_coverage.md, session 34: in-study against
fresh-process searches at N = 40).  A key made from ``id(obj)`` must be stored with that
object as its ``owner``: a lookup with an owner finds the entry only while the stored owner *is* that object (an
id is reused once its object is gone; the entry keeps its owner alive until it is dropped).  ``hits`` and
``misses`` count the lookups (``get`` / ``get_or_build``).

A lock guards each lookup and change (``eqopt.grid`` may run solves in threads of one process); ``build`` runs
outside it, so two threads may both build one entry (the later store wins; both built the same thing).
"""

from __future__ import annotations

import threading
from collections import OrderedDict

__all__ = ["BoundedCache"]

_MISSING = object()


class BoundedCache:
    """At most ``maxsize`` entries (least recently used dropped first; 0 keeps none: a study's switch to measure a
    run without the cache); ``name`` says whose it is (repr, errors)."""

    def __init__(self, maxsize: int, name: str):
        if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 0:
            raise ValueError(f"BoundedCache {name!r}: maxsize must be an integer >= 0, got {maxsize!r}")
        self.maxsize, self.name = maxsize, name
        self.hits = self.misses = 0
        self._entries: OrderedDict = OrderedDict()   # key -> (owner or None, value), least recent first
        self._lock = threading.Lock()

    def get(self, key, default=None, *, owner=_MISSING, accept=None):
        """The value stored under ``key`` (now the most recent), or ``default`` (a miss) when there is none, when
        ``owner`` is given and is not the entry's owner, or when ``accept(value)`` is false (the entry is left
        where it was: the caller rebuilds and stores)."""
        with self._lock:
            entry = self._entries.get(key, _MISSING)
            if entry is _MISSING or (owner is not _MISSING and entry[0] is not owner):
                self.misses += 1
                return default
            if accept is None:
                self.hits += 1
                self._entries.move_to_end(key)
                return entry[1]
        found = accept(entry[1])   # (the caller's code runs outside the lock)
        with self._lock:
            if not found:
                self.misses += 1
                return default
            self.hits += 1
            if key in self._entries:   # (another thread may have dropped it meanwhile)
                self._entries.move_to_end(key)
            return entry[1]

    def put(self, key, value, *, owner=None) -> None:
        """Store ``value`` under ``key`` (with ``owner``, see the module docstring) as the most recent entry,
        dropping the least recent ones beyond ``maxsize``."""
        with self._lock:
            self._entries[key] = (owner, value)
            self._entries.move_to_end(key)
            while len(self._entries) > self.maxsize:
                self._entries.popitem(last=False)

    def get_or_build(self, key, build, *, owner=_MISSING):
        """The value under ``key`` (for ``owner``, if given), else ``build()`` stored there and returned."""
        value = self.get(key, _MISSING, owner=owner)
        if value is _MISSING:
            value = build()
            self.put(key, value, owner=None if owner is _MISSING else owner)
        return value

    def clear(self) -> None:
        """Drop every entry and reset the counters."""
        with self._lock:
            self._entries.clear()
            self.hits = self.misses = 0

    # read-only views (tests and studies look inside): no counting, no reordering
    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key) -> bool:
        return key in self._entries

    def __iter__(self):
        with self._lock:
            return iter(list(self._entries))

    def __getitem__(self, key):
        return self._entries[key][1]

    def __repr__(self) -> str:
        return (f"BoundedCache({self.name!r}, {len(self._entries)}/{self.maxsize} entries, {self.hits} hits, "
                f"{self.misses} misses)")
