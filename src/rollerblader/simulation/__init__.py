"""The hybrid simulator: a robot and a gait in, a trajectory out."""

from .batch import BatchResult, FailedRun, simulate_many
from .mujoco_engine import (
    EngineComparison,
    MujocoOptions,
    MujocoResult,
    compare_engines,
    simulate_mujoco,
)
from .result import ContactChange, EventLog, RunStatus, SimResult
from .samples import CsvSink, SampleChunk, SampleSink
from .simulate import FORMULATIONS, SimulationError, SolverOptions, Start, simulate
from .singular import SingularConfigurationError
from .steering import SteerResult

__all__ = ["FORMULATIONS", "BatchResult", "ContactChange", "CsvSink", "EngineComparison",
           "EventLog", "FailedRun", "MujocoOptions", "MujocoResult", "RunStatus",
           "SampleChunk", "SampleSink", "SimResult", "SimulationError",
           "SingularConfigurationError", "SolverOptions", "Start", "SteerResult",
           "compare_engines", "simulate", "simulate_many", "simulate_mujoco"]
