"""Simulate every built-in gait for a few cycles and plot two of them (runs headless)."""

from pathlib import Path

from rollerblader import Robot
from rollerblader.gaits import gait_names, get_gait
from rollerblader.simulation import simulate

out = Path("example-output")
out.mkdir(exist_ok=True)
robot = Robot()
for name in gait_names():
    res = simulate(robot, get_gait(name), cycles=3)
    x, y, th = res.q[-1, :3]
    print(f"{name:<17} final pose x = {x:+.4f} m, y = {y:+.4f} m, theta = {th:+.4f} rad, "
          f"touchdown loss {res.summary()['energy']['touchdown_loss_per_cycle']:.4f} J/cycle")
    if name in ("symmetric", "gait2"):
        res.plot(out / f"{name}.png")
        res.to_csv(out / f"{name}.csv")
print("plots in", out)
