"""Fixtures for the hardware tests: the library's Type I reference gaits, a gait with a
blade that never touches down, and quick playback options for streams over real
sockets."""

from __future__ import annotations

import math

import pytest

from rollerblader.gaits import Gait, Sinusoid, SinusoidalLeg, get_gait
from rollerblader.hardware import PlaybackOptions, Rig


@pytest.fixture
def gait1() -> Gait:
    """PUSH 0.25 T, COAST 0.5 T, RETURN 0.25 T, legs half a cycle apart."""
    return get_gait("gait1")


@pytest.fixture
def gait2() -> Gait:
    """PUSH 0.5 T, RETURN 0.5 T: blades down alternately."""
    return get_gait("gait2")


@pytest.fixture
def hovering() -> Gait:
    """The left blade never touches down; the right one skates."""
    return Gait("hovering",
                SinusoidalLeg(Sinusoid(0.0, 0.2), Sinusoid(0.345, 0.05), down=False),
                SinusoidalLeg(Sinusoid(0.0, -0.2), Sinusoid(0.345, 0.05)), 1.0)


@pytest.fixture(scope="session")
def rig() -> Rig:
    return Rig.load()


@pytest.fixture
def quick() -> PlaybackOptions:
    """Short settle/hold and brisk ramps, so a real-time stream takes about 2 s."""
    return PlaybackOptions(rate=40.0, settle=0.1, hold=0.1, safe_speed=math.radians(200.0))
