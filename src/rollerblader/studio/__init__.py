"""The gait studio: a local web page over the package's API (``rollerblader studio``).

Design a gait (built in, or a file from the studio's folder), watch the exact simulation
redraw as parameters change, and drive the robot from the keyboard or a gamepad. See
``docs/studio.md``. It is a local tool: no authentication, one user.
"""

from .app import create_app
from .engine import Command, Drive, drive_gait, run_gait
from .server import serve
from .workspace import PathRefused, Workspace

__all__ = ["Command", "Drive", "PathRefused", "Workspace", "create_app", "drive_gait",
           "run_gait", "serve"]
