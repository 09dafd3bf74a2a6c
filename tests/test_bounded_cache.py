"""The one bounded cache type (:class:`eqopt.cache.BoundedCache`) that every per-process memory of eqopt uses.

Pure bookkeeping: the expected contents follow from the least-recently-used rule by hand (no numerics, no
tolerances).  The last test checks the identity rule where a module keys by ``id()`` (the deflation's problems).
"""

from __future__ import annotations

import numpy as np
import pytest

from eqopt.cache import BoundedCache


def test_the_least_recently_used_entry_is_dropped_first():
    cache = BoundedCache(3, "test")
    for k in "abc":
        cache.put(k, k.upper())
    assert cache.get("a") == "A"            # a is now the most recent: b is the oldest
    cache.put("d", "D")
    assert list(cache) == ["c", "a", "d"] and "b" not in cache and len(cache) == 3
    cache.put("c", "C2")                    # a store refreshes too: a is the oldest now
    cache.put("e", "E")
    assert list(cache) == ["d", "c", "e"] and cache["c"] == "C2"


def test_get_or_build_builds_once_and_counts():
    cache, calls = BoundedCache(2, "test"), []

    def build():
        calls.append(1)
        return None                         # a stored None is a value, not a miss
    assert cache.get_or_build("k", build) is None and cache.get_or_build("k", build) is None
    assert len(calls) == 1 and (cache.hits, cache.misses) == (1, 1)
    assert cache.get("other", "absent") == "absent" and cache.misses == 2


def test_an_entry_stored_for_an_owner_is_found_only_for_that_object():
    """A key made from id(obj) can be reused by another object once obj is gone: the owner is compared by
    identity, and a stale entry is rebuilt in place."""
    cache = BoundedCache(4, "test")
    first, second = object(), object()
    cache.put(7, "first's", owner=first)
    assert cache.get(7, owner=first) == "first's"
    assert cache.get(7, owner=second) is None                        # same key, another object: a miss
    assert cache.get_or_build(7, lambda: "second's", owner=second) == "second's"
    assert cache.get(7, owner=first) is None and len(cache) == 1
    assert cache.get(7) == "second's"                                # no owner asked: the entry as stored


def test_a_rejected_entry_is_a_miss_and_keeps_its_place():
    cache = BoundedCache(2, "test")
    cache.put("old", 1)
    cache.put("new", 2)
    assert cache.get("old", accept=lambda v: v > 5) is None and cache.misses == 1
    cache.put("third", 3)                   # "old" was not refreshed by the rejected lookup: it goes
    assert list(cache) == ["new", "third"]


def test_clear_empties_and_resets_the_counters():
    cache = BoundedCache(2, "test")
    cache.get_or_build("a", lambda: 1)
    cache.get_or_build("a", lambda: 1)
    cache.clear()
    assert len(cache) == 0 and (cache.hits, cache.misses) == (0, 0) and list(cache) == []
    assert cache.get_or_build("a", lambda: 2) == 2


def test_size_zero_keeps_nothing_and_a_bad_size_is_refused():
    cache = BoundedCache(0, "off")
    assert cache.get_or_build("a", lambda: 1) == 1 and len(cache) == 0
    for bad in (-1, 2.5, True, "8"):
        with pytest.raises(ValueError, match=r"'named'.*maxsize.*" + repr(bad).replace(".", r"\.")):
            BoundedCache(bad, "named")


def test_the_deflation_problem_cache_checks_the_scene_by_identity():
    """A stale entry under id(scene) stored for another object is not served: the scene's own problem is built."""
    import eqopt
    from eqopt.discovery import deflation

    scene = eqopt.builtin_scene("tent")
    deflation._PROBLEMS.put(id(scene), "stale", owner=object())
    problem, cons = deflation._problem_and_constraints(scene, np.zeros((0, 2), dtype=int))
    assert not isinstance(problem, str) and problem.N == scene.segments
    again, cons_again = deflation._problem_and_constraints(scene, np.zeros((0, 2), dtype=int))
    assert again is problem and cons_again is cons
