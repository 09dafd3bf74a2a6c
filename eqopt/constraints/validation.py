"""Input validation shared by scenes and obstacles: :class:`SceneError` and the field readers.

They live here (not in :mod:`eqopt.scene`) because the obstacle classes of
:mod:`eqopt.constraints.obstacles` validate their fields too and
:mod:`eqopt.scene` imports the obstacles; ``eqopt.scene.SceneError`` is the
same class, re-exported.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

__all__ = ["SceneError", "real", "point", "number", "items"]


class SceneError(ValueError):
    """Invalid scene input.  ``field`` names the offending field, ``value`` its value."""

    def __init__(self, field: str, value: Any, reason: str, source: str | None = None):
        self.field = field
        self.value = value
        self.source = source
        self.reason = reason
        where = f" in {source}" if source else ""
        super().__init__(f"{field}{where}: {reason} (got {value!r})")


def real(field: str, value, *, source=None) -> float:
    """``value`` as a finite float, else :class:`SceneError` naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SceneError(field, value, "must be a real number", source)
    v = float(value)
    if not math.isfinite(v):
        raise SceneError(field, value, "must be finite", source)
    return v


def point(field: str, value, *, source=None) -> tuple[float, float]:
    """``value`` as a pair of finite floats, else :class:`SceneError` naming ``field``."""
    try:
        items = list(value)
    except TypeError:
        raise SceneError(field, value, "must be a pair (x, y) of numbers", source) from None
    if len(items) != 2:
        raise SceneError(field, value, "must be a pair (x, y) of numbers", source)
    return (real(f"{field}[0]", items[0], source=source), real(f"{field}[1]", items[1], source=source))


def number(field: str, value, *, positive: bool = False, nonneg: bool = False) -> float:
    """``float(value)`` (anything float() takes: numpy scalars, a numeric string), finite and, if asked, > 0 or
    >= 0; else a ValueError "``field`` must be ..., got ``value``" (the membrane and mooring inputs)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{field} must be finite, got {value!r}")
    if positive and not v > 0.0:
        raise ValueError(f"{field} must be > 0, got {value!r}")
    if nonneg and v < 0.0:
        raise ValueError(f"{field} must be >= 0, got {value!r}")
    return v


def items(field: str, value, single: type, hint: str) -> tuple:
    """``value`` as a tuple of entries: one ``single`` given on its own, or any iterable of entries; anything else
    is a SceneError naming ``field`` (``hint`` says what it must be).  The entries themselves are the caller's
    to check."""
    if isinstance(value, single):
        return (value,)
    try:
        return tuple(value)
    except TypeError:
        raise SceneError(field, value, hint) from None
