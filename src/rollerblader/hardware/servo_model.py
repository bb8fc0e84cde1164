"""Servo dynamics: the gait the robot actually follows when its servos lag, saturate or
are weak.

A gait prescribes the shape r(t) = (gamma1, d1, gamma2, d2). On the prototype each leg's
three HS-805BB servos take it there (``legs``: inverse kinematics to the six servo
angles), and a real servo does not follow its command exactly. :class:`ServoDynamics`
models each servo k as a first-order lag with a rate limit,

    s_k' = clip((c_k - s_k) / tau_k, -R_k, +R_k),

(c_k the commanded servo angle, s_k the angle reached [rad], tau_k the time constant [s],
R_k the largest shaft speed [rad/s], e.g. the HS-805BB's rated speed; tau_k = 0 is a pure
rate limiter, s_k = c_k while |c_k'| <= R_k), and each leg's stroke by a gain g for a
weak motor: the commanded gamma and d of that leg are scaled about their cycle means,
``mean + g (value - mean)``, before the servos see them.

:func:`follow` turns a :class:`~rollerblader.gaits.Gait` into the gait the robot follows:

1. the commanded servo angles over one cycle (gain applied; the blade's lift while it is
   up from :class:`~rollerblader.hardware.lift.LiftProfile`; the leg's exact inverse
   kinematics), sampled at ``2 * max_knots`` instants with their exact rates;
2. the servo ODE integrated over as many cycles as it takes to reach its periodic
   response (to ``1e-12`` rad; each step is exact for a cubic-Hermite command, then the
   rate limit clips the step), the fixed point of the cycle map found by secant steps;
3. the leg's forward kinematics of the servo angles reached gives gamma and d, which a
   periodic cubic spline through the fewest knots (256 .. ``max_knots``) that represents
   them to ``tol`` turns into the gait path's own form (cubic segments); the largest
   error, measured half-way between the knots, is reported.

With ``space="shape"`` the same lag and rate limit act on gamma and d directly instead
(see :class:`ServoDynamics`); a linear lag of a sinusoidal variable is then exact
(closed form, checked against the integrated response).

The followed gait has the commanded gait's contact schedule; the simulator runs on it
unchanged (data flows one way: gait -> servos -> followed gait -> simulation). With the
gain alone (no lag, no rate limit) the scaled path is represented exactly (same segment
form as the commanded one, sinusoids stay sinusoids). The default model is ideal:
``follow`` then returns the commanded gait itself, bit for bit.

The height the servos reach is not part of the planar model: while a blade is down the
ground holds it there; :attr:`ServoResponse.ground_error` reports how far the lag would
have lifted it or pushed it into the ground (large values mean the planar model is
optimistic for this servo model).

The class is called ``ServoDynamics`` because :class:`~rollerblader.hardware.servos.
ServoModel` already names the servo's speed *rating*, which this model uses.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._validation import ParameterError, RollerbladerError, check_keys, finite, read_toml
from ..gaits import Gait, Leg, Segment, ShapePath
from ..gaits.limits import GAMMA_LIMIT, LEG_REACH
from .legs import LEGS, SERVO_NAMES, LegGeometry
from .lift import LiftProfile
from .servos import HS805BB, ServoModel

MIN_KNOTS = 256            # fewest spline knots per cycle tried
PERIODIC_TOL = 1e-12       # periodic regime: servo angle after a cycle = at its start [rad]
MAX_CYCLES = 5000          # cycles of the servo ODE before giving up on a periodic regime
SPACES = ("servo", "shape")
SINGULAR_F = 1e-14         # sin^2 gamma1 + sin^2 gamma2 below this: the singular config.


def _six(where: str, value: Any, low: float, high: float | None, *, allow_inf: bool = False,
         low_open: bool = False) -> tuple[float, ...]:
    """A per-servo tuple of 6 floats from a scalar or a sequence of 6."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = (value,) * 6
    if not isinstance(value, (tuple, list)) or len(value) != 6:
        raise ParameterError(where, value, f"a number or 6 numbers ({', '.join(SERVO_NAMES)})")
    out = []
    for name, v in zip(SERVO_NAMES, value, strict=True):
        if allow_inf and isinstance(v, (int, float)) and not isinstance(v, bool) \
                and v == math.inf:
            out.append(math.inf)
            continue
        out.append(finite(f"{where}.{name}", v, low=low, high=high, low_open=low_open))
    return tuple(out)


@dataclass(frozen=True)
class ServoDynamics:
    """How the six servos follow their commands: lag, rate limit, and a gain per leg.

    Parameters
    ----------
    tau : float or 6 floats
        First-order time constant of each servo, order ``left1 .. right3`` [s], in
        0 .. 10; 0 is no lag.
    rate_limit : float or 6 floats
        Largest shaft speed of each servo [rad/s], > 0; ``math.inf`` is no limit. Servo 3
        turns twice as fast as the shank (the 2:1 gear), so its limit binds first.
    gain : (float, float)
        Stroke gain of the (left, right) leg, in (0, 2]: gamma and d are commanded as
        ``mean + gain (value - mean)`` (means over the cycle); 1 is a healthy motor,
        e.g. 0.85 a leg that reaches only 85 % of its stroke.
    space : str
        Where the lag and the rate limit act. ``"servo"`` (default): on each servo's
        angle, through the leg's inverse and forward kinematics (what the real servos
        do). ``"shape"``: on gamma and d directly, gamma with servo 1's tau and limit,
        d with the larger tau of servos 2 and 3 and the d-speed at which the first of
        them reaches its limit at the commanded pose (the blade's lift is taken as
        commanded, and d's limit is evaluated there, so servos 2 and 3 may exceed it by
        a few per cent). The shape form keeps a gait's symmetries: with a lag (and no
        binding rate limit) a symmetric Type II gait still passes its singular
        configurations with compatible velocities, which the servo form breaks (see
        :attr:`ServoResponse.singular_mismatch`); a lag of a sinusoid is then exact
        (closed form).

    Notes
    -----
    The default (no lag, no limit, gains 1) is ideal: :func:`follow` returns the
    commanded gait unchanged. See :meth:`rated` for the HS-805BB's rated speed.
    """

    tau: tuple[float, ...] = (0.0,) * 6
    rate_limit: tuple[float, ...] = (math.inf,) * 6
    gain: tuple[float, float] = (1.0, 1.0)
    space: str = "servo"

    def __post_init__(self) -> None:
        if self.space not in SPACES:
            raise ParameterError("servos.space", self.space, "'servo' or 'shape'")
        object.__setattr__(self, "tau", _six("servos.tau", self.tau, 0.0, 10.0))
        object.__setattr__(self, "rate_limit", _six("servos.rate_limit", self.rate_limit,
                                                    0.0, None, allow_inf=True,
                                                    low_open=True))
        g = self.gain
        if isinstance(g, (int, float)) and not isinstance(g, bool):
            g = (g, g)
        if not isinstance(g, (tuple, list)) or len(g) != 2:
            raise ParameterError("servos.gain", g, "2 numbers (left, right) in (0, 2]")
        object.__setattr__(self, "gain", tuple(
            finite(f"servos.gain.{side}", v, low=0.0, high=2.0, low_open=True)
            for side, v in zip(LEGS, g, strict=True)))

    # -- constructors ------------------------------------------------------------------
    @classmethod
    def rated(cls, voltage: float = 4.8, speed_fraction: float = 1.0,
              tau: float | tuple[float, ...] = 0.0, gain: tuple[float, float] = (1.0, 1.0),
              model: ServoModel = HS805BB, space: str = "servo") -> ServoDynamics:
        """Every servo limited to ``speed_fraction`` times its rated no-load speed.

        Parameters
        ----------
        voltage : float
            Supply voltage [V], within the model's rated range (4.8 .. 6.0 V).
        speed_fraction : float
            Fraction (0, 1] of the rated speed.
        tau : float or 6 floats
            Time constants [s].
        gain : (float, float)
            Stroke gains of the left and right legs.
        model : ServoModel
            The servo's speed rating (default the HS-805BB: 316 deg/s at 4.8 V).
        space : str
            ``"servo"`` or ``"shape"`` (see the class).
        """
        frac = finite("servos.speed_fraction", speed_fraction, low=0.0, high=1.0,
                      low_open=True)
        return cls(tau=tau, rate_limit=model.rated_speed(voltage) * frac, gain=gain,
                   space=space)

    @property
    def is_ideal(self) -> bool:
        """True when the servos follow their commands exactly."""
        return (all(t == 0.0 for t in self.tau) and all(r == math.inf for r in self.rate_limit)
                and self.gain == (1.0, 1.0))

    @property
    def gain_only(self) -> bool:
        """True when only the legs' gains differ from ideal (no lag, no rate limit)."""
        return all(t == 0.0 for t in self.tau) and all(r == math.inf for r in self.rate_limit)

    # -- files ----------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A TOML-ready ``[servos]`` table (explicit per servo; rate limits in deg/s,
        ``inf`` for none) that :meth:`from_dict` reads back."""
        return {"tau": dict(zip(SERVO_NAMES, self.tau, strict=True)),
                "rate_limit_deg_s": {n: (math.degrees(r) if math.isfinite(r) else math.inf)
                                     for n, r in zip(SERVO_NAMES, self.rate_limit,
                                                     strict=True)},
                "gain": dict(zip(LEGS, self.gain, strict=True)), "space": self.space}

    @classmethod
    def from_dict(cls, table: Mapping[str, Any], where: str = "servos") -> ServoDynamics:
        """Read a ``[servos]`` table (named ``where`` in messages); every key is optional.

        Keys: ``tau`` [s] (a number, or a table by servo name); ``rate_limit_deg_s``
        (a number [deg/s], ``inf``, ``"rated"`` or ``"none"``, or a table by servo name);
        ``voltage`` [V] and ``speed_fraction`` (for ``"rated"``, defaults 4.8 and 1);
        ``gain`` (a number for both legs, or ``{ left = .., right = .. }``); ``space``
        (``"servo"`` or ``"shape"``).

        Parameters
        ----------
        table : mapping
            The ``[servos]`` table, keys as listed above.
        where : str, optional
            The table's name in messages (default ``"servos"``).
        """
        check_keys(where, table, {"tau", "rate_limit_deg_s", "voltage", "speed_fraction",
                                  "gain", "space"})
        voltage = table.get("voltage", 4.8)
        frac = finite(f"{where}.speed_fraction", table.get("speed_fraction", 1.0), low=0.0,
                      high=1.0, low_open=True)

        def per_servo(key: str, value: Any, convert) -> tuple[float, ...]:
            if isinstance(value, Mapping):
                check_keys(f"{where}.{key}", value, set(SERVO_NAMES), set(SERVO_NAMES))
                return tuple(convert(f"{where}.{key}.{n}", value[n]) for n in SERVO_NAMES)
            return (convert(f"{where}.{key}", value),) * 6

        def tau(name: str, v: Any) -> float:
            return finite(name, v, low=0.0, high=10.0)

        def rate(name: str, v: Any) -> float:
            if v == "none" or (isinstance(v, float) and v == math.inf):
                return math.inf
            if v == "rated":
                try:
                    return HS805BB.rated_speed(voltage) * frac
                except ParameterError as exc:
                    raise exc.renamed(f"{where}.voltage") from None
            if isinstance(v, str):
                raise ParameterError(name, v, 'a speed [deg/s] > 0, "rated" or "none"')
            return math.radians(finite(name, v, low=0.0, low_open=True))

        gain = table.get("gain", 1.0)
        if isinstance(gain, Mapping):
            check_keys(f"{where}.gain", gain, set(LEGS))
            gain = (gain.get("left", 1.0), gain.get("right", 1.0))
        return cls(tau=per_servo("tau", table.get("tau", 0.0), tau),
                   rate_limit=per_servo("rate_limit_deg_s",
                                        table.get("rate_limit_deg_s", "none"), rate),
                   gain=gain, space=table.get("space", "servo"))

    @classmethod
    def from_toml(cls, path: str | Path) -> ServoDynamics:
        """Read the ``[servos]`` table of the TOML file ``path`` (a servo-model file, or a
        robot file with such a table); a file without one is the ideal model.

        Parameters
        ----------
        path : str or pathlib.Path
            The TOML file.
        """
        data = read_toml(path, "servo model")
        table = data.get("servos", {})
        try:
            return cls.from_dict(table, "servos")
        except ParameterError as exc:
            raise exc.renamed(f"servo model file {str(path)!r}: {exc.field}") from None


# -- the followed gait ------------------------------------------------------------------------
@dataclass(frozen=True)
class FollowedLeg(Leg):
    """A leg whose gamma and d are given as path segments (the servos' periodic response)
    and whose blade keeps the commanded leg's contact schedule.

    Parameters
    ----------
    gamma, d : tuple of Segment
        The pieces of gamma [rad] and d [m] over one period of each.
    periods : (float, float)
        Periods of gamma and d [s].
    down : bool
        Whether the blade is down at t = 0+.
    switch_times : tuple of float
        Instants in (0, period] at which the blade switches (the commanded leg's).
    """

    gamma: tuple[Segment, ...]
    d: tuple[Segment, ...]
    periods: tuple[float, float]
    down: bool
    switch_times: tuple[float, ...] = ()

    def gamma_segments(self, period: float) -> tuple[Segment, ...]:
        """The pieces of gamma [rad] (the gait ``period`` is not needed).

        Parameters
        ----------
        period : float
            The gait's period [s] (unused).
        """
        return self.gamma

    def d_segments(self, period: float) -> tuple[Segment, ...]:
        """The pieces of d [m] (the gait ``period`` is not needed).

        Parameters
        ----------
        period : float
            The gait's period [s] (unused).
        """
        return self.d

    def variable_periods(self, period: float) -> tuple[float, float]:
        """Periods of (gamma, d) [s] (the gait ``period`` is not needed).

        Parameters
        ----------
        period : float
            The gait's period [s] (unused).
        """
        return self.periods

    def switches(self, period: float) -> tuple[bool, tuple[float, ...]]:
        """The commanded leg's contact switches (the gait ``period`` is not needed).

        Parameters
        ----------
        period : float
            The gait's period [s] (unused).
        """
        return self.down, self.switch_times

    def check(self, where: str, period: float) -> None:
        """Refuse a path out of the planar model's ranges, naming ``where`` (the gait
        ``period`` is not needed).

        Parameters
        ----------
        where : str
            The leg's name in messages (e.g. ``"gait.left"``).
        period : float
            The gait's period [s] (unused).
        """
        path = ShapePath(periods=(*self.periods, *self.periods),
                         segments=(self.gamma, self.d, self.gamma, self.d))
        r = path(np.linspace(0.0, max(self.periods), 4097)).r
        glo, ghi = float(r[:, 0].min()), float(r[:, 0].max())
        dlo, dhi = float(r[:, 1].min()), float(r[:, 1].max())
        if not (np.isfinite(r).all()):
            raise ParameterError(where, "a path with non-finite values", "a finite path")
        if dlo < LEG_REACH[0] or dhi > LEG_REACH[1]:
            raise ParameterError(f"{where}.d", f"range {dlo:.4g}..{dhi:.4g} m",
                                 f"d to stay within {LEG_REACH[0]}..{LEG_REACH[1]} m")
        if glo <= -GAMMA_LIMIT or ghi >= GAMMA_LIMIT:
            raise ParameterError(f"{where}.gamma", f"range {glo:.4g}..{ghi:.4g} rad",
                                 "gamma to stay strictly within -pi/2..pi/2 rad")

    def mirrored(self) -> FollowedLeg:
        """The mirror image (gamma -> -gamma, d kept)."""
        return FollowedLeg(tuple(_scaled(s, 0.0, -1.0) for s in self.gamma), self.d,
                           self.periods, self.down, self.switch_times)


def _scaled(seg: Segment, mean: float, gain: float) -> Segment:
    """``mean + gain (seg - mean)`` as a segment of the same form."""
    c0, c1, c2, c3 = seg.poly
    return Segment(seg.start, seg.end, seg.tau0,
                   (mean + gain * (c0 - mean), gain * c1, gain * c2, gain * c3),
                   gain * seg.amplitude, seg.omega, seg.phase)


@dataclass(frozen=True, eq=False)
class ServoResponse:
    """The gait the robot follows, and how well it is represented.

    Attributes
    ----------
    gait : Gait
        The followed gait (the commanded one itself for an ideal model).
    commanded : Gait
        The gait as commanded.
    servos : ServoDynamics
        The model.
    exact : bool
        True when ``gait`` is exact (ideal model, or gains only).
    knots : int
        Spline knots per cycle (0 when exact).
    error : (4,) tuple of float
        Largest difference between the followed path and the servos' periodic response,
        half-way between knots, for (gamma1, d1, gamma2, d2) [rad, m, rad, m].
    cycles : int
        Cycles of the servo ODE integrated to reach the periodic regime.
    ground_error : (float, float)
        Per blade, the largest |height| [m] the servos reach while the blade is scheduled
        down (the ground holds it at 0; see the module notes); 0 in shape space.
    singular_mismatch : float
        Largest |d1' + d2'| [m/s] of the followed gait where it passes the singular
        configuration gamma1 = gamma2 = 0 with both blades down (0 if it does not). The
        ideal blades accept only 0 there; above about 1e-7 m/s the simulator refuses the
        gait (the real blades would have to slide).
    t, command, response : ndarray
        One cycle of sample times (n,) [s], and the channels the model acts on, as
        commanded and as reached: in servo space the six servo angles (n, 6) [rad], in
        shape space (gamma1, d1, gamma2, d2) (n, 4) [rad, m] (empty when exact).
    """

    gait: Gait
    commanded: Gait
    servos: ServoDynamics
    exact: bool
    knots: int = 0
    error: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    cycles: int = 0
    ground_error: tuple[float, float] = (0.0, 0.0)
    singular_mismatch: float = 0.0
    t: np.ndarray = field(default_factory=lambda: np.empty(0))
    command: np.ndarray = field(default_factory=lambda: np.empty((0, 6)))
    response: np.ndarray = field(default_factory=lambda: np.empty((0, 6)))

    def summary(self) -> dict[str, Any]:
        """How the followed gait was made and how well it represents the response,
        JSON-ready.

        Returns
        -------
        dict
            ``gait`` (the commanded gait's name); ``space`` (``servo`` or ``shape``);
            ``model``: ``ideal``, ``gains`` (leg gains only), ``closed-form`` (linear lags
            of sinusoids in shape space) or ``spline``; ``exact``; ``cycles`` of the servo
            ODE integrated; ``knots`` per cycle; ``error_gamma_rad`` [rad] and
            ``error_d_m`` [m], the largest of the two legs' errors; ``ground_error_m``,
            per blade [m]; ``singular_mismatch_m_per_s`` [m/s].
        """
        sv = self.servos
        if not self.exact:
            model = "spline"
        elif sv.is_ideal:
            model = "ideal"
        elif sv.gain_only:
            model = "gains"
        else:
            model = "closed-form"
        return {
            "gait": self.commanded.name,
            "space": sv.space,
            "model": model,
            "exact": self.exact,
            "cycles": self.cycles,
            "knots": self.knots,
            "error_gamma_rad": max(self.error[0], self.error[2]),
            "error_d_m": max(self.error[1], self.error[3]),
            "ground_error_m": list(self.ground_error),
            "singular_mismatch_m_per_s": self.singular_mismatch,
        }

    def report(self) -> str:
        """One line for the terminal (also ``str(response)``): how the followed gait was
        made and its error."""
        s = self.summary()
        if self.exact:
            if s["model"] == "ideal":
                how = "ideal servos: the commanded gait"
            elif s["model"] == "gains":
                how = "leg gains only: exact"
            else:
                how = (f"linear lags of sinusoids in shape space: closed form (the "
                       f"integrated response agrees to {max(self.error):.1e})")
            return f"servo response of gait {s['gait']!r}: {how}"
        text = (f"servo response of gait {s['gait']!r} ({s['space']} "
                f"space): periodic after {s['cycles']} cycle(s), spline of {s['knots']} "
                f"knots per cycle, error {s['error_gamma_rad']:.2e} rad "
                f"(gamma), {s['error_d_m']:.2e} m (d)")
        if s["space"] == "servo":
            text += (f"; blade off its ground height by up to "
                     f"{max(s['ground_error_m']) * 1e3:.3f} mm while down")
        if s["singular_mismatch_m_per_s"] > 1e-7:
            text += (f"; passes gamma1 = gamma2 = 0 with d1' + d2' = "
                     f"{s['singular_mismatch_m_per_s']:.2e} m/s (the ideal blades cannot: "
                     f"the simulator refuses it; a linear lag in shape space keeps it 0 "
                     f"for a symmetric gait)")
        return text

    def __str__(self) -> str:
        return self.report()


def _common_period(gait: Gait) -> float:
    T = gait.period
    for name, p in zip(("gamma1", "d1", "gamma2", "d2"), gait.path.periods, strict=True):
        ratio = T / p if math.isfinite(p) else math.nan
        if not (math.isfinite(ratio) and ratio >= 1 - 1e-9
                and abs(ratio - round(ratio)) < 1e-9):
            raise ParameterError(f"gait.{name} period", p,
                                 f"a period that divides the gait period {T:g} s (the "
                                 "servo response is computed over one gait cycle)")
    return T


def _segment_mean(segs: tuple[Segment, ...], period: float) -> float:
    """Mean of a periodic piecewise variable over its period, integrated exactly (a
    sinusoid over whole periods contributes exactly 0, so a sinusoid's mean is its
    offset, bit for bit)."""
    total = 0.0
    for s in segs:
        a, b = s.start - s.tau0, s.end - s.tau0
        c0, c1, c2, c3 = s.poly
        total += (c0 * (b - a) + c1 * (b**2 - a**2) / 2 + c2 * (b**3 - a**3) / 3
                  + c3 * (b**4 - a**4) / 4)
        if s.amplitude == 0.0:
            continue
        if s.omega == 0.0:
            total += s.amplitude * math.sin(s.phase) * (b - a)
            continue
        turns = s.omega * (b - a) / (2.0 * math.pi)
        if abs(turns - round(turns)) > 1e-12:
            total -= s.amplitude / s.omega * (math.cos(s.omega * b + s.phase)
                                              - math.cos(s.omega * a + s.phase))
    return total / period


def _means(gait: Gait) -> np.ndarray:
    """Cycle means of (gamma1, d1, gamma2, d2) [rad, m]."""
    path = gait.path
    return np.array([_segment_mean(segs, p)
                     for segs, p in zip(path.segments, path.periods, strict=True)])


def _gain_only(gait: Gait, servos: ServoDynamics) -> Gait:
    _common_period(gait)
    m = _means(gait)
    legs = []
    for i, leg in enumerate((gait.left, gait.right)):
        g = servos.gain[i]
        down, sw = leg.switches(gait.period)
        legs.append(FollowedLeg(
            tuple(_scaled(s, float(m[2 * i]), g) for s in leg.gamma_segments(gait.period)),
            tuple(_scaled(s, float(m[2 * i + 1]), g) for s in leg.d_segments(gait.period)),
            leg.variable_periods(gait.period), bool(down), tuple(sw)))
    return Gait(gait.name + "+servos", legs[0], legs[1], gait.period,
                f"{gait.name} with leg gains {servos.gain[0]:g}/{servos.gain[1]:g}",
                family=gait.family)


def periodic_response(u: np.ndarray, udot: np.ndarray, h: float, tau: np.ndarray,
                      rate: np.ndarray, tol: float = PERIODIC_TOL,
                      max_cycles: int = MAX_CYCLES) -> tuple[np.ndarray, int]:
    """Periodic response of rate-limited first-order lags to periodic commands.

    Parameters
    ----------
    u, udot : ndarray (n + 1, c)
        Commands [rad] and their exact rates [rad/s] at t_k = k h, k = 0 .. n, one
        column per servo; row n is one period after row 0 (equal to it).
    h : float
        Sample spacing [s].
    tau : ndarray (c,)
        Time constants [s] (0: no lag).
    rate : ndarray (c,) or (n, c)
        Rate limits [rad/s] (inf: none), constant or per step.
    tol : float
        Periodicity required, |s(T) - s(0)| [rad].
    max_cycles : int
        Cycles integrated at most.

    Returns
    -------
    s : ndarray (n + 1, c)
        The periodic response at the sample times [rad].
    cycles : int
        Cycles integrated.

    Each step is the exact solution of ``tau s' + s = u`` for the cubic Hermite
    interpolant of (u, udot) over the step, then clipped to ``rate * h``; the start of the
    periodic orbit is the fixed point of the cycle map, found by secant steps per servo
    (one step for a linear lag, which the cycle map then is).
    """
    u = np.asarray(u, dtype=float)
    ud = np.asarray(udot, dtype=float)
    tau = np.asarray(tau, dtype=float)
    rate = np.asarray(rate, dtype=float)
    u0, u1, d0, d1 = u[:-1], u[1:], ud[:-1], ud[1:]
    a2 = (3.0 * (u1 - u0) / h - 2.0 * d0 - d1) / h
    a3 = (d0 + d1 - 2.0 * (u1 - u0) / h) / h**2
    # particular solution y_p = u - tau u' + tau^2 u'' - tau^3 u''' at both step ends
    p0 = u0 - tau * d0 + tau**2 * 2.0 * a2 - tau**3 * 6.0 * a3
    ph = u1 - tau * d1 + tau**2 * (2.0 * a2 + 6.0 * a3 * h) - tau**3 * 6.0 * a3
    with np.errstate(divide="ignore", over="ignore"):
        E = np.where(tau > 0.0, np.exp(-h / np.where(tau > 0, tau, 1.0)), 0.0)
    step = np.broadcast_to(rate * h, u0.shape)
    limited = bool(np.isfinite(rate).any())
    n = len(u0)

    def cycle(y0: np.ndarray, keep: bool) -> np.ndarray:
        y = y0.copy()
        out = np.empty((n + 1, len(y0))) if keep else None
        if keep:
            out[0] = y
        for k in range(n):
            y_new = ph[k] + (y - p0[k]) * E
            if limited:
                y_new = y + np.clip(y_new - y, -step[k], step[k])
            y = y_new
            if keep:
                out[k + 1] = y
        return out if keep else y

    ya = u[0].copy()
    ga = cycle(ya, False) - ya
    yb = ya + ga
    gb = cycle(yb, False) - yb
    cycles = 2
    while np.max(np.abs(gb)) > tol:
        if cycles >= max_cycles:
            raise RollerbladerError(
                f"servo response: no periodic regime after {cycles} cycles (a servo still "
                f"changes by {np.max(np.abs(gb)):.2e} rad per cycle)")
        dy, dg = yb - ya, gb - ga
        with np.errstate(divide="ignore", invalid="ignore"):
            slope = dg / dy   # d(F(y) - y)/dy, in [-1, 0) for a contracting cycle map
        ok = np.isfinite(slope) & (slope < -1e-12) & (slope >= -1.0 - 1e-9)
        ynew = np.where(ok, yb - gb / np.where(ok, slope, 1.0), yb + gb)
        ya, ga = yb, gb
        yb = ynew
        gb = cycle(yb, False) - yb
        cycles += 1
    return cycle(yb, True), cycles + 1


def follow(gait: Gait, servos: ServoDynamics, leg: LegGeometry | None = None,
           lift: LiftProfile | None = None, *, tol: float = 1e-9,
           max_knots: int = 4096) -> ServoResponse:
    """The gait the robot follows when ``gait`` is commanded through ``servos``.

    Parameters
    ----------
    gait : Gait
        The commanded gait. Each shape variable's period must divide the gait period. Its
        steering (if any) is kept as it is: the model has no parameters for the
        steering servos, which it takes to follow exactly.
    servos : ServoDynamics
        The servo model; the ideal one returns ``gait`` itself.
    leg : LegGeometry, optional
        The prototype leg (default: the documented default leg).
    lift : LiftProfile, optional
        How a blade is lifted while it is up (default clearance 0.025 m).
    tol : float
        Wanted representation error of the followed gamma [rad] and d [m]; the spline
        gets the fewest knots (256, 512, ... ``max_knots``) that meet it, and the error
        reached is reported either way.
    max_knots : int
        Most spline knots per cycle, a power of two >= 256; the servo ODE is integrated
        at twice that many steps per cycle.

    Returns
    -------
    ServoResponse
        The followed gait (same contact schedule) and its error, the cycles integrated,
        and the blade's height error while down.

    Raises
    ------
    ReachError
        If the commanded gait takes a leg out of reach.
    ParameterError
        For a gait whose variables do not repeat with its period, a gait sequence whose
        members steer (with servos that are not ideal), or bad options.
    """
    from scipy.interpolate import CubicSpline

    from .playback import gait_task

    if not isinstance(servos, ServoDynamics):
        raise ParameterError("servos", servos, "a ServoDynamics")
    if servos.is_ideal:
        return ServoResponse(gait, gait, servos, exact=True)
    if gait.steers and gait.steering is None:   # a sequence whose members steer
        raise ParameterError("gait", gait.name, "a single gait when the servos are not "
                             "ideal: a followed gait carries one steering sinusoid per "
                             "blade, not a sequence's members' steering")
    if servos.gain_only:
        # the steering servos have no parameters here: they follow the steering exactly
        followed = replace(_gain_only(gait, servos), steering=gait.steering)
        return ServoResponse(followed, gait, servos, exact=True,
                             singular_mismatch=singular_mismatch(followed))
    tol = finite("tol", tol, low=0.0, low_open=True)
    if not (isinstance(max_knots, int) and max_knots >= MIN_KNOTS
            and max_knots & (max_knots - 1) == 0):
        raise ParameterError("max_knots", max_knots, f"a power of two >= {MIN_KNOTS}")
    leg = leg or LegGeometry()
    lift = lift or LiftProfile()
    T = _common_period(gait)
    n = 2 * max_knots
    t = np.arange(n + 1) * (T / n)
    task, rate, down = gait_task(gait, t, lift)
    m = _means(gait)
    for i in range(2):
        g = servos.gain[i]
        task[:, i, 0] = m[2 * i] + g * (task[:, i, 0] - m[2 * i])
        task[:, i, 1] = m[2 * i + 1] + g * (task[:, i, 1] - m[2 * i + 1])
        rate[:, i, :2] *= g
    task[-1], rate[-1] = task[0], rate[0]  # exactly periodic
    joints = np.empty_like(task)
    for i, side in enumerate(LEGS):
        joints[:, i] = leg.solve(side, task[:, i], t, f"in gait {gait.name!r}")
    tau, limit = np.array(servos.tau), np.array(servos.rate_limit)
    if servos.space == "servo":
        cmd = leg.servo_from_joints(joints).reshape(n + 1, 6)
        cmd_rate = leg.servo_rates(leg.joint_rates(joints, rate)).reshape(n + 1, 6)
        response, cycles = periodic_response(cmd, cmd_rate, T / n, tau, limit)
        reached = leg.forward(leg.joints_from_servo(response.reshape(n + 1, 2, 3)))
        values = np.stack([reached[:, 0, 0], reached[:, 0, 1], reached[:, 1, 0],
                           reached[:, 1, 1]], axis=-1)
        ground = tuple(float(np.max(np.abs(reached[down[:, i], i, 2]), initial=0.0))
                       for i in range(2))
    else:
        cmd = np.stack([task[:, 0, 0], task[:, 0, 1], task[:, 1, 0], task[:, 1, 1]], -1)
        cmd_rate = np.stack([rate[:, 0, 0], rate[:, 0, 1], rate[:, 1, 0], rate[:, 1, 1]], -1)
        # d's limit: the d-speed at which servo 2 or 3 reaches its own limit (at the
        # commanded pose, per step); d's lag: the slower of the two
        unit = np.zeros_like(task)
        unit[:, :, 1] = 1.0
        per_d = np.abs(leg.servo_rates(leg.joint_rates(joints, unit)))  # |ds_k/dd|
        rates = np.empty((n + 1, 4))
        taus = np.empty(4)
        for i in range(2):
            rates[:, 2 * i] = limit[3 * i]
            with np.errstate(divide="ignore"):
                rates[:, 2 * i + 1] = np.minimum(limit[3 * i + 1] / per_d[:, i, 1],
                                                 limit[3 * i + 2] / per_d[:, i, 2])
            taus[2 * i], taus[2 * i + 1] = tau[3 * i], max(tau[3 * i + 1], tau[3 * i + 2])
        response, cycles = periodic_response(cmd, cmd_rate, T / n, taus, rates[:-1])
        values = response.copy()
        ground = (0.0, 0.0)
    values[-1] = values[0]
    # exact where the closed form exists: a linear lag of a sinusoid in shape space
    exact: dict[int, tuple[Segment, ...]] = {}
    periods = [T] * 4
    if servos.space == "shape":
        scaled = _gain_only(gait, servos).path
        for k in range(4):
            lagged = _lagged_sinusoid(scaled.segments[k], scaled.periods[k], taus[k])
            if lagged is not None and np.isinf(rates[:, k]).all():
                exact[k], periods[k] = lagged, scaled.periods[k]
    err = [0.0] * 4
    for k, segs in exact.items():
        sg = segs[0]
        tt = t - sg.tau0
        err[k] = float(np.max(np.abs(sg.poly[0] + sg.amplitude * np.sin(sg.omega * tt
                                                                      + sg.phase)
                                     - values[:, k])))
    fit = [k for k in range(4) if k not in exact]
    stride = n // MIN_KNOTS
    splines: dict[int, Any] = {}
    knots = 0
    while fit:
        knots_t = t[::stride]
        splines = {k: CubicSpline(knots_t, values[::stride, k], bc_type="periodic")
                   for k in fit}
        for k in fit:
            err[k] = float(np.max(np.abs(splines[k](t) - values[:, k])))
        knots = len(knots_t) - 1
        if max(err[k] for k in fit) <= tol or stride == 2:
            break
        stride //= 2
    pieces = dict(exact)
    for k, cs in splines.items():
        pieces[k] = tuple(Segment(float(cs.x[j]), float(cs.x[j + 1]), float(cs.x[j]),
                                  (float(cs.c[3, j]), float(cs.c[2, j]), float(cs.c[1, j]),
                                   float(cs.c[0, j])))
                          for j in range(len(cs.x) - 1))
    legs = []
    for i, cmd_leg in enumerate((gait.left, gait.right)):
        dn, sw = cmd_leg.switches(gait.period)
        legs.append(FollowedLeg(pieces[2 * i], pieces[2 * i + 1],
                                (periods[2 * i], periods[2 * i + 1]), bool(dn), tuple(sw)))
    followed = Gait(gait.name + "+servos", legs[0], legs[1], gait.period,
                    f"{gait.name} as the servos follow it", family=gait.family,
                    steering=gait.steering)  # the steering servos: followed exactly
    return ServoResponse(followed, gait, servos, exact=not fit, knots=knots,
                         error=tuple(err), cycles=cycles, ground_error=ground,
                         singular_mismatch=singular_mismatch(followed), t=t, command=cmd,
                         response=response)


def _lagged_sinusoid(segs: tuple[Segment, ...], period: float, tau: float
                     ) -> tuple[Segment, ...] | None:
    """The periodic response of a first-order lag ``tau`` [s] to a variable that is one
    constant-plus-sinusoid piece over whole periods (Type II), in closed form: amplitude
    / sqrt(1 + (w tau)^2), phase - atan(w tau); None for any other form."""
    if len(segs) != 1:
        return None
    sg = segs[0]
    c0, c1, c2, c3 = sg.poly
    if c1 or c2 or c3 or sg.start != 0.0 or sg.end != period:
        return None
    if sg.amplitude == 0.0 or sg.omega == 0.0:
        return segs
    turns = sg.omega * period / (2.0 * math.pi)
    if abs(turns - round(turns)) > 1e-12:
        return None
    wt = sg.omega * tau
    return (Segment(sg.start, sg.end, sg.tau0, sg.poly, sg.amplitude / math.sqrt(1.0 + wt**2),
                    sg.omega, sg.phase - math.atan(wt)),)


def singular_mismatch(gait: Gait, samples: int = 8192) -> float:
    """Largest |d1' + d2'| [m/s] where ``gait`` passes gamma1 = gamma2 = 0 (both legs
    along the body y axis) with both blades down; 0 if it never does.

    Parameters
    ----------
    gait : Gait
        Any gait (one cycle is searched, on ``samples`` points refined by a bounded
        minimisation of sin^2 gamma1 + sin^2 gamma2).
    samples : int
        Grid points over the cycle.

    Notes
    -----
    There both blades constrain the same body velocity (their axles lie on one line), so
    the ideal blades accept only d1' + d2' = 0 (docs/conventions.md, Nonholonomic
    constraints).
    """
    from scipy.optimize import minimize_scalar

    T = gait.period
    t = np.arange(samples + 1) * (T / samples)

    def f(tt):
        r = gait.shape(tt).r
        return np.sin(r[..., 0]) ** 2 + np.sin(r[..., 2]) ** 2

    v = f(t)
    worst = 0.0
    for i in np.nonzero((v[1:-1] <= v[:-2]) & (v[1:-1] <= v[2:]) & (v[1:-1] < 1e-6))[0] + 1:
        ts, fs = float(t[i]), float(v[i])
        if not v[i - 1] == v[i] == v[i + 1]:   # flat (gamma held at 0): nothing to refine
            res = minimize_scalar(lambda x: float(f(x)), bounds=(t[i - 1], t[i + 1]),
                                  method="bounded", options={"xatol": 1e-14})
            if res.fun < fs:
                ts, fs = float(res.x), float(res.fun)
        if fs >= SINGULAR_F or gait.contacts(ts) != (True, True):
            continue
        rd = gait.shape(ts).rdot
        worst = max(worst, abs(float(rd[1] + rd[3])))
    return worst
