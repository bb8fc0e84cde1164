"""``rollerblader teleop`` at the keyboard: a terminal view (curses) of the simulated robot
with the commanded and achieved velocity, driven in real time, one cycle per period.

Keys: up/down (or w/s) change the forward speed by 0.05 m/s, left/right (or a/d) the turn
rate by 0.1 rad/s, space brakes, c coasts, q quits. The arrows are a dead-man's handle:
with no key for 1.5 s (a terminal sends a held key again and again) the robot coasts.
"""

from __future__ import annotations

import curses
import math
import time

import numpy as np

from ..control.teleop import Command, teleoperate

DEAD_MAN = 1.5   # s without a key: coast
SPEED_STEP, TURN_STEP = 0.05, 0.1
MAP_W, MAP_H, MAP_SCALE = 48, 16, 0.1  # characters, metres per character


class _Keys:
    """The keyboard state, read between cycles."""

    def __init__(self, screen, chooser):
        self.screen = screen
        self.v = self.w = 0.0
        self.key = "coast"
        self.last = -math.inf
        self.quit = False
        (x0, x1), (t0, t1) = chooser.range
        self.vmax, self.wmin, self.wmax = x1 / chooser.period, t0 / chooser.period, \
            t1 / chooser.period

    def poll(self, until: float, behind: bool = False) -> None:
        """Read keys until wall time ``until``; with ``behind``, also those already typed
        once it has passed (streaming live to the servos keeps the run behind the clock:
        each cycle takes its period on the line, after the ramp in)."""
        if not behind and time.monotonic() >= until:
            return
        while not self.quit:
            self.screen.timeout(max(0, int(1000 * (until - time.monotonic()))))
            ch = self.screen.getch()
            if ch == -1:
                if time.monotonic() >= until:
                    return
                continue
            now = time.monotonic()
            if ch in (ord("q"), ord("Q")):
                self.quit = True
            elif ch == ord(" "):
                self.key, self.v, self.w = "brake", 0.0, 0.0
            elif ch in (ord("c"), ord("C")):
                self.key = "coast"
            elif ch in (curses.KEY_UP, ord("w")):
                self.v = min(self.vmax, self.v + SPEED_STEP)
                self.key, self.last = "drive", now
            elif ch in (curses.KEY_DOWN, ord("s")):
                self.v = max(0.0, self.v - SPEED_STEP)
                self.key, self.last = "drive", now
            elif ch in (curses.KEY_LEFT, ord("a")):
                self.w = min(self.wmax, self.w + TURN_STEP)
                self.key, self.last = "drive", now
            elif ch in (curses.KEY_RIGHT, ord("d")):
                self.w = max(self.wmin, self.w - TURN_STEP)
                self.key, self.last = "drive", now

    def command(self, t: float) -> Command:
        if self.key == "drive" and time.monotonic() - self.last > DEAD_MAN:
            self.key = "coast"  # the dead-man's handle let go
        return Command(t, self.v, self.w, self.key)


def _draw(screen, trail, pose, cmd, achieved, cycle) -> None:
    screen.erase()
    h, w = screen.getmaxyx()
    lines = [f"rollerblader teleop  cycle {cycle}  (arrows/wasd drive, space brake, "
             "c coast, q quit)",
             f"pose   x {pose[0]:+7.3f} m   y {pose[1]:+7.3f} m   theta {pose[2]:+7.3f} rad",
             f"asked  {cmd.key:<6} v {cmd.v:+.2f} m/s  omega {cmd.omega:+.2f} rad/s",
             f"got    v {achieved[0]:+.2f} m/s  omega {achieved[1]:+.2f} rad/s"]
    for i, line in enumerate(lines):
        if i < h:
            screen.addnstr(i, 0, line, max(1, w - 1))
    top = len(lines) + 1
    grid = [[" "] * MAP_W for _ in range(MAP_H)]

    def cell(x, y):
        cx = int(round((x - pose[0]) / MAP_SCALE)) + MAP_W // 2
        cy = MAP_H // 2 - int(round((y - pose[1]) / (2 * MAP_SCALE)))
        return (cy, cx) if 0 <= cx < MAP_W and 0 <= cy < MAP_H else None

    for x, y in trail[-400:]:
        c = cell(x, y)
        if c:
            grid[c[0]][c[1]] = "."
    arrows = ">^<v"
    grid[MAP_H // 2][MAP_W // 2] = arrows[int(round(pose[2] / (math.pi / 2))) % 4]
    for i, row in enumerate(grid):
        if top + i < h:
            screen.addnstr(top + i, 0, "|" + "".join(row) + "|", max(1, w - 1))
    screen.refresh()


def require_terminal() -> None:
    """Check that the keyboard can drive: standard input and output are a terminal that
    curses knows (``TERM``).

    Raises
    ------
    RollerbladerError
        One line saying what is missing and what to give instead (``--script``).
    """
    import sys

    from .._validation import RollerbladerError

    streams = [name for name, stream in (("input", sys.stdin), ("output", sys.stdout))
               if stream is None or not stream.isatty()]
    if streams:
        raise RollerbladerError(
            f"teleop at the keyboard needs a terminal (standard {' and '.join(streams)} "
            f"{'is' if len(streams) == 1 else 'are'} not one); give --script COMMANDS.csv "
            "to drive from a script")
    try:
        curses.setupterm(fd=sys.stdout.fileno())
    except curses.error as exc:
        raise RollerbladerError(f"teleop at the keyboard needs a terminal curses can draw "
                                f"on ({exc}; is TERM set?); give --script COMMANDS.csv to "
                                "drive from a script") from None


def drive_with_keyboard(chooser, plant, duration: float | None):
    """Drive ``plant`` from the keyboard until q (or ``duration`` seconds of robot time).

    Parameters
    ----------
    chooser : GaitChooser
        The family's gaits.
    plant : SimulatedPlant or MirroredPlant
        The robot (a MirroredPlant also streams each cycle to the servos).
    duration : float or None
        Most robot time [s]; None: until q (at most 10,000 cycles).
    """
    T = chooser.period
    limit = 10_000 * T if duration is None else duration
    live = hasattr(plant, "servos")  # each cycle streamed to the servos as it is chosen

    def run(screen):
        curses.curs_set(0)
        screen.keypad(True)
        keys = _Keys(screen, chooser)
        trail: list[tuple[float, float]] = []
        state = {"achieved": np.zeros(2), "cmd": Command(0.0, 0.0, 0.0, "coast")}
        wall0 = time.monotonic()

        def commands(t):
            keys.poll(wall0 + t, live)  # real time: a cycle per period
            if keys.quit:
                raise _Quit
            state["cmd"] = keys.command(t)
            return state["cmd"]

        def on_cycle(k, pose, cmd, ach, traj):
            trail.extend(map(tuple, traj.q[:, :2]))
            state["achieved"] = ach
            _draw(screen, trail, pose, cmd, ach, k + 1)

        _draw(screen, trail, plant.state.pose, state["cmd"], state["achieved"], 0)
        return teleoperate(commands, chooser, plant, duration=limit, on_cycle=on_cycle,
                           stop=_Quit)

    return curses.wrapper(run)


class _Quit(Exception):
    """q was pressed."""
