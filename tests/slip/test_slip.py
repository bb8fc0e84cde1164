"""The slip plant (docs/slip.md): blades that stick and slip under Coulomb friction,
rolling and caster losses, and the energy balance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import Robot, get_gait
from rollerblader._validation import ParameterError
from rollerblader.gaits.gait import Gait
from rollerblader.gaits.sinusoidal import Sinusoid, SinusoidalLeg
from rollerblader.model.kernels import blade_points, fibre_both, world_bias, world_mass
from rollerblader.simulation import simulate
from rollerblader.simulation.result import ContactChange, EventLog
from rollerblader.simulation.slipping import SlipResult


def _gap(a, b) -> float:
    assert np.array_equal(a.t, b.t)
    return float(np.max(np.abs(a.q - b.q)))


# -- mu -> inf is the exact model -------------------------------------------------------------
def test_large_mu_reproduces_the_exact_trajectory():
    g = get_gait("gait2")  # starts with its shape at rest: no impulse at the start
    exact = simulate(Robot(), g, cycles=2, formulation="full")
    slip = simulate(Robot(mu=1e6), g, cycles=2)
    assert isinstance(slip, SlipResult)
    assert _gap(exact, slip) <= 1e-8


def test_large_mu_with_a_singular_start_converges_as_one_over_root_mu():
    # symmetric starts from rest at a singular shape: the exact model's impulsive start
    # needs an unbounded force, so with finite friction the blades slide at first; the gap
    # to the exact run falls by sqrt(10) per decade of mu
    g = get_gait("symmetric")
    exact = simulate(Robot(), g, cycles=2, formulation="full")
    gaps = [_gap(exact, simulate(Robot(mu=mu), g, cycles=2)) for mu in (1e6, 1e7, 1e8)]
    assert gaps[2] <= 1e-4
    for a, b in zip(gaps, gaps[1:], strict=False):
        assert 2.5 < a / b < 4.0


def test_large_mu_with_a_finite_time_touchdown_converges_as_one_over_mu():
    # skate-and-stride's touchdown at t = 1 s lands sliding; the slide lasts ~ 1/mu, so
    # the gap to the exact impulsive touchdown falls tenfold per decade of mu
    g = get_gait("skate-and-stride")
    exact = simulate(Robot(), g, cycles=2, formulation="full")
    gaps = [_gap(exact, simulate(Robot(mu=mu), g, cycles=2)) for mu in (1e5, 1e6, 1e7)]
    assert gaps[2] <= 1e-8
    assert 5.0 < gaps[0] / gaps[1] < 20.0 and 5.0 < gaps[1] / gaps[2] < 20.0


def test_ideal_robot_runs_the_exact_simulator():
    res = simulate(Robot(blade_load=0.1), get_gait("gait2"), cycles=1)
    assert not isinstance(res, SlipResult)


# -- mu = 0: nothing pushes the robot ---------------------------------------------------------
def _centre_of_mass(res) -> np.ndarray:
    P = res.robot.params
    B = np.empty((2, 2))
    out = []
    for q in res.q:
        blade_points(np.ascontiguousarray(q), P, B)
        out.append((P[0] * q[:2] + P[3] * (B[0] + B[1])) / (P[0] + 2 * P[3]))
    return np.array(out)


@pytest.mark.parametrize("name", ["symmetric", "asymmetric", "gait2"])
def test_frictionless_floor_cannot_propel_the_robot(name):
    # no horizontal external force: the total linear momentum (zero from rest) is
    # conserved, so the centre of mass of platform and blades stays where it started
    res = simulate(Robot(mu=0.0), get_gait(name), cycles=2)
    com = _centre_of_mass(res)
    assert np.max(np.abs(com - com[0])) <= 1e-9
    assert res.energy_balance["slip_loss"] == 0.0
    exact = simulate(Robot(), get_gait(name), cycles=2)
    assert np.max(np.abs(_centre_of_mass(exact) - com[0])) > 1e-2  # with grip it moves


# -- coasting with friction only loses energy -------------------------------------------------
def _coast_gait() -> Gait:
    return Gait("coast", SinusoidalLeg(Sinusoid(0.4), Sinusoid(0.35)),
                SinusoidalLeg(Sinusoid(-0.4), Sinusoid(0.35)), 1.0)


def test_coasting_with_friction_loses_energy_monotonically():
    g = _coast_gait()
    r = g.shape(0.0).r
    Z, dZ = np.empty(3), np.empty((3, 4))
    robot = Robot(mu=0.1, rolling=0.02, caster_viscous=0.3, caster_coulomb=0.02)
    fibre_both(r, robot.params, Z, dZ)
    xi0 = 4.0 * Z / abs(Z[2])  # the rolling twist of the fixed shape, 4 rad/s
    res = simulate(robot, g, cycles=2, rate=200, initial_velocity=xi0)
    eb = res.energy_balance
    assert res.event_log.count("slip") >= 1  # fast enough to skid
    assert abs(eb["actuator_work"]) <= 1e-12 * eb["scale"]  # the shape is held still
    assert np.all(np.diff(res.energy) < 0.0)
    assert eb["slip_loss"] > 0 and eb["rolling_loss"] > 0 and eb["caster_loss"] > 0
    assert abs(eb["residual"]) <= 1e-8 * eb["scale"]


# -- events where the multiplier reaches mu N -------------------------------------------------
def _multipliers(robot: Robot, q, qd, rdd, sticking) -> np.ndarray:
    """The lateral forces of the sticking blades from the KKT system of the full
    Lagrange-d'Alembert equations, solved densely (independent of the plant's code)."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    M, Om = np.empty((7, 7)), np.empty((2, 7))
    h, Omd = np.empty(7), np.empty(2)
    world_mass(q, robot.params, M, Om)
    world_bias(q, qd, robot.params, h, Omd)
    A = Om[sticking]
    k = len(sticking)
    K = np.zeros((3 + k, 3 + k))
    K[:3, :3] = M[:3, :3]
    K[:3, 3:] = -A[:, :3].T
    K[3:, :3] = A[:, :3]
    rhs = np.concatenate([-h[:3] - M[:3, 3:] @ rdd, -Omd[sticking] - A[:, 3:] @ rdd])
    out = np.zeros(2)
    out[sticking] = np.linalg.solve(K, rhs)[3:]
    return out


def test_slip_and_stick_events_are_where_the_force_reaches_its_limit():
    robot = Robot(mu=0.5)
    g = get_gait("gait2")
    res = simulate(robot, g, cycles=2)
    limit = robot.mu * robot.blade_load * robot.weight
    slips = [e for e in res.events if e.kind == "slip"]
    sticks = [e for e in res.events if e.kind == "stick"]
    assert len(slips) >= 2 and len(sticks) >= 2
    checked = 0
    for e in slips:
        if any(o.t == e.t and o.kind == "touchdown" for o in res.events):
            continue  # a landing blade slides from the start (its lateral velocity)
        pose = np.zeros(3) if e.t == 0.0 else _pose_at(res, e)
        q = np.concatenate([pose, g.shape(e.t).r])
        down = [i for i in (0, 1) if res.contacts[np.searchsorted(res.t, e.t), i]]
        lam = _multipliers(robot, q, e.qdot_before, g.shape(e.t).rddot, down)
        if e.t == 0.0:  # at the start the force needed is beyond the limit at once
            assert abs(lam[e.blade]) > limit
            continue
        assert abs(abs(lam[e.blade]) - limit) <= 1e-6 * limit
        checked += 1
    for e in sticks:  # the blade's lateral velocity has returned to zero
        q = np.concatenate([_pose_at(res, e), g.shape(e.t).r])
        assert e.t > 0.0
        M, Om = np.empty((7, 7)), np.empty((2, 7))
        world_mass(q, robot.params, M, Om)
        assert abs(Om[e.blade] @ np.array(e.qdot_before)) <= 1e-8
    assert checked >= 1


def _pose_at(res, e: ContactChange) -> np.ndarray:
    """The pose at an event: the final pose of the same run stopped at the event's time
    (the pose is continuous; the event log keeps velocities only)."""
    part = simulate(res.robot, res.gait, cycles=e.t / res.gait.period, rate=10)
    return part.q[-1, :3]


def test_mirrored_gait_gives_the_mirror_slip_run():
    robot = Robot(mu=0.4)
    g = get_gait("asymmetric")
    a = simulate(robot, g, cycles=1.5)
    b = simulate(robot, g.mirrored(), cycles=1.5)
    assert np.max(np.abs(a.q[:, 0] - b.q[:, 0])) <= 1e-8
    assert np.max(np.abs(a.q[:, 1] + b.q[:, 1])) <= 1e-8
    assert np.max(np.abs(a.q[:, 2] + b.q[:, 2])) <= 1e-8
    ea = [(round(e.t, 9), e.kind, e.blade) for e in a.events if e.kind in ("slip", "stick")]
    eb = [(round(e.t, 9), e.kind, 1 - e.blade) for e in b.events
          if e.kind in ("slip", "stick")]
    assert ea and sorted(ea) == sorted(eb)
    assert np.array_equal(a.slip, b.slip[:, ::-1])


# -- the energy balance closes ----------------------------------------------------------------
@pytest.mark.parametrize("robot", [
    Robot(mu=0.3),
    Robot(mu=0.4, rolling=0.02, caster_viscous=0.3, caster_coulomb=0.05),
    Robot(mu=0.5, viscous_lateral=40.0),
    Robot(rolling=0.03),
], ids=["coulomb", "all-losses", "smooth", "ideal-blades-rolling"])
@pytest.mark.parametrize("name", ["asymmetric", "gait2"])
def test_energy_balance_closes(robot, name):
    res = simulate(robot, get_gait(name), cycles=2)
    eb = res.energy_balance
    assert abs(eb["residual"]) <= 1e-8 * eb["scale"]
    assert min(eb["slip_loss"], eb["rolling_loss"], eb["caster_loss"]) >= 0.0
    assert res.summary()["energy_balance"] == eb
    if math.isinf(robot.mu):
        assert eb["touchdown_loss"] >= 0.0 if name == "gait2" else True


def test_slip_loss_is_the_integral_of_friction_power():
    # independent of the plant's quadrature: mu N |v_lat| over the samples
    robot = Robot(mu=0.3)
    res = simulate(robot, get_gait("asymmetric"), cycles=1, rate=4000)
    limit = robot.mu * robot.blade_load * robot.weight
    power = (limit * np.abs(res.lateral_velocity) * res.slip).sum(axis=1)
    assert np.trapezoid(power, res.t) == pytest.approx(res.energy_balance["slip_loss"],
                                                      rel=2e-3)


# -- the robot's parameters -------------------------------------------------------------------
def test_robot_friction_parameters_round_trip_through_toml(tmp_path):
    from rollerblader._io import dumps_toml

    assert Robot().to_dict() == {"M": 3.0, "Ic": 0.04, "Ip": 0.005, "m": 0.35, "b": 0.12}
    r = Robot(mu=0.3, rolling=0.01, caster_viscous=0.2, blade_load=0.3)
    path = tmp_path / "r.toml"
    path.write_text(dumps_toml({"robot": r.to_dict()}))
    assert Robot.from_toml(path) == r
    path.write_text("[robot]\nmu = inf\nrolling = 0.01\n")
    back = Robot.from_toml(path)
    assert math.isinf(back.mu) and back.rolling == 0.01
    path.write_text("M = 3.0\nb = 0.12\n")  # a file of an older version
    assert Robot.from_toml(path) == Robot()


@pytest.mark.parametrize("field, value, words", [
    ("mu", -0.1, "robot.mu"), ("mu", float("nan"), "robot.mu"),
    ("blade_load", 0.6, "robot.blade_load"), ("rolling", -1.0, "robot.rolling")])
def test_bad_friction_parameters_are_refused(field, value, words):
    with pytest.raises(ParameterError, match=words):
        Robot(**{field: value})


def test_event_log_keeps_slip_and_stick_events():
    log = EventLog()
    qd = tuple(float(i) for i in range(7))
    for kind in ("start", "slip", "stick", "touchdown"):
        log.append(ContactChange(0.5, kind, None if kind == "start" else 1, "both", "both",
                                 1.0, 1.0, qd, qd, (0.1,), (0.1,)))
    assert [e.kind for e in log] == ["start", "slip", "stick", "touchdown"]
    assert log.count("slip") == 1 and log.count("stick") == 1 and log[1].blade == 1


def test_rolling_rows_are_current_and_match_the_blade_velocity():
    from rollerblader.dynamics.slip import rolling_rows
    from rollerblader.model import slip_codegen

    assert slip_codegen.TARGET.read_text() == slip_codegen.generate()
    rng = np.random.default_rng(1)
    P = Robot().params
    for _ in range(5):
        q, qd = rng.normal(size=7), rng.normal(size=7)
        q[4] = q[6] = 0.35
        R = np.empty((2, 7))
        rolling_rows(q, P, R)
        eps = 1e-6
        Bp, Bm = np.empty((2, 2)), np.empty((2, 2))
        blade_points(q + eps * qd, P, Bp)
        blade_points(q - eps * qd, P, Bm)
        v = (Bp - Bm) / (2 * eps)  # blade velocities by central differences
        for i, sign in ((0, 1.0), (1, -1.0)):
            phi = q[2] + q[3 + 2 * i]
            w = sign * np.array([-math.sin(phi), math.cos(phi)])
            roll = np.array([-w[1], w[0]])  # J w
            assert R[i] @ qd == pytest.approx(v[i] @ roll, abs=1e-8)


def test_symmetric_gait_with_slip_stays_on_its_axis():
    # mirror symmetry survives Coulomb friction: both blades slip and stick together
    res = simulate(Robot(mu=0.5), get_gait("symmetric"), cycles=2)
    assert res.event_log.count("slip") >= 2
    assert np.max(np.abs(res.q[:, 1:3])) <= 1e-9
    times = [e.t for e in res.events if e.kind == "slip"]
    assert times[0::2] == times[1::2]  # in pairs, one per blade, at the same instant
