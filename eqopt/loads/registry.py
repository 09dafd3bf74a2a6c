"""The one registry of load kinds: every list of kinds in eqopt reads it.

A load kind declares itself once, in its own module (inside or outside the package), by its term
class: a :class:`~eqopt.loads.base.ClassicalTerm` subclass registers itself from its class statement
(``class MyTerm(ClassicalTerm, kind="q", name="deck", ...)``), any other
:class:`~eqopt.loads.base.LoadTerm` subclass with :func:`register_load_kind`.  What it declares
(:class:`LoadKind`):

==============  =======================================================================================
``kind``        the term's kind id (``term.kind``): the letter ("g", "p", "w", "h") or a name ("weight")
``name``        a word for texts and errors ("gravity")
``letter``      the symbol of the kind in ``Load.intensity(letter)``, ``with_intensity`` (None: no letter)
``toml_key``    the key in a scene file's ``[load]`` table (None: not writable)
``keyword``     the keyword of ``Load(keyword=...)`` (None: none)
``parameter``   the sweep / trace / grid / load-cycle parameter (the ratio of this load acting against
                gravity to gravity) and the CLI's ``--param`` choice (None: not a parameter)
``description`` the parameter's description (``sweep`` summaries, CLI help)
``with_gravity`` the parameter counts the load acting *with* gravity (snow), not against it (the default)
``linear_in_intensity`` the nodal forces are linear in the intensity (F(c q) = c F(q) at every shape): a trace
                over the kind's parameter then takes dR/dlam as the exact R(1) - R(0) instead of a central
                difference (default False: a user kind stays on the difference unless it declares this)
``term``        the term class
==============  =======================================================================================

The views :data:`LETTERS`, :data:`TOML_KEYS` and :func:`parameters` are live: a kind registered
after eqopt was imported (a user's file) appears in them, so sweep parameters, scene files and the
command line take it.  Registering a second kind under a taken letter, TOML key, keyword or parameter
raises ValueError, unless it is the same class (same qualified name: a script or notebook cell
run again, a file imported under another name), which then replaces the old one.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["LoadKind", "register_load_kind", "unregister_load_kind", "load_kinds", "get_load_kind",
           "kind_by_keyword", "kind_names", "parameters", "parameter_label", "parameter_sense", "LETTERS", "TOML_KEYS", "LiveMapping"]


def check_real(name: str, value) -> float:
    """Return ``value`` as a finite float or raise ValueError naming the field."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


@dataclass(frozen=True)
class LoadKind:
    """What one load kind declares (see the module docstring)."""

    kind: str
    name: str
    term: type
    letter: str | None = None
    toml_key: str | None = None
    keyword: str | None = None
    parameter: str | None = None
    description: str | None = None
    #: the sweep parameter is the ratio of this load acting with gravity (snow: s/g = 0.3 is Gravity(1) + Snow(0.3)),
    #: not against it (h/g = 0.3 is Gravity(1) - Pressure(0.3), the default)
    with_gravity: bool = False
    #: the nodal forces are linear in the intensity (see the module docstring); False: not declared
    linear_in_intensity: bool = False
    #: ``Load(keyword=value)``: the terms it stands for (default: ``term(value)`` after a real-number check)
    from_keyword: Callable | None = field(default=None, compare=False)

    def __post_init__(self):
        for label in ("kind", "name"):
            value = getattr(self, label)
            if not isinstance(value, str) or not value:
                raise ValueError(f"LoadKind.{label} must be a non-empty string, got {value!r}")
        for label in ("letter", "toml_key", "keyword", "parameter"):
            value = getattr(self, label)
            if value is not None and (not isinstance(value, str) or not value.isidentifier()):
                raise ValueError(f"LoadKind.{label} must be None or an identifier, got {value!r}")
        if self.parameter is not None and self.letter is None:
            raise ValueError(f"LoadKind {self.kind!r}: a sweep parameter needs a letter (its intensity is set by "
                             "Load.with_intensity(letter, value))")
        if self.parameter == "L":
            raise ValueError("LoadKind.parameter 'L' is the length ratio L/x0")

    def terms(self, value) -> list:
        """The terms of ``Load(keyword=value)``."""
        if self.from_keyword is not None:
            return list(self.from_keyword(value))
        return [self.term(check_real(f"load.{self.letter or self.kind} ({self.name})", value))]

    @property
    def label(self) -> str:
        """The parameter's axis label, e.g. ``h/g``."""
        return f"{self.parameter}/g"

    def _claims(self):
        # kind ids and letters share one namespace (get_load_kind looks a key up as either)
        ids = {("kind", self.kind)} | ({("kind", self.letter)} if self.letter is not None else set())
        return ids | {(f, getattr(self, f)) for f in ("letter", "toml_key", "keyword", "parameter")
                      if getattr(self, f) is not None}


#: kind id -> LoadKind, in registration order
_REGISTRY: dict[str, LoadKind] = {}
#: load_kinds() of the registry as it is (None: changed since)
_SORTED: list = [None]


def _same_class(a: type, b: type) -> bool:
    """A definition run again: the same class name (its module may differ: a script run twice, exec'd text)."""
    return a.__qualname__ == b.__qualname__


def register_load_kind(kind: LoadKind) -> LoadKind:
    """Register ``kind`` (see the module docstring for clashes); returns it."""
    if not isinstance(kind, LoadKind):
        raise ValueError(f"register_load_kind needs a LoadKind, got {kind!r}")
    claims = kind._claims()
    rerun = []
    for other in _REGISTRY.values():
        clash = claims & other._claims()
        if not clash:
            continue
        if _same_class(other.term, kind.term):
            rerun.append(other.kind)  # the same definition run again: replaced below
            continue
        what = ", ".join(f"{f} {v!r}" for f, v in sorted(clash))
        raise ValueError(f"load kind {kind.name!r} ({kind.term.__qualname__}): {what} already belongs to load kind "
                         f"{other.name!r} ({other.term.__module__}.{other.term.__qualname__})")
    for old in rerun:
        del _REGISTRY[old]
    _REGISTRY[kind.kind] = kind
    _SORTED[0] = None
    return kind


def unregister_load_kind(kind: str) -> None:
    """Remove a registered kind by its kind id (for tests and interactive sessions)."""
    if kind not in _REGISTRY:
        raise KeyError(f"no load kind {kind!r} is registered")
    del _REGISTRY[kind]
    _SORTED[0] = None


def load_kinds() -> tuple[LoadKind, ...]:
    """Every registered kind, in the order of the terms in a Load (display rank), then of registration."""
    if _SORTED[0] is None:
        _SORTED[0] = tuple(sorted(_REGISTRY.values(), key=lambda k: getattr(k.term, "display_rank", 0)))
    return _SORTED[0]


def get_load_kind(key: str) -> LoadKind:
    """The kind with this kind id or letter (ValueError naming the registered ones otherwise)."""
    if key in _REGISTRY:
        return _REGISTRY[key]
    for k in _REGISTRY.values():
        if k.letter == key:
            return k
    raise ValueError(f"unknown load kind {key!r}; registered kinds are {[k.kind for k in load_kinds()]}")


def kind_by_keyword(keyword: str) -> LoadKind | None:
    """The kind whose ``Load(...)`` keyword is ``keyword``, or None."""
    for k in _REGISTRY.values():
        if k.keyword == keyword:
            return k
    return None


class LiveMapping(Mapping):
    """A read-only mapping rebuilt from the registry at every access (so late registrations show)."""

    def __init__(self, build: Callable[[], dict]):
        self._build = build

    def __getitem__(self, key):
        return self._build()[key]

    def __iter__(self):
        return iter(self._build())

    def __len__(self) -> int:
        return len(self._build())

    def __repr__(self) -> str:
        return repr(self._build())


class _Letters(Sequence):
    """The letters of the registered kinds, live (``"p" in LETTERS``)."""

    def _tuple(self) -> tuple[str, ...]:
        return tuple(k.letter for k in load_kinds() if k.letter is not None)

    def __getitem__(self, i):
        return self._tuple()[i]

    def __len__(self) -> int:
        return len(self._tuple())

    # Sequence's own __iter__ / __contains__ index one letter at a time, each index rebuilding the tuple
    # (K^2 for "g" in LOAD_KINDS, which Load.intensity asks on every call: 2 ms of a 4 ms start); one tuple
    def __iter__(self):
        return iter(self._tuple())

    def __contains__(self, letter) -> bool:
        return letter in self._tuple()

    def __eq__(self, other) -> bool:
        return tuple(self) == tuple(other) if isinstance(other, Sequence) else NotImplemented

    def __hash__(self) -> int:
        return hash(self._tuple())

    def __repr__(self) -> str:
        return repr(self._tuple())


#: letters of the registered kinds ("g", "p", "w", "h", then any registered later), live
LETTERS = _Letters()
#: scene-file ``[load]`` key -> term class (``from_toml_value`` reads, ``toml_value`` writes), live
TOML_KEYS = LiveMapping(lambda: {k.toml_key: k.term for k in load_kinds() if k.toml_key is not None})


def parameters() -> dict[str, str]:
    """Load-ratio parameter -> description, for every kind that declares one (sweeps, traces, the CLI)."""
    return {k.parameter: k.description or f"{k.name} / gravity, {k.label} ({k.name} against gravity)"
            for k in load_kinds() if k.parameter is not None}


def parameter_kind(parameter: str) -> LoadKind | None:
    """The kind whose parameter is ``parameter``, or None."""
    for k in load_kinds():
        if k.parameter == parameter:
            return k
    return None


def parameter_label(parameter: str) -> str:
    """Axis label of a sweep parameter: ``h/g`` for a load ratio, ``L/x0`` for the length ratio."""
    if parameter == "L":
        return "L/x0"
    k = parameter_kind(parameter)
    return k.label if k is not None else parameter


def parameter_sense(parameter: str) -> float:
    """The intensity per unit of a load-ratio parameter and of gravity: -1 against gravity, +1 with it."""
    k = parameter_kind(parameter)
    return 1.0 if (k is not None and k.with_gravity) else -1.0


def kind_names(terms) -> str:
    """The registered names of the terms' kinds, each once, in order ("bridge, wind"), for messages."""
    names = []
    for t in terms:
        k = _REGISTRY.get(getattr(t, "kind", None))
        name = k.name if k is not None else type(t).__name__
        if name not in names:
            names.append(name)
    return ", ".join(names)
