"""rollerblader: model, simulate, drive and track the ROLLERBLADER robot.

Chitta, Heger and Kumar, "Design and Gait Control of a Rollerblading Robot", ICRA 2004.
"""

from ._validation import ParameterError, RollerbladerError
from .gaits import Gait, get_gait, load_gait
from .model import Robot
from .trajectory import Trajectory

__version__ = "0.1.0"

__all__ = ["Gait", "ParameterError", "Robot", "RollerbladerError", "Trajectory", "get_gait",
           "load_gait", "__version__"]
