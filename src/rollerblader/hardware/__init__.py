"""The physical prototype: leg kinematics, servos, the MiniSSC II link, gait playback.

Modules, one job each:

* :mod:`.legs` -- 3-joint leg kinematics (gamma, d, blade height) <-> joints <-> servos;
* :mod:`.lift` -- blade height while a blade is up;
* :mod:`.servos` -- the HS-805BB speed rating and the peak speed report;
* :mod:`.calibration` -- servo angle <-> MiniSSC II position count (TOML);
* :mod:`.poses` -- named poses (the safe pose);
* :mod:`.playback` -- gait -> servo series, safe ramps, the checked frame plan;
* :mod:`.minissc` -- protocol bytes, link capacity, the pyserial link, dry runs;
* :mod:`.streamer` -- fixed-rate absolute-deadline streaming, stop and abort;
* :mod:`.record` -- the CSV of the frames actually sent, written as they are sent;
* :mod:`.emulator` -- a MiniSSC II emulator on TCP or a pseudo-terminal;
* :mod:`.servo_model` -- servo dynamics (lag and gain) and the gait the legs then follow;
* :mod:`.loads` -- joint and servo torques of a gait, the torque rating, balancing springs;
* :mod:`.plots` -- 3D blade paths, servo angles and speeds (matplotlib).

See ``docs/hardware.md`` and ``docs/servo-model.md``.
"""

from .calibration import Calibration, LimitError, ServoCalibration
from .legs import GEAR, LEGS, SERVO_NAMES, LegGeometry, ReachError
from .lift import LiftProfile, blade_heights
from .loads import (
    HS805BB_TORQUE,
    LoadReport,
    LoadSeries,
    Spring,
    TorqueRating,
    best_spring,
    gait_loads,
    joint_torques,
)
from .minissc import LinkError, SerialLink, check_link, frame, packet
from .playback import (
    GaitCheck,
    Plan,
    PlaybackOptions,
    Rig,
    ServoSeries,
    check_gait,
    gait_series,
    plan_playback,
    ramp,
    stream_plan,
)
from .poses import Pose
from .record import SentLog
from .servo_model import FollowedLeg, ServoDynamics, ServoResponse, follow
from .servos import HS805BB, ServoModel, SpeedError, SpeedReport
from .streamer import Stop, Streamer, StreamResult, VirtualClock, stop_on_signals

__all__ = [
    "GEAR", "HS805BB", "HS805BB_TORQUE", "LEGS", "SERVO_NAMES", "Calibration", "FollowedLeg",
    "GaitCheck", "LegGeometry", "LiftProfile", "LimitError", "LinkError", "LoadReport",
    "LoadSeries", "Plan", "PlaybackOptions", "Pose", "ReachError", "Rig", "SentLog",
    "SerialLink", "ServoCalibration", "ServoDynamics", "ServoModel", "ServoResponse",
    "ServoSeries", "SpeedError", "SpeedReport", "Spring", "Stop", "StreamResult", "Streamer",
    "TorqueRating", "VirtualClock", "best_spring", "blade_heights", "check_gait",
    "check_link", "follow", "frame", "gait_loads", "gait_series", "joint_torques", "packet",
    "plan_playback", "ramp", "stop_on_signals", "stream_plan",
]
