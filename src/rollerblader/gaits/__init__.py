"""Gaits: prescribed shape paths r(t) with their contact schedules."""

from .braking import brake_for, coast
from .fourier import FourierLeg, FourierSeries
from .gait import Gait, Leg
from .library import (
    BUILTIN,
    gait_from_dict,
    gait_names,
    gait_sequence,
    get_gait,
    load_gait,
    save_gait,
)
from .path import ContactEvent, ContactSchedule, Segment, ShapePath, ShapeSample
from .sequence import SequenceGait, segment_displacements
from .sinusoidal import Sinusoid, SinusoidalLeg
from .steering import BladeSteering, Steering
from .stroke import Phase, StrokeLeg

__all__ = [
    "BUILTIN", "ContactEvent", "ContactSchedule", "FourierLeg", "FourierSeries", "Gait", "Leg", "Segment", "ShapePath",
    "Phase", "ShapeSample", "Sinusoid", "SinusoidalLeg", "StrokeLeg", "gait_from_dict", "gait_names", "get_gait",
    "load_gait", "save_gait",
    "SequenceGait", "BladeSteering", "Steering", "brake_for", "coast", "gait_sequence", "segment_displacements",
]
