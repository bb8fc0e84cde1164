"""Going somewhere: gait families in closed loop (docs/control.md).

Modules: :mod:`.paths` (reference paths), :mod:`.plant` (the robot a controller drives, a
cycle at a time), :mod:`.follow` (pure pursuit at the scale of a cycle, choosing gaits
from a family), :mod:`.plots`.
"""

from .follow import FollowResult, GaitChooser, PurePursuit, follow_path
from .paths import Circle, Polyline, ReferencePath
from .plant import PlantState, SimulatedPlant, weaken

__all__ = ["Circle", "FollowResult", "GaitChooser", "PlantState", "Polyline", "PurePursuit",
           "ReferencePath", "SimulatedPlant", "follow_path", "weaken"]
