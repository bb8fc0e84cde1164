"""Gait synthesis: ask for a displacement per cycle, get a gait (docs/synthesis.md).

Modules: :mod:`.target` (what to achieve), :mod:`.families` (parameter vector -> gait),
:mod:`.limits` (the prototype's reach and servo speed as margins), :mod:`.objective`
(the exact simulator as residuals and costs), :mod:`.seed` (starting points from the
height functions), :mod:`.search` (the search).
"""

from .families import FAMILIES, Family, MixedFamily, Type1Family, Type2Family, family
from .limits import Limits
from .objective import COSTS, Join
from .search import SynthesisResult, UnreachableTarget, synthesize
from .target import LENGTH_SCALE, Target

__all__ = ["COSTS", "FAMILIES", "LENGTH_SCALE", "Family", "Join", "Limits", "MixedFamily",
           "SynthesisResult", "Target", "Type1Family", "Type2Family", "UnreachableTarget",
           "family", "synthesize"]
