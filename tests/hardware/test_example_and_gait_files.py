"""The headless example runs end to end; gait files and lifted-leg gaits play."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np

from rollerblader.gaits import load_gait
from rollerblader.hardware import PlaybackOptions, VirtualClock, plan_playback, stream_plan
from rollerblader.hardware.minissc import DryRunLink

ROOT = Path(__file__).resolve().parents[2]


def test_example_servo_dry_run_runs_headless_and_checks_what_arrived(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "servo_dry_run.py"),
                           str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "every position arrived as commanded" in proc.stdout
    assert (tmp_path / "servo_dry_run.png").stat().st_size > 50_000


def test_a_gait_file_plays_like_a_built_in_gait(tmp_path, rig):
    p = tmp_path / "slow.toml"
    p.write_text('name = "slow"\nperiod = 2.0\n'
                 '[left]\ngamma = { offset = 0.1, amplitude = 0.2, period = 2.0 }\n'
                 'd = { offset = 0.34, amplitude = 0.05, period = 2.0 }\n'
                 '[right]\ngamma = { offset = -0.1, amplitude = -0.2, period = 2.0 }\n'
                 'd = { offset = 0.34, amplitude = 0.05, period = 2.0 }\n')
    plan = plan_playback(load_gait(str(p)), rig, PlaybackOptions(cycles=2))
    assert (plan.phase == "gait").sum() == 160
    assert np.nanmax(plan.gait_time) == 4.0


def test_a_gait_with_a_blade_always_up_keeps_it_clear_and_sets_it_down_at_the_end(
        rig, hovering):
    plan = plan_playback(hovering, rig, PlaybackOptions())
    gait = plan.phase == "gait"
    np.testing.assert_allclose(plan.task[gait, 0, 2], rig.lift.clearance)
    np.testing.assert_allclose(plan.task[gait, 1, 2], 0.0)
    assert plan.task[-1, 0, 2] == 0.0  # back on the ground in the safe pose
    clock = VirtualClock()
    res = stream_plan(plan, DryRunLink(io.StringIO(), plan.rate), clock=clock,
                      sleep=clock.sleep)
    assert res.completed and res.sent == len(plan)
