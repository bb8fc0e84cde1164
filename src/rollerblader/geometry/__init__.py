"""Geometric analysis of the two-blade mode: connection fields and height functions.

Modules: :mod:`.connection` (slices of shape space, the local connection and the momentum
term's coefficient on a grid, singular points masked; the height function's central
differences and the se(2) bracket beside the connection they use), :mod:`.height` (height
functions, their convention and derivation, the small-loop displacement estimate and its comparison
with the exact simulation), :mod:`.plots` (figures in the style of sysplotter's).
See docs/geometry.md.
"""

from .connection import (
    ConnectionFields,
    ShapeSlice,
    connection_fields,
    local_connection,
    se2_bracket,
)
from .height import (
    EstimateRow,
    LoopEstimate,
    SinusoidalLoop,
    compare_with_simulation,
    estimate_loop,
    height_function,
)

__all__ = ["ConnectionFields", "EstimateRow", "LoopEstimate", "ShapeSlice", "SinusoidalLoop",
           "compare_with_simulation", "connection_fields", "estimate_loop", "height_function",
           "local_connection", "se2_bracket"]
