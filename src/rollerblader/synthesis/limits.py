"""What every synthesised gait must respect, as margins (>= 0 when met), from the gait
alone: the prototype leg's reach and joint-1 range, the rated servo speed, and a distance
from the singular configuration of the two-blade mode.

The margins are what the optimiser keeps non-negative; the final gait is checked again by
:func:`rollerblader.hardware.playback.check_gait`, the same check ``servo check`` runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..gaits import Gait
from ..hardware.legs import LegGeometry, ReachError
from ..hardware.lift import LiftProfile
from ..hardware.playback import gait_series
from ..hardware.servos import HS805BB, ServoModel

SAMPLES = 128          # samples per cycle for the margins and the servo costs
SINGULAR_MARGIN = 0.05  # rad: hypot(gamma1, gamma2) kept above this with both blades down
REACH_MARGIN = 0.002    # m kept inside the leg's reach


@dataclass(frozen=True, eq=False)
class Limits:
    """The prototype a synthesised gait must be playable on.

    Parameters
    ----------
    leg : LegGeometry
        The leg (reach, joint limits).
    lift : LiftProfile
        How a lifted blade is carried (it bounds the reach of a lifted leg).
    servo : ServoModel
        The servos' speed rating.
    voltage : float
        Supply voltage [V] at which the rated speed is taken (4.8 V: the slowest).
    speed_fraction : float
        Fraction of the rated no-load speed a gait may use, (0, 1].
    """

    leg: LegGeometry = field(default_factory=LegGeometry)
    lift: LiftProfile = field(default_factory=LiftProfile)
    servo: ServoModel = HS805BB
    voltage: float = 4.8
    speed_fraction: float = 1.0

    def __post_init__(self) -> None:
        self.servo.rated_speed(self.voltage)  # refuses a voltage out of the rated range

    @property
    def allowed_speed(self) -> float:
        """The fastest a servo may turn [rad/s]."""
        return self.servo.rated_speed(self.voltage) * self.speed_fraction

    @property
    def reach(self) -> tuple[float, float]:
        """The range of d [m] a leg reaches both on the ground and lifted, less a margin."""
        lo0, hi0 = self.leg.reach_range(0.0)
        lo1, hi1 = self.leg.reach_range(self.lift.clearance)
        return max(lo0, lo1) + REACH_MARGIN, min(hi0, hi1) - REACH_MARGIN


@dataclass(frozen=True)
class GaitMeasures:
    """A gait's margins and servo figures (from the gait alone).

    Attributes
    ----------
    margins : numpy.ndarray
        Each >= 0 when met: d above and below its reach [m], gamma inside joint 1's range
        [rad] (per leg), each servo's speed below the allowed one (fraction of it), and the
        distance from the singular configuration [rad] (two-blade gaits).
    names : tuple of str
        What each margin is.
    peak_speed : float
        Fastest servo speed over the cycle, as a fraction of the allowed speed.
    travel : float
        Total angle the six servos turn through over a cycle [rad].
    """

    margins: np.ndarray
    names: tuple[str, ...]
    peak_speed: float
    travel: float


def measure(gait: Gait, limits: Limits, always_down: bool) -> GaitMeasures:
    """Margins and servo figures of ``gait`` on ``limits``' prototype.

    Parameters
    ----------
    gait : Gait
        The gait.
    limits : Limits
        The prototype.
    always_down : bool
        Whether both blades stay down (then the singular margin is included).
    """
    T = gait.period
    t = np.arange(SAMPLES) * (T / SAMPLES)
    r = gait.shape(t).r
    try:
        series = gait_series(gait, limits.leg, limits.lift, t)
        rates = np.abs(series.servo_rates)
        peaks = rates.max(axis=0) / limits.allowed_speed
        travel = float(rates.sum() * (T / SAMPLES))
    except ReachError:  # out of reach somewhere: the reach margins say where
        peaks = np.full(6, 10.0)
        travel = math.inf
    return shape_measures(r, peaks, travel, limits, always_down)


def shape_measures(r: np.ndarray, peaks: np.ndarray, travel: float, limits: Limits,
                   always_down: bool) -> GaitMeasures:
    """:func:`measure` from shape samples and servo figures already computed (also for a
    shape that is no valid gait: its margins say how far out it is).

    Parameters
    ----------
    r : numpy.ndarray, shape (n, 4)
        Shape samples over a cycle [rad, m].
    peaks : numpy.ndarray, shape (6,)
        Each servo's peak speed as a fraction of the allowed one.
    travel : float
        Servo travel per cycle [rad].
    limits : Limits
        The prototype.
    always_down : bool
        Whether both blades stay down (then the singular margin is included).
    """
    lo, hi = limits.reach
    glo, ghi = limits.leg.gamma_limits
    names, margins = [], []
    for i, side in enumerate(("left", "right")):
        d, g = r[:, 2 * i + 1], r[:, 2 * i]
        names += [f"{side} d >= {lo:.3f} m", f"{side} d <= {hi:.3f} m",
                  f"{side} gamma >= {math.degrees(glo):.0f} deg",
                  f"{side} gamma <= {math.degrees(ghi):.0f} deg"]
        margins += [d.min() - lo, hi - d.max(), g.min() - glo, ghi - g.max()]
    allowed = limits.allowed_speed
    names += [f"servo {k + 1} speed <= {math.degrees(allowed):.0f} deg/s" for k in range(6)]
    margins += list(1.0 - np.asarray(peaks))
    if always_down:
        names.append(f"hypot(gamma1, gamma2) >= {SINGULAR_MARGIN} rad (singular)")
        margins.append(float(np.hypot(r[:, 0], r[:, 2]).min()) - SINGULAR_MARGIN)
    return GaitMeasures(np.array(margins, dtype=float), tuple(names),
                        float(np.max(peaks)), travel)
