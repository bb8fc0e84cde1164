"""The MuJoCo engine (docs/mujoco.md): the model built from the robot, the prescribed
shape, symmetry, agreement with the exact model at high mu and with our slip plant, and
the paper's effect of a lower mu."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from rollerblader import Robot, get_gait  # noqa: E402
from rollerblader._validation import ParameterError, RollerbladerError  # noqa: E402
from rollerblader.gaits.gait import Gait  # noqa: E402
from rollerblader.gaits.sinusoidal import Sinusoid, SinusoidalLeg  # noqa: E402
from rollerblader.model.kernels import world_mass  # noqa: E402
from rollerblader.model.robot import GRAVITY  # noqa: E402
from rollerblader.simulation import simulate  # noqa: E402
from rollerblader.simulation.mujoco_engine import (  # noqa: E402
    IDEAL_ROBOT_MU,
    MujocoOptions,
    MujocoResult,
    compare_engines,
    engine_mu,
    mujoco_model,
    simulate_mujoco,
)
from rollerblader.trajectory import Trajectory  # noqa: E402

# A coarser step than the default keeps the folder fast where the claim does not need the
# default's accuracy (the contact time constant follows: four steps).
FAST = MujocoOptions(dt=2.5e-4)
PLANAR = ("x", "y", "theta", "gamma1", "d1", "gamma2", "d2")


def _held(gamma1: float, gamma2: float, d: float = 0.35) -> Gait:
    """Both blades down, the shape held fixed."""
    leg = lambda g: SinusoidalLeg(Sinusoid(g), Sinusoid(d))  # noqa: E731
    return Gait("held", leg(gamma1), leg(gamma2), period=1.0)


# -- the model built from the robot file ------------------------------------------------------
def test_mjcf_mass_matrix_is_the_robots():
    # a robot unlike the default; MuJoCo's joint-space inertia (from its bodies) against
    # ours (derived symbolically from the Lagrangian), on the seven planar joints
    robot = Robot(M=2.4, Ic=0.031, Ip=0.0043, m=0.41, b=0.137, mu=0.7)
    model = mujoco.MjModel.from_xml_string(mujoco_model(robot))
    data = mujoco.MjData(model)
    assert math.isclose(float(model.body_mass.sum()), robot.M + 2 * robot.m, rel_tol=1e-12)
    dofs = [int(model.joint(n).dofadr[0]) for n in PLANAR]
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = np.concatenate([rng.uniform(-1, 1, 3), [rng.uniform(-1, 1),
                            rng.uniform(0.2, 0.45), rng.uniform(-1, 1), rng.uniform(0.2, 0.45)]])
        for name, v in zip(PLANAR, q, strict=True):
            data.qpos[model.joint(name).qposadr[0]] = v
        mujoco.mj_forward(model, data)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        ours, rows = np.zeros((7, 7)), np.zeros((2, 7))
        world_mass(q, robot.params, ours, rows)
        assert np.max(np.abs(full[np.ix_(dofs, dofs)] - ours)) <= 1e-12


def test_the_blades_own_inertia_turns_with_the_leg():
    # with its axle fixed along the leg (delta = 0), a blade's inertia Ib about the
    # vertical turns at theta' + gamma_i' exactly as the leg's Ip does
    robot = Robot(Ip=0.004, Ib=0.0015, mu=0.5)
    model = mujoco.MjModel.from_xml_string(mujoco_model(robot))
    data = mujoco.MjData(model)
    q = np.array([0.1, -0.2, 0.7, 0.3, 0.31, -0.45, 0.38])
    for name, v in zip(PLANAR, q, strict=True):
        data.qpos[model.joint(name).qposadr[0]] = v
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dofs = [int(model.joint(n).dofadr[0]) for n in PLANAR]
    ours, rows = np.zeros((7, 7)), np.zeros((2, 7))
    world_mass(q, Robot(Ip=0.0055).params, ours, rows)
    assert np.max(np.abs(full[np.ix_(dofs, dofs)] - ours)) <= 1e-12


def test_mjcf_takes_friction_and_load_from_the_robot():
    robot = Robot(mu=0.37, blade_load=0.2, caster_viscous=0.8, rolling=0.02)
    model = mujoco.MjModel.from_xml_string(mujoco_model(robot))
    for n in ("1", "2"):
        assert model.geom_friction[model.geom("wheel" + n).id][0] == 0.37
        assert model.dof_frictionloss[model.joint("spin" + n).dofadr[0]] == pytest.approx(
            0.02 * 0.2 * robot.weight * MujocoOptions().wheel_radius, rel=1e-12)
    assert model.geom_friction[model.geom("floor").id][0] == 0.0
    for n in ("x", "y"):
        assert model.dof_damping[model.joint(n).dofadr[0]] == 0.8
    assert model.dof_damping[model.joint("theta").dofadr[0]] == 0.0
    assert math.isclose(model.opt.gravity[2], -GRAVITY)


def test_ideal_blades_get_the_stated_finite_mu():
    assert engine_mu(Robot()) == IDEAL_ROBOT_MU == 1.0
    assert engine_mu(Robot(mu=0.3)) == 0.3
    model = mujoco.MjModel.from_xml_string(mujoco_model(Robot()))
    assert model.geom_friction[model.geom("wheel1").id][0] == 1.0


def test_what_the_engine_does_not_model_is_refused():
    with pytest.raises(ParameterError, match=r"^robot.viscous_lateral: got 0.5"):
        mujoco_model(Robot(viscous_lateral=0.5))
    with pytest.raises(ParameterError, match=r"^robot.caster_coulomb"):
        simulate_mujoco(Robot(caster_coulomb=0.1), get_gait("symmetric"))
    with pytest.raises(ParameterError, match=r"^mujoco.dt: got 0.0, expected"):
        MujocoOptions(dt=0.0)
    with pytest.raises(ParameterError, match=r"^mujoco.contact_timeconst"):
        MujocoOptions(dt=1e-3, contact_timeconst=1e-3)
    with pytest.raises(ParameterError, match=r"^cycles: got -1"):
        simulate_mujoco(Robot(), get_gait("symmetric"), cycles=-1)
    with pytest.raises(ParameterError, match=r"^gait.steering: .* axles are fixed"):
        simulate_mujoco(Robot(), get_gait("steer-sideways"))
    with pytest.raises(ParameterError, match=r"^start: got 'moving'"):
        simulate_mujoco(Robot(), get_gait("symmetric"), start="moving")


# -- rest, loads, the prescribed shape ---------------------------------------------------------
def test_at_rest_with_the_shape_held_it_stays_at_rest_on_the_blades_share_of_the_weight():
    robot = Robot(mu=0.8, blade_load=0.3)
    res = simulate_mujoco(robot, _held(0.3, -0.2), cycles=1.0, start="rest", options=FAST)
    assert np.max(np.abs(res.q[:, :3])) <= 1e-12
    assert np.max(np.abs(res.qdot[:, :3])) <= 1e-12
    assert res.contacts.all()
    # the floor carries each wheel's share blade_load (M + 2 m) g, the casters the rest
    assert np.allclose(res.normal_force, 0.3 * (robot.M + 2 * robot.m) * GRAVITY,
                       rtol=1e-6)
    assert np.max(np.abs(res.shape_error)) <= 1e-12


def test_a_rolling_wheel_carries_the_blades_share_of_the_weight():
    # moving, with friction to spare (no slip): the floor's load on each wheel stays
    # blade_load (M + 2 m) g, however the legs swing
    robot = Robot(mu=100.0)
    res = simulate_mujoco(robot, get_gait("symmetric"), cycles=1.0, options=FAST)
    assert not res.slip.any()
    assert np.allclose(res.normal_force, robot.blade_load * robot.weight, rtol=1e-3)
    assert res.unloaded_fraction == (0.0, 0.0)


@pytest.mark.parametrize("name,tol_gamma,tol_d", [("symmetric", 4e-4, 2e-4),
                                                  ("gait2", 1e-4, 2e-4)])
def test_the_shape_follows_the_gait(name, tol_gamma, tol_d):
    res = simulate_mujoco(Robot(mu=1.0), get_gait(name), cycles=1.0)
    err = res.tracking_error
    print(name, err)
    assert max(err["gamma1"], err["gamma2"]) <= tol_gamma
    assert max(err["d1"], err["d2"]) <= tol_d


def test_the_mirrored_gait_gives_the_mirrored_path():
    g = get_gait("asymmetric")
    a = simulate_mujoco(Robot(mu=0.6), g, cycles=1.0, options=FAST)
    b = simulate_mujoco(Robot(mu=0.6), g.mirrored(), cycles=1.0, options=FAST)
    assert np.max(np.abs(a.q[:, 2])) > 0.1  # it does turn
    gap = max(np.max(np.abs(a.q[:, 0] - b.q[:, 0])), np.max(np.abs(a.q[:, 1] + b.q[:, 1])),
              np.max(np.abs(a.q[:, 2] + b.q[:, 2])))
    print("mirror gap", gap)
    assert gap <= 1e-9


# -- against the exact model and our slip plant ------------------------------------------------
@pytest.mark.parametrize("name", ["symmetric", "gait2"])
def test_with_high_mu_the_displacement_per_cycle_is_the_exact_models(name):
    g = get_gait(name)
    exact = simulate(Robot(), g, cycles=2).cycle_displacements()[-1]
    res = simulate_mujoco(Robot(mu=100.0), g, cycles=2)
    got = res.cycle_displacements()[-1]
    # measured (docs/mujoco.md): 1e-4 of the distance on symmetric, 3.2e-3 of the turn on
    # gait2; the next test shows the gap is MuJoCo's O(dt) stepping
    scale = math.hypot(exact[0], exact[1])
    print(name, exact, got)
    assert np.all(np.abs(got[:2] - exact[:2]) <= 5e-3 * scale)
    assert abs(got[2] - exact[2]) <= 5e-3 * max(abs(exact[2]), 0.05)


def test_the_gap_to_the_exact_model_shrinks_with_the_step():
    # MuJoCo's first-order step imposes each contact with the Jacobian of the step's
    # start: the gap is O(dt), so it falls as the step falls
    g = get_gait("gait2")
    exact = simulate(Robot(), g, cycles=1)
    gaps = []
    for dt in (4e-4, 1e-4):
        opt = MujocoOptions(dt=dt)
        res = simulate_mujoco(Robot(mu=100.0), g, cycles=1, options=opt)
        gaps.append(float(np.max(np.hypot(*(res.q[:, :2] - exact.q[:, :2]).T))))
    print("gaps", gaps)
    assert gaps[1] < 0.5 * gaps[0]


def test_a_lower_mu_moves_less_in_both_engines():
    # the paper's effect: with caster friction resisting the motion, slipping blades
    # push less (docs/slip.md); MuJoCo agrees with our slip plant on how much less
    g = get_gait("symmetric")
    dx = {}
    for mu in (1.0, 0.1):
        c = compare_engines(Robot(mu=mu, caster_viscous=1.0), g, 4, options=FAST)
        dx[mu] = (c.ours.cycle_displacements()[-1][0], c.mujoco.cycle_displacements()[-1][0])
        print(mu, dx[mu])
        assert abs(dx[mu][1] - dx[mu][0]) <= 0.02 * dx[mu][0]
    assert dx[0.1][0] < 0.6 * dx[1.0][0]
    assert dx[0.1][1] < 0.6 * dx[1.0][1]


def test_a_mujoco_run_of_something_else_is_not_compared():
    g = get_gait("gait2")
    res = simulate_mujoco(Robot(mu=0.5), g, cycles=0.2, options=FAST)
    with pytest.raises(ParameterError, match=r"^mujoco_result: .* of this robot, gait"):
        compare_engines(Robot(mu=0.5), g, 0.3, mujoco_result=res)
    with pytest.raises(ParameterError, match=r"^mujoco_result"):
        compare_engines(Robot(mu=0.6), g, 0.2, mujoco_result=res)
    c = compare_engines(Robot(mu=0.5), g, 0.2, mujoco_result=res)
    assert c.mujoco is res and len(c.t) == 21


def test_caster_friction_and_rolling_resistance_decelerate_as_the_laws_say():
    # legs parallel (gamma1 = gamma2): the robot can only translate along the blades'
    # rolling direction, with all its mass M + 2 m. Casters: v = v0 exp(-c t / M_tot);
    # rolling resistance: v = v0 - 2 c_r N t / M_tot (until it stops)
    g = _held(0.3, 0.3)
    v0 = 0.5
    xi0 = (v0 * math.cos(0.3), v0 * math.sin(0.3), 0.0)
    base = Robot(mu=1.0)
    M_tot = base.M + 2 * base.m
    res = simulate_mujoco(Robot(mu=1.0, caster_viscous=0.9), g, cycles=1.0,
                          initial_velocity=xi0, options=FAST)
    speed = np.hypot(res.qdot[:, 0], res.qdot[:, 1])
    assert np.allclose(speed, v0 * np.exp(-0.9 * res.t / M_tot), rtol=5e-3)
    res = simulate_mujoco(Robot(mu=1.0, rolling=0.01), g, cycles=1.0, initial_velocity=xi0,
                          options=FAST)
    speed = np.hypot(res.qdot[:, 0], res.qdot[:, 1])
    N = base.blade_load * base.weight
    expected = np.maximum(v0 - 2 * 0.01 * N * res.t / M_tot, 0.0)
    assert np.allclose(speed, expected, rtol=5e-3, atol=1e-3)


# -- what the result offers --------------------------------------------------------------------
def test_the_result_is_read_by_plots_and_trajectory_files(tmp_path):
    res = simulate_mujoco(Robot(mu=0.5), get_gait("gait2"), cycles=1.0, options=FAST)
    assert isinstance(res, MujocoResult)
    # the gait's touchdown at t = 0.5 s, counted once (the contact chatter is debounced)
    td = [e for e in res.events if e.kind == "touchdown"]
    assert len(td) == 1 and td[0].blade == 1 and abs(td[0].t - 0.5) <= 2e-3
    assert res.summary()["plant"] == "mujoco"
    res.to_csv(tmp_path / "m.csv")
    back = Trajectory.from_csv(tmp_path / "m.csv")
    assert np.allclose(back.q, res.q, atol=1e-9)
    assert np.array_equal(back.contacts, res.contacts)
    assert "lateral1" in back.extra
    res.plot(tmp_path / "m.png")
    assert (tmp_path / "m.png").stat().st_size > 10_000


def test_missing_mujoco_is_one_line_naming_the_extra():
    import subprocess
    import sys

    code = ("import sys; sys.modules['mujoco'] = None\n"
            "from rollerblader import Robot, get_gait\n"
            "from rollerblader.simulation.mujoco_engine import simulate_mujoco\n"
            "try:\n    simulate_mujoco(Robot(), get_gait('symmetric'))\n"
            "except Exception as e:\n    print(type(e).__name__, e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120).stdout.strip()
    assert out == ('RollerbladerError the MuJoCo engine needs the mujoco package: '
                   'pip install "rollerblader[mujoco]"')
    assert isinstance(RollerbladerError("x"), ValueError)
