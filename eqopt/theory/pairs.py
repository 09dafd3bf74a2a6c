"""Recognise the paper's load pairs (gravity against p, w or h) from a Load's coefficients."""

from __future__ import annotations

from dataclasses import dataclass

from ..loads import Load

__all__ = ["LoadPair", "identify_pair", "PAIR_KINDS"]

#: The second loads of the paper's pairs (acting against gravity); defined here, not in .ranges, so that
#: recognising a pair never imports the exact ranges' solvers.
PAIR_KINDS = ("p", "w", "h")


@dataclass(frozen=True)
class LoadPair:
    """Gravity g > 0 against ``kind`` with ratio = (second intensity acting upward) / g."""

    kind: str
    ratio: float


def identify_pair(load: Load) -> LoadPair | None:
    """The paper's pair for ``load`` or None.

    A pair is g > 0 plus exactly one of p, w, h, which must act against gravity (negative
    in eqopt's sign convention); ``ratio`` is then -p/g, -w/g or -h/g > 0.
    """
    if not isinstance(load, Load) or any(t.kind not in ("g",) + PAIR_KINDS for t in load.terms):
        return None
    g = load.intensity("g")
    if not g > 0:
        return None
    others = {k: load.intensity(k) for k in PAIR_KINDS if load.intensity(k) != 0.0}
    if len(others) != 1:
        return None
    (kind, value), = others.items()
    if value >= 0:
        return None
    return LoadPair(kind, -value / g)
