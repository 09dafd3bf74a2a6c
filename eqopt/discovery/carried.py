"""Runs carried on from one bead batch to the next: the search's side of :func:`.relaxation.relax_jobs`'s tail.

A relaxation left alone in its batch (the others ended) is suspended there and stepped on with the search's next
batch (:data:`.search.SOLO_TAIL`).  Its outcome is offered where it ends - later than it would have been, so a
state it finds is known later and the starts between see fewer known states.  Its bead steps, start, solve and
states are counted in a record of its own source (:func:`settle_carried`), not in the record open when it ends.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .relaxation import Suspended
from .result import Source

__all__ = ["Carried", "settle_carried", "finish_carried"]


@dataclass(frozen=True)
class Carried:
    """A suspended relaxation (``job``) of the search: its start's name, the saddles its probes passed, the
    source whose batch it started in and the bead step it was first suspended at."""

    job: Suspended
    how: str
    passed: list
    source: Source
    at: int

    def moved(self, job: Suspended) -> Carried:
        return replace(self, job=job)


def settle_carried(S, carried: Carried, bead, where: str = "") -> None:
    """The outcome ``bead`` of a carried run offered by the search ``S`` (a ``_Search``) under a record of the
    run's own source, which says where it was suspended and where it ended; the record open meanwhile keeps its
    own counts and bead steps."""
    where = where or ("after the rounds" if S._open is None else f"in the {S._open[0].value} source's batch")
    saved = (S._open, S.deflations, S._steps0, S._replayed0)
    steps, replayed = S.bead_steps, S.replayed
    S.begin(carried.source)
    S.settle((carried.how, bead, carried.passed))
    S.end(f"the run from [{carried.how}], suspended at bead step {carried.at} (alone in its batch), stepped on "
          f"with the next batch; it ended {where} at step {bead.steps}")
    S._open, S.deflations, S._steps0, S._replayed0 = saved
    S._steps0 += S.bead_steps - steps
    S._replayed0 += S.replayed - replayed


def finish_carried(S, where: str) -> None:
    """The search's carried runs stepped to their ends (together) and offered; ``where``: when (their records)."""
    if S.carried:
        S.relax_all([], where=where)
