"""Every equilibrium at one parameter, not only the one a start leads to (:func:`discover`).

See :mod:`eqopt.discovery.search` for the sources of starts and the exhaustion criterion,
:mod:`eqopt.discovery.deflation` for deflated Newton, :mod:`eqopt.discovery.landing` for where a sweep's
jump lands, and docs/discovery.md.
"""

from .result import DiscoveryResult, FoundState, SearchRecord, Source, Stable, Symmetry
from .search import discover

__all__ = ["discover", "DiscoveryResult", "FoundState", "SearchRecord", "Source", "Stable", "Symmetry"]
