"""Tracking accuracy and speed on synthetic overhead video (issue 5's targets).

    python benchmarks/bench_tracking.py [--quick] [--fps 30] [--duration 8]

Renders four trajectories (undulate, circle, spin through +-pi, wander) as 640x480 H.264
video seen by a tilted camera with a mild barrel lens, sensor noise, optical and motion
blur, uneven lighting and occasional occlusion; tracks them on one core; and compares with
the ground truth. Targets: position <= 0.5 cm RMS and <= 1.5 cm max, heading <= 1 deg RMS,
>= 200 frames per second on one core. The same run measures a naive baseline (centroid of
the orange pixels, heading from OpenCV's minAreaRect) and quotes the paper's 2.5 cm.
Ratios are value / target for errors (below 1 meets the target) and value / target for
speed (above 1 meets it).
"""

from __future__ import annotations

import os

# one core: no thread pools anywhere (set before NumPy and OpenCV load)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from rollerblader.tracking import (  # noqa: E402
    Calibration,
    CameraEffects,
    MarkerDetector,
    RenderOptions,
    VideoSource,
    demo_trajectory,
    render_video,
    track_video,
)
from rollerblader.tracking.marker import wrap_quarter  # noqa: E402

TARGETS = {"pos_rms_cm": 0.5, "pos_max_cm": 1.5, "heading_rms_deg": 1.0, "fps": 200.0}
PAPER_MAX_CM = 2.5
KINDS = ("undulate", "circle", "spin", "wander")


def naive_track(video: Path, cal: Calibration) -> dict[int, tuple[float, float, float]]:
    """Baseline: centroid of the largest orange blob, heading from minAreaRect, nearest
    90-degree branch to the previous frame. Same colour mask and calibration."""
    det = MarkerDetector(cal)
    out: dict[int, tuple[float, float, float]] = {}
    prev = 0.0
    with VideoSource(video) as src:
        for fr in src:
            mask = det.colour_mask(fr.image)
            cs, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
            if not cs:
                continue
            c = max(cs, key=cv2.contourArea)
            m = cv2.moments(c)
            if m["m00"] < 10:
                continue
            uv = np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])
            (_, _), (_, _), ang = cv2.minAreaRect(c)
            a = math.radians(ang)
            p0 = cal.image_to_floor(uv)
            p1 = cal.image_to_floor(uv + 10.0 * np.array([math.cos(a), math.sin(a)]))
            alpha = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
            th = prev + float(wrap_quarter(alpha - prev))
            prev = th
            out[fr.index] = (float(p0[0]), float(p0[1]), th)
    return out


def decode_rate(video: Path) -> float:
    t0 = time.perf_counter()
    n = sum(1 for _ in VideoSource(video))
    return n / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fps", type=float, default=30.0, help="frame rate of the videos")
    ap.add_argument("--duration", type=float, default=8.0, help="length of each run [s]")
    ap.add_argument("--quick", action="store_true", help="2 s runs (a smoke test)")
    ap.add_argument("--keep", metavar="DIR", help="keep the videos in DIR")
    args = ap.parse_args(argv)
    duration = 2.0 if args.quick else args.duration
    cv2.setNumThreads(1)
    cal = Calibration.pinhole((640, 480), view_width=2.4, centre=(0.35, 0.1),
                              tilt=math.radians(15.0), distortion=(-0.06, 0.01, 0, 0, 0))
    effects = CameraEffects(noise=5.0, blur=0.8, lighting=0.5, occlusion_rate=0.3,
                            occlusion_duration=0.3, exposure=0.01, seed=7)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench-tracking-"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"rendering {len(KINDS)} runs of {duration:g} s at {args.fps:g} fps, 640x480 H.264 "
          f"(tilt 15 deg, lens k1 -0.06, noise {effects.noise:g}, blur {effects.blur:g} px, "
          f"lighting {effects.lighting:g}, exposure {1000 * effects.exposure:g} ms, "
          f"{effects.occlusion_rate:g} occlusions/s; {cal.pixels_per_metre((0.35, 0.1)):.0f} "
          f"px/m, marker 0.08 m = {0.08 * cal.pixels_per_metre((0.35, 0.1)):.0f} px)",
          flush=True)
    t_render = time.perf_counter()
    runs = {}
    for i, kind in enumerate(KINDS):
        traj = demo_trajectory(kind, duration=duration, seed=i)
        # turn each run a different way and centre it in the view (it must stay in it)
        phi = 0.4 + i
        c, s = math.cos(phi), math.sin(phi)
        xy = traj.q[:, :2] @ np.array([[c, s], [-s, c]])
        mid = 0.5 * (xy.min(axis=0) + xy.max(axis=0))
        place = (0.35 - mid[0], 0.1 - mid[1], phi)
        opts = RenderOptions(fps=args.fps, effects=CameraEffects(**{**effects.__dict__,
                                                                    "seed": 7 + i}),
                             place=place)
        runs[kind] = render_video(traj, work / f"{kind}.mp4", cal, opts)
    t_render = time.perf_counter() - t_render
    # from here on: one core only
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    rows = []
    all_pos, all_head, all_pos_n, all_head_n, all_mod_n = [], [], [], [], []
    frames = seconds = detect_s = 0.0
    naive_s = naive_frames = 0.0
    wrong = occluded = tracked_total = 0
    decode = []
    for kind in KINDS:
        rr = runs[kind]
        tr = rr.truth
        res = track_video(rr.path, cal)                  # default options
        fr = res.frames
        pos = np.hypot(res.x - tr.x[fr], res.y - tr.y[fr]) * 100
        head = np.degrees(res.theta - tr.theta[fr])
        head -= 90.0 * np.round(np.median(head) / 90.0)     # the branch is a convention
        all_pos.append(pos)
        all_head.append(head)
        frames += len(res.records)
        seconds += res.seconds
        detect_s += float(res.meta["detect_seconds"])
        hidden = tr.visible < 0.85
        occluded += int(hidden.sum())
        wrong += int(hidden[fr].sum())
        tracked_total += len(fr)
        decode.append(decode_rate(rr.path))
        t0 = time.perf_counter()
        nv = naive_track(rr.path, cal)
        naive_s += time.perf_counter() - t0
        naive_frames += len(tr.t)
        k = np.array(sorted(nv))
        npos = np.array([nv[j][:2] for j in k])
        nth = np.array([nv[j][2] for j in k])
        pos_n = np.hypot(npos[:, 0] - tr.x[k], npos[:, 1] - tr.y[k]) * 100
        head_n = np.degrees(nth - tr.theta[k])
        head_n -= 90.0 * np.round(np.median(head_n) / 90.0)
        all_pos_n.append(pos_n)
        all_head_n.append(head_n)
        all_mod_n.append(np.degrees(wrap_quarter(np.radians(head_n))))
        rows.append((kind, len(tr.t), len(fr), math.sqrt(np.mean(pos**2)), pos.max(),
                     math.sqrt(np.mean(head**2)), math.sqrt(np.mean(pos_n**2)), pos_n.max(),
                     math.sqrt(np.mean(head_n**2))))
    pos = np.concatenate(all_pos)
    head = np.concatenate(all_head)
    pos_n = np.concatenate(all_pos_n)
    head_n = np.concatenate(all_head_n)
    fps = frames / seconds
    fps_detect = frames / detect_s
    fps_naive = naive_frames / naive_s
    print(f"rendered in {t_render:.1f} s; tracking on one core (cv2.setNumThreads(1), CPU "
          "affinity 1)\n")
    print(f"{'run':10s} {'frames':>6s} {'tracked':>7s} | {'pos RMS':>7s} {'max':>6s} "
          f"{'head RMS':>8s} | naive: {'pos RMS':>7s} {'max':>6s} {'head RMS':>8s}")
    for r in rows:
        print(f"{r[0]:10s} {r[1]:6d} {r[2]:7d} | {r[3]:6.3f}c {r[4]:5.3f}c {r[5]:7.3f}d | "
              f"       {r[6]:6.3f}c {r[7]:5.3f}c {r[8]:7.3f}d")
    print("  (c = cm, d = deg)\n")
    res_tab = [
        ("position RMS [cm]", "<=", TARGETS["pos_rms_cm"], math.sqrt(np.mean(pos**2)),
         math.sqrt(np.mean(pos_n**2)), "-"),
        ("position max [cm]", "<=", TARGETS["pos_max_cm"], float(pos.max()), float(pos_n.max()),
         f"{PAPER_MAX_CM:g}"),
        ("heading RMS [deg]", "<=", TARGETS["heading_rms_deg"], math.sqrt(np.mean(head**2)),
         math.sqrt(np.mean(head_n**2)), "-"),
        ("frames/s, one core", ">=", TARGETS["fps"], fps, fps_naive, "~10 (camera)"),
    ]
    print(f"{'':22s} {'target':>9s} {'reached':>9s} {'ratio':>7s} {'meets':>6s} | "
          f"{'naive':>9s} {'paper':>12s}")
    ok_all = True
    for name, sense, target, value, naive, paper in res_tab:
        ratio = value / target
        ok = ratio <= 1.0 if sense == "<=" else ratio >= 1.0
        ok_all &= ok
        print(f"{name:22s} {sense}{target:7.2f} {value:9.3f} {ratio:6.2f}x {'yes' if ok else 'NO':>6s}"
              f" | {naive:9.3f} {paper:>12s}")
    print(f"\nvs the paper's 2.5 cm: max position error {pos.max() / PAPER_MAX_CM:.3f}x "
          f"(naive centroid {pos_n.max() / PAPER_MAX_CM:.2f}x); naive / ours: position RMS "
          f"{math.sqrt(np.mean(pos_n**2)) / math.sqrt(np.mean(pos**2)):.1f}x, heading RMS "
          f"{math.sqrt(np.mean(head_n**2)) / math.sqrt(np.mean(head**2)):.1f}x")
    mod_n = np.concatenate(all_mod_n)
    print(f"naive heading RMS ignoring its 90-degree branch slips: "
          f"{math.sqrt(np.mean(mod_n**2)):.2f} deg")
    print(f"speed: {fps:.0f} frames/s end to end (decode + detect), {fps_detect:.0f} "
          f"frames/s detection alone, decoding alone {np.mean(decode):.0f} frames/s")
    print(f"frames: {tracked_total} of {int(frames)} tracked; {occluded} had the marker more "
          f"than 15% hidden, of which {wrong} were tracked (should be 0)")
    if not args.keep:
        for p in work.iterdir():
            p.unlink()
        work.rmdir()
    return 0 if ok_all and wrong == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
