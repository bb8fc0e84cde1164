"""The plant a controller drives, one gait cycle at a time.

:class:`SimulatedPlant` is the robot in simulation: each cycle is an exact run of the
chosen gait from the state the last one ended in (pose and body velocity; the dynamics do
not depend on where the robot is, so a cycle is simulated from the origin and placed at
the current pose). It may differ from the controller's model: its own robot file (masses,
hip width; a robot with finite friction or losses runs on the slip plant), and a weak
leg (``leg_gain``: that leg's stroke scaled about the join shape, so that consecutive
cycles still meet). Anything with ``state`` and ``step(gait)`` can be a plant: the
prototype with the camera in the loop is one (:mod:`rollerblader.control.prototype`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validation import ParameterError, finite
from ..gaits import Gait
from ..gaits.scaling import scale_strokes as weaken
from ..model.robot import Robot
from ..trajectory import Trajectory, place


@dataclass(frozen=True)
class PlantState:
    """Where the robot is at a cycle boundary.

    Attributes
    ----------
    t : float
        Time [s].
    pose : numpy.ndarray
        (x [m], y [m], theta [rad]) in the world frame.
    velocity : numpy.ndarray or None
        Body velocity (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]); None where it is not
        measured (the prototype: the camera gives the pose only).
    """

    t: float
    pose: np.ndarray
    velocity: np.ndarray | None = None


@dataclass(eq=False)
class SimulatedPlant:
    """The robot in simulation, advanced one gait cycle at a time.

    Parameters
    ----------
    robot : Robot
        The plant's robot (may differ from the controller's model).
    leg_gain : (float, float)
        Left and right stroke gains, each in (0, 2] (a weak motor: below 1).
    about : numpy.ndarray, optional
        The shape the gains scale about (default: each cycle's own start shape).
    start : PlantState, optional
        The state at t = 0 (default: at rest at the origin).
    rate : float
        Output samples per second [Hz].
    """

    robot: Robot = field(default_factory=Robot)
    leg_gain: tuple[float, float] = (1.0, 1.0)
    about: np.ndarray | None = None
    start: PlantState | None = None
    rate: float = 50.0

    def __post_init__(self) -> None:
        if len(self.leg_gain) != 2:
            raise ParameterError("--leg-gain", self.leg_gain, "two gains LEFT,RIGHT")
        self.leg_gain = tuple(finite(f"--leg-gain ({side})", g, low=0.0, high=2.0,
                                     low_open=True)
                              for side, g in zip(("left", "right"), self.leg_gain,
                                                 strict=True))
        self.state = self.start or PlantState(0.0, np.zeros(3), np.zeros(3))

    def step(self, gait: Gait) -> Trajectory:
        """Run one cycle of ``gait`` from the current state; returns its samples (world
        frame) and moves the state to the cycle's end.

        Parameters
        ----------
        gait : Gait
            The gait for this cycle (its shape must start where the last cycle's ended).
        """
        from ..simulation import Start, simulate

        about = self.about if self.about is not None else gait.shape(0.0).r
        played = weaken(gait, self.leg_gain, np.asarray(about))
        xi = self.state.velocity
        moving = xi is not None and bool(np.any(xi))
        # the blades down at the cycle's start take the model's touchdown impulse
        # (docs/conventions.md); the slip plant runs from the origin and is placed
        vel = tuple(xi) if moving else None
        if self.robot.ideal:
            start = Start(self.state.t, tuple(self.state.pose), vel, law="touchdown")
        else:
            start = Start(velocity=vel, law="touchdown")
        run = simulate(self.robot, played, cycles=1, rate=self.rate, start=start)
        traj = run.trajectory
        if not self.robot.ideal:
            traj = place(traj, self.state.pose, self.state.t)
        end = traj.q[-1, :3].copy()
        self.state = PlantState(self.state.t + gait.period, end, run.cycle_xi[-1].copy())
        return traj
