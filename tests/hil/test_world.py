"""The hardware-in-the-loop world on its own: position counts back to the shape, a cycle
of received bytes simulated as the simulated plant runs the gait, the camera served as
MJPEG and tracked, loopback only."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerblader import ParameterError
from rollerblader.control import GaitChooser, SimulatedPlant
from rollerblader.control.defaults import default_family
from rollerblader.control.prototype import MjpegReader, ServoStream
from rollerblader.hardware.minissc import frame
from rollerblader.hardware.playback import Rig, gait_task
from rollerblader.hardware.world import HilWorld, ShapeDecoder, WorldOptions
from rollerblader.tracking.marker import MarkerSpec
from rollerblader.tracking.tracker import Tracker, TrackerOptions

# hardware in the loop: a world, its camera and servo streams in real time
pytestmark = pytest.mark.realtime


class _Null:
    """A link that sends nothing (the frames are fed to the emulator by hand)."""

    def write(self, data: bytes) -> None:
        pass

    def poll(self) -> None:
        pass

    def close(self, flush: bool = True) -> None:
        pass


@pytest.fixture(scope="module")
def straight():
    return GaitChooser(default_family()).gait(0.15, 0.0)[0]


def test_counts_decode_to_the_shape_within_one_count(straight):
    rig = Rig()
    counts, _ = ServoStream(_Null(), rig, 40.0).gait_frames(straight)
    t = np.arange(1, len(counts) + 1) / 40.0
    task, _, down = gait_task(straight, t, rig.lift)
    r, h, got_down = ShapeDecoder(rig, WorldOptions()).decode(counts)
    # one count moves a servo by deg_per_count; half of it, through the leg, bounds the
    # error: gamma is servo 1's angle itself, d and height move by at most the links'
    # lengths times the angle (thigh + shank, and the shank twice for servo 3's gear)
    q = math.radians(max(s.deg_per_count for s in rig.calibration.servos)) / 2
    leg = rig.leg
    assert np.abs(r[:, [0, 2]] - task[:, :, 0]).max() <= q + 1e-12
    lever = leg.thigh + leg.shank / 2 + leg.shank
    assert np.abs(r[:, [1, 3]] - task[:, :, 1]).max() <= lever * q
    assert np.abs(h - task[:, :, 2]).max() <= lever * q
    assert (got_down == down).all()


def test_a_cycle_of_received_bytes_moves_the_robot_as_the_gait_does(straight):
    rig = Rig()
    counts, _ = ServoStream(_Null(), rig, 40.0).gait_frames(straight)
    now = [0.0]
    world = HilWorld(WorldOptions(), rig, clock=lambda: now[0])
    world.t0 = world.t_sim = 0.0
    t = 1.0
    for row in [counts[-1]] * 10 + list(counts):  # the join held, then one cycle
        world.emulator.feed(frame(rig.calibration.channels, row), t)
        now[0] = t
        world._ingest()
        world._advance(t)
        t += 1 / 40.0
    now[0] = t + 0.2  # the servos hold the last sample: its rate is then known
    world._ingest()
    world._advance(t + 0.2)
    sim = SimulatedPlant()
    sim.step(straight)
    # the straight gait ends (nearly) at rest, so the hold adds (nearly) nothing
    assert np.abs(world.pose[:2] - sim.state.pose[:2]).max() < 0.005
    assert abs(world.pose[2] - sim.state.pose[2]) < 0.02
    assert world.samples == 10 + len(counts) and not world.faults
    # the same cycle with the left leg 15 % weak goes less far, as the plant's does
    now[0] = 0.0
    weak = HilWorld(WorldOptions(leg_gain=(0.85, 1.0)), rig, clock=lambda: now[0])
    weak.t0 = weak.t_sim = 0.0
    t = 1.0
    for row in [counts[-1]] * 10 + list(counts):
        weak.emulator.feed(frame(rig.calibration.channels, row), t)
        now[0] = t
        weak._ingest()
        weak._advance(t)
        t += 1 / 40.0
    weak._advance(t + 0.2)
    plant = SimulatedPlant(leg_gain=(0.85, 1.0))
    plant.step(straight)
    assert np.abs(weak.pose[:2] - plant.state.pose[:2]).max() < 0.005
    assert weak.pose[0] < world.pose[0] - 0.001


def test_the_camera_is_served_as_mjpeg_with_timestamps_and_tracked():
    opts = WorldOptions(start=(0.2, -0.1, 0.3), fps=10.0)
    with HilWorld(opts) as world:
        _, (host, port) = world.start()
        reader = MjpegReader(f"http://{host}:{port}/")
        try:
            got = [reader.read() for _ in range(4)]
        finally:
            reader.close()
    ts = np.array([g[0] for g in got])
    # dated by the frame, not its arrival: whole periods of 0.1 s apart (a reader slowed
    # by the load gets the latest frame, so it may miss some in between)
    periods = np.diff(ts) / 0.1
    assert (periods > 0.5).all() and np.allclose(periods, np.round(periods), atol=0.2)
    tracker = Tracker(world.calibration, TrackerOptions(marker=MarkerSpec(side=0.08),
                                                        initial_heading=0.3))
    for t, img in got:
        assert img.shape == (240, 320, 3)
        rec = tracker.update(img, t)
        assert rec.ok
        assert abs(rec.fit.x - 0.2) < 0.005 and abs(rec.fit.y + 0.1) < 0.005
        assert abs(rec.theta - 0.3) < 0.02


def test_the_world_serves_the_loopback_only():
    with pytest.raises(ParameterError, match="loopback"):
        HilWorld().start(host="0.0.0.0")
    with pytest.raises(ParameterError, match="--leg-gain"):
        WorldOptions(leg_gain=(0.0, 1.0))
