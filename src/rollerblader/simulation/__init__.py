"""The hybrid simulator: a robot and a gait in, a trajectory out."""

from .batch import BatchResult, FailedRun, simulate_many
from .result import ContactChange, EventLog, RunStatus, SimResult
from .samples import CsvSink, SampleChunk, SampleSink
from .simulate import FORMULATIONS, SimulationError, SolverOptions, simulate
from .singular import SingularConfigurationError
from .steering import SteerResult

__all__ = ["FORMULATIONS", "BatchResult", "ContactChange", "CsvSink", "EventLog",
           "FailedRun", "RunStatus", "SampleChunk", "SampleSink", "SimResult",
           "SimulationError", "SingularConfigurationError", "SolverOptions", "SteerResult", "simulate",
           "simulate_many"]
