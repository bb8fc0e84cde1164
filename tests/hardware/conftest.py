"""Fixtures for the hardware tests: the Type I reference gaits of MODEL.md section 7
(built here from the gait interface, so these tests do not wait for the library's own
``gait1``/``gait2``), a gait with a blade that never touches down, and quick playback
options for streams over real sockets."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from rollerblader.gaits import Gait, Leg, Segment, Sinusoid, SinusoidalLeg
from rollerblader.hardware import PlaybackOptions, Rig


@dataclass(frozen=True)
class StrokeLeg(Leg):
    """PUSH (blade down, d 0.27 -> 0.42 along a half cosine), COAST (down, d held),
    RETURN (blade up, back along the mirror profile); gamma held; ``delay`` the fraction
    of the cycle by which the leg runs behind."""

    gamma: float
    push: float
    coast: float
    delay: float = 0.0
    d0: float = 0.27
    d1: float = 0.42

    def d_segments(self, period):
        p, c = self.push * period, self.coast * period
        r = period - p - c
        mid, amp = (self.d0 + self.d1) / 2, (self.d1 - self.d0) / 2
        segs = [Segment(0.0, p, 0.0, (mid, 0, 0, 0), -amp, math.pi / p, math.pi / 2)]
        if c > 0:
            segs.append(Segment(p, p + c, 0.0, (self.d1, 0, 0, 0)))
        segs.append(Segment(p + c, period, p + c, (mid, 0, 0, 0), amp, math.pi / r,
                            math.pi / 2))
        if not self.delay:
            return tuple(segs)
        out = []
        for s in segs:
            out += s.shifted(self.delay * period, period)
        return tuple(out)

    def gamma_segments(self, period):
        return (Segment(0.0, period, 0.0, (self.gamma, 0, 0, 0)),)

    def switches(self, period):
        lift = ((self.push + self.coast + self.delay) % 1.0) * period
        land = (self.delay % 1.0) * period
        times = sorted({lift if lift > 0 else period, land if land > 0 else period})
        phase0 = (-self.delay) % 1.0
        return phase0 < self.push + self.coast, tuple(times)

    def check(self, where, period):
        pass


def type1(name: str, push: float, coast: float) -> Gait:
    return Gait(name, StrokeLeg(+0.4, push, coast), StrokeLeg(-0.4, push, coast, 0.5), 1.0,
                "Type I test gait")


@pytest.fixture
def gait1() -> Gait:
    """MODEL.md section 7: PUSH 0.25 T, COAST 0.5 T, RETURN 0.25 T."""
    return type1("gait1", 0.25, 0.5)


@pytest.fixture
def gait2() -> Gait:
    """MODEL.md section 7: PUSH 0.5 T, RETURN 0.5 T."""
    return type1("gait2", 0.5, 0.0)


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
