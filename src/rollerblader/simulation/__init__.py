"""The hybrid simulator."""

from .batch import simulate_many
from .result import ContactChange, SimResult
from .simulate import FORMULATIONS, SimulationError, SolverOptions, simulate
from .singular import SingularConfigurationError

__all__ = ["FORMULATIONS", "ContactChange", "SimResult", "SimulationError",
           "SingularConfigurationError", "SolverOptions", "simulate", "simulate_many"]
