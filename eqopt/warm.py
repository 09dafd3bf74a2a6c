"""The warm state a re-solve of a nearby scene starts from: one typed record for every back-end.

A result carries a :class:`WarmState` (``Equilibrium.warm``); ``solve(..., warm_start=result)``
hands it to the back-end that made it (another back-end gets the primal state and tensions only).  Every field is in the
scaled units of :class:`~eqopt.solvers.base.DiscreteProblem` and has one meaning:

=================  ==============  ===============================================================
field              written by      meaning
=================  ==============  ===============================================================
method             solve           the back-end that made the state (its duals only fit it)
nodes, tension     solve           the primal state (N+1, 2) and the link tensions (N,)
x                  nlp             IPOPT's own primal iterate (interior coordinates, before polish)
lam_links          nlp             IPOPT multipliers of the scaled link rows |d|^2/l^2 - 1 <= 0
lam_g              nlp             all IPOPT constraint multipliers, in the compiled row order
contact_pairs      contact loop    the self-contact node pairs (K, 2) of the state
contact_forces     solve           the self-contact forces of those pairs (K,; 0 where a pair carries none), set
                                   when the state comes from another back-end (its duals do not fit)
lam_pairs          nlp             IPOPT multipliers of those pairs (K,)
obstacle_kinds     nlp             the obstacle kinds the obstacle multipliers belong to
lam_obs            nlp             IPOPT multipliers of the obstacle rows
active             equations       the active rows of the constraint set (M,)
multipliers        equations       the multipliers of the constraint set (M,)
non_crossing       contact loop    the state is known not to cross itself (skips a test)
points             nlp             the positions (P, 2) of the free points (Scene.points)
barrier            descent         "cold": restart IPOPT from its default barrier (a perturbed state)
=================  ==============  ===============================================================

No field is required: a back-end uses what is there and of the right size, and starts cold
otherwise.  ``to_arrays`` / ``from_arrays`` store the record in NPZ files without pickle.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields, replace

import numpy as np

__all__ = ["WarmState"]

_ARRAY_FIELDS = ("nodes", "tension", "x", "lam_links", "lam_g", "contact_pairs", "contact_forces", "lam_pairs", "lam_obs",
                 "active", "multipliers", "points")
_PLAIN_FIELDS = ("method", "obstacle_kinds", "non_crossing", "barrier")


@dataclass(frozen=True, eq=False)
class WarmState:
    """Warm-start data of one state (see the module docstring for every field)."""

    method: str = ""
    nodes: np.ndarray | None = None
    tension: np.ndarray | None = None
    x: np.ndarray | None = None
    lam_links: np.ndarray | None = None
    lam_g: np.ndarray | None = None
    contact_pairs: np.ndarray | None = None
    contact_forces: np.ndarray | None = None
    lam_pairs: np.ndarray | None = None
    obstacle_kinds: tuple[str, ...] | None = None
    lam_obs: np.ndarray | None = None
    active: np.ndarray | None = None
    multipliers: np.ndarray | None = None
    non_crossing: bool = False
    barrier: str = "warm"
    points: np.ndarray | None = None

    def replace(self, **changes) -> "WarmState":
        return replace(self, **changes)

    def sized(self, name: str, size: int) -> np.ndarray | None:
        """Field ``name`` as a float array if it holds exactly ``size`` numbers, else None."""
        value = getattr(self, name)
        if value is None or np.size(value) != size:
            return None
        return np.asarray(value, dtype=float).ravel()

    def pairs(self) -> np.ndarray:
        """The contact pairs as an (K, 2) integer array (empty when there are none)."""
        if self.contact_pairs is None:
            return np.zeros((0, 2), dtype=int)
        return np.asarray(self.contact_pairs, dtype=int).reshape(-1, 2)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """NPZ entries ``warm__FIELD`` for the arrays and one ``warm_json`` text entry for the rest."""
        out = {f"warm__{k}": np.asarray(getattr(self, k)) for k in _ARRAY_FIELDS if getattr(self, k) is not None}
        plain = {k: getattr(self, k) for k in _PLAIN_FIELDS}
        if plain["obstacle_kinds"] is not None:
            plain["obstacle_kinds"] = list(plain["obstacle_kinds"])
        out["warm_json"] = np.array(json.dumps(plain))
        return out

    @staticmethod
    def from_arrays(data) -> "WarmState":
        """The inverse of :meth:`to_arrays` (``data``: a mapping such as an open NPZ file)."""
        keys = set(getattr(data, "files", data))
        kw = {k: np.asarray(data[f"warm__{k}"]) for k in _ARRAY_FIELDS if f"warm__{k}" in keys}
        if "warm_json" in keys:
            plain = json.loads(str(np.asarray(data["warm_json"])))
            known = {f.name for f in fields(WarmState)}
            kw.update({k: v for k, v in plain.items() if k in known and k in _PLAIN_FIELDS})
            if kw.get("obstacle_kinds") is not None:
                kw["obstacle_kinds"] = tuple(kw["obstacle_kinds"])
        return WarmState(**kw)
