"""MuJoCo as a second opinion: the same robot, built from the robot file, with wheels of
finite friction (docs/mujoco.md).

:func:`mujoco_model` writes the MJCF of the robot: the platform on slide x, slide y and
hinge z joints above a floor with gravity; each leg a hinge (gamma_i) at its pivot (0, +-b)
and a slide (d_i) along it; at its end the blade, a wheel (a sphere where it meets the
floor, drawn as an inline-skate wheel's rounded profile) on a hinge axle along the leg,
that rolls freely and whose contact with the floor has friction mu; the wheel hangs on a short vertical slide pressed
down with a constant force so that the floor carries N_i = blade_load (M + 2 m) g under it,
as in our slip plant. The platform has no vertical freedom: its planar joints are the
casters, frictionless supports that carry the rest of the weight, (1 - 2 blade_load) W.

:func:`simulate_mujoco` drives the legs along the gait with stiff position servos and
velocity feed-forward, lifts and lowers the wheels on the gait's contact schedule, and
returns a :class:`MujocoResult`: a :class:`~rollerblader.simulation.result.SimResult` with
the same columns and units, so every plot and comparison reads it.

:func:`compare_engines` runs our slip plant and MuJoCo on the same gait and measures the
gap (:class:`EngineComparison`).

MuJoCo is an optional dependency (``pip install "rollerblader[mujoco]"``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._progress import progress_bar
from .._validation import ParameterError, RollerbladerError, check_fields, finite
from ..frames import body_from_world
from ..gaits.gait import Gait
from ..model.robot import GRAVITY, Robot
from .result import ContactChange, EventLog, RunStatus, SimResult

# The friction coefficient the MuJoCo engine (and the slip plant beside it) uses when the
# robot's blades are ideal (mu = inf): MuJoCo has no infinite friction.
IDEAL_ROBOT_MU = 1.0
# A moving MuJoCo body needs some mass and inertia: what the model's massless parts
# (the leg links' mass, the reach carriage's rotational inertia) get [kg, kg m^2]. It is
# taken off the platform and the legs, so the totals are the robot's.
TINY_MASS = 1e-6
TINY_INERTIA = 1e-9
# A wheel's contact must hold (or stay broken) this long [s] before the run counts a
# touchdown (liftoff): a sliding wheel chatters on MuJoCo's soft contact (docs/mujoco.md).
DEBOUNCE = 2e-3
# Steps whose commands (shape, wheel forces) are made at once.
CHUNK = 20_000
INTEGRATORS = ("implicitfast", "RK4")
INSTALL_HINT = 'pip install "rollerblader[mujoco]"'


def _mujoco():
    """The ``mujoco`` module, or one clear line saying how to install it."""
    try:
        import mujoco
    except ImportError:
        raise RollerbladerError("the MuJoCo engine needs the mujoco package: "
                                f"{INSTALL_HINT}") from None
    return mujoco


@dataclass(frozen=True)
class MujocoOptions:
    """How the MuJoCo model is built and stepped (the choices are justified in
    ``docs/mujoco.md``).

    Parameters
    ----------
    dt : float
        Largest time step [s], in [1e-5, 2e-3]; the step used divides the output sample
        interval 1/rate exactly.
    wheel_radius : float
        Radius of each blade's wheel [m] (the prototype's inline-skate wheels: 72 mm).
    wheel_width : float
        Width of the wheel's rounded profile along its axle [m].
    wheel_fraction : float
        Share of each blade's mass m in the spinning wheel, in (0, 0.5] [-]; its spin
        inertia 0.5 m_w r^2 adds m_w / 2 of inertia along the rolling direction.
    lift_fraction : float
        Share of m on the wheel's vertical slide (it moves up and down with the wheel),
        in (0, 0.5] [-].
    clearance : float
        Height a lifted wheel is raised above the floor [m].
    landing_speed : float
        Speed at which a wheel is lowered onto the floor and raised from it [m/s]: the
        vertical slide's damping is N_i / landing_speed, so the wheel lands without
        bouncing (the damping does nothing once it rests on the floor).
    servo_frequency : float, optional
        Natural frequency of the shape servos [Hz]: gains kp = I w^2, kv = 2 I w
        (critically damped), I each joint's largest inertia over the gait. Default
        min(150, 0.025 / dt) (w dt <= 0.16: well inside the step's stability).
    contact_timeconst : float, optional
        MuJoCo's contact ``solref`` time constant [s] (stiffness of the soft contact;
        at least two steps), damping ratio 1. Default four steps, 4 dt.
    impratio : float
        MuJoCo's ratio of frictional to normal impedance, >= 1 (larger: stiffer friction).
    noslip_iterations : int
        Iterations of MuJoCo's noslip post-processor, which removes the creep that soft
        friction allows (0: off).
    solver_iterations : int
        Largest number of Newton iterations of the constraint solver per step.
    cone : {"elliptic", "pyramidal"}
        MuJoCo's friction cone.
    integrator : {"implicitfast", "RK4"}
        MuJoCo's integrator (its semi-implicit Euler, ``"Euler"``, goes unstable with
        servos this stiff: their damping is explicit there).
    """

    dt: float = 1e-4
    wheel_radius: float = 0.036
    wheel_width: float = 0.024
    wheel_fraction: float = 0.002
    lift_fraction: float = 0.002
    clearance: float = 0.0005
    landing_speed: float = 1.0
    servo_frequency: float | None = None
    contact_timeconst: float | None = None
    impratio: float = 1.0
    noslip_iterations: int = 20
    solver_iterations: int = 100
    cone: str = "elliptic"
    integrator: str = "implicitfast"

    def __post_init__(self):
        dt = finite("mujoco.dt", self.dt, low=1e-5, high=2e-3)
        if self.servo_frequency is None:
            object.__setattr__(self, "servo_frequency", min(150.0, 0.025 / dt))
        if self.contact_timeconst is None:
            object.__setattr__(self, "contact_timeconst", 4.0 * dt)
        check_fields(self, "mujoco", {
            "dt": (1e-5, 2e-3), "wheel_radius": (0.0, 1.0), "wheel_width": (0.0, 1.0),
            "wheel_fraction": (0.0, 0.5), "lift_fraction": (0.0, 0.5),
            "clearance": (1e-5, 0.1), "landing_speed": (0.0, 10.0),
            "servo_frequency": (0.0, None),
            "contact_timeconst": (0.0, 1.0), "impratio": (1.0, 1e4)},
            open_low={"wheel_radius", "wheel_width", "wheel_fraction", "lift_fraction",
                      "landing_speed",
                      "servo_frequency", "contact_timeconst"})
        for name, low in (("noslip_iterations", 0), ("solver_iterations", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ParameterError(f"mujoco.{name}", v, f"a whole number >= {low}")
        if self.cone not in ("elliptic", "pyramidal"):
            raise ParameterError("mujoco.cone", self.cone, "'elliptic' or 'pyramidal'")
        if self.integrator not in INTEGRATORS:
            raise ParameterError("mujoco.integrator", self.integrator,
                                 f"one of {', '.join(INTEGRATORS)}")
        if self.contact_timeconst < 2 * self.dt:
            raise ParameterError("mujoco.contact_timeconst", self.contact_timeconst,
                                 f"at least two time steps, >= {2 * self.dt:g} s")


def engine_mu(robot: Robot) -> float:
    """The lateral friction coefficient the MuJoCo engine uses for ``robot``: its own mu,
    or :data:`IDEAL_ROBOT_MU` for ideal blades (mu = inf).

    Parameters
    ----------
    robot : Robot
        The robot.
    """
    return IDEAL_ROBOT_MU if math.isinf(robot.mu) else robot.mu


def _check_robot(robot: Robot) -> None:
    if not isinstance(robot, Robot):
        raise ParameterError("robot", robot, "a rollerblader.Robot")
    if robot.viscous_lateral > 0.0:
        raise ParameterError("robot.viscous_lateral", robot.viscous_lateral,
                             "0 with the MuJoCo engine (its blades stick and slip; the "
                             "smooth law is our slip plant's only)")
    if robot.caster_coulomb > 0.0:
        raise ParameterError("robot.caster_coulomb", robot.caster_coulomb,
                             "0 with the MuJoCo engine (a joint's friction loss acts per "
                             "axis, not against the velocity of O)")


@dataclass(frozen=True)
class _Layout:
    """Masses and loads the MJCF is built from (all derived from the robot)."""

    m_wheel: float
    m_lift: float
    m_carriage: float
    I_spin: float
    I_leg: float
    M_plate: float
    Ic_plate: float
    N_blade: float
    preload: float
    kp: tuple[float, float]
    kv: tuple[float, float]


def _layout(robot: Robot, gait: Gait | None, opt: MujocoOptions) -> _Layout:
    r = opt.wheel_radius
    m_w = opt.wheel_fraction * robot.m
    m_l = opt.lift_fraction * robot.m
    m_c = robot.m - m_w - m_l
    if robot.m <= 0.0:
        raise ParameterError("robot.m", robot.m, "> 0 with the MuJoCo engine (the wheel "
                             "needs a mass)")
    I_spin = 0.5 * m_w * r * r
    # about the vertical: the wheel (a disc: I_spin / 2), the lift slide and the carriage
    # (TINY_INERTIA each) turn with the leg; the leg link gets the rest of Ip
    # (the blade's own inertia Ib turns with the leg too: its axle is fixed along it)
    I_leg = robot.Ip + getattr(robot, "Ib", 0.0) - 0.5 * I_spin - 2 * TINY_INERTIA
    if I_leg < TINY_INERTIA:
        raise ParameterError("robot.Ip", robot.Ip, f">= {0.5 * I_spin + 3 * TINY_INERTIA:.3g}"
                             " kg m^2 with the MuJoCo engine (the wheel's own inertia about "
                             "the vertical, with these wheel options)")
    M_plate = robot.M - 2 * TINY_MASS
    Ic_plate = robot.Ic - 2 * TINY_MASS * robot.b**2
    N = robot.blade_load * robot.weight
    preload = N - (m_l + m_w) * GRAVITY
    if preload < 0.0:
        raise ParameterError("robot.blade_load", robot.blade_load,
                             f">= {(m_l + m_w) * GRAVITY / robot.weight:.3g} with the MuJoCo "
                             "engine (the wheel's own weight already presses that hard)")
    d_max = 0.5
    if gait is not None:
        rr = gait.shape(np.linspace(0.0, gait.period, 513)).r
        d_max = float(np.max(np.abs(rr[:, [1, 3]])))
    w = 2 * math.pi * opt.servo_frequency
    I_g = robot.Ip + getattr(robot, "Ib", 0.0) + robot.m * d_max**2
    I_d = robot.m
    return _Layout(m_w, m_l, m_c, I_spin, I_leg, M_plate, Ic_plate, N, preload,
                   (I_g * w * w, I_d * w * w), (2 * I_g * w, 2 * I_d * w))


def mujoco_model(robot: Robot, gait: Gait | None = None, *,
                 options: MujocoOptions | None = None) -> str:
    """The MJCF (MuJoCo's XML) of ``robot``, built from its parameters.

    Parameters
    ----------
    robot : Robot
        Masses, inertias, hip half-width b, blade friction mu (``IDEAL_ROBOT_MU`` when
        ideal), blade_load, caster_viscous (the platform joints' damping) and rolling
        (each wheel axle's friction loss, rolling * N_i * r) [SI units].
    gait : Gait, optional
        Sets the servo gains (the legs' largest reach); default: a reach of 0.5 m.
    options : MujocoOptions, optional
        Wheel size, servo stiffness, contact softness and solver (the defaults when
        omitted).

    Returns
    -------
    str
        The MJCF text. Joints: ``x``, ``y``, ``theta`` (the platform), ``gamma1``,
        ``d1``, ``lift1``, ``spin1`` and the same for leg 2; actuators ``gamma1_pos``,
        ``gamma1_vel``, ``d1_pos``, ``d1_vel``, ``lift1`` (a force [N], negative: down),
        and the same for leg 2; geoms ``floor``, ``wheel1``, ``wheel2``.

    Raises
    ------
    RollerbladerError
        The robot has a parameter the engine does not model (viscous_lateral,
        caster_coulomb) or one too small for the wheel (see the message).
    """
    _check_robot(robot)
    opt = options or MujocoOptions()
    lay = _layout(robot, gait, opt)
    mu = engine_mu(robot)
    r, hw = opt.wheel_radius, 0.5 * opt.wheel_width
    fl = robot.rolling * lay.N_blade * r  # axle friction torque [N m]: force rolling * N
    cv = robot.caster_viscous
    t_i = TINY_INERTIA
    c_lift = max(lay.N_blade, 1e-3) / opt.landing_speed  # [N s/m]

    def leg(i: int, s: int) -> str:
        n = str(i)
        return f"""
      <body name="leg{n}" pos="0 {s * robot.b!r} 0">
        <joint name="gamma{n}" type="hinge" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="{TINY_MASS!r}" diaginertia="{lay.I_leg!r} {lay.I_leg!r} {lay.I_leg!r}"/>
        <geom type="capsule" fromto="0 0 0 0 {s * 0.3} 0" size="0.006" contype="0" conaffinity="0" rgba="0.4 0.4 0.4 1" mass="0"/>
        <body name="carriage{n}">
          <joint name="d{n}" type="slide" axis="0 {s} 0"/>
          <inertial pos="0 0 0" mass="{lay.m_carriage!r}" diaginertia="{t_i!r} {t_i!r} {t_i!r}"/>
          <body name="blade{n}">
            <joint name="lift{n}" type="slide" axis="0 0 1" limited="true" range="-0.02 {opt.clearance!r}" damping="{c_lift!r}" solreflimit="{opt.contact_timeconst!r} 1" solimplimit="0.95 0.99 0.001"/>
            <inertial pos="0 0 0" mass="{lay.m_lift!r}" diaginertia="{t_i!r} {t_i!r} {t_i!r}"/>
            <body name="wheelbody{n}">
              <joint name="spin{n}" type="hinge" axis="0 {s} 0" frictionloss="{fl!r}"/>
              <inertial pos="0 0 0" mass="{lay.m_wheel!r}" diaginertia="{0.5 * lay.I_spin!r} {lay.I_spin!r} {0.5 * lay.I_spin!r}"/>
              <geom name="wheel{n}" type="sphere" size="{r!r}" friction="{mu!r} 0 0" condim="3" contype="1" conaffinity="0" mass="0" rgba="0.9 0.4 0.1 0.3"/>
              <geom name="tyre{n}" type="ellipsoid" size="{r!r} {hw!r} {r!r}" contype="0" conaffinity="0" mass="0" rgba="0.9 0.4 0.1 1"/>
            </body>
          </body>
        </body>
      </body>"""

    kp_g, kp_d = lay.kp
    kv_g, kv_d = lay.kv
    acts = []
    for n in ("1", "2"):
        acts.append(f"""
    <position name="gamma{n}_pos" joint="gamma{n}" kp="{kp_g!r}"/>
    <velocity name="gamma{n}_vel" joint="gamma{n}" kv="{kv_g!r}"/>
    <position name="d{n}_pos" joint="d{n}" kp="{kp_d!r}"/>
    <velocity name="d{n}_vel" joint="d{n}" kv="{kv_d!r}"/>
    <motor name="lift{n}" joint="lift{n}" gear="1"/>""")
    tc = opt.contact_timeconst
    return f"""<mujoco model="rollerblader">
  <!-- built by rollerblader.simulation.mujoco_engine from the robot's parameters:
       M={robot.M!r} Ic={robot.Ic!r} Ip={robot.Ip!r} m={robot.m!r} b={robot.b!r} mu={mu!r}
       blade_load={robot.blade_load!r} N_i={lay.N_blade!r} N -->
  <compiler angle="radian" autolimits="true" balanceinertia="false" boundmass="0" boundinertia="0"/>
  <option timestep="{opt.dt!r}" gravity="0 0 {-GRAVITY!r}" integrator="{opt.integrator}"
          cone="{opt.cone}" solver="Newton" iterations="{opt.solver_iterations}"
          tolerance="1e-10" impratio="{opt.impratio!r}"
          noslip_iterations="{opt.noslip_iterations}" noslip_tolerance="1e-10"/>
  <default>
    <geom solref="{tc!r} 1" solimp="0.95 0.99 0.001"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" friction="0 0 0" condim="3" contype="0" conaffinity="1" rgba="0.8 0.8 0.8 1"/>
    <body name="platform" pos="0 0 {r!r}">
      <joint name="x" type="slide" axis="1 0 0" damping="{cv!r}"/>
      <joint name="y" type="slide" axis="0 1 0" damping="{cv!r}"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{lay.M_plate!r}" diaginertia="{lay.Ic_plate!r} {lay.Ic_plate!r} {lay.Ic_plate!r}"/>
      <geom type="cylinder" size="{1.2 * robot.b!r} 0.01" contype="0" conaffinity="0" mass="0" rgba="0.3 0.5 0.8 1"/>{leg(1, 1)}{leg(2, -1)}
    </body>
  </worldbody>
  <actuator>{''.join(acts)}
  </actuator>
</mujoco>
"""


# --------------------------------------------------------------------------------------
# the run
# --------------------------------------------------------------------------------------
@dataclass
class MujocoResult(SimResult):
    """A :class:`~rollerblader.simulation.result.SimResult` of the MuJoCo engine, with what
    its contacts report.

    Attributes
    ----------
    t, q, qdot, momenta, energy, residual, contacts, event_log, cycle_t, cycle_q, \
cycle_xi, robot, gait, formulation, cycles, status, message, nfev, nsteps, nrejected, \
sample_stride, n_samples, extremes, options
        As in :class:`~rollerblader.simulation.result.SimResult`, for the planar joints
        (x, y, theta and the shape as MuJoCo's joints have it); ``formulation`` is
        ``"mujoco"``, ``momenta`` NaN (MuJoCo has no S_q), ``energy`` the planar kinetic
        energy 1/2 qdot' M(q) qdot of our model [J] (wheel spin and vertical motion left
        out), ``residual`` the largest |lateral velocity| of a blade in contact [m/s],
        ``contacts`` whether each wheel touches the floor, the events the touchdowns and
        liftoffs MuJoCo's contacts show (at step resolution, debounced), ``robot`` the
        robot with the mu used, ``nsteps`` the MuJoCo steps (``nfev`` and ``nrejected``
        0, ``sample_stride`` 1).
    normal_force, lateral_force : ndarray (n, 2)
        Each wheel's contact force on it from the floor: vertical [N], and along its axle
        w_i [N] (0 while lifted).
    lateral_velocity : ndarray (n, 2)
        Each blade's velocity along its axle, v_Bi . w_i [m/s].
    slip : ndarray of bool (n, 2)
        Whether each wheel's friction is at its cone (|force along the floor| >= 0.99 mu N).
    shape_error : ndarray (n, 4)
        MuJoCo's shape minus the gait's, (gamma1, d1, gamma2, d2) [rad, m].
    mu : float
        The friction coefficient used [-].
    unloaded_fraction : tuple of 2 floats
        For each wheel, the share of the samples in which the gait has it down but the
        floor carries none of its load (MuJoCo's soft contact lifts a sliding wheel:
        docs/mujoco.md) [-].
    mujoco_options : MujocoOptions
        How the model was built and stepped.
    """

    normal_force: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    lateral_force: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    lateral_velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    slip: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=bool))
    shape_error: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    mu: float = IDEAL_ROBOT_MU
    unloaded_fraction: tuple[float, float] = (0.0, 0.0)
    mujoco_options: MujocoOptions = field(default_factory=MujocoOptions)

    @property
    def trajectory(self):
        """The samples as a :class:`~rollerblader.trajectory.Trajectory` (the usual 17
        columns, then ``energy``, ``residual``, ``normal1``, ``normal2``, ``lateral1``,
        ``lateral2`` [N], ``vlat1``, ``vlat2`` [m/s])."""
        tr = super().trajectory
        extra = {"energy": self.energy, "residual": self.residual}
        for i in (0, 1):
            extra[f"normal{i + 1}"] = self.normal_force[:, i]
        for i in (0, 1):
            extra[f"lateral{i + 1}"] = self.lateral_force[:, i]
        for i in (0, 1):
            extra[f"vlat{i + 1}"] = self.lateral_velocity[:, i]
        tr.extra = extra
        return tr

    def slip_intervals(self, blade: int) -> list[tuple[float, float]]:
        """The time intervals [s] in which ``blade``'s friction is at its cone, from the
        samples.

        Parameters
        ----------
        blade : int
            0 (left) or 1 (right).
        """
        s = self.slip[:, blade].astype(int)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], s, [0]])))
        last = len(self.t) - 1
        return [(float(self.t[a]), float(self.t[min(b, last)]))
                for a, b in zip(edges[::2], edges[1::2], strict=True)]

    @property
    def tracking_error(self) -> dict[str, float]:
        """The largest |shape error| of each shape variable over the samples
        [rad or m]."""
        names = ("gamma1", "d1", "gamma2", "d2")
        return {n: float(np.max(np.abs(self.shape_error[:, k]), initial=0.0))
                for k, n in enumerate(names)}

    def summary(self) -> dict[str, Any]:
        """The JSON summary of :class:`SimResult` plus ``plant`` (``"mujoco"``), ``mu``,
        ``tracking_error`` [rad, m], the mean normal force of each wheel while down [N],
        the ``unloaded_fraction`` of each wheel, the largest lateral force [N] and slip
        speed [m/s] and the MuJoCo options."""
        out = super().summary()
        out["plant"] = "mujoco"
        out["mu"] = self.mu
        out["tracking_error"] = self.tracking_error
        nf = []
        for i in (0, 1):
            down = self.contacts[:, i]
            nf.append(float(np.mean(self.normal_force[down, i])) if down.any() else None)
        out["normal_force_mean"] = nf
        out["unloaded_fraction"] = list(self.unloaded_fraction)
        out["max_lateral_force"] = float(np.max(np.abs(self.lateral_force), initial=0.0))
        out["max_slip_speed"] = float(np.max(np.abs(self.lateral_velocity) * self.slip,
                                             initial=0.0))
        out["mujoco"] = asdict(self.mujoco_options)
        return out

    def report(self) -> str:
        """The lines of :meth:`SimResult.report` plus the shape tracking and contact
        forces."""
        te = self.tracking_error
        nf = [v for v in self.summary()["normal_force_mean"] if v is not None]
        return super().report() + "\n" + (
            f"mujoco          mu = {self.mu:g}, step {self.options['dt']:.3g} s, "
            f"shape tracking within {max(te['gamma1'], te['gamma2']):.2g} rad, "
            f"{max(te['d1'], te['d2']):.2g} m; normal load "
            + (", ".join(f"{v:.3f}" for v in nf) + " N" if nf else "none")
            + ", unloaded {:.1%}, {:.1%} of the time down".format(*self.unloaded_fraction))


def _down(gait: Gait, t: np.ndarray) -> np.ndarray:
    """Which blades are down just after each time of ``t`` (the schedule, vectorised)."""
    sc = gait.schedule
    cyc = t - sc.period * np.floor(t / sc.period)
    out = np.empty((len(t), 2), dtype=bool)
    for blade in (0, 1):
        sw = np.sort([s for s in sc.switches[blade] if s < sc.period])
        n = np.searchsorted(sw, cyc, side="right")
        out[:, blade] = bool(sc.initially_down[blade]) ^ (n % 2 == 1)
    return out


class _Plant:
    """A built MuJoCo model and data, with the indices the run reads."""

    def __init__(self, robot: Robot, gait: Gait, opt: MujocoOptions, dt: float):
        self.mj = _mujoco()
        self.xml = mujoco_model(robot, gait, options=replace(opt, dt=dt))
        self.model = self.mj.MjModel.from_xml_string(self.xml)
        self.data = self.mj.MjData(self.model)
        m = self.model
        jq = lambda n: int(m.joint(n).qposadr[0])  # noqa: E731
        jv = lambda n: int(m.joint(n).dofadr[0])  # noqa: E731
        names = ("x", "y", "theta", "gamma1", "d1", "gamma2", "d2")
        self.qi = np.array([jq(n) for n in names])
        self.vi = np.array([jv(n) for n in names])
        self.lift_q = np.array([jq("lift1"), jq("lift2")])
        self.lift_v = np.array([jv("lift1"), jv("lift2")])
        self.spin_v = np.array([jv("spin1"), jv("spin2")])
        act = lambda n: int(m.actuator(n).id)  # noqa: E731
        self.pos_a = np.array([act(n) for n in ("gamma1_pos", "d1_pos", "gamma2_pos",
                                                "d2_pos")])
        self.vel_a = np.array([act(n) for n in ("gamma1_vel", "d1_vel", "gamma2_vel",
                                                "d2_vel")])
        self.lift_a = np.array([act("lift1"), act("lift2")])
        self.wheel_g = np.array([int(m.geom("wheel1").id), int(m.geom("wheel2").id)])
        self.wheel_b = np.array([int(m.body("wheelbody1").id), int(m.body("wheelbody2").id)])
        self.P = robot.params
        self.Mw = np.zeros((7, 7))
        self.Om = np.zeros((2, 7))
        self.f6 = np.zeros(6)
        self.v6 = np.zeros(6)

    def planar(self) -> tuple[np.ndarray, np.ndarray]:
        return self.data.qpos[self.qi].copy(), self.data.qvel[self.vi].copy()

    def touching(self) -> np.ndarray:
        """Whether each wheel has a contact with the floor."""
        d = self.data
        out = np.zeros(2, dtype=bool)
        if d.ncon:
            g = d.contact.geom[:d.ncon]
            out[0] = bool(np.any(g == self.wheel_g[0]))
            out[1] = bool(np.any(g == self.wheel_g[1]))
        return out

    def energy_rows(self, q: np.ndarray, qd: np.ndarray) -> tuple[float, np.ndarray]:
        """Our model's planar kinetic energy [J] and the blades' lateral velocities
        [m/s] (the constraint rows times qdot)."""
        from ..model._generated import world_mass

        world_mass(q, self.P, self.Mw, self.Om)
        return 0.5 * float(qd @ self.Mw @ qd), self.Om @ qd

    def forces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each wheel's (normal, along-axle, along-floor magnitude) contact force [N]."""
        d, m = self.data, self.model
        fn, flat, ft = np.zeros(2), np.zeros(2), np.zeros(2)
        for k in range(d.ncon):
            c = d.contact[k]
            for i in (0, 1):
                g = self.wheel_g[i]
                if g not in (c.geom1, c.geom2):
                    continue
                self.mj.mj_contactForce(m, d, k, self.f6)
                frame = np.asarray(c.frame).reshape(3, 3)
                f = frame.T @ self.f6[:3]  # on geom2, world frame
                if c.geom1 == g:
                    f = -f
                axle = d.xmat[self.wheel_b[i]].reshape(3, 3)[:, 1] * (1 if i == 0 else -1)
                fn[i] += f[2]
                flat[i] += float(f[:2] @ axle[:2])
                ft[i] += math.hypot(f[0], f[1])
        return fn, flat, ft


def _descent_time(h: float, m: float, force: float, speed: float) -> float:
    """How long [s] a mass m [kg] pushed down by ``force`` [N] through a damper
    force / speed [N s/m] takes to fall h [m] from rest: the root of
    h = (F / c) (t - (m / c) (1 - exp(-c t / m))), by bisection."""
    c = force / speed
    def fallen(t: float) -> float:
        return force / c * (t - m / c * -math.expm1(-c * t / m))

    lo, hi = 0.0, h / speed + 10.0 * m / c + math.sqrt(2.0 * h * m / force)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fallen(mid) < h else (lo, mid)
    return 0.5 * (lo + hi)


def _start_velocity(robot: Robot, gait: Gait, initial_velocity) -> np.ndarray:
    """qdot at t = 0+ of our slip plant's start with the friction MuJoCo's wheels have
    (:func:`engine_mu`), for a MuJoCo run to begin where ours does: no impulse across a
    blade (docs/slip.md), so a blade that the start leaves moving sideways slides."""
    from .simulate import simulate

    model = replace(robot, mu=engine_mu(robot))  # the friction MuJoCo's wheels have
    res = simulate(model, gait, cycles=1e-3, rate=1e5, initial_velocity=initial_velocity)
    return np.array(res.events[0].qdot_after)


def simulate_mujoco(robot: Robot, gait: Gait, *, cycles: float = 1.0, rate: float = 100.0,
                    initial_velocity=None, start: str = "model",
                    options: MujocoOptions | None = None,
                    progress: bool | None = False) -> MujocoResult:
    """Simulate ``gait`` on ``robot`` with MuJoCo (:func:`mujoco_model`), from the origin.

    Parameters
    ----------
    robot : Robot
        Physical parameters; mu is the wheels' friction (``IDEAL_ROBOT_MU`` for ideal
        blades).
    gait : Gait
        The shape path the servos follow and the schedule on which the wheels are
        lowered and lifted.
    cycles : float
        Duration in gait cycles, in (0, 1e5].
    rate : float
        Output sampling rate [Hz], in (0, 1e5]: samples at t = 0, 1/rate, ... and the end.
    initial_velocity : sequence of 3 floats, optional
        Body velocity xi0 at t = 0 [m/s, m/s, rad/s], as for
        :func:`~rollerblader.simulation.simulate`.
    start : {"model", "rest"}
        ``"model"``: begin with the velocities of our model's start (zero momentum along
        S_q, its impulsive limit at a singular configuration, or ``initial_velocity``), so
        that both engines begin in the same state; ``"rest"``: the platform at rest and the
        legs at the gait's rate (MuJoCo's friction then sets the robot going).
    options : MujocoOptions, optional
        Model and solver settings (defaults when omitted).
    progress : bool or None
        Show a progress bar on stderr (None: only on a terminal).

    Returns
    -------
    MujocoResult

    Raises
    ------
    RollerbladerError
        mujoco is not installed (``pip install "rollerblader[mujoco]"``), or an input is
        out of range (one line naming it).
    """
    from .simulate import check_shape_rates

    _check_robot(robot)
    if not isinstance(gait, Gait):
        raise ParameterError("gait", gait, "a rollerblader.Gait")
    if gait.steers:
        raise ParameterError("gait.steering", "a steering path", "none with the MuJoCo "
                             "engine (its wheels' axles are fixed along the legs)")
    cycles = finite("cycles", cycles, low=0.0, low_open=True, high=1e5)
    rate = finite("rate", rate, low=0.0, low_open=True, high=1e5)
    if start not in ("model", "rest"):
        raise ParameterError("start", start, "'model' or 'rest'")
    if start == "rest" and initial_velocity is not None:
        raise ParameterError("start", start, "'model' when an initial velocity is given")
    opt = options or MujocoOptions()
    if not isinstance(opt, MujocoOptions):
        raise ParameterError("options", opt, "a MujocoOptions")
    check_shape_rates(gait)
    T = gait.period
    t_end = cycles * T
    sub = max(1, math.ceil((1.0 / rate) / opt.dt - 1e-9))
    dt = 1.0 / (rate * sub)
    plant = _Plant(robot, gait, opt, dt)
    mj, model, data = plant.mj, plant.model, plant.data
    wall0 = time.perf_counter()

    n_full = int(math.floor(t_end / dt + 1e-9))
    tail = t_end - n_full * dt
    n_steps = n_full + (1 if tail > 1e-12 * max(1.0, t_end) else 0)
    lay = _layout(robot, gait, opt)
    m_v = lay.m_lift + lay.m_wheel
    # a wheel is lowered early by its descent time from the clearance, so that it lands
    # at the scheduled touchdown
    t_fall = _descent_time(opt.clearance, m_v, max(lay.N_blade, 1e-3), opt.landing_speed)

    def commands(k0: int, k1: int):
        """Step times k0..k1 [s], the shape and its rate there (the servos aim at the
        shape at the end of each step: MuJoCo's semi-implicit step moves the joints with
        the velocity at the end of the step) and the wheels' vertical forces [N]; made a
        chunk at a time, so that a long run needs no memory per step."""
        tt = np.minimum(np.arange(k0, k1 + 1) * dt, t_end)
        sh = gait.shape(tt)
        down = _down(gait, tt) | _down(gait, tt + t_fall)
        return tt, sh.r, sh.rdot, np.where(down, -lay.preload,
                                           lay.preload + 2.0 * m_v * GRAVITY)

    t_c, r_c, rd_c, lf_c = commands(0, min(CHUNK, n_steps))
    sched0 = _down(gait, np.zeros(1))[0]

    # -- initial state: the shape at r(0), each wheel settled on the floor (or lifted) --
    r0 = r_c[0]
    q0 = np.array([0.0, 0.0, 0.0, *r0])
    data.qpos[plant.qi] = q0
    data.qpos[plant.lift_q] = np.where(sched0, 0.0, opt.clearance)
    data.ctrl[plant.pos_a] = r0
    data.ctrl[plant.vel_a] = 0.0
    data.ctrl[plant.lift_a] = lf_c[0]
    for _ in range(int(math.ceil(0.1 / dt))):  # settle the wheels' vertical slides
        mj.mj_step(model, data)
        data.qpos[plant.qi] = q0
        data.qvel[:] = np.where(np.isin(np.arange(model.nv), plant.lift_v), data.qvel, 0.0)
    data.time = 0.0
    if start == "model":
        qd0 = _start_velocity(robot, gait, initial_velocity)
    else:
        qd0 = np.concatenate([np.zeros(3), rd_c[0]])
    data.qvel[plant.vi] = qd0
    data.qvel[plant.lift_v] = 0.0
    mj.mj_forward(model, data)
    for i in (0, 1):  # wheels rolling with the blade: no slip along the rolling direction
        mj.mj_objectVelocity(model, data, mj.mjtObj.mjOBJ_BODY, int(plant.wheel_b[i]),
                             plant.v6, 0)
        axle = data.xmat[plant.wheel_b[i]].reshape(3, 3)[:, 1] * (1 if i == 0 else -1)
        roll = np.array([-axle[1], axle[0]])
        data.qvel[plant.spin_v[i]] = -float(plant.v6[3:5] @ roll) / opt.wheel_radius
    mj.mj_forward(model, data)

    # -- stepping ------------------------------------------------------------------------
    n_samples = n_steps // sub + (0 if n_steps % sub == 0 else 1) + 1
    ts = np.empty(n_samples)
    qs, qds = np.empty((n_samples, 7)), np.empty((n_samples, 7))
    contacts = np.empty((n_samples, 2), dtype=bool)
    fn, fl, slip = np.zeros((n_samples, 2)), np.zeros((n_samples, 2)), \
        np.zeros((n_samples, 2), dtype=bool)
    vlat, energy = np.zeros((n_samples, 2)), np.zeros(n_samples)
    mu = engine_mu(robot)
    log = EventLog()
    cycle_t: list[float] = []
    cycle_q: list[np.ndarray] = []
    cycle_gd: list[np.ndarray] = []

    def record(j: int, t: float) -> None:
        mj.mj_forward(model, data)  # contacts and forces at this state, not the step's start
        q, qd = plant.planar()
        ts[j], qs[j], qds[j] = t, q, qd
        touch = plant.touching()
        contacts[j] = touch
        nf, lf, tf = plant.forces()
        fn[j], fl[j] = nf, lf
        slip[j] = touch & (tf >= 0.99 * mu * np.maximum(nf, 0.0)) & (nf > 0.0)
        energy[j], vlat[j] = plant.energy_rows(q, qd)

    record(0, 0.0)
    q_start, qd_start = plant.planar()
    log.append(ContactChange(0.0, "start", None, _mode(contacts[0]), _mode(contacts[0]),
                             0.0, float(energy[0]), tuple([0.0] * 7), tuple(qd_start),
                             (), (), False))
    cycle_t.append(0.0)
    cycle_q.append(q_start[:3])
    cycle_gd.append(qd_start[:3])
    next_cycle = 1
    state = contacts[0].copy()  # the contact state the log has (debounced)
    raw = state.copy()  # what MuJoCo's contacts say now
    run = np.zeros(2)  # since when they say it
    episode: list[float | None] = [None, None]  # when they left ``state`` this time
    snap: list[Any] = [None, None]
    prev_q, prev_qd = q_start, qd_start
    j = 0
    bar = progress_bar(t_end, f"mujoco {gait.name}", "s", show=progress, seconds=True)
    try:
        for k in range(n_steps):
            c = k % CHUNK
            if c == 0 and k:
                t_c, r_c, rd_c, lf_c = commands(k, min(k + CHUNK, n_steps))
            step = t_c[c + 1] - t_c[c]
            if step != dt:  # the last, shorter step to the end time
                setattr(model.opt, "timestep", step)  # noqa: B010 (MuJoCo's struct)
            data.ctrl[plant.pos_a] = r_c[c + 1]
            data.ctrl[plant.vel_a] = rd_c[c + 1]
            data.ctrl[plant.lift_a] = lf_c[c]
            mj.mj_step(model, data)
            t = float(t_c[c + 1])
            now = plant.touching()
            due = []
            for i in (0, 1):
                # a change is logged once the new state has lasted DEBOUNCE, at the time
                # the contacts first left the old one (a sliding wheel chatters: neither
                # its chatter nor its delay becomes an event)
                if now[i] != raw[i]:
                    raw[i], run[i] = now[i], t
                    if raw[i] != state[i] and episode[i] is None:
                        episode[i] = t
                        q, qd = plant.planar()
                        snap[i] = (prev_qd, qd, plant.energy_rows(q, qd)[0])
                if t - run[i] >= DEBOUNCE - 1e-12:
                    if raw[i] == state[i]:
                        episode[i] = None
                    else:
                        due.append(i)
            for i in sorted(due, key=lambda b: episode[b]):
                after = state.copy()
                after[i] = raw[i]
                qd_b, qd_a, e = snap[i]
                log.append(ContactChange(float(episode[i]), "touchdown" if after[i] else
                                         "liftoff", int(i), _mode(state), _mode(after), e,
                                         e, tuple(qd_b), tuple(qd_a), (), (), False))
                state = after
                episode[i] = None
            boundary = next_cycle * T
            if t >= boundary - 1e-9 * T and boundary <= t_end + 1e-9 * T:
                q, qd = plant.planar()
                a = (boundary - float(t_c[c])) / step
                cycle_t.append(boundary)
                cycle_q.append((1 - a) * prev_q[:3] + a * q[:3])
                cycle_gd.append((1 - a) * prev_qd[:3] + a * qd[:3])
                next_cycle += 1
            if (k + 1) % sub == 0 or k == n_steps - 1:
                j += 1
                record(j, t)
                bar.update(float(ts[j] - ts[j - 1]))
            prev_q, prev_qd = plant.planar()
            if not np.all(np.isfinite(prev_q)):
                raise RollerbladerError(f"the MuJoCo run diverged at t = {t:.6g} s (try a "
                                        "smaller mujoco dt)")
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    log.trim()
    for e in log:  # each sample's contacts: the debounced state of the log
        if e.kind in ("touchdown", "liftoff"):
            contacts[ts >= e.t, e.blade] = e.kind == "touchdown"
    cq = np.array(cycle_q).reshape(-1, 3)
    residual = np.max(np.abs(vlat) * contacts, axis=1)
    err = qs[:, 3:] - gait.shape(ts).r
    sched = _down(gait, ts)
    unloaded = tuple(float(np.mean(fn[sched[:, i], i] <= 0.0)) if sched[:, i].any() else 0.0
                     for i in (0, 1))
    return MujocoResult(
        t=ts, q=qs, qdot=qds, momenta=np.full((n_samples, 3), np.nan), energy=energy,
        residual=residual, contacts=contacts, event_log=log, cycle_t=np.array(cycle_t),
        cycle_q=cq, cycle_xi=body_from_world(cq[:, 2], np.array(cycle_gd).reshape(-1, 3)),
        robot=replace(robot, mu=mu), gait=gait, formulation="mujoco", cycles=cycles,
        status=RunStatus.OK,
        message="ok", nfev=0, nsteps=n_steps, nrejected=0, sample_stride=1,
        n_samples=n_samples,
        extremes={"energy_min": float(energy.min()), "energy_max": float(energy.max()),
                  "residual_max": float(residual.max())},
        options={"dt": dt, "rate": rate, "start": start, "wall_time": wall,
                 "mujoco_version": mj.__version__},
        normal_force=fn, lateral_force=fl, lateral_velocity=vlat, slip=slip,
        shape_error=err, mu=mu, unloaded_fraction=unloaded, mujoco_options=opt)


def _mode(down) -> str:
    return ("none", "right", "left", "both")[2 * bool(down[0]) + bool(down[1])]


# --------------------------------------------------------------------------------------
# the comparison
# --------------------------------------------------------------------------------------
def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class EngineComparison:
    """Our slip plant and MuJoCo on the same robot, gait and start.

    Attributes
    ----------
    ours : SimResult
        Our slip plant's run (:func:`~rollerblader.simulation.simulate` with mu =
        :func:`engine_mu`).
    mujoco : MujocoResult
        MuJoCo's run.
    t : ndarray (n,)
        The sample times both runs share [s].
    position_gap : ndarray (n,)
        |O_mujoco - O_ours| at each sample [m].
    heading_gap : ndarray (n,)
        theta_mujoco - theta_ours, wrapped to (-pi, pi] [rad].
    mu : float
        The friction coefficient of both runs [-].
    """

    ours: SimResult
    mujoco: MujocoResult
    t: np.ndarray
    position_gap: np.ndarray
    heading_gap: np.ndarray
    mu: float

    def summary(self) -> dict[str, Any]:
        """The gap in numbers: ``rms_position_gap``, ``max_position_gap``,
        ``final_position_gap`` [m], the same for the heading [rad], ``displacement_per_cycle``
        of each engine (body frame at the cycle's start: ``x`` forward, ``y`` left [m],
        ``theta`` [rad]; one entry per whole cycle), ``mean_displacement_per_cycle`` and
        their relative difference, the shape ``tracking_error`` [rad, m] and the wall times
        [s]."""
        def per_cycle(res) -> list[dict[str, float]]:
            return [{"x": float(d[0]), "y": float(d[1]), "theta": float(d[2])}
                    for d in res.cycle_displacements()]

        def mean_step(res) -> dict[str, float] | None:
            d = res.cycle_displacements()
            if not len(d):
                return None
            m = d.mean(axis=0)
            return {"x": float(m[0]), "y": float(m[1]), "theta": float(m[2]),
                    "distance": float(math.hypot(m[0], m[1]))}

        a, b = mean_step(self.ours), mean_step(self.mujoco)
        rel = None
        if a is not None and b is not None and a["distance"] > 0:
            rel = (b["distance"] - a["distance"]) / a["distance"]
        pg, hg = self.position_gap, np.abs(self.heading_gap)
        return {
            "gait": self.ours.gait.name, "cycles": self.ours.cycles, "mu": self.mu,
            "rms_position_gap": float(np.sqrt(np.mean(pg**2))),
            "max_position_gap": float(pg.max()), "final_position_gap": float(pg[-1]),
            "rms_heading_gap": float(np.sqrt(np.mean(hg**2))),
            "max_heading_gap": float(hg.max()), "final_heading_gap": float(self.heading_gap[-1]),
            "displacement_per_cycle": {"rollerblader": per_cycle(self.ours),
                                       "mujoco": per_cycle(self.mujoco)},
            "mean_displacement_per_cycle": {"rollerblader": a, "mujoco": b},
            "relative_distance_difference": rel,
            "tracking_error": self.mujoco.tracking_error,
            "wall_time": {"rollerblader": float(self.ours.options.get("wall_time", 0.0)),
                          "mujoco": float(self.mujoco.options["wall_time"])},
            "mujoco_dt": float(self.mujoco.options["dt"]),
        }

    def report(self) -> str:
        """A table for the terminal: displacement per cycle of each engine, the heading
        and the gaps."""
        s = self.summary()
        lines = [f"engines compared: gait {s['gait']}, {s['cycles']:g} cycle(s), mu = "
                 f"{s['mu']:g} (rollerblader: our slip plant; mujoco: step "
                 f"{s['mujoco_dt']:.3g} s)",
                 f"{'cycle':>5}  {'dx ours':>10} {'dx mujoco':>10}  {'dy ours':>10} "
                 f"{'dy mujoco':>10}  {'dth ours':>10} {'dth mujoco':>10}   [m, m, rad]"]
        ours = s["displacement_per_cycle"]["rollerblader"]
        mj = s["displacement_per_cycle"]["mujoco"]
        for k, (a, b) in enumerate(zip(ours, mj, strict=False)):
            if k >= 10 and k < len(ours) - 2:
                if k == 10:
                    lines.append(f"{'...':>5}")
                continue
            lines.append(f"{k + 1:>5}  {a['x']:+10.5f} {b['x']:+10.5f}  {a['y']:+10.5f} "
                         f"{b['y']:+10.5f}  {a['theta']:+10.5f} {b['theta']:+10.5f}")
        rel = s["relative_distance_difference"]
        if rel is not None:
            lines.append(f"mean distance per cycle: mujoco {100 * rel:+.2f} % against ours")
        lines.append(f"position gap    RMS {s['rms_position_gap']:.4g} m, max "
                     f"{s['max_position_gap']:.4g} m, final {s['final_position_gap']:.4g} m")
        lines.append(f"heading gap     RMS {s['rms_heading_gap']:.4g} rad, max "
                     f"{s['max_heading_gap']:.4g} rad, final {s['final_heading_gap']:+.4g} rad")
        return "\n".join(lines)

    def plot(self, path: str | Path | None = None, *, dpi: float = 150):
        """Both paths side by side (robots drawn along each, the same axes), and the
        gaps over time; saved to ``path`` (PNG, SVG, PDF) when given. Returns the figure.

        Parameters
        ----------
        path : str or pathlib.Path, optional
            Where to save it (atomically); not saved when None.
        dpi : float
            Resolution of a saved PNG [dots per inch].
        """
        from ..analysis.plots import _figure_format, draw_robot, new_figure, save_figure

        if path is not None:
            _figure_format(path, "plot")
        fig = new_figure((13.0, 7.0))
        gs = fig.add_gridspec(2, 2, height_ratios=(1.6, 1.0))
        runs = (("rollerblader (slip plant)", self.ours, "#0072b2"),
                ("MuJoCo", self.mujoco, "#d55e00"))
        axes = [fig.add_subplot(gs[0, 0], label="path-rollerblader"),
                fig.add_subplot(gs[0, 1], label="path-mujoco")]
        lo = np.minimum(self.ours.q[:, :2].min(0), self.mujoco.q[:, :2].min(0))
        hi = np.maximum(self.ours.q[:, :2].max(0), self.mujoco.q[:, :2].max(0))
        pad = 0.6
        T = self.ours.gait.period
        for ax, (name, res, color) in zip(axes, runs, strict=True):
            for _, other, c2 in runs:
                if other is not res:
                    ax.plot(other.q[:, 0], other.q[:, 1], color=c2, linewidth=0.8,
                            alpha=0.35, linestyle="--")
            ax.plot(res.q[:, 0], res.q[:, 1], color=color, linewidth=1.6, label=name)
            for tk in np.arange(0.0, float(res.t[-1]) + 1e-9, 0.5 * T)[:12]:
                k = int(np.argmin(np.abs(res.t - tk)))
                draw_robot(ax, res.q[k], res.robot, res.contacts[k], alpha=0.5)
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
            ax.set_aspect("equal")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.set_title(name, loc="left", fontsize="medium")
            ax.grid(True, linewidth=0.4, alpha=0.5)
        ax_g = fig.add_subplot(gs[1, :], label="gap")
        ax_g.plot(self.t, self.position_gap, color="#332288", label="position gap [m]")
        ax_g.set_xlabel("t [s]")
        ax_g.set_ylabel("position gap [m]")
        ax_h = ax_g.twinx()
        ax_h.plot(self.t, self.heading_gap, color="#117733", label="heading gap [rad]")
        ax_h.set_ylabel("heading gap [rad]")
        ax_g.legend(handles=ax_g.get_lines() + ax_h.get_lines(), loc="upper left",
                    fontsize="small")
        ax_g.grid(True, linewidth=0.4, alpha=0.5)
        s = self.summary()
        fig.suptitle(f"{s['gait']}: our slip plant and MuJoCo, mu = {self.mu:g}, "
                     f"{s['cycles']:g} cycle(s); RMS gap {s['rms_position_gap']:.3g} m",
                     fontsize="large")
        if path is not None:
            save_figure(fig, path, dpi=dpi)
        return fig


def compare_engines(robot: Robot, gait: Gait, cycles: float = 3.0, *, rate: float = 100.0,
                    initial_velocity=None, options: MujocoOptions | None = None,
                    mujoco_result: MujocoResult | None = None,
                    progress: bool | None = False) -> EngineComparison:
    """Run our slip plant and MuJoCo on the same gait and measure the gap.

    Parameters
    ----------
    robot : Robot
        The robot; with ideal blades (mu = inf) both engines use mu =
        :data:`IDEAL_ROBOT_MU`, as :func:`engine_mu` says.
    gait : Gait
        The gait.
    cycles : float
        Duration in gait cycles, in (0, 1e5].
    rate : float
        Sampling rate of both runs [Hz].
    initial_velocity : sequence of 3 floats, optional
        Body velocity at t = 0 [m/s, m/s, rad/s] (default: from rest).
    options : MujocoOptions, optional
        MuJoCo's settings.
    mujoco_result : MujocoResult, optional
        A MuJoCo run of this robot, gait, duration and rate already made (it is then
        not run again).
    progress : bool or None
        Show progress bars on stderr (None: only on a terminal).

    Returns
    -------
    EngineComparison
    """
    from .simulate import simulate

    mu = engine_mu(robot)
    finite_robot = replace(robot, mu=mu)
    if mujoco_result is not None and (
            not isinstance(mujoco_result, MujocoResult) or mujoco_result.gait != gait
            or mujoco_result.robot != finite_robot or mujoco_result.cycles != cycles
            or mujoco_result.options.get("rate") != rate):
        raise ParameterError("mujoco_result", "a different run", "a MujocoResult of this "
                             "robot, gait, number of cycles and rate")
    if mujoco_result is None:
        mujoco_result = simulate_mujoco(finite_robot, gait, cycles=cycles, rate=rate,
                                        initial_velocity=initial_velocity, options=options,
                                        progress=progress)
    ours = simulate(finite_robot, gait, cycles=cycles, rate=rate,
                    initial_velocity=initial_velocity, progress=progress)
    n = min(len(ours.t), len(mujoco_result.t))
    if n < 2 or not np.allclose(ours.t[:n], mujoco_result.t[:n], atol=1e-9):
        raise RollerbladerError("compare_engines: the two runs were not sampled at the "
                                "same times (give the MuJoCo run the same cycles and rate)")
    a, b = ours.q[:n], mujoco_result.q[:n]
    gap = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    return EngineComparison(ours, mujoco_result, ours.t[:n].copy(), gap,
                            _wrap(b[:, 2] - a[:, 2]), mu)
