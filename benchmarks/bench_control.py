"""Open loop against closed loop on a plant unlike the model (issue 11's benchmark).

    python benchmarks/bench_control.py [--cycles N]

The plant: platform 30 % heavier, blades 30 % lighter, left leg 15 % weak; the model: the
reference robot (the shipped family's). Two tasks:

* a circle of radius 1 m: open loop plays the family's gait for (0.15 m, 0.15 rad) per
  cycle, which on the model runs round that circle; closed loop follows it
  (``follow_path``). Cross-track error RMS and max over the cycles [cm].
* a goal 1.5 m ahead and 0.5 m left: open loop plays ``plan_motion``'s sequence; closed
  loop follows the straight line from the start to the goal until within 3 cm. Distance
  to the goal at the end [cm] and cycles taken.

Printed side by side, with the ratio open / closed (above 1: the loop helps).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from rollerblader.control import Circle, GaitChooser, Polyline, SimulatedPlant, follow_path
from rollerblader.control.defaults import default_family
from rollerblader.control.plan import plan_motion
from rollerblader.model.robot import Robot

PLANT = Robot(M=3.9, Ic=0.052, m=0.35 * 0.7)
GAIN = (0.85, 1.0)


def circle(chooser, cycles):
    path = Circle(1.0)
    gait, _, _ = chooser.gait(0.15, 0.15)
    plant = SimulatedPlant(robot=PLANT, leg_gain=GAIN)
    ct = [0.0]
    for _ in range(cycles):
        plant.step(gait)
        ct.append(path.project(*plant.state.pose[:2]).cross_track)
    t0 = time.perf_counter()
    closed = follow_path(path, chooser, SimulatedPlant(robot=PLANT, leg_gain=GAIN),
                         cycles=cycles)
    wall = time.perf_counter() - t0
    return np.abs(ct), np.abs(closed.cross_track), wall


def goal(chooser, fam, cycles):
    target = np.array([1.5, 0.5, 0.0])
    plan = plan_motion(target, fam)
    plant = SimulatedPlant(robot=PLANT, leg_gain=GAIN)
    for _, _, n, g in plan.legs:
        for _ in range(n):
            plant.step(g)
    open_gap = float(np.hypot(*(plant.state.pose[:2] - target[:2])))
    closed = follow_path(Polyline(np.array([[0.0, 0.0], target[:2]])), chooser,
                         SimulatedPlant(robot=PLANT, leg_gain=GAIN), cycles=cycles)
    closed_gap = float(np.hypot(*(closed.cycle_pose[-1, :2] - target[:2])))
    return open_gap, plan.cycles, closed_gap, len(closed.commands), closed.reached


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=40, help="cycles of the circle")
    args = ap.parse_args()
    fam = default_family()
    chooser = GaitChooser(fam)
    o, c, wall = circle(chooser, args.cycles)
    print(f"circle R = 1 m, {args.cycles} cycles, plant: M x1.3, m x0.7, left leg x0.85")
    print(f"{'':<24}{'open loop':>12}{'closed loop':>14}{'open/closed':>14}")
    for name, f in (("cross-track RMS [cm]", lambda a: math.sqrt(np.mean(a ** 2))),
                    ("cross-track max [cm]", np.max)):
        a, b = 100 * f(o), 100 * f(c)
        print(f"{name:<24}{a:>12.2f}{b:>14.2f}{a / b:>14.1f}")
    print(f"(closed loop: {wall:.1f} s of wall time for {args.cycles} cycles)")
    og, on, cg, cn, reached = goal(chooser, fam, 30)
    print("goal (1.5 m, 0.5 m): distance left at the end")
    print(f"{'':<24}{'open loop':>12}{'closed loop':>14}{'open/closed':>14}")
    print(f"{'gap [cm]':<24}{100 * og:>12.2f}{100 * cg:>14.2f}{og / max(cg, 1e-9):>14.1f}")
    print(f"{'cycles':<24}{on:>12d}{cn:>14d}   (closed loop reached: {reached})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
