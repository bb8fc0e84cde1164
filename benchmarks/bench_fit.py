"""The fit's wall time on a synthetic experiment, against one simulation's.

The experiment: the ``asymmetric`` gait through servos with a 0.05 s lag and a weak left
leg (gain 0.9), 3 cycles, rendered as 640x480 H.264 video at 10 Hz with noise and blur
and a 0.5 s pre-roll, and tracked. Then ``fit(run, "asymmetric", params=("lag",
"leg_gain"))`` from ideal servos (4 values with the time offset). Printed: the fit's wall
time, its simulations, the wall time of one simulation of the same plant (the followed
gait and ``simulate``, the unit of the fit's work, median of 5, measured in the same run)
and their ratio, and the values recovered against the truth.

Targets: the fit within 120 single simulations' time, and every value within 3 of its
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
TARGET_RATIO = 120.0


def main() -> int:
    from rollerblader import Robot, get_gait
    from rollerblader.fitting import fit
    from rollerblader.hardware.servo_model import ServoDynamics, follow
    from rollerblader.simulation import simulate
    from rollerblader.tracking import (
        CameraEffects,
        RenderOptions,
        auto_camera,
        render_video,
        track_video,
    )

    gait = get_gait("asymmetric")
    truth = ServoDynamics(tau=TRUE["lag"], gain=(TRUE["leg_gain.left"],
                                                 TRUE["leg_gain.right"]))
    res = simulate(Robot(), follow(gait, truth).gait, cycles=3, rate=100)
    opts = RenderOptions(fps=10.0, pre_roll=-TRUE["time_offset"], place=(0.3, -0.2, 0.7),
                         effects=CameraEffects(noise=4.0, blur=0.7, lighting=0.4, seed=3))
    cal = auto_camera(res.trajectory, opts)
    with tempfile.TemporaryDirectory() as tmp:
        video = Path(tmp) / "run.mp4"
        render_video(res.trajectory, video, cal, opts)
        run = track_video(video, cal).to_experiment()
    singles = []
    for _ in range(5):
        t0 = time.perf_counter()
        simulate(Robot(), follow(gait, truth, tol=1e-7, max_knots=1024).gait, cycles=3.2,
                 rate=100)
        singles.append(time.perf_counter() - t0)
    single = statistics.median(singles)
    r = fit(run, gait, params=("lag", "leg_gain"))
    ratio = r.wall_time / single
    print(f"fit of {len(r.names)} values (lag, leg gains, time offset) to {r.samples} tracked "
          f"samples: {r.wall_time:.2f} s, {r.simulations} simulations")
    print(f"  one simulation of the plant (follow + simulate, 3.2 cycles): {single:.3f} s; "
          f"fit / one simulation: x{ratio:.0f} (target <= {TARGET_RATIO:.0f})")
    ok = ratio <= TARGET_RATIO
    for name, value in TRUE.items():
        k = r.names.index(name)
        u = r.uncertainty[k]
        z = (r.values[k] - value) / u if u else math.inf
        ok &= abs(z) <= 3
        print(f"  {name:<15} {r.values[k]:.5f} +- {u:.5f} (truth {value:g}, {z:+.1f} sigma)")
    print(f"  RMS gap before {100 * r.rms_before[0]:.2f} cm, after "
          f"{100 * r.rms_after[0]:.3f} cm")
    print("all targets met" if ok else "SOME TARGETS MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
