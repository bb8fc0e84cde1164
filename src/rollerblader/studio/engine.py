"""What the studio computes: a gait's simulation as the page draws it, and the drive.

Everything here is the package's own API (:func:`~rollerblader.simulation.simulate`, the
gait readers); the web layer (:mod:`rollerblader.studio.app`) only moves JSON.

The drive is an *interim* mapping, until the control layer's gait families exist: a
velocity command (forward ``u``, turn ``v``, each in [-1, 1]) picks a blend of the
``symmetric`` and ``antisymmetric`` Type II gaits,

    gamma1_c = 0.3 (u' - v'),   gamma2_c = 0.3 (-u' - v'),
    (u', v') = (u, k v) / (|u| + k |v|),   k = 0.15,

with the reach of both gaits (d = 0.345 + 0.075 sin(2 pi t / T + 3 pi / 2)), and a period
T = 1 s / s for the command's size s = max(|u|, |v| / 4), at least 0.25 (so T <= 4 s: a
Type II gait from a given state follows the same path at any speed, so T sets the speed;
turning in place, which is fast in this model, runs at the slowest period). A gait with
a small amplitude is not slower here, it is faster (near gamma = 0 the blades' constraint
turns a small leg swing into a large body motion), which is why amplitudes stay at 0.3. The robot is simulated half a cycle at a time, each piece starting from the
state where the last ended: every blend passes gamma1 = gamma2 = 0 with the same reach at
t = 0 and t = T/2, so the shape is continuous from piece to piece (a change of blend is a
touchdown onto the new gait: momentum along S_q conserved, as docs/conventions.md,
Contact transitions). With no command (s < 0.1) the robot coasts: the left blade is
lifted and the shape held, so it rolls on the right blade (both blades down with both
legs at gamma = 0 is the model's singular configuration, which no gait may hold). The
brake stops the robot at the end of the piece being played (an ideal brake: the velocity
is set to zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import ParameterError, RollerbladerError, finite
from ..gaits import Gait, Sinusoid, SinusoidalLeg, gait_from_dict
from ..model.robot import Robot
from ..simulation import SolverOptions, simulate
from ..simulation.plants import singular_instants

MAX_CYCLES = 50.0
MAX_SAMPLES = 2000          # samples sent to the page per run (decimated beyond)
RATE = 100.0                # simulation output rate [Hz]
DRIVE_RATE = 100.0
COAST_PIECE = 0.25          # [s] length of a coasting or braking piece
AMPLITUDE = 0.3             # [rad] gamma amplitude of the drive's blends
D_OFFSET, D_AMPLITUDE = 0.345, 0.075
MIN_COMMAND, SLOWEST = 0.1, 0.25
TURN_MIX, TURN_SPEED = 0.15, 0.25


def _r(a, digits: int = 7) -> list:
    """A float array as a JSON list, rounded for display (the page draws, never computes)."""
    return np.round(np.asarray(a, dtype=float), digits).tolist()


def parse_gait(data: object) -> Gait:
    """A gait from the page's JSON, validated by the same code as a gait file.

    Parameters
    ----------
    data : dict
        The gait table (as ``Gait.to_dict`` writes it).
    """
    if not isinstance(data, dict):
        raise ParameterError("gait", type(data).__name__, "a table (JSON object)")
    try:
        return gait_from_dict(data)
    except TypeError as exc:  # wrong value types reaching a dataclass
        raise RollerbladerError(f"gait: {exc}") from None


def _events(res, t_offset: float = 0.0) -> list[dict]:
    out = []
    for e in res.events[1:]:
        out.append({"t": e.t + t_offset, "kind": e.kind, "blade": e.blade,
                    "energy_change": e.energy_change})
    return out


def _samples(res, stride: int = 1) -> dict:
    idx = np.arange(0, len(res.t), stride)
    if idx[-1] != len(res.t) - 1:
        idx = np.append(idx, len(res.t) - 1)
    q = res.q[idx]
    xi = res.body_velocity[idx]
    return {"t": _r(res.t[idx], 9), "x": _r(q[:, 0]), "y": _r(q[:, 1]), "theta": _r(q[:, 2]),
            "gamma1": _r(q[:, 3]), "d1": _r(q[:, 4]), "gamma2": _r(q[:, 5]),
            "d2": _r(q[:, 6]), "xi_x": _r(xi[:, 0]), "xi_y": _r(xi[:, 1]),
            "xi_theta": _r(xi[:, 2]), "energy": _r(res.energy[idx], 9),
            "contact1": res.contacts[idx, 0].astype(int).tolist(),
            "contact2": res.contacts[idx, 1].astype(int).tolist()}


def run_gait(gait: Gait, cycles: float = 5.0, robot: Robot | None = None) -> dict:
    """Simulate ``gait`` from rest and return what the page draws.

    Parameters
    ----------
    gait : Gait
        The gait.
    cycles : float
        Number of cycles, in (0, 50].
    robot : Robot, optional
        The robot; the reference robot by default.

    Returns
    -------
    dict
        ``samples`` (columns t [s], x, y [m], theta [rad], the shape, xi_x, xi_y [m/s],
        xi_theta [rad/s], energy [J], contact1, contact2; at most 2000 rows, decimated
        evenly, the last sample kept), ``events`` (touchdowns and liftoffs), ``singular``
        (times [s] of singular configurations with both blades down), ``end`` (the final
        pose at full precision) and ``summary`` (per-cycle displacement, energy).
    """
    robot = robot or Robot()
    cycles = finite("cycles", cycles, low=0.0, low_open=True, high=MAX_CYCLES)
    res = simulate(robot, gait, cycles=cycles, rate=RATE)
    stride = max(1, math.ceil(len(res.t) / MAX_SAMPLES))
    t_end = float(res.t[-1])
    # the scan of the plant that ran (the steering plant's for a steering gait)
    times = singular_instants(robot, gait, 0.0, t_end, SolverOptions().window)
    both = [float(t) for t in times if all(gait.contacts(float(t)))]  # both blades down
    s = res.summary()
    x, y, th = (float(v) for v in res.q[-1, :3])
    return {"gait": gait.name, "cycles": cycles, "period": gait.period, "b": robot.b,
            "samples": _samples(res, stride), "events": _events(res),
            "singular": both, "end": {"x": x, "y": y, "theta": th},
            "summary": {"per_cycle": s["displacement_per_cycle"],
                        "energy_start": s["energy"]["start_after"],
                        "energy_final": s["energy"]["final"],
                        "touchdown_loss": s["energy"]["touchdown_loss_total"],
                        "max_residual": s["max_constraint_residual"],
                        "impulsive_start": s["energy"]["impulsive_start"]}}


# -- the drive (interim mapping; see the module docstring) -----------------------------------
@dataclass(frozen=True)
class Command:
    """A drive command from the keyboard or a gamepad.

    Parameters
    ----------
    forward : float
        Forward (+) or backward (-) command in [-1, 1].
    turn : float
        Counter-clockwise (+, to the left) or clockwise (-) command in [-1, 1].
    brake : bool
        Stop the robot.
    """

    forward: float = 0.0
    turn: float = 0.0
    brake: bool = False

    def __post_init__(self):
        finite("command.forward", self.forward, low=-1.0, high=1.0)
        finite("command.turn", self.turn, low=-1.0, high=1.0)
        if not isinstance(self.brake, bool):
            raise ParameterError("command.brake", self.brake, "true or false")

    @classmethod
    def from_dict(cls, data: object) -> Command:
        """Read a command from the page's JSON ``{forward, turn, brake}``.

        Parameters
        ----------
        data : object
            The parsed JSON.
        """
        if not isinstance(data, dict):
            raise ParameterError("command", data, "a table with forward, turn, brake")
        unknown = set(data) - {"forward", "turn", "brake"}
        if unknown:
            k = sorted(unknown)[0]
            raise ParameterError(f"command.{k}", data[k], "one of forward, turn, brake")
        return cls(data.get("forward", 0.0), data.get("turn", 0.0), data.get("brake", False))

    @property
    def size(self) -> float:
        return max(abs(self.forward), abs(self.turn))

    @property
    def speed(self) -> float:
        """What sets the period: max(|forward|, |turn| / 4), at least 0.25."""
        return max(SLOWEST, abs(self.forward), TURN_SPEED * abs(self.turn))

    @property
    def coasting(self) -> bool:
        return self.brake or self.size < MIN_COMMAND


def drive_gait(command: Command, half: int) -> Gait:
    """The gait of one drive piece: the blend that ``command`` picks, started at half
    cycle ``half`` (0: t = 0 of the blend, 1: t = T/2), or the held shape of coasting.

    Parameters
    ----------
    command : Command
        The command.
    half : int
        Which half of the blend's cycle the piece is (0 or 1).
    """
    if half not in (0, 1):
        raise ParameterError("half", half, "0 or 1")
    d_phase = 1.5 * math.pi + half * math.pi
    if command.coasting:
        d_held = D_OFFSET + D_AMPLITUDE * math.sin(d_phase)
        return Gait("coast", SinusoidalLeg(Sinusoid(0.0), Sinusoid(d_held), down=False),
                    SinusoidalLeg(Sinusoid(0.0), Sinusoid(d_held)), COAST_PIECE,
                    "drive: left blade lifted, shape held", family="drive")
    u, v = command.forward, TURN_MIX * command.turn
    n = abs(u) + abs(v)
    u, v = u / n, v / n
    T = 1.0 / command.speed
    g_phase = half * math.pi
    d = Sinusoid(D_OFFSET, D_AMPLITUDE, T, d_phase)
    return Gait("drive", SinusoidalLeg(Sinusoid(0.0, AMPLITUDE * (u - v), T, g_phase), d),
                SinusoidalLeg(Sinusoid(0.0, AMPLITUDE * (-u - v), T, g_phase), d), T,
                "drive: blend of symmetric and antisymmetric", family="drive")


@dataclass
class Drive:
    """The robot under teleoperation: pose, body velocity and where in the blend's cycle
    the shape is, advanced one piece at a time by :meth:`step`.

    Parameters
    ----------
    robot : Robot
        The robot.
    pose : numpy.ndarray, shape (3,)
        World pose (x, y, theta) [m, m, rad].
    xi : numpy.ndarray, shape (3,) or None
        Body velocity [m/s, m/s, rad/s]; None at rest.
    half : int
        Which half of the blend's cycle the shape is in (0 or 1).
    t : float
        Time since the drive started [s].
    """

    robot: Robot = field(default_factory=Robot)
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    xi: np.ndarray | None = None
    half: int = 0
    t: float = 0.0
    _nominal: dict = field(default_factory=dict)

    def reset(self) -> None:
        """Back to rest at the origin."""
        self.pose, self.xi, self.half, self.t = np.zeros(3), None, 0, 0.0

    def nominal(self, command: Command) -> list[float]:
        """The commanded velocity: the mean body velocity (xi_x, xi_y [m/s], xi_theta
        [rad/s]) over the first cycle of the command's gait from rest.

        Parameters
        ----------
        command : Command
            The command.
        """
        if command.coasting:
            return [0.0, 0.0, 0.0]
        key = (round(command.forward, 3), round(command.turn, 3))
        if key not in self._nominal:
            g = drive_gait(Command(*key), 0)
            res = simulate(self.robot, g, cycles=1.0, rate=10.0)
            x, y, th = res.q[-1, :3]
            self._nominal[key] = [float(x) / g.period, float(y) / g.period, float(th) / g.period]
        return self._nominal[key]

    def step(self, command: Command) -> dict:
        """Simulate the next piece under ``command`` and return it in the world frame.

        Parameters
        ----------
        command : Command
            The command in force for this piece.

        Returns
        -------
        dict
            ``samples`` (t from the drive's start [s], world pose, shape, body velocity,
            contacts), ``commanded`` and ``achieved`` body velocity (mean over the piece),
            ``gait`` (the amplitudes and period picked).
        """
        if command.brake:
            self.xi = None  # an ideal brake: the robot stops
        g = drive_gait(command, self.half)
        cycles = 1.0 if command.coasting else 0.5
        iv = None if self.xi is None else self.xi
        if command.coasting and iv is None:
            iv = np.zeros(3)
        res = simulate(self.robot, g, cycles=cycles, rate=DRIVE_RATE, initial_velocity=iv)
        x0, y0, th0 = self.pose
        c, s = math.cos(th0), math.sin(th0)
        q = res.q
        X = x0 + c * q[:, 0] - s * q[:, 1]
        Y = y0 + s * q[:, 0] + c * q[:, 1]
        TH = th0 + q[:, 2]
        xi = res.body_velocity
        duration = float(res.t[-1])
        achieved = [float(q[-1, 0]) / duration, float(q[-1, 1]) / duration,
                    float(q[-1, 2]) / duration]
        out = {"t": _r(self.t + res.t, 9), "x": _r(X), "y": _r(Y), "theta": _r(TH),
               "gamma1": _r(q[:, 3]), "d1": _r(q[:, 4]), "gamma2": _r(q[:, 5]),
               "d2": _r(q[:, 6]), "xi_x": _r(xi[:, 0]), "xi_y": _r(xi[:, 1]),
               "xi_theta": _r(xi[:, 2]), "contact1": res.contacts[:, 0].astype(int).tolist(),
               "contact2": res.contacts[:, 1].astype(int).tolist()}
        self.pose = np.array([X[-1], Y[-1], TH[-1]])
        self.xi = xi[-1].copy()
        if not command.coasting:
            self.half = 1 - self.half
        self.t += duration
        legs = g.to_dict()
        return {"samples": out, "b": self.robot.b, "duration": duration,
                "commanded": self.nominal(command), "achieved": achieved,
                "pose": [float(v) for v in self.pose],
                "gait": {"name": g.name, "period": g.period,
                         "gamma1_amplitude": legs["left"]["gamma"]["amplitude"],
                         "gamma2_amplitude": legs["right"]["gamma"]["amplitude"]}}
