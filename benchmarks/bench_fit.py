"""The fit's wall time on a synthetic experiment, against one simulation's.

The experiment: the ``asymmetric`` gait through servos with a 0.05 s lag and a weak left
leg (gain 0.9), 3 cycles, rendered as 640x480 H.264 video at 10 Hz with noise and blur
and a 0.5 s pre-roll, and tracked. Then ``fit(run, "asymmetric", params=("lag",
"leg_gain"))`` from ideal servos (4 values with the time offset). Printed: the fit's wall
time, its simulations, the wall time of one simulation of the same plant (the followed
gait and ``simulate``, the unit of the fit's work, median of 5, measured in the same run)
and their ratio, and the values recovered against the truth.

Then the same for blades that slip: ``gait2`` on mu = 0.3 with rolling resistance 0.01,
through the same servos, rendered and tracked alike, fitted with ``params=("mu",
"rolling", "lag", "leg_gain")`` (6 values with the time offset). And the singular-instant
scan of 3 cycles of the servo-followed ``asymmetric`` gait, pruned (the default) and
sampling every point (``prune=False``, what the scan did before), median of 5 each.

Targets: each fit within 120 single simulations' time, and every value within 3 of its
standard uncertainties of the truth. Run: ``python benchmarks/bench_fit.py``.
"""

from __future__ import annotations

import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

TRUE = {"lag": 0.05, "leg_gain.left": 0.9, "leg_gain.right": 1.0, "time_offset": -0.5}
TRUE_SLIP = {"mu": 0.3, "rolling": 0.01, **TRUE}
TARGET_RATIO = 120.0


def _tracked(robot, gait, servos):
    """The plant's 3-cycle run rendered (10 Hz H.264, noise, blur, 0.5 s pre-roll) and
    tracked, as an Experiment."""
    from rollerblader.hardware.servo_model import follow
    from rollerblader.simulation import simulate
    from rollerblader.tracking import (
        CameraEffects,
        RenderOptions,
        auto_camera,
        render_video,
        track_video,
    )

    res = simulate(robot, follow(gait, servos).gait, cycles=3, rate=100)
    opts = RenderOptions(fps=10.0, pre_roll=-TRUE["time_offset"], place=(0.3, -0.2, 0.7),
                         effects=CameraEffects(noise=4.0, blur=0.7, lighting=0.4, seed=3))
    cal = auto_camera(res.trajectory, opts)
    with tempfile.TemporaryDirectory() as tmp:
        video = Path(tmp) / "run.mp4"
        render_video(res.trajectory, video, cal, opts)
        return track_video(video, cal).to_experiment()


def _single(robot, gait, servos) -> float:
    """Median wall time of one simulation of the plant as the fit runs it [s]."""
    from rollerblader.hardware.servo_model import follow
    from rollerblader.simulation import simulate

    singles = []
    for _ in range(5):
        t0 = time.perf_counter()
        simulate(robot, follow(gait, servos, tol=1e-7, max_knots=1024).gait, cycles=3.2,
                 rate=100)
        singles.append(time.perf_counter() - t0)
    return statistics.median(singles)


def _bench_fit(title, run, gait, params, robot, servos, truth) -> bool:
    from rollerblader.fitting import fit

    single = _single(robot, gait, servos)
    r = fit(run, gait, params=params)
    ratio = r.wall_time / single
    print(f"fit of {len(r.names)} values ({title}) to {r.samples} tracked samples: "
          f"{r.wall_time:.2f} s, {r.simulations} simulations")
    print(f"  one simulation of the plant (follow + simulate, 3.2 cycles): {single:.3f} s; "
          f"fit / one simulation: x{ratio:.0f} (target <= {TARGET_RATIO:.0f})")
    ok = ratio <= TARGET_RATIO
    for name, value in truth.items():
        k = r.names.index(name)
        u = r.uncertainty[k]
        z = (r.values[k] - value) / u if u else math.inf
        ok &= abs(z) <= 3
        print(f"  {name:<15} {r.values[k]:.5f} +- {u:.5f} (truth {value:g}, {z:+.1f} sigma)")
    print(f"  RMS gap before {100 * r.rms_before[0]:.2f} cm, after "
          f"{100 * r.rms_after[0]:.3f} cm; re-splined servo response moves the residuals "
          f"by {1e6 * r.representation_gap:.1f} um")
    return bool(ok)


def _bench_scan(gait, servos) -> None:
    from rollerblader import Robot
    from rollerblader.hardware.servo_model import follow
    from rollerblader.simulation import SolverOptions
    from rollerblader.simulation.singular import scan

    path = follow(gait, servos, tol=1e-7, max_knots=1024).gait.path
    times = {}
    for prune in (True, False):
        walls = []
        for _ in range(5):
            t0 = time.perf_counter()
            scan(path, 0.0, 3 * gait.period, Robot().params, SolverOptions().window,
                 prune=prune)
            walls.append(time.perf_counter() - t0)
        times[prune] = statistics.median(walls)
    print(f"singular scan of 3 cycles of the servo-followed {gait.name}: "
          f"{1e3 * times[True]:.1f} ms pruned, {1e3 * times[False]:.1f} ms sampling "
          f"every point (x{times[False] / times[True]:.0f})")


def main() -> int:
    from rollerblader import Robot, get_gait
    from rollerblader.hardware.servo_model import ServoDynamics

    servos = ServoDynamics(tau=TRUE["lag"], gain=(TRUE["leg_gain.left"],
                                                  TRUE["leg_gain.right"]))
    gait = get_gait("asymmetric")
    ok = _bench_fit("lag, leg gains, time offset", _tracked(Robot(), gait, servos), gait,
                    ("lag", "leg_gain"), Robot(), servos, TRUE)
    slippy = Robot(mu=TRUE_SLIP["mu"], rolling=TRUE_SLIP["rolling"])
    gait2 = get_gait("gait2")
    ok &= _bench_fit("mu, rolling, lag, leg gains, time offset",
                     _tracked(slippy, gait2, servos), gait2,
                     ("mu", "rolling", "lag", "leg_gain"), slippy, servos, TRUE_SLIP)
    _bench_scan(gait, servos)
    print("all targets met" if ok else "SOME TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
