"""Frozen records for the continuum route's results, without the dataclass machinery's class-creation cost.

A frozen ``@dataclass`` compiles ``__init__``, ``__repr__``, ``__eq__``, ``__hash__``, ``__setattr__`` and
``__delattr__`` from source when its class is created: 0.5-1.4 ms a class on the shared machine, and the
continuum route's first call in a process created five of them (``Classical``, ``GroundedCatenary``,
``GroundedOutcome``, ``SmoothSolution``, ``ContinuumEquilibrium``: ~5 ms, half the first call's module loading;
issue 24 goal 4).  These classes are plain Python: each writes its own ``__init__`` (its fields in order,
positional or by name, with the dataclass's defaults) that stores them with :meth:`Record._store`, and names its
fields in ``_fields``.  This base gives what the dataclasses gave:

* assignment and deletion raise :class:`dataclasses.FrozenInstanceError`, as a frozen dataclass does
  (``functools.cached_property`` still works: it writes the instance's ``__dict__`` directly);
* ``repr`` lists the fields (``_no_repr`` leaves some out, as ``field(repr=False)`` did);
* ``==`` and ``hash`` are the object's identity (``eq=False``); :class:`Value` compares and hashes the fields
  (``_no_compare`` leaves some out, as ``field(compare=False)`` did), the class too;
* pickling and copying work as for any plain object (the state is the instance ``__dict__``, restored without
  ``__setattr__``);
* ``replace(**changes)``: a copy with some fields changed (``dataclasses.replace`` wants a dataclass).
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError

__all__ = ["Record", "Value"]


class Record:
    """A frozen record compared by identity (see the module docstring)."""

    __slots__ = ()
    #: the fields in the constructor's order
    _fields: tuple[str, ...] = ()
    #: fields left out of ``repr``
    _no_repr: frozenset = frozenset()

    def _store(self, values: dict) -> None:
        self.__dict__.update(values)

    def __setattr__(self, name, value):
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name):
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}={getattr(self, k)!r}" for k in self._fields if k not in self._no_repr)
        return f"{type(self).__qualname__}({parts})"

    def replace(self, **changes):
        """A copy with the named fields changed (the constructor runs again)."""
        unknown = sorted(set(changes) - set(self._fields))
        if unknown:
            raise TypeError(f"{type(self).__name__} has no field {unknown[0]!r}")
        return type(self)(**{k: changes.get(k, getattr(self, k)) for k in self._fields})


class Value(Record):
    """A frozen record compared and hashed by its fields (a frozen dataclass with ``eq=True``)."""

    __slots__ = ()
    #: fields left out of ``==`` and ``hash``
    _no_compare: frozenset = frozenset()

    def _key(self) -> tuple:
        return tuple(getattr(self, k) for k in self._fields if k not in self._no_compare)

    def __eq__(self, other):
        if other.__class__ is self.__class__:
            return self._key() == other._key()
        return NotImplemented

    def __hash__(self):
        return hash(self._key())
