"""Independent derivations for the hardware tests: the leg's inverse kinematics by the law
of cosines from the leg file's dimensions, and servo positions from the calibration file's
numbers. Nothing here calls the package's kinematics or calibration code, so the tests
that compare with it can fail."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np

_DATA = resources.files("rollerblader") / "data"
LEG = tomllib.loads((_DATA / "leg.toml").read_text())["leg"]
SERVOS = tomllib.loads((_DATA / "calibration.toml").read_text())["servo"]
ORDER = ("left1", "left2", "left3", "right1", "right2", "right3")


def joint_angles(gamma, d, height):
    """(alpha1, alpha2, alpha3) [rad] of a leg whose blade's lowest point is at horizontal
    distance ``d`` [m] from the pivot and ``height`` [m] above the ground.

    The ankle is found from the contact point (back along the level bracket, up by the
    bracket's drop and the wheel's radius); the hip is ``hip_offset`` out from the pivot and
    ``hip_height`` up; the thigh and shank then close a triangle (law of cosines), knee up:
    alpha3 < 0."""
    gamma, d, height = (np.asarray(v, dtype=float) for v in (gamma, d, height))
    X = d - LEG["hip_offset"] - LEG["bracket_length"]
    Y = height + LEG["bracket_drop"] + LEG["wheel_radius"] - LEG["hip_height"]
    L1, L2 = LEG["thigh"], LEG["shank"]
    cos3 = (X**2 + Y**2 - L1**2 - L2**2) / (2.0 * L1 * L2)
    a3 = -np.arccos(cos3)
    a2 = np.arctan2(Y, X) - np.arctan2(L2 * np.sin(a3), L1 + L2 * np.cos(a3))
    return np.stack(np.broadcast_arrays(gamma, a2, a3), axis=-1)


def servo_angles(gamma, d, height):
    """The leg's three servo angles [rad]: s1 = alpha1 - its zero, s2 = alpha2 - its zero,
    s3 = 2 (beta3 - its zero) with beta3 = alpha2 + alpha3 (the 2:1 gear)."""
    j = joint_angles(gamma, d, height)
    z1, z2, z3 = (math.radians(LEG[k]) for k in ("alpha1_zero_deg", "alpha2_zero_deg",
                                                  "beta3_zero_deg"))
    return np.stack([j[..., 0] - z1, j[..., 1] - z2, 2.0 * (j[..., 1] + j[..., 2] - z3)],
                    axis=-1)


def counts(angles_deg) -> list[int]:
    """Position counts of the six servo angles [deg] (order left1..right3)."""
    out = []
    for name, a in zip(ORDER, angles_deg, strict=True):
        s = SERVOS[name]
        out.append(int(round(s["neutral"] + s["direction"] * a / s["deg_per_count"])))
    return out


def frame_bytes(positions) -> str:
    return " ".join(f"ff {SERVOS[n]['channel']:02x} {p:02x}"
                    for n, p in zip(ORDER, positions, strict=True))


def peak_servo_speed(gait, heights=None, dt: float = 2e-4) -> tuple[float, int]:
    """Peak |servo speed| [rad/s] over one cycle of ``gait`` and which servo (0..5), by
    central differences of :func:`servo_angles` on a grid of ``dt`` [s]. ``heights(t)``
    gives the two blades' heights (n, 2) [m]; by default both are on the ground."""
    t = np.arange(0.0, gait.period + dt / 2, dt)
    r = gait.shape(t).r.reshape(len(t), 4)
    h = np.zeros((len(t), 2)) if heights is None else heights(t)
    s = np.concatenate([servo_angles(r[:, 0], r[:, 1], h[:, 0]),
                        servo_angles(r[:, 2], r[:, 3], h[:, 1])], axis=1)
    rate = np.abs(np.gradient(s, dt, axis=0))
    k = int(np.argmax(rate.max(axis=0)))
    return float(rate[:, k].max()), k
