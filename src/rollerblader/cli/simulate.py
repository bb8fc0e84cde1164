"""``rollerblader simulate``, ``rollerblader gaits`` and ``rollerblader equations``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .._validation import ParameterError, RollerbladerError

PLOT_EXT = (".png", ".svg", ".pdf")
ANIM_EXT = (".gif", ".mp4")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate a gait and write its trajectory, summary "
                       "and plots", description="Simulate a built-in gait (see `rollerblader "
                       "gaits`) or a gait TOML file, from rest unless --initial-velocity.")
    p.add_argument("gait", metavar="GAIT_OR_FILE", help="built-in gait name or .toml file")
    p.add_argument("--cycles", type=float, default=1.0, metavar="N",
                   help="number of gait cycles (default 1)")
    p.add_argument("--robot", metavar="FILE", help="robot parameters (TOML); default: the "
                   "reference robot")
    p.add_argument("--formulation", choices=("reduced", "full"), default="reduced",
                   help="reduced (momenta on S_q, the paper's way) or full "
                   "(Lagrange-d'Alembert with multipliers)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="output sampling rate in Hz (default 100)")
    p.add_argument("--initial-velocity", metavar="XI_X,XI_Y,XI_THETA",
                   help="initial body velocity at O, body frame [m/s, m/s, rad/s]")
    p.add_argument("--rtol", type=float, default=None, help="integrator relative tolerance")
    p.add_argument("--out", metavar="CSV", help="write the samples as CSV")
    p.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    p.add_argument("--plot", metavar="PNG|SVG|PDF", help="write the overview figure")
    p.add_argument("--gait-plot", metavar="PNG|SVG|PDF", help="write the gait's timing diagram "
                   "and blade paths relative to the body (as the paper's Fig. 5a-b)")
    p.add_argument("--animate", metavar="GIF|MP4", help="write an animation")
    p.add_argument("--quiet", action="store_true", help="print no summary")
    p.set_defaults(func=cmd_simulate)

    g = sub.add_parser("gaits", help="list the built-in gaits, one line each")
    g.set_defaults(func=cmd_gaits)

    e = sub.add_parser("equations", help="print the reduced equations of a contact mode")
    e.add_argument("--mode", choices=("both", "left", "right", "none"), default="both")
    e.add_argument("--format", choices=("text", "latex"), default="text")
    e.set_defaults(func=cmd_equations)


def _parse_velocity(text: str):
    parts = text.split(",")
    if len(parts) != 3:
        raise ParameterError("--initial-velocity", text, "three numbers XI_X,XI_Y,XI_THETA")
    try:
        return tuple(float(v) for v in parts)
    except ValueError:
        raise ParameterError("--initial-velocity", text,
                             "three numbers XI_X,XI_Y,XI_THETA") from None


def _check_output(flag: str, path: str | None, extensions=None) -> None:
    if path is None:
        return
    p = Path(path)
    if extensions and p.suffix.lower() not in extensions:
        raise ParameterError(flag, path, f"a file ending in {' or '.join(extensions)}")
    if not p.parent.exists() and str(p.parent) not in ("", "."):
        raise ParameterError(flag, path, "a path in an existing folder")


def cmd_simulate(args) -> int:
    from ..gaits import load_gait
    from ..model.robot import Robot
    from ..simulation import simulate

    # Everything is checked before anything runs or is written.
    _check_output("--out", args.out)
    _check_output("--json", args.json)
    _check_output("--plot", args.plot, PLOT_EXT)
    _check_output("--gait-plot", args.gait_plot, PLOT_EXT)
    _check_output("--animate", args.animate, ANIM_EXT)
    robot = Robot.from_toml(args.robot) if args.robot else Robot()
    gait = load_gait(args.gait)
    xi0 = _parse_velocity(args.initial_velocity) if args.initial_velocity else None
    from .._validation import finite

    finite("--cycles", args.cycles, low=0.0, low_open=True, high=1e5)
    finite("--rate", args.rate, low=0.0, low_open=True, high=1e5)
    tol = {}
    if args.rtol is not None:
        tol["rtol"] = finite("--rtol", args.rtol, low=1e-14, high=1e-2)
    res = simulate(robot, gait, cycles=args.cycles, formulation=args.formulation,
                   rate=args.rate, initial_velocity=xi0,
                   progress=sys.stderr.isatty(), **tol)
    if args.out:
        res.save_csv(args.out)
    if args.json:
        res.save_json(args.json)
    if args.plot:
        res.plot(args.plot)
    if args.gait_plot:
        from ..analysis.plots import plot_gait_diagram

        plot_gait_diagram(res, args.gait_plot)
    if args.animate:
        res.animate(args.animate)
    if not args.quiet:
        print(res.text_summary())
        for flag, path in (("csv", args.out), ("json", args.json), ("plot", args.plot),
                           ("gait plot", args.gait_plot), ("animation", args.animate)):
            if path:
                print(f"wrote {flag:<9} {path}")
    return 0


def cmd_gaits(args) -> int:
    from ..gaits import BUILTIN

    width = max(len(n) for n in BUILTIN)
    for name, make in BUILTIN.items():
        g = make()
        print(f"{name:<{width}}  {g.description}")
    return 0


def cmd_equations(args) -> int:
    from ..model.equations import render

    if sys.stderr.isatty():
        print("deriving the equations (SymPy, up to half a minute)...", file=sys.stderr)
    try:
        print(render(args.mode, args.format))
    except ValueError as exc:
        raise RollerbladerError(str(exc)) from None
    return 0
