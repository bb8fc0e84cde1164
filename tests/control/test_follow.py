"""Plans, path following and teleoperation with a joined gait family."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rollerblader import ParameterError
from rollerblader.cli.main import main
from rollerblader.control import (
    Circle,
    GaitChooser,
    PlantState,
    Polyline,
    SimulatedPlant,
    follow_path,
)
from rollerblader.control.defaults import default_family
from rollerblader.control.plan import plan_motion, relative
from rollerblader.control.teleop import Command, teleoperate
from rollerblader.gaits import load_gait
from rollerblader.model.robot import Robot
from rollerblader.simulation import simulate

FAMILY = default_family()
# the plant of the issue: masses 30 % off (platform heavier, blades lighter: a uniform
# scale would change nothing in the ideal model) and the left leg 15 % weak
MISMATCHED = Robot(M=3.9, Ic=0.052, m=0.35 * 0.7)


@pytest.fixture(scope="module")
def chooser():
    return GaitChooser(FAMILY)


def test_the_shipped_family_members_do_what_the_family_says():
    join = np.array(FAMILY.join.shape)
    assert FAMILY.reached == len(FAMILY.members)
    for m in FAMILY.members:
        gait = FAMILY.family.gait(m.x)
        s = gait.shape(0.0)
        assert np.allclose(s.r, join, atol=1e-9) and np.allclose(s.rdot, 0.0, atol=1e-8)
        run = simulate(FAMILY.robot, gait, cycles=2)
        assert np.allclose(run.cycle_displacements(), m.target, atol=1e-6)
        assert np.abs(run.cycle_xi).max() < 1e-6  # at rest at every boundary


def test_a_plan_ends_at_its_goal_at_rest(tmp_path, capsys):
    # the plan through the CLI, read back by the gait reader, simulated from rest
    start, goal = (0.2, -0.1, 0.3), (1.0, 0.5, -0.4)
    out = tmp_path / "plan.toml"
    assert main(["plan", "--to", "1,0.5,-0.4", "--from", "0.2,-0.1,0.3", "--out", str(out),
                 "--plot", str(tmp_path / "plan.png")]) == 0
    assert "gap" in capsys.readouterr().out
    run = simulate(FAMILY.robot, load_gait(out), cycles=1)
    want = relative(np.array(start), np.array(goal))
    assert np.allclose(run.q[-1, :3], want, atol=1e-6)
    assert np.abs(run.cycle_xi[-1]).max() < 1e-8  # at rest
    assert (tmp_path / "plan.png").stat().st_size > 0
    with pytest.raises(Exception, match="away from the start"):
        plan_motion(start, FAMILY, start)


def test_following_converges_from_a_20_cm_offset(chooser):
    path = Polyline(np.array([[0.0, 0.0], [4.0, 0.0]]))
    plant = SimulatedPlant(start=PlantState(0.0, np.array([0.0, 0.2, 0.0]), np.zeros(3)))
    res = follow_path(path, chooser, plant, cycles=14)
    ct = np.abs(res.cross_track)
    assert ct[0] == pytest.approx(0.2)
    assert ct[-1] < 0.005 and ct[-4:].max() < 0.01
    assert res.cycle_pose[-1, 0] > 1.5  # and it went along the path


def test_following_keeps_to_a_circle_with_a_mismatched_plant(chooser):
    plant = SimulatedPlant(robot=MISMATCHED, leg_gain=(0.85, 1.0))
    res = follow_path(Circle(1.0), chooser, plant, cycles=22)
    ct = np.abs(res.cross_track)
    assert ct[6:].max() < 0.25 and math.sqrt(np.mean(ct[6:] ** 2)) < 0.12
    # it went round: the heading advanced with the circle (counter-clockwise)
    proj = Circle(1.0).project(*res.cycle_pose[-1, :2])
    assert proj.s > 1.5
    # open loop, the same plant leaves the circle
    gait, _, _ = chooser.gait(0.15, 0.15)
    open_plant = SimulatedPlant(robot=MISMATCHED, leg_gain=(0.85, 1.0))
    for _ in range(22):
        open_plant.step(gait)
    assert abs(Circle(1.0).project(*open_plant.state.pose[:2]).cross_track) > ct[6:].max()


def test_the_plant_starts_a_cycle_with_the_touchdown_law():
    """A velocity the blades do not allow is refused as it is, and taken onto them by
    the touchdown law of docs/conventions.md when asked by name: the impulse acts along the
    constraints only (energy does not grow), the velocity after it is admissible, and the
    law leaves an admissible velocity unchanged."""
    from rollerblader.model.kernels import body_terms
    from rollerblader.simulation import Start

    gait = FAMILY.family.gait(FAMILY.members[7].x)
    xi = np.array([0.3, 0.1, 0.5])  # a velocity the blades do not allow
    with pytest.raises(ParameterError, match="initial_velocity"):
        simulate(Robot(), gait, cycles=1, start=Start(velocity=xi))
    run = simulate(Robot(), gait, cycles=1, start=Start(velocity=xi, law="touchdown"))
    assert run.success
    after = np.array(run.cycle_xi[0])
    Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
    s0 = gait.shape(0.0)
    body_terms(np.asarray(s0.r), Robot().params, Mb, Ab)
    rows = [b for b, down in enumerate(gait.contacts(0.0)) if down]
    assert rows
    assert np.abs(Ab[rows] @ np.concatenate([after, s0.rdot])).max() < 1e-9
    M = Mb[:3, :3]
    assert after @ M @ after <= xi @ M @ xi + 1e-12
    again = simulate(Robot(), gait, cycles=1, start=Start(velocity=after, law="touchdown"))
    np.testing.assert_allclose(again.cycle_xi[0], after, atol=1e-9)
    exact = simulate(Robot(), gait, cycles=1, start=Start(velocity=after))
    np.testing.assert_allclose(exact.q[-1], again.q[-1], atol=1e-9)


def test_teleop_follows_a_step_in_the_command(chooser):
    script = [Command(0.0, 0.1, 0.0), Command(3.0, 0.2, 0.3), Command(6.0, key="brake")]
    res = teleoperate(script, chooser, SimulatedPlant(), duration=7.0)
    ach = res.achieved
    assert np.allclose(ach[:3], [0.1, 0.0], atol=1e-6)
    assert np.allclose(ach[3:6], [0.2, 0.3], atol=1e-6)  # from the first cycle after it
    assert res.keys == ("drive",) * 6 + ("brake",)
    # with a weak leg the achieved velocity settles onto the step within a few cycles
    script = [Command(0.0, 0.15, 0.0)]
    weak = teleoperate(script, chooser, SimulatedPlant(leg_gain=(0.9, 1.0)), duration=6.0)
    assert np.abs(weak.achieved[-1] - [0.15, 0.0]).max() < 0.06


def test_teleop_script_cli(tmp_path, capsys):
    cmds = tmp_path / "c.csv"
    cmds.write_text("t,v,omega,key\n0,0.1,0,drive\n2,,,\n3,0,0,brake\n")
    out, rep = tmp_path / "t.csv", tmp_path / "t.json"
    assert main(["teleop", "--script", str(cmds), "--out", str(out), "--json", str(rep)]) == 0
    d = json.loads(rep.read_text())
    assert [c["key"] for c in d["per_cycle"]] == ["drive", "drive", "coast", "brake",
                                                   "brake", "brake"]
    assert out.read_text().startswith("t,x,y,theta,")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,v,omega\n0,fast,0\n")
    assert main(["teleop", "--script", str(bad)]) == 2
    assert "line 2" in capsys.readouterr().err


def test_follow_cli_writes_csv_plot_and_summary(tmp_path, capsys):
    path = tmp_path / "p.csv"
    path.write_text("x,y\n0,0\n0.6,0\n")
    out, plot, rep = tmp_path / "f.csv", tmp_path / "f.png", tmp_path / "f.json"
    assert main(["follow", str(path), "--out", str(out), "--plot", str(plot), "--json",
                 str(rep)]) == 0
    s = json.loads(rep.read_text())
    assert s["reached"] and s["cross_track_max"] < 0.01
    assert plot.stat().st_size > 0 and out.read_text().startswith("t,x,y,theta,")
    assert main(["follow", "--circle", "0.05"]) == 2
    assert "--circle" in capsys.readouterr().err


def test_teleop_drives_the_servos_through_the_emulator(tmp_path, capsys):
    from rollerblader.hardware.emulator import Emulator, received_counts
    from rollerblader.hardware.playback import PlaybackOptions, Rig, plan_playback

    cmds = tmp_path / "c.csv"
    cmds.write_text("t,v,omega\n0,0.15,0.2\n1,,,\n")
    rep = tmp_path / "t.json"
    with Emulator() as em:
        em.listen_tcp("127.0.0.1", 0)
        host, port = em.address
        assert main(["teleop", "--script", str(cmds), "--duration", "2", "--json", str(rep),
                     "--port", f"socket://{host}:{port}"]) == 0
        records = list(em.records)
    assert "servos:" in capsys.readouterr().out
    # what arrived is the plan of the same run's gaits, frame for frame (real socket)
    d = json.loads(rep.read_text())
    assert [c["key"] for c in d["per_cycle"]] == ["drive", "coast"]
    fam = FAMILY
    chooser = GaitChooser(fam)
    gait, _, _ = chooser.gait(0.15, 0.2)
    from rollerblader.gaits import gait_sequence
    from rollerblader.gaits.braking import coast
    seq = gait_sequence([(gait, 1), (coast(fam.join.shape), 1)])
    plan = plan_playback(seq, Rig(), PlaybackOptions(rate=40.0, cycles=1))
    got = received_counts(records, plan.channels)
    assert got.shape == plan.counts.shape and np.array_equal(got, plan.counts)
