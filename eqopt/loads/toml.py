"""Scene-file keys of the load terms: ``[load] gravity = 1.0`` etc. (read by eqopt.scene)."""

from __future__ import annotations

from .bridge import BridgeTerm
from .gravity import GravityTerm
from .pressure import PressureTerm
from .weight import WeightTerm
from .wind import WindTerm

__all__ = ["TOML_TERMS"]

#: [load] table key -> term class (``from_toml_value`` reads the value, ``toml_value`` writes it)
TOML_TERMS = {cls.toml_key: cls for cls in (GravityTerm, BridgeTerm, WindTerm, PressureTerm, WeightTerm)}
