"""``rollerblader servo follow`` closed through the camera, hardware in the loop: the
emulator (a real socket) drives a simulated robot with a weak left leg, whose rendered
camera (MJPEG over a real HTTP socket) the tracker reads; and ``servo play`` of the same
gait, open loop, through the same kind of world."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hil_support import World, safe_counts  # tests/hil

from rollerblader.control import GaitChooser
from rollerblader.control.defaults import default_family
from rollerblader.gaits import save_gait
from rollerblader.hardware.playback import Rig, pose_servo, ramp
from rollerblader.hardware.poses import Pose

# hardware in the loop: a world, its camera and servo streams in real time
pytestmark = pytest.mark.realtime

CYCLES = 5
WEAK = "0.85,1"  # the left leg 15 % weak, as in issue 11's tests


@pytest.fixture
def run(cli):
    """The shared ``cli`` fixture (tests/conftest.py) under this file's name."""
    return cli


def _join_counts(rig: Rig) -> np.ndarray:
    s = default_family().join.shape
    return pose_servo(rig, Pose("join", (s[0], s[1], 0.0), (s[2], s[3], 0.0)))[2]


def _planned_frames(rig: Rig, cycles: int, rate: float = 40.0) -> tuple[int, int, int]:
    """(settle + ramp in, cycles, ramp out + hold) frames, from the rig's ramps."""
    s = default_family().join.shape
    join = np.array([[s[0], s[1], 0.0], [s[2], s[3], 0.0]])
    safe = rig.pose("safe").task
    r_in = ramp(rig.leg, safe, join, math.radians(60.0), rig.lift.clearance, "in")
    r_out = ramp(rig.leg, join, safe, math.radians(60.0), rig.lift.clearance, "out")
    n_in = len(r_in.frames(rig.leg, rate)[1])
    n_out = len(r_out.frames(rig.leg, rate)[1])
    return round(1.0 * rate) + n_in, cycles * round(rate), n_out + round(0.5 * rate)


def _before_ramp_out(truth: np.ndarray) -> np.ndarray:
    """The world's state at the end of the last cycle: where the legs come to stand at
    the join shape for the last time (they stay there until the ramp to the safe pose
    lifts the blades)."""
    s = default_family().join.shape
    near = (np.abs(truth[:, 4] - s[0]) < 0.02) & (np.abs(truth[:, 6] - s[2]) < 0.02)
    held = truth[np.flatnonzero(near)[-1], 4:]  # the join as the servos' counts give it
    at = np.abs(truth[:, 4:] - held).max(axis=1) < 1e-6
    last = np.flatnonzero(at)[-1]
    first = last
    while first > 0 and at[first - 1]:
        first -= 1
    return truth[first]


def test_weak_leg_world_is_followed_closed_loop_and_open_loop_drifts(run, tmp_path):
    (tmp_path / "line.csv").write_text("x,y\n0,0\n3,0\n")
    world = World(tmp_path, "--leg-gain", WEAK, name="closed")
    try:
        code, out, err = run("servo", "follow", "line.csv", "--port", world.port,
                             "--camera", world.camera, "--calibration", world.cam,
                             "--cycles", CYCLES, "--max-turn", "0.1", "--json", "f.json",
                             "--out", "f.csv")
        assert code == 0, err
        wcode, wout, werr = world.finish()
    finally:
        world.kill()
    assert wcode == 0, werr
    s = json.loads((tmp_path / "f.json").read_text())
    assert s["cycles"] == CYCLES and s["prototype"]["lost_cycles"] == 0
    # the path is kept: the camera says so, and so does the world's own truth
    assert s["cross_track_max"] < 0.05, out
    truth = world.truth_rows()
    end = _before_ramp_out(truth)
    assert end[1] > 0.6 and abs(end[2]) < 0.05 and abs(end[3]) < 0.2, end
    # what was measured at the last boundary is where the simulated robot was then
    fp = s["final_pose"]
    near = np.abs(truth[:, 1] - fp["x"]) < 0.02
    assert near.any() and np.abs(truth[near, 2] - fp["y"]).min() < 0.01
    # the emulator received the frames the plan says: settle, ramp in, the cycles (each
    # ending at the join shape), ramp out to the safe pose
    rig = Rig()
    frames = world.frames()
    n_in, n_cyc, n_out = _planned_frames(rig, CYCLES)
    # what arrived is what the streamer says it sent; with what it skipped (a loaded
    # machine: frames whose time had passed), that is the plan
    sent, skipped = s["prototype"]["frames_sent"], s["prototype"]["frames_skipped"]
    assert len(frames) == sent
    assert sent + skipped == n_in + n_cyc + n_out
    assert (frames[0] == safe_counts()).all() and (frames[-1] == safe_counts()).all()
    join = _join_counts(rig)
    if not skipped:
        ends = frames[n_in - 1:n_in + n_cyc:40]
        assert len(ends) == CYCLES + 1
        assert (ends == join).all(), ends
    # the trajectory CSV has every cycle
    rows = (tmp_path / "f.csv").read_text().splitlines()
    assert rows[0].startswith("t,x,y,theta") and len(rows) > 10 * CYCLES

    # open loop: the same straight gait played CYCLES times drifts off the line
    gait, _, _ = GaitChooser(default_family()).gait(0.15, 0.0)
    save_gait(gait, tmp_path / "straight.toml")
    world = World(tmp_path, "--leg-gain", WEAK, name="open")
    try:
        code, out, err = run("servo", "play", "straight.toml", "--cycles", CYCLES,
                             "--port", world.port)
        assert code == 0, err
        wcode, _, werr = world.finish()
    finally:
        world.kill()
    assert wcode == 0, werr
    open_end = _before_ramp_out(world.truth_rows())
    # (measured: 0.14 to 0.3 rad after 5 cycles open loop, 0.01 to 0.12 closed loop)
    assert abs(open_end[3]) > 0.08 and abs(open_end[3]) > abs(end[3]), (open_end, end)


def test_a_short_path_is_followed_to_its_goal_on_the_weak_leg_world(run, tmp_path):
    """Issue 11: the hardware-in-the-loop run reaches its goal. An open path 0.45 m long
    (three cycles of the 0.15 m step): the run stops by itself at the goal, and the world's
    own simulated robot, not only the camera, stands there.

    Without the velocity correction (``--no-velocity``): with it, a boundary that measures
    more spin than ``REST_DRIFT`` at the goal is braked, and on this world (quantised
    servos, a weak leg) the brake spins the robot up instead (about -0.65 rad/s measured;
    docs/control.md, Known problems), so that part is not what this test can pin down."""
    goal = np.array([0.45, 0.0])
    (tmp_path / "short.csv").write_text(f"x,y\n0,0\n{goal[0]},{goal[1]}\n")
    world = World(tmp_path, "--leg-gain", WEAK, name="goal")
    try:
        code, out, err = run("servo", "follow", "short.csv", "--port", world.port,
                             "--camera", world.camera, "--calibration", world.cam,
                             "--cycles", 8, "--max-turn", "0.1", "--no-velocity",
                             "--json", "g.json")
        assert code == 0, err
        wcode, _, werr = world.finish()
    finally:
        world.kill()
    assert wcode == 0, werr
    s = json.loads((tmp_path / "g.json").read_text())
    assert s["reached"] and s["cycles"] < 8, out
    fp = np.array([s["final_pose"]["x"], s["final_pose"]["y"]])
    assert np.hypot(*(fp - goal)) < 0.1, fp  # the goal tolerance (0.05) and a cycle's roll
    end = _before_ramp_out(world.truth_rows())
    assert np.hypot(end[1] - goal[0], end[2] - goal[1]) < 0.1, end
