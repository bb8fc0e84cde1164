"""Gait synthesis: synthesised gaits do what they claim when simulated independently."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rollerblader.cli.main import main
from rollerblader.gaits import FourierLeg, FourierSeries, Gait, get_gait, load_gait, save_gait
from rollerblader.hardware.playback import Rig, check_gait
from rollerblader.model.robot import Robot
from rollerblader.simulation import simulate
from rollerblader.synthesis import Target, family, synthesize
from rollerblader.synthesis.gait_family import GaitFamily, parse_grid, synthesize_family
from rollerblader.synthesis.target import compose, power

ROBOT = Robot()


@pytest.fixture(scope="module")
def curved():
    """A curved periodic Type II target, reached without the cost stage (quick)."""
    return synthesize(Target(0.25, 0.0, 0.2), "type2", choose=False)


def _mirror(g):
    return np.array([g[0], -g[1], -g[2]])


def test_a_synthesised_gait_read_from_its_file_reaches_the_target(curved, tmp_path):
    # independent of the synthesis: the gait file through the real reader, the simulator
    # at its default tolerance (not the search's), the summary's own periodicity test
    path = tmp_path / "g.toml"
    save_gait(curved.gait, path)
    gait = load_gait(path)
    run = simulate(ROBOT, gait, cycles=6)
    per = run.periodicity()
    assert per["settled"] and per["after_cycles"] == 0
    got = np.array([per["displacement_per_cycle"][k] for k in ("x", "y", "theta")])
    assert np.abs(got - [0.25, 0.0, 0.2]).max() <= max(1e-6, np.abs(curved.error).max())
    # and the world-frame poses at the cycle boundaries are the target repeated
    for k, q in enumerate(run.cycle_q):
        assert np.allclose(q, power(curved.target.vector, k), atol=1e-6)


def test_the_mirrored_gait_makes_the_mirrored_motion(curved):
    run = simulate(ROBOT, curved.gait.mirrored(), cycles=3)
    for d in run.cycle_displacements():
        assert np.allclose(d, _mirror(curved.achieved), atol=1e-7)


def test_a_mirrored_target_is_reached_too(curved):
    res = synthesize(curved.target.mirrored(), "type2", choose=False)
    assert np.allclose(res.achieved, _mirror(curved.achieved), atol=1e-6)


def test_synthesised_gaits_pass_the_hardware_checks(curved):
    from_rest = synthesize(Target(0.1, 0.0, 0.0, from_rest=3), "type1", choose=False,
                           cost="path-length")
    rig = Rig()
    for res in (curved, from_rest):
        check = check_gait(res.gait, rig)  # raises on reach or count limits
        assert check.speeds.ok, check.speeds.refusal()
        assert res.peak_servo_speed <= 1.0


def test_from_rest_target_is_the_pose_after_n_cycles():
    res = synthesize(Target(0.1, 0.0, 0.0, from_rest=3), "type1", choose=False,
                     cost="path-length")
    run = simulate(ROBOT, res.gait, cycles=3)
    assert np.allclose(run.cycle_q[-1], [0.3, 0.0, 0.0], atol=1e-6)


def test_an_orbit_of_a_lifting_family_repeats_from_its_start_velocity():
    res = synthesize(Target(0.2, 0.05, 0.3), "mixed", choose=False)
    assert res.initial_velocity is not None and res.orbit_multiplier is not None
    run = simulate(ROBOT, res.gait, cycles=3, initial_velocity=res.initial_velocity)
    for d in run.cycle_displacements():
        assert np.allclose(d, [0.2, 0.05, 0.3], atol=1e-6)
    assert np.allclose(run.cycle_xi, res.initial_velocity, atol=1e-6)


def test_an_impossible_target_is_reported_with_the_closest_motion(tmp_path, capsys):
    # 2 m sideways in one cycle from rest: the blades roll forwards and back, and pushing
    # sideways against them reaches about 0.4 m
    out = tmp_path / "g.toml"
    rc = main(["synthesize", "--target", "0,2,0", "--from-rest", "1", "--family", "type1",
               "--out", str(out)])
    assert rc == 1 and not out.exists()
    err = capsys.readouterr().err
    assert "cannot reach" in err and "closest it came is" in err
    closest = [float(v.split()[0]) for v in err.split("closest it came is ")[1].split(", ")
               [:2] for v in [v.split(" ", 1)[1]]]
    assert 0.0 < closest[1] < 2.0  # dy: some way towards the target, short of it


def test_the_cost_stage_only_lowers_the_cost():
    t = Target(0.15, 0.0, 0.0)
    a = synthesize(t, "type2", cost="path-length", choose=False)
    b = synthesize(t, "type2", cost="path-length")
    assert b.cost <= a.cost + 1e-12
    assert b.relative_error <= 1e-3 and b.periodic


@pytest.mark.parametrize("argv, flag", [
    (["--target", "1,2"], "--target"),
    (["--target", "0.1,0,0", "--order", "0"], "--order"),
    (["--target", "0.1,0,0", "--family", "type1", "--order", "2"], "--order"),
    (["--target", "0.1,0,0", "--from-rest", "0"], "--from-rest"),
    (["--target", "0.1,0,0", "--period", "-1"], "--period"),
    (["--target", "0,0,0"], "--target"),
    (["--target", "0.1,0,0", "--voltage", "9"], "--voltage"),
    (["--target", "0.1,0,0", "--out", "g.txt"], "--out"),
])
def test_bad_flags_name_themselves(argv, flag, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["synthesize", *argv]) == 2
    err = capsys.readouterr().err
    assert flag in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_cli_writes_a_gait_that_simulate_reads(tmp_path, capsys):
    out, rep = tmp_path / "g.toml", tmp_path / "r.json"
    assert main(["synthesize", "--target", "0.2,0,0.1", "--cost", "path-length", "--out",
                 str(out), "--json", str(rep)]) == 0
    data = json.loads(rep.read_text())
    assert data["relative_error"] <= 1e-3 and data["periodic"] is True
    assert data["simulations"] > 0 and data["wall_time"] > 0
    capsys.readouterr()
    assert main(["simulate", str(out), "--cycles", "3"]) == 0
    assert "+0.200000 m forward" in capsys.readouterr().out


# -- Fourier legs ------------------------------------------------------------------------
def _fourier_twin(gait: Gait) -> Gait:
    def fs(s):
        return FourierSeries(s.offset, (s.amplitude * math.sin(s.phase),),
                             (s.amplitude * math.cos(s.phase),))
    return Gait("twin", *(FourierLeg(fs(leg.gamma), fs(leg.d)) for leg in (gait.left,
                                                                          gait.right)))


def test_an_order_one_fourier_gait_is_the_sinusoidal_gait():
    ref = get_gait("asymmetric")
    twin = _fourier_twin(ref)
    t = np.linspace(0.0, 2.0, 101)
    for a, b in zip(ref.shape(t), twin.shape(t), strict=True):
        assert np.allclose(a, b, atol=1e-14)
    assert np.abs(simulate(ROBOT, ref, cycles=2).q - simulate(ROBOT, twin, cycles=2).q
                  ).max() < 1e-12


def test_fourier_harmonics_add_up_and_round_trip(tmp_path):
    g1 = FourierSeries(0.3, (0.1, 0.02, -0.01), (0.05, 0.0, 0.03))
    d = FourierSeries(0.345, (0.0, 0.01, 0.0), (0.04, 0.0, 0.0))
    gait = Gait("k3", FourierLeg(g1, d), FourierLeg(g1.negated(), d), 2.0)
    t = np.linspace(0.0, 4.0, 57)
    u = t / 2.0
    expect = 0.3 + sum(a * np.cos(2 * np.pi * k * u) + b * np.sin(2 * np.pi * k * u)
                       for k, (a, b) in enumerate(zip(g1.cos, g1.sin, strict=True), 1))
    rate = sum(2 * np.pi * k / 2.0 * (-a * np.sin(2 * np.pi * k * u)
                                      + b * np.cos(2 * np.pi * k * u))
               for k, (a, b) in enumerate(zip(g1.cos, g1.sin, strict=True), 1))
    s = gait.shape(t)
    assert np.allclose(s.r[:, 0], expect, atol=1e-14)
    assert np.allclose(s.rdot[:, 0], rate, atol=1e-13)
    assert np.allclose(s.r[:, 2], -expect, atol=1e-14)
    before = gait.path.before(1.3)
    assert np.allclose(before.r, gait.shape(1.3).r, atol=1e-14)
    path = tmp_path / "k3.toml"
    save_gait(gait, path)
    back = load_gait(path)
    assert np.allclose(back.shape(t).r, s.r, atol=1e-15)


def test_a_fourier_leg_out_of_reach_is_refused():
    with pytest.raises(Exception, match="gait.left.d"):
        Gait("far", FourierLeg(FourierSeries(0.3), FourierSeries(0.5, (0.2,), (0.0,))),
             FourierLeg(FourierSeries(-0.3), FourierSeries(0.345)))


def test_a_higher_order_family_reaches_a_target():
    res = synthesize(Target(0.2, 0.0, 0.0), family("type2", order=2), choose=False)
    assert res.relative_error <= 1e-3 and res.periodic
    assert all(isinstance(leg, FourierLeg) for leg in (res.gait.left, res.gait.right))


# -- families ------------------------------------------------------------------------------
def test_parse_grid_and_its_errors():
    axes = parse_grid("DX=0:0.4:3,DTHETA=0.1")
    assert axes == {"dx": (0.0, 0.2, 0.4), "dy": (0.0,), "dtheta": (0.1,)}
    for bad in ("DZ=0:1:2", "DX=0:1", "DX=0:1:2,DX=1", "DX=0:1:100"):
        with pytest.raises(Exception, match="--grid"):
            parse_grid(bad)


@pytest.fixture(scope="module")
def small_family():
    return synthesize_family("type2", "DX=0:0.2:3", cost="path-length", workers=1)


def test_a_family_is_stored_and_interpolated(small_family, tmp_path):
    fam = small_family
    assert [m.status for m in fam.members] == ["still", "ok", "ok"]
    run = simulate(ROBOT, fam.family.gait(fam.members[0].x), cycles=1)
    assert np.abs(run.q[:, :3]).max() < 1e-12  # the still member leaves the robot at rest
    fam.save(tmp_path / "fam")
    back = GaitFamily.load(tmp_path / "fam")
    assert np.allclose(back.parameters(0.15, 0.0, 0.0),
                       0.5 * (fam.members[1].x + fam.members[2].x))
    gait = back.gait(0.15, 0.0, 0.0)
    d = simulate(ROBOT, gait, cycles=3).cycle_displacements()
    assert np.allclose(d, [0.15, 0.0, 0.0], atol=1e-6)
    member = load_gait(tmp_path / "fam" / "gaits" / "0002.toml")
    assert np.allclose(simulate(ROBOT, member, cycles=1).cycle_displacements()[0],
                       [0.2, 0.0, 0.0], atol=1e-6)
    with pytest.raises(Exception, match="dx"):
        back.parameters(0.5, 0.0, 0.0)
    with pytest.raises(Exception, match="new or empty folder"):
        fam.save(tmp_path / "fam")


def test_a_family_runs_on_the_dask_engine(tmp_path):
    fam = synthesize_family("type2", "DX=0.1:0.2:2", cost="path-length", workers=2)
    assert [m.status for m in fam.members] == ["ok", "ok"]
    for m in fam.members:
        run = simulate(ROBOT, fam.family.gait(m.x), cycles=2)
        assert np.allclose(run.cycle_displacements(), m.target, atol=1e-6)


def test_compose_and_power_are_rigid_motions():
    g = np.array([0.1, 0.02, 0.3])
    assert np.allclose(power(g, 3), compose(compose(g, g), g))
    # a full turn of a pure rotation comes back
    assert np.allclose(power(np.array([0.0, 0.0, math.pi / 2]), 4), [0, 0, 2 * math.pi])
