"""The model: from the robot's geometry to its equations of motion."""

from .robot import Robot

__all__ = ["Robot"]
