"""The servo model (Hitec HS-805BB) and the check of a motion's speeds against its rating.

Hitec rates the HS-805BB at 0.19 s per 60 degrees at 4.8 V and 0.14 s per 60 degrees at
6.0 V (no load). Between those two supply voltages this module interpolates the *transit
time* per 60 degrees linearly (the rating is quoted as a time), so the rated speed is
``60 deg / t60(V)`` with ``t60(V) = 0.19 + (V - 4.8) (0.14 - 0.19) / 1.2`` s; outside
4.8 .. 6.0 V there is no rating and the voltage is refused. A loaded servo is slower than
its no-load rating: ``speed_fraction`` (default 1.0) scales the allowed speed down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import RollerbladerError, finite


def between_ratings(volts: tuple[float, float], rated: tuple[float, float],
                    voltage: float) -> float:
    """A servo figure at supply ``voltage`` [V], linear between its ratings ``rated`` at the
    two rated voltages ``volts`` (a voltage outside them is refused).

    Parameters
    ----------
    volts : (float, float)
        The rated supply voltages [V], low then high.
    rated : (float, float)
        The figure at those voltages (any unit).
    voltage : float
        Supply voltage [V].
    """
    lo, hi = volts
    v = finite("voltage", voltage, low=lo, high=hi)
    a, b = rated
    return a + (v - lo) * (b - a) / (hi - lo)


@dataclass(frozen=True)
class ServoModel:
    """A hobby servo's no-load speed rating at two supply voltages.

    Parameters
    ----------
    name : str
        Model name, for messages.
    volts : (float, float)
        The two rated supply voltages [V], low then high.
    seconds_per_60deg : (float, float)
        Transit time for 60 degrees at those voltages [s].
    """

    name: str = "HS-805BB"
    volts: tuple[float, float] = (4.8, 6.0)
    seconds_per_60deg: tuple[float, float] = (0.19, 0.14)

    def transit_time(self, voltage: float) -> float:
        """Seconds per 60 degrees at ``voltage`` [V], linear between the ratings.

        Parameters
        ----------
        voltage : float
            Supply voltage [V], within ``volts``.
        """
        return between_ratings(self.volts, self.seconds_per_60deg, voltage)

    def rated_speed(self, voltage: float) -> float:
        """No-load speed [rad/s] at supply ``voltage`` [V] (4.8 .. 6.0 V for the HS-805BB).

        Parameters
        ----------
        voltage : float
            Supply voltage [V].

        Raises
        ------
        ParameterError
            For a voltage outside the rated range.
        """
        return math.radians(60.0) / self.transit_time(voltage)

    def voltage_for(self, speed: float) -> float | None:
        """Lowest rated voltage [V] at which the servo reaches ``speed`` [rad/s], or None
        if not even the highest does.

        Parameters
        ----------
        speed : float
            Servo speed [rad/s].
        """
        need_t = math.radians(60.0) / speed if speed > 0 else math.inf
        (lo, hi), (t_lo, t_hi) = self.volts, self.seconds_per_60deg
        if need_t >= t_lo:
            return lo
        if need_t < t_hi:
            return None
        return lo + (need_t - t_lo) * (hi - lo) / (t_hi - t_lo)


HS805BB = ServoModel()


@dataclass(frozen=True)
class ServoPeak:
    """The fastest moment of one servo over a motion.

    Attributes
    ----------
    servo : str
        Servo name (``left1`` .. ``right3``).
    speed : float
        Peak |speed| [rad/s].
    t : float
        When it occurs [s] (in the motion's own time, e.g. gait time).
    allowed : float
        The speed allowed at the chosen voltage and speed fraction [rad/s].
    """

    servo: str
    speed: float
    t: float
    allowed: float

    @property
    def ratio(self) -> float:
        """Peak speed as a fraction of the allowed one (> 1: too fast)."""
        return self.speed / self.allowed

    @property
    def ok(self) -> bool:
        return self.speed <= self.allowed * (1.0 + 1e-9)


@dataclass(frozen=True)
class SpeedReport:
    """Peak speed of every servo over a motion, against the servo's rating.

    Attributes
    ----------
    peaks : tuple of ServoPeak
        One per servo, in servo order.
    voltage : float
        Supply voltage [V].
    rated : float
        No-load rated speed at that voltage [rad/s].
    speed_fraction : float
        Fraction of the rating allowed.
    model : ServoModel
        The servo.
    what : str
        What the motion is (e.g. ``gait 'symmetric'``), for messages.
    """

    peaks: tuple[ServoPeak, ...]
    voltage: float
    rated: float
    speed_fraction: float
    model: ServoModel
    what: str = "the motion"

    @property
    def ok(self) -> bool:
        return all(p.ok for p in self.peaks)

    @property
    def worst(self) -> ServoPeak:
        return max(self.peaks, key=lambda p: p.ratio)

    def table(self) -> str:
        """A fixed-width table, one servo a line (speeds in deg/s)."""
        lines = [f"peak servo speeds of {self.what} ({self.model.name} at {self.voltage:.2f} V:"
                 f" rated {math.degrees(self.rated):.0f} deg/s, allowed "
                 f"{math.degrees(self.rated * self.speed_fraction):.0f} deg/s)",
                 f"  {'servo':<8}{'peak deg/s':>11}{'at t [s]':>10}{'of allowed':>12}"]
        for p in self.peaks:
            flag = "" if p.ok else "  TOO FAST"
            lines.append(f"  {p.servo:<8}{math.degrees(p.speed):>11.1f}{p.t:>10.3f}"
                         f"{100 * p.ratio:>11.1f}%{flag}")
        return "\n".join(lines)

    def refusal(self) -> str | None:
        """Why the motion cannot be played (one line), or None if every servo keeps up."""
        if self.ok:
            return None
        w = self.worst
        over = [p.servo for p in self.peaks if not p.ok]
        need_v = self.model.voltage_for(w.speed / self.speed_fraction)
        hint = (f"it would keep up at {need_v:.2f} V" if need_v is not None
                else f"no supply in {self.model.volts[0]}..{self.model.volts[1]} V is "
                     f"enough; slow the gait by x{w.ratio:.2f} (e.g. a longer period)")
        return (f"{self.what} needs servo {w.servo} to turn at {math.degrees(w.speed):.0f} "
                f"deg/s at t={w.t:.3f} s, {100 * (w.ratio - 1):.1f}% "
                f"({math.degrees(w.speed - w.allowed):.0f} deg/s) more than the "
                f"{math.degrees(w.allowed):.0f} deg/s allowed for the {self.model.name} at "
                f"{self.voltage:.2f} V" + (f" x {self.speed_fraction:g}"
                                            if self.speed_fraction != 1.0 else "")
                + f" (too fast: {', '.join(over)}); {hint}")


class SpeedError(RollerbladerError):
    """A motion needs a servo to turn faster than it can.

    Parameters
    ----------
    report : SpeedReport
        The report of the motion; its message lists the servos that are too fast.
    """

    def __init__(self, report: SpeedReport):
        self.report = report
        super().__init__(report.refusal())


def speed_report(t: np.ndarray, servo_rates: np.ndarray, names: tuple[str, ...],
                 voltage: float = 6.0, speed_fraction: float = 1.0,
                 model: ServoModel = HS805BB, what: str = "the motion") -> SpeedReport:
    """Peak speeds of servo speed series ``servo_rates`` (n, k) [rad/s] sampled at ``t``.

    Parameters
    ----------
    t : array (n,)
        Sample times [s].
    servo_rates : array (n, k)
        Servo speeds [rad/s] (exact rates, not differences, so peaks are not smeared).
    names : tuple of k str
        Servo names.
    voltage : float
        Supply voltage [V], within the model's rated range.
    speed_fraction : float
        Fraction (0, 1] of the no-load rating that is allowed.
    model : ServoModel, optional
        The servos' speed rating (default the HS-805BB's).
    what : str, optional
        Name of the motion in the report's title.
    """
    rated = model.rated_speed(voltage)
    frac = finite("speed_fraction", speed_fraction, low=0.0, high=1.0, low_open=True)
    allowed = rated * frac
    rates = np.abs(np.asarray(servo_rates, dtype=float))
    peaks = []
    for k, name in enumerate(names):
        i = int(np.argmax(rates[:, k])) if len(rates) else 0
        speed = float(rates[i, k]) if len(rates) else 0.0
        peaks.append(ServoPeak(name, speed, float(t[i]) if len(t) else 0.0, allowed))
    return SpeedReport(tuple(peaks), float(voltage), rated, frac, model, what)
