"""Render a run as overhead video, track the marker, and compare the track with the run.

    python examples/track_synthetic.py [--out DIR] [--kind wander] [--duration 6]

Headless (Matplotlib's Agg backend); writes into DIR (default: ``track_synthetic_out`` in
the current folder):

- ``run.mp4``              the synthetic video (10 Hz, as the paper's camera)
- ``run.calibration.json`` the camera's calibration
- ``sim.csv``              the "simulated" run (here a synthetic trajectory)
- ``track.csv``            what the tracker made of the video
- ``compare.png``          simulation vs experiment, in the manner of the paper's Fig. 5

The video starts 1.2 s before the robot moves, and the robot is placed at (0.4, -0.2) m,
heading 30 deg on the floor: the comparison should find both.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

from rollerblader.tracking import (  # noqa: E402
    CameraEffects,
    RenderOptions,
    auto_camera,
    compare,
    comparison_figure,
    demo_trajectory,
    read_experiment,
    render_video,
    save_figure,
    track_video,
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="track_synthetic_out", help="output folder")
    ap.add_argument("--kind", default="wander", choices=("undulate", "circle", "spin",
                                                         "wander"))
    ap.add_argument("--duration", type=float, default=6.0, help="length of the run [s]")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    # 1. a run to film (in a real study: the simulator's output CSV)
    traj = demo_trajectory(args.kind, duration=args.duration)
    traj.to_csv(out / "sim.csv", meta={"period": "1.0", "source": f"demo {args.kind}"})

    # 2. film it: a camera tilted 12 degrees, noise, blur, uneven light, some occlusion
    options = RenderOptions(fps=10.0, place=(0.4, -0.2, math.radians(30.0)), pre_roll=1.2,
                            effects=CameraEffects(noise=5.0, blur=0.8, lighting=0.5,
                                                  occlusion_rate=0.3, seed=1))
    camera = auto_camera(traj, options, tilt=math.radians(12.0))
    camera.to_json(out / "run.calibration.json")
    render_video(traj, out / "run.mp4", camera, options)

    # 3. track the marker (the calibration would come from 'rollerblader calibrate')
    result = track_video(out / "run.mp4", camera)
    result.to_csv(out / "track.csv")
    print(result.report())

    # 4. compare with the run it came from
    cmp = compare(read_experiment(out / "sim.csv"), read_experiment(out / "track.csv"))
    print(cmp.report())
    save_figure(comparison_figure(cmp, title=f"demo '{args.kind}': simulation vs tracked"),
                out / "compare.png")
    print(f"files in {out}")
    ok = abs(cmp.time_offset + 1.2) < 0.05 and math.hypot(cmp.start_pose[0] - 0.4,
                                                          cmp.start_pose[1] + 0.2) < 0.01
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
