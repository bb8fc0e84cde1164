"""``rollerblader connection``: the two-blade connection over a slice of shape space."""

from __future__ import annotations

import argparse
import json
import sys

from .._io import Outputs
from .._validation import ParameterError, user_names

PLOT_EXT = (".png", ".svg", ".pdf")
JSON_EXT = (".json",)

# The API's field names -> the flags that set them
FLAGS = {"vary": "--vary", "at": "--at", "grid": "--grid", "range.u": "--range",
         "range.v": "--range",
         **{f"at.{n}": f"--at {n}" for n in ("gamma1", "d1", "gamma2", "d2")},
         **{f"range.{a}.{e}": f"--range ({a} {e})" for a in "uv" for e in ("low", "high")}}


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``connection`` to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser(
        "connection", help="the two-blade connection, momentum term and height functions "
                           "over a 2-D slice of shape space",
        description="With both blades down, evaluate on a grid over two shape variables "
                    "(the other two fixed) the local connection A as three vector fields "
                    "(xi_x, xi_y, xi_theta), the momentum term's coefficient and the height "
                    "functions (docs/geometry.md). Singular configurations (axle lines "
                    "coincide) are marked. Prints a summary.")
    p.add_argument("--vary", required=True, metavar="U,V",
                   help="the two varied shape variables, e.g. gamma1,gamma2")
    p.add_argument("--at", required=True, metavar="NAME=VALUE,NAME=VALUE",
                   help="values of the two other variables [rad or m], e.g. d1=0.345,d2=0.345")
    p.add_argument("--range", metavar="ULOW:UHIGH,VLOW:VHIGH",
                   help="grid ranges, e.g. -0.6:0.6,0.2:0.5 "
                   "(default -1.2:1.2 for a gamma, 0.2:0.5 for a d)")
    p.add_argument("--grid", type=int, default=21, metavar="N",
                   help="points per axis, an integer in [3, 201] (default 21)")
    p.add_argument("--robot", metavar="FILE", help="robot parameters (TOML) (default: the "
                   "reference robot)")
    p.add_argument("--out", metavar="PNG|SVG|PDF", help="write the fields' figure "
                   "(default: none)")
    p.add_argument("--json", metavar="FILE", help="write the fields as JSON (.json, or - for "
                   "standard output) (default: none)")
    p.add_argument("--loop", metavar="U0,V0,AU,AV",
                   help="also compare the estimate of a sinusoidal loop u = U0 + AU sin(2 pi t), "
                   "v = V0 + AV cos(2 pi t) with the exact simulated displacement at 1, 1/2, "
                   "1/4 and 1/8 of its amplitude (a table; the loop is drawn on --out) "
                   "(default: none)")
    p.add_argument("--loop-plot", metavar="PNG|SVG|PDF", help="with --loop, write the "
                   "estimate against the exact displacement (default: none)")
    p.set_defaults(func=cmd_connection)


def _parse_at(text: str) -> tuple[tuple[str, float], ...]:
    out = []
    for part in text.split(","):
        name, eq, value = part.partition("=")
        try:
            if not eq:
                raise ValueError
            out.append((name.strip(), float(value)))
        except ValueError:
            raise ParameterError("--at", text, "NAME=VALUE pairs separated by commas, e.g. "
                                 "d1=0.345,d2=0.345") from None
    return tuple(out)


def cmd_connection(args) -> int:
    """Run ``rollerblader connection``: evaluate and write the fields of a slice.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    import numpy as np

    from ..geometry import ShapeSlice, connection_fields
    from ..geometry.connection import slice_ranges
    from ..model.robot import Robot

    with Outputs() as outs:
        inputs = [args.robot] if args.robot else []
        plot = outs.add("--out", args.out, PLOT_EXT, inputs=inputs)
        if args.loop_plot and not args.loop:
            raise ParameterError("--loop-plot", args.loop_plot, "--loop as well")
        loop_plot = outs.add("--loop-plot", args.loop_plot, PLOT_EXT, inputs=inputs)
        jsn = outs.add("--json", args.json, JSON_EXT, stdout=True, inputs=inputs)
        robot = Robot.from_toml(args.robot) if args.robot else Robot()
        with user_names(FLAGS):
            sl = ShapeSlice(tuple(s.strip() for s in args.vary.split(",")), _parse_at(args.at))
            ur, vr = slice_ranges(args.range, sl.vary, "--range")
            fields = connection_fields(robot, sl, ur, vr, args.grid)
        loops, rows = [], []
        if args.loop:
            from ..geometry import SinusoidalLoop, compare_with_simulation
            from ..geometry.height import table

            try:
                u0, v0, au, av = (float(x) for x in args.loop.split(","))
            except ValueError:
                raise ParameterError("--loop", args.loop, "four numbers U0,V0,AU,AV") from None
            try:
                loops = [SinusoidalLoop(sl, (u0, v0), (au, av))]
                rows = compare_with_simulation(robot, loops[0], (1.0, 0.5, 0.25, 0.125))
            except ParameterError as exc:
                raise ParameterError("--loop", args.loop, f"a loop inside the ranges "
                                     f"({exc.field}: {exc.allowed})") from None
            if loop_plot:
                from ..geometry.plots import plot_estimate

                plot_estimate(rows, loop_plot)
        if plot:
            from ..geometry.plots import plot_fields

            plot_fields(fields, plot, loops)
        if jsn:
            with open(jsn, "w") as f:
                json.dump(fields.to_dict(), f, allow_nan=False)
    lines = [f"connection over ({sl.vary[0]}, {sl.vary[1]}) at "
             + ", ".join(f"{n} = {x:g}" for n, x in sl.fixed)
             + f": {args.grid} x {args.grid} points, {int(fields.singular.sum())} singular"]
    for k, name in enumerate(("xi_x", "xi_y", "xi_theta")):
        h = fields.height[k]
        fin = h[np.isfinite(h)]
        if fin.size:
            lines.append(f"  height {name}: min {fin.min():.4g}, max {fin.max():.4g}")
    if rows:
        lines.append(table(rows))
    report = outs.report({"--out": "figure", "--json": "json", "--loop-plot": "loop plot"})
    text = "\n".join(lines) + ("\n" + report if report else "")
    print(text, file=sys.stderr if outs.uses_stdout else sys.stdout)
    return 0


def __getattr__(name: str):
    """The connection's default range, as the command reads it (``DEFAULT_RANGE``), from
    the geometry package on first use: it loads NumPy, which ``rollerblader --help``
    does not need."""
    if name == "DEFAULT_RANGE":
        from ..geometry.connection import DEFAULT_RANGE

        return DEFAULT_RANGE
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
