"""Per-servo calibration: servo angle <-> MiniSSC II position count, and its TOML file.

Each of the six servos (``left1`` .. ``right3``; servo k of a leg drives joint k, see
:mod:`rollerblader.hardware.legs`) has a table::

    [servo.left1]
    channel = 0            # MiniSSC II servo number, 0..254 (0..7 on the first board)
    neutral = 127          # position count at which the servo angle is zero
    direction = 1          # +1: count grows with the joint's positive sense; -1: opposite
    deg_per_count = 0.7087 # servo shaft degrees per count (180/254 in 180-degree mode)
    min = 0                # lowest position count allowed (mechanical stop, cable, ...)
    max = 254              # highest position count allowed

and ``count = neutral + direction * angle_deg / deg_per_count``, rounded to the nearest
integer. Angles are *servo shaft* angles: servo 3 turns twice as far as the shank it
drives (the 2:1 gear). A count outside ``min .. max`` is refused, never clipped.
The documented default is ``data/calibration.toml``.

A robot with steerable blades declares a fourth servo per steered leg, ``[servo.left4]``
and/or ``[servo.right4]`` (same keys): it turns the blade about the vertical by the
steering angle delta, servo angle = delta (docs/steering.md, Hardware). They come after
the six in every array of servo angles or counts that includes them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, check_keys, finite, read_toml
from .legs import SERVO_NAMES, STEER_SERVO_NAMES

MAX_POSITION = 254  # 255 is the sync byte
_DEFAULT_FILE = Path(__file__).resolve().parent.parent / "data" / "calibration.toml"


class LimitError(RollerbladerError):
    """A servo angle that maps to a position count outside the servo's limits."""


def _int(field: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ParameterError(field, value, f"an integer in {low}..{high}")
    return value


@dataclass(frozen=True)
class ServoCalibration:
    """How one servo's angle maps to MiniSSC II position counts.

    Parameters
    ----------
    name : str
        Servo name (``left1`` .. ``right3``).
    channel : int
        MiniSSC II servo number (0 .. 254).
    neutral : float
        Position count [counts] at which the servo angle is zero (may be fractional).
    direction : int
        +1 if the count grows with the joint's positive sense, -1 if it falls.
    deg_per_count : float
        Servo shaft rotation per count [deg/count] (> 0).
    min, max : int
        Allowed position counts, ``0 <= min < max <= 254``.
    """

    name: str
    channel: int
    neutral: float = 127.0
    direction: int = 1
    deg_per_count: float = 180.0 / 254.0
    min: int = 0
    max: int = MAX_POSITION

    def __post_init__(self) -> None:
        w = f"calibration.servo.{self.name}"
        _int(w + ".channel", self.channel, 0, MAX_POSITION)
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise ParameterError(w + ".direction", self.direction, "1 or -1")
        object.__setattr__(self, "deg_per_count", finite(
            w + ".deg_per_count", self.deg_per_count, low=0.05, high=5.0))
        _int(w + ".min", self.min, 0, MAX_POSITION)
        _int(w + ".max", self.max, 0, MAX_POSITION)
        if not self.min < self.max:
            raise ParameterError(w + ".max", self.max, f"an integer > min = {self.min}")
        object.__setattr__(self, "neutral", finite(w + ".neutral", self.neutral,
                                                   low=self.min, high=self.max))

    @property
    def rad_per_count(self) -> float:
        return math.radians(self.deg_per_count)

    def angle_limits(self) -> tuple[float, float]:
        """Servo angles [rad] at the ``min`` and ``max`` counts, low then high."""
        a = [(c - self.neutral) * self.direction * self.rad_per_count
             for c in (self.min, self.max)]
        return min(a), max(a)

    def exact_counts(self, angle: np.ndarray) -> np.ndarray:
        """Unrounded counts of servo angles [rad].

        Parameters
        ----------
        angle : numpy.ndarray
            Servo angles [rad].
        """
        return self.neutral + self.direction * np.asarray(angle, dtype=float) / self.rad_per_count

    def angle(self, counts: np.ndarray) -> np.ndarray:
        """Servo angles [rad] of position counts.

        Parameters
        ----------
        counts : numpy.ndarray
            Position counts (0..254).
        """
        return (np.asarray(counts, dtype=float) - self.neutral) * self.direction * self.rad_per_count

    def to_dict(self) -> dict[str, Any]:
        return {"channel": self.channel, "neutral": self.neutral, "direction": self.direction,
                "deg_per_count": self.deg_per_count, "min": self.min, "max": self.max}


@dataclass(frozen=True)
class Calibration:
    """The six servos' calibration, in servo order ``left1 .. right3``.

    Parameters
    ----------
    servos : tuple of 6 ServoCalibration
        With distinct channels.
    source : str
        Where it was read from, for messages.
    steering : tuple of ServoCalibration
        The steering servos declared (``left4`` and/or ``right4``, in that order); empty
        for fixed blades.
    """

    servos: tuple[ServoCalibration, ...]
    source: str = "built-in default"
    steering: tuple[ServoCalibration, ...] = ()

    def __post_init__(self) -> None:
        names = tuple(s.name for s in self.servos)
        if names != SERVO_NAMES:
            raise ParameterError("calibration.servo", list(names),
                                 f"the six servos {list(SERVO_NAMES)}")
        steer = tuple(s.name for s in self.steering)
        if steer not in ((), *((n,) for n in STEER_SERVO_NAMES), STEER_SERVO_NAMES):
            raise ParameterError("calibration.servo", list(steer),
                                 f"steering servos among {list(STEER_SERVO_NAMES)}, in order")
        seen: dict[int, str] = {}
        for s in self.all_servos:
            if s.channel in seen:
                raise ParameterError(f"calibration.servo.{s.name}.channel", s.channel,
                                     f"a channel not already used by {seen[s.channel]}")
            seen[s.channel] = s.name

    @property
    def channels(self) -> tuple[int, ...]:
        """The six leg servos' MiniSSC II numbers (the steering servos' are in
        :attr:`all_servos`)."""
        return tuple(s.channel for s in self.servos)

    @property
    def all_servos(self) -> tuple[ServoCalibration, ...]:
        """The six leg servos, then the steering servos declared."""
        return self.servos + self.steering

    def steering_servo(self, blade: int) -> ServoCalibration | None:
        """The steering servo of ``blade`` (0 left, 1 right), or None if none is declared.

        Parameters
        ----------
        blade : int
            0 for the left leg, 1 for the right one.
        """
        for s in self.steering:
            if s.name == STEER_SERVO_NAMES[blade]:
                return s
        return None

    def by_channel(self, channel: int) -> ServoCalibration | None:
        """The calibration of the servo on MiniSSC II servo number ``channel``, or None.

        Parameters
        ----------
        channel : int
            MiniSSC II servo number (0..254).
        """
        for s in self.all_servos:
            if s.channel == channel:
                return s
        return None

    def to_counts(self, angles: np.ndarray, t: np.ndarray | None = None,
                  when: str = "") -> np.ndarray:
        """Position counts (n, 6) of servo angles (n, 6) [rad], checked against the limits.

        Parameters
        ----------
        angles : numpy.ndarray, shape (n, 6) or (n, 6 + k)
            Servo angles in the order ``left1 .. right3`` [rad], optionally followed by
            those of the first k steering servos (:attr:`all_servos`).
        t : numpy.ndarray, shape (n,), optional
            Time of each sample [s], for messages.
        when : str, optional
            What the samples are (e.g. ``"pose 'safe'"``), for messages without ``t``.

        Raises
        ------
        LimitError
            For the first sample outside a servo's limits, naming the servo, its channel,
            the time ``t[i]`` [s] (or ``when``), the angle and the allowed range.
        """
        a = np.atleast_2d(np.asarray(angles, dtype=float))
        servos = self._columns(a)
        exact = np.stack([s.exact_counts(a[:, k]) for k, s in enumerate(servos)], -1)
        counts = np.rint(exact)
        bad = np.zeros(counts.shape, dtype=bool)
        for k, s in enumerate(servos):
            bad[:, k] = ~np.isfinite(counts[:, k]) | (counts[:, k] < s.min) | (counts[:, k] > s.max)
        if bad.any():
            i, k = (int(v) for v in np.argwhere(bad)[0])
            s = servos[k]
            lo, hi = s.angle_limits()
            label = f"at t={float(np.atleast_1d(t)[i]):.4f} s" if t is not None else f"at sample {i}"
            if when:
                label = f"{when} {label}"
            n_bad = int(bad[:, k].sum())
            raise LimitError(
                f"servo {s.name} (channel {s.channel}) {label}: angle "
                f"{math.degrees(a[i, k]):+.2f} deg needs position {exact[i, k]:.1f}, outside "
                f"its limits {s.min}..{s.max} ({math.degrees(lo):+.1f}..{math.degrees(hi):+.1f}"
                f" deg; calibration {self.source}); {n_bad} sample(s) out of range")
        return counts.astype(np.int64)

    def to_angles(self, counts: np.ndarray) -> np.ndarray:
        """Servo angles (n, 6) [rad] of position counts (n, 6).

        Parameters
        ----------
        counts : numpy.ndarray, shape (n, 6) or (n, 6 + k)
            Position counts (0..254) in the order ``left1 .. right3``, optionally followed
            by those of the first k steering servos.
        """
        c = np.atleast_2d(np.asarray(counts, dtype=float))
        return np.stack([s.angle(c[:, k]) for k, s in enumerate(self._columns(c))], -1)

    def _columns(self, a: np.ndarray) -> tuple[ServoCalibration, ...]:
        """The servos of the columns of ``a``: the six, then steering servos."""
        n = a.shape[1]
        if not len(self.servos) <= n <= len(self.all_servos):
            raise ParameterError("servo angles", f"{n} columns",
                                 f"{len(self.servos)}..{len(self.all_servos)} columns (the "
                                 "six leg servos, then the steering servos declared)")
        return self.all_servos[:n]

    def angle_resolution(self) -> np.ndarray:
        """One count of each servo [rad], shape (6,)."""
        return np.array([s.rad_per_count for s in self.servos])

    def to_dict(self) -> dict[str, Any]:
        """The calibration as a calibration file's table: ``{"servo": {name: {...}}}``."""
        return {"servo": {s.name: s.to_dict() for s in self.all_servos}}

    def to_toml(self, path: str | Path) -> Path:
        """Write the calibration as a file :meth:`from_toml` reads back (whole or not at
        all), through the package's one TOML writer.

        Parameters
        ----------
        path : str or pathlib.Path
            The TOML file to write.
        """
        from .._io import write_toml

        return write_toml(path, self.to_dict(), "calibration file")

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "calibration") -> Calibration:
        """A calibration from the parsed TOML of a calibration file (one ``[servo.NAME]``
        table per servo).

        Parameters
        ----------
        data : dict
            The file's contents: a ``servo`` table with the six servos' tables.
        source : str, optional
            The file's name in messages (default ``"calibration"``).
        """
        check_keys("calibration", data, {"servo"}, {"servo"})
        table = data["servo"]
        if not isinstance(table, dict):
            raise ParameterError("calibration.servo", table, "a table of the six servos")
        for steer in STEER_SERVO_NAMES:
            missing = [f"{steer[:-1]}{k}" for k in (1, 2, 3) if f"{steer[:-1]}{k}" not in table]
            if steer in table and missing:
                raise ParameterError(f"calibration.servo.{steer}", "a steering servo",
                                     f"it only beside its leg's servos: {', '.join(missing)} "
                                     "missing (a misspelt name?)")
        check_keys("calibration.servo", table, set(SERVO_NAMES) | set(STEER_SERVO_NAMES),
                   set(SERVO_NAMES))
        servos = []
        for name in SERVO_NAMES + tuple(n for n in STEER_SERVO_NAMES if n in table):
            entry = table[name]
            where = f"calibration.servo.{name}"
            if not isinstance(entry, dict):
                raise ParameterError(where, entry, "a table")
            check_keys(where, entry, {"channel", "neutral", "direction", "deg_per_count",
                                      "min", "max"}, {"channel"})
            servos.append(ServoCalibration(name=name, **entry))
        return cls(tuple(servos[:6]), source, tuple(servos[6:]))

    @classmethod
    def from_toml(cls, path: str | Path | None = None) -> Calibration:
        """Read a calibration file; without ``path``, the documented default.

        Parameters
        ----------
        path : str or pathlib.Path, optional
            The calibration file (TOML); ``None`` for the shipped ``data/calibration.toml``.
        """
        p = _DEFAULT_FILE if path is None else Path(path)
        data = read_toml(p, "calibration")
        try:
            return cls.from_dict(data, str(p) if path is not None else "default")
        except TypeError as exc:  # pragma: no cover - check_keys catches unknown keys
            raise RollerbladerError(f"calibration file {str(p)!r}: {exc}") from None


def default_calibration_file() -> Path:
    """The documented default calibration shipped with the package."""
    return _DEFAULT_FILE
