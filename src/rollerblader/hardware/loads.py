"""Servo loads: the torque each of a leg's three servos must give over a gait, against
the HS-805BB's rated torque, and a gravity-assist spring that lowers the peak.

The leg (``legs``) is modelled in generalised coordinates q = (gamma, alpha2, beta3): the
vertical-axis joint, the thigh's elevation and the shank's angle with the horizontal.
Servo 1 sets gamma, servo 2 sets alpha2, servo 3 sets beta3 through its 2:1 gear and
belt (beta3 = beta3_zero + s3 / 2, whatever servo 2 does), so by virtual work the servo
torques are ``(Q_gamma, Q_alpha2, Q_beta3 / 2)`` with Q the generalised forces. The
thigh and shank are uniform thin bars (``thigh_mass``, ``shank_mass``), link 3 with the
blade a point mass at the wheel axle (``blade_mass``), kept level by the second belt
(the belt, not a servo, holds its moment about the ankle). With ``e = beta3 - alpha2``,
``k = (m_s / 2 + m_b) L1 L2`` and the horizontal reaches x of the points from joint 1's
axis::

    Q_alpha2 = M11 alpha2'' + k cos e beta3'' - k sin e beta3'^2
               - 1/2 gamma'^2 dIz/dalpha2 + g L1 cos alpha2 (m_t / 2 + m_s + m_b)
    Q_beta3  = M22 beta3'' + k cos e alpha2'' + k sin e alpha2'^2
               - 1/2 gamma'^2 dIz/dbeta3 + g L2 cos beta3 (m_s / 2 + m_b)
    Q_gamma  = Iz gamma'' + (dIz/dalpha2 alpha2' + dIz/dbeta3 beta3') gamma'

with ``M11 = (m_t / 3 + m_s + m_b) L1^2``, ``M22 = (m_s / 3 + m_b) L2^2`` and Iz the
leg's inertia about joint 1's vertical axis (each bar ``m (x_a^2 + x_a x_b + x_b^2) / 3``,
the blade ``m_b x^2``). That is the lifted leg: statics plus the lift's accelerations
(joint accelerations by differentiating the exact joint rates, second order). While a
blade is down, the ground carries the blade: its weight, and the constraint force along
its axle (along the leg: the push that propels the robot, which also stops the blade
moving along the leg, so the platform moves instead). The torques shown then are the
links' own weight and inertia (m_b = 0 above); the push itself loads servos 2 and 3
too, but it needs the simulation's constraint multipliers and is not included. The
platform is taken as still (its own accelerations and turning are left out). Gravity
g = 9.81 m/s^2.

**Sign convention**: a servo's torque is the torque it applies to the links it drives,
positive in the positive sense of its angle (servo 1: counter-clockwise seen from above;
servo 2: raising the thigh; servo 3: raising the shank). Holding a leg up against
gravity takes positive torques at servos 2 and 3.

**Spring**: a torsion spring on a servo's output gives ``preload - stiffness * s`` (s the
servo angle from its zero [rad], stiffness >= 0 [N m/rad], preload [N m] at s = 0); the
servo then gives the rest, ``torque - (preload - stiffness * s)``. :func:`best_spring`
finds the spring minimising the peak |servo torque| (a linear minimax fit, solved
exactly as a linear programme) or its mean square (least squares).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._validation import ParameterError, finite
from .legs import GEAR, LEGS, SERVO_NAMES, LegGeometry
from .servos import between_ratings

G = 9.81                 # gravity [m/s^2]
OZ_IN = 0.00706155       # N m per oz in


@dataclass(frozen=True)
class TorqueRating:
    """A servo's rated (stall) torque at two supply voltages, linear between them.

    Parameters
    ----------
    name : str
        Model name.
    volts : (float, float)
        Rated supply voltages [V].
    oz_in : (float, float)
        Rated torque at those voltages [oz in] (1 oz in = 0.00706155 N m).

    Notes
    -----
    The HS-805BB defaults: 275 oz in at 4.8 V (Hitec's figure) and 320 oz in at 6.0 V
    (the figure the ROLLERBLADER paper quotes; Hitec's sheet gives 343), i.e. 1.94 and
    2.26 N m. These are stall figures: a servo that must hold a large fraction of them
    for long runs hot.
    """

    name: str = "HS-805BB"
    volts: tuple[float, float] = (4.8, 6.0)
    oz_in: tuple[float, float] = (275.0, 320.0)

    def rated_torque(self, voltage: float) -> float:
        """Rated torque [N m] at ``voltage`` [V] (within the rated range).

        Parameters
        ----------
        voltage : float
            Supply voltage [V], within ``volts``.
        """
        return OZ_IN * between_ratings(self.volts, self.oz_in, voltage)


HS805BB_TORQUE = TorqueRating()


def generalised(joints: np.ndarray) -> np.ndarray:
    """(gamma, alpha2, beta3) [rad] of ``joints`` = (alpha1, alpha2, alpha3) [rad], shape
    (..., 3); also maps joint rates and accelerations (the map is linear).

    Parameters
    ----------
    joints : numpy.ndarray, shape (..., 3)
        Joint angles (alpha1, alpha2, alpha3) [rad] (or their rates [rad/s], or
        accelerations [rad/s^2]).
    """
    j = np.asarray(joints, dtype=float)
    return np.stack([j[..., 0], j[..., 1], j[..., 1] + j[..., 2]], axis=-1)


def joint_torques(leg: LegGeometry, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  down: np.ndarray | bool = False, g: float = G) -> np.ndarray:
    """Generalised forces (Q_gamma, Q_alpha2, Q_beta3) [N m] that move one leg along q(t).

    Parameters
    ----------
    leg : LegGeometry
        Lengths [m] and masses [kg].
    q, qd, qdd : ndarray (..., 3)
        (gamma, alpha2, beta3) [rad], their rates [rad/s] and accelerations [rad/s^2].
    down : bool or ndarray (...)
        Whether the blade is on the ground (the ground then carries the blade: its
        weight and inertia drop out, see the module notes).
    g : float
        Gravity [m/s^2].

    Returns
    -------
    ndarray (..., 3)
        The generalised forces, each in the positive sense of its coordinate [N m].
    """
    q, qd, qdd = (np.asarray(v, dtype=float) for v in (q, qd, qdd))
    a, b = q[..., 1], q[..., 2]
    gd, ad, bd = qd[..., 0], qd[..., 1], qd[..., 2]
    gdd, add, bdd = qdd[..., 0], qdd[..., 1], qdd[..., 2]
    L1, L2 = leg.thigh, leg.shank
    mt, ms = leg.thigh_mass, leg.shank_mass
    mb = np.where(np.asarray(down, dtype=bool), 0.0, leg.blade_mass)  # ground holds it
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    e = b - a
    k = (0.5 * ms + mb) * L1 * L2
    M11 = (mt / 3.0 + ms + mb) * L1**2
    M22 = (ms / 3.0 + mb) * L2**2
    # reaches from joint 1's axis and their derivatives
    xh = leg.hip_offset
    xk = xh + L1 * ca
    xa = xk + L2 * cb
    xb = xa + leg.bracket_length
    dxk_a, dxa_b = -L1 * sa, -L2 * sb
    Iz = mt * (xh**2 + xh * xk + xk**2) / 3 + ms * (xk**2 + xk * xa + xa**2) / 3 + mb * xb**2
    dIz_a = (mt * (xh + 2 * xk) * dxk_a / 3 + ms * ((2 * xk + xa) + (xk + 2 * xa)) * dxk_a / 3
             + 2 * mb * xb * dxk_a)
    dIz_b = ms * (xk + 2 * xa) * dxa_b / 3 + 2 * mb * xb * dxa_b
    Qa = (M11 * add + k * np.cos(e) * bdd - k * np.sin(e) * bd**2 - 0.5 * gd**2 * dIz_a
          + g * L1 * ca * (0.5 * mt + ms + mb))
    Qb = (M22 * bdd + k * np.cos(e) * add + k * np.sin(e) * ad**2 - 0.5 * gd**2 * dIz_b
          + g * L2 * cb * (0.5 * ms + mb))
    Qg = Iz * gdd + (dIz_a * ad + dIz_b * bd) * gd
    return np.stack([Qg, Qa, Qb], axis=-1)


def servo_torques(generalised_forces: np.ndarray) -> np.ndarray:
    """Servo shaft torques (servo 1, 2, 3) [N m] of ``generalised_forces`` (Q_gamma,
    Q_alpha2, Q_beta3) (..., 3) [N m]: servo 3 turns GEAR times as far as beta3, so it
    gives 1/GEAR of Q_beta3.

    Parameters
    ----------
    generalised_forces : numpy.ndarray, shape (..., 3)
        (Q_gamma, Q_alpha2, Q_beta3) [N m].
    """
    Q = np.asarray(generalised_forces, dtype=float)
    return np.stack([Q[..., 0], Q[..., 1], Q[..., 2] / GEAR], axis=-1)


@dataclass(frozen=True)
class Spring:
    """A gravity-assist torsion spring on one servo's output.

    Parameters
    ----------
    servo : str
        ``left1`` .. ``right3``.
    stiffness : float
        [N m/rad], >= 0.
    preload : float
        Spring torque at the servo's zero angle [N m], in the servo's positive sense.
    """

    servo: str
    stiffness: float = 0.0
    preload: float = 0.0

    def __post_init__(self) -> None:
        if self.servo not in SERVO_NAMES:
            raise ParameterError("spring.servo", self.servo, f"one of {', '.join(SERVO_NAMES)}")
        object.__setattr__(self, "stiffness", finite("spring.stiffness", self.stiffness,
                                                     low=0.0, high=1e4))
        object.__setattr__(self, "preload", finite("spring.preload", self.preload,
                                                   low=-1e3, high=1e3))

    def torque(self, angle: np.ndarray) -> np.ndarray:
        """Spring torque [N m] at servo angles ``angle`` [rad]: preload - stiffness * angle.

        Parameters
        ----------
        angle : numpy.ndarray
            Servo angles [rad].
        """
        return self.preload - self.stiffness * np.asarray(angle, dtype=float)


@dataclass(frozen=True, eq=False)
class LoadSeries:
    """Servo torques over a motion.

    Attributes
    ----------
    t : ndarray (n,)
        Times [s].
    torque : ndarray (n, 6)
        Servo shaft torques [N m], order ``left1 .. right3`` (springs already deducted).
    angle : ndarray (n, 6)
        Servo angles [rad] from each servo's zero.
    down : ndarray of bool (n, 2)
        Whether each blade is down.
    springs : tuple of Spring
        The springs deducted.
    """

    t: np.ndarray
    torque: np.ndarray
    angle: np.ndarray
    down: np.ndarray
    springs: tuple[Spring, ...] = ()

    def with_springs(self, *springs: Spring) -> LoadSeries:
        """The servo torques once ``springs`` help (each deducts its own torque)."""
        tq = self.torque.copy()
        for s in springs:
            k = SERVO_NAMES.index(s.servo)
            tq[:, k] -= s.torque(self.angle[:, k])
        return replace(self, torque=tq, springs=self.springs + tuple(springs))

    def report(self, voltage: float = 4.8, rating: TorqueRating = HS805BB_TORQUE,
               what: str = "the motion") -> LoadReport:
        """Peak |torque| of each servo against the rated torque at ``voltage`` [V] of
        ``rating``; ``what`` names the motion in the table's title.

        Parameters
        ----------
        voltage : float, optional
            Supply voltage [V], within the rating's range (default 4.8 V).
        rating : TorqueRating, optional
            The servos' torque rating (default the HS-805BB's).
        what : str, optional
            Name of the motion in the report's title.
        """
        rated = rating.rated_torque(voltage)
        peaks = []
        for k, name in enumerate(SERVO_NAMES):
            a = np.abs(self.torque[:, k])
            i = int(np.argmax(a))
            peaks.append(ServoLoad(name, float(a[i]), float(self.t[i]), float(self.torque[i, k])))
        return LoadReport(tuple(peaks), float(voltage), rated, rating, what, self.springs)


@dataclass(frozen=True)
class ServoLoad:
    """Peak load of one servo: |torque| [N m], when [s], and its signed value [N m].

    Attributes
    ----------
    servo : str
        Servo name, ``left1`` .. ``right3``.
    peak : float
        Largest |torque| [N m].
    t : float
        When it occurs [s].
    signed : float
        The torque at that time, with its sign [N m].
    """

    servo: str
    peak: float
    t: float
    signed: float


@dataclass(frozen=True)
class LoadReport:
    """Peak torque of every servo against the rated torque.

    Attributes
    ----------
    peaks : tuple of ServoLoad
    voltage : float
        Supply voltage [V].
    rated : float
        Rated torque at that voltage [N m].
    rating : TorqueRating
    what : str
    springs : tuple of Spring
    """

    peaks: tuple[ServoLoad, ...]
    voltage: float
    rated: float
    rating: TorqueRating
    what: str = "the motion"
    springs: tuple[Spring, ...] = ()

    @property
    def ok(self) -> bool:
        """True when no servo needs more than its rated torque."""
        return all(p.peak <= self.rated for p in self.peaks)

    def peak(self, servo: str) -> ServoLoad:
        """The peak of ``servo`` (``left1`` .. ``right3``).

        Parameters
        ----------
        servo : str
            Servo name, ``left1`` .. ``right3``.
        """
        return self.peaks[SERVO_NAMES.index(servo)]

    def table(self) -> str:
        """A fixed-width table, one servo a line."""
        spring = ("" if not self.springs else " with springs on "
                  + ", ".join(s.servo for s in self.springs))
        lines = [f"peak servo torques of {self.what}{spring} ({self.rating.name} at "
                 f"{self.voltage:.2f} V: rated {self.rated:.3f} N m = "
                 f"{self.rated / OZ_IN:.0f} oz in)",
                 f"  {'servo':<8}{'peak N m':>10}{'oz in':>8}{'at t [s]':>10}{'of rated':>10}"]
        for p in self.peaks:
            flag = "" if p.peak <= self.rated else "  OVER RATED"
            lines.append(f"  {p.servo:<8}{p.peak:>10.3f}{p.peak / OZ_IN:>8.1f}{p.t:>10.3f}"
                         f"{100 * p.peak / self.rated:>9.1f}%{flag}")
        return "\n".join(lines)


def gait_loads(series, leg: LegGeometry, g: float = G) -> LoadSeries:
    """Servo torques over a sampled motion (a :class:`~rollerblader.hardware.playback.
    ServoSeries`, e.g. ``check_gait(...).series``).

    Parameters
    ----------
    series : ServoSeries
        Joint angles and exact rates at increasing times (at least 3 samples); the joint
        accelerations are their second-order finite differences.
    leg : LegGeometry
        Lengths and masses.
    g : float
        Gravity [m/s^2].
    """
    t = np.asarray(series.t, dtype=float)
    if t.size < 3 or not np.all(np.diff(t) > 0):
        raise ParameterError("series.t", t, "at least 3 increasing times")
    q = generalised(series.joints)
    qd = generalised(series.joint_rates)
    qdd = np.gradient(qd, t, axis=0, edge_order=2)
    torque = np.empty((len(t), 6))
    for i in range(len(LEGS)):
        Q = joint_torques(leg, q[:, i], qd[:, i], qdd[:, i], series.down[:, i], g)
        torque[:, 3 * i:3 * i + 3] = servo_torques(Q)
    return LoadSeries(t, torque, np.asarray(series.servo, dtype=float),
                      np.asarray(series.down, dtype=bool))


def best_spring(loads: LoadSeries, servo: str, method: str = "minimax") -> Spring:
    """The spring on ``servo`` that minimises its peak |torque| (``minimax``) or its mean
    square torque (``lstsq``) over the samples of ``loads``, with stiffness >= 0.

    Parameters
    ----------
    loads : LoadSeries
        Servo torques and angles (uniform samples weigh time equally in ``lstsq``).
    servo : str
        ``left1`` .. ``right3``.
    method : str
        ``minimax`` (a linear programme: exact) or ``lstsq``.
    """
    if servo not in SERVO_NAMES:
        raise ParameterError("servo", servo, f"one of {', '.join(SERVO_NAMES)}")
    k = SERVO_NAMES.index(servo)
    tau, s = loads.torque[:, k], loads.angle[:, k]
    if method == "lstsq":
        A = np.stack([np.ones_like(s), -s], axis=-1)
        (p, kk), *_ = np.linalg.lstsq(A, tau, rcond=None)
        if kk < 0.0:
            p, kk = float(np.mean(tau)), 0.0
        return Spring(servo, float(kk), float(p))
    if method != "minimax":
        raise ParameterError("method", method, "'minimax' or 'lstsq'")
    from scipy.optimize import linprog

    # variables (p, k, E): minimise E subject to |tau - p + k s| <= E, k >= 0
    ones = np.ones_like(s)
    A = np.concatenate([np.stack([-ones, s, -ones], -1), np.stack([ones, -s, -ones], -1)])
    b = np.concatenate([-tau, tau])
    res = linprog([0.0, 0.0, 1.0], A_ub=A, b_ub=b,
                  bounds=[(None, None), (0.0, None), (0.0, None)], method="highs")
    if not res.success:  # pragma: no cover - a feasible, bounded LP
        raise RuntimeError(f"best_spring: the linear programme failed: {res.message}")
    return Spring(servo, float(max(res.x[1], 0.0)), float(res.x[0]))


def spring_advice(loads: LoadSeries, servos: tuple[str, ...] = ("left2", "left3", "right2",
                                                                  "right3")) -> list[str]:
    """One line for each of ``servos``: the minimax spring (:func:`best_spring`) for the
    torques of ``loads`` and how much it lowers that servo's peak torque.

    Parameters
    ----------
    loads : LoadSeries
        Servo torques of a motion.
    servos : tuple of str, optional
        Servos to advise on (default those of joints 2 and 3 of both legs).
    """
    out = []
    before = loads.report()
    for name in servos:
        spring = best_spring(loads, name)
        after = loads.with_springs(spring).report()
        a, b = before.peak(name).peak, after.peak(name).peak
        drop = 100.0 * (a - b) / a if a > 0 else 0.0
        k, p = spring.stiffness + 0.0, round(spring.preload, 3) + 0.0  # no "-0.000"
        out.append(f"  {name:<7} spring {k:.3f} N m/rad, preload "
                   f"{p:+.3f} N m at the servo's zero: peak {a:.3f} -> "
                   f"{b:.3f} N m ({drop:.0f}% lower)")
    return out


def parse_spring(text: str, where: str = "--spring") -> Spring:
    """A spring from ``SERVO:STIFFNESS:PRELOAD`` (e.g. ``left2:1.1:0.64``: stiffness
    [N m/rad], preload [N m] at the servo's zero); ``where`` names it in errors.

    Parameters
    ----------
    text : str
        ``SERVO:STIFFNESS:PRELOAD``, stiffness [N m/rad], preload [N m].
    where : str, optional
        Where the text came from, for messages (default ``"--spring"``).
    """
    parts = str(text).split(":")
    allowed = "SERVO:STIFFNESS:PRELOAD, e.g. left2:1.1:0.64 (N m/rad, N m)"
    if len(parts) != 3:
        raise ParameterError(where, text, allowed)
    try:
        k, p = float(parts[1]), float(parts[2])
    except ValueError:
        raise ParameterError(where, text, allowed) from None
    try:
        return Spring(parts[0], k, p)
    except ParameterError as exc:
        raise ParameterError(where, text, f"{allowed}; {exc}") from None
