"""``rollerblader sweep`` and ``rollerblader sweep-plot`` (docs/sweeps.md)."""

from __future__ import annotations

import argparse
import sys

from .._validation import ParameterError, RollerbladerError

# third-party packages the sweep commands need (the 'sweep' extra)
_NEEDS = ("distributed", "pyarrow", "pandas")


def _check_extra() -> None:
    import importlib.util

    for name in _NEEDS:
        if importlib.util.find_spec(name) is None:
            raise RollerbladerError(f"needs the optional 'sweep' extra (the Python package "
                                    f"{name!r} is not installed): pip install "
                                    "'rollerblader[sweep]'")


def _positive_int(flag: str):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"got {text!r}, expected a whole number >= 1") \
                from None
        if v < 1:
            raise argparse.ArgumentTypeError(f"got {v}, expected a whole number >= 1")
        return v
    parse.__name__ = flag
    return parse


def register(sub: argparse._SubParsersAction) -> None:
    """Add the sweep commands to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser(
        "sweep", help="run a study over gait and robot parameters on Dask",
        description="Simulate every run of a sweep spec (a [grid] or a seeded [sample] over "
        "parameters of a gait file and a robot file) in parallel on Dask, writing one "
        "Parquet row per run to DIR as chunks finish (see docs/sweeps.md).")
    p.add_argument("spec", metavar="SPEC.toml", help="the sweep spec (TOML)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (created; its parent must exist; must be new or "
                   "empty unless --resume)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="address of an existing Dask scheduler (default: start a "
                   "LocalCluster on this machine)")
    p.add_argument("--workers", type=_positive_int("--workers"), metavar="N",
                   help="LocalCluster worker processes, >= 1 (default: the number of cores;"
                   " not with --scheduler, whose cluster has its own)")
    p.add_argument("--chunk-size", type=_positive_int("--chunk-size"), metavar="N",
                   help="runs per Dask task, >= 1 (default: about 16 tasks per worker, at "
                   "most 64 runs each)")
    p.add_argument("--resume", action="store_true",
                   help="continue the sweep already in DIR (same spec), skipping the runs "
                   "it holds (default: off)")
    p.add_argument("--trajectories", action="store_true",
                   help="also write each run's samples to DIR/_trajectories/KEY.parquet "
                   "(default: off)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar and no summary (default: both, the bar on a "
                   "terminal only)")
    p.set_defaults(func=cmd_sweep)

    q = sub.add_parser(
        "sweep-plot", help="plot a sweep: a heat map over two parameters or a line over one",
        description="Plot a column of a sweep's rows over its varied parameters: a heat map "
        "over --x and --y (scattered points for a [sample] sweep), or a line over --x; "
        "failed runs are drawn as crosses (hatched cells on a heat map).")
    q.add_argument("dir", metavar="DIR", help="a sweep's output folder")
    q.add_argument("--x", metavar="PATH",
                   help="parameter on the horizontal axis (default: the first varied one)")
    q.add_argument("--y", metavar="PATH",
                   help="parameter on the vertical axis (default: the second varied one, "
                   "if any; a line plot when there is none)")
    q.add_argument("--color", default="dx_per_cycle", metavar="COLUMN",
                   help="column to show (default dx_per_cycle; any figure column: final_x, "
                   "final_y, final_theta, dx_per_cycle, dy_per_cycle, dtheta_per_cycle, "
                   "settled_dx, settled_dy, settled_dtheta, energy_final, "
                   "max_constraint_residual, wall_s)")
    q.add_argument("--at", action="append", default=[], metavar="PATH=VALUE",
                   help="hold another varied parameter of a grid at VALUE (the nearest "
                   "grid value); repeatable (default: none, required when the grid varies "
                   "more parameters than are plotted)")
    q.add_argument("--line", action="store_true",
                   help="a line plot over --x even when the sweep varies two parameters "
                   "(one line per value of --y; default: off)")
    q.add_argument("--size", default="800x600", metavar="WxH",
                   help="image size in pixels, each 100..4000 (default 800x600)")
    q.add_argument("--out", required=True, metavar="PNG|SVG|PDF", help="the figure file")
    q.set_defaults(func=cmd_sweep_plot)


def cmd_sweep(args) -> int:
    """Run ``rollerblader sweep``: run a parameter sweep.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    _check_extra()
    from ..parallel import start_forkserver, stop_forkserver
    from ..sweep.spec import load_spec

    if args.workers is not None and args.scheduler is not None:
        raise ParameterError("--workers", args.workers, "no --workers with --scheduler (that "
                             "cluster has its own workers)")
    if args.scheduler is None:
        start_forkserver()  # the workers' kernels load while the spec is read
    try:
        return _sweep(args, load_spec(args.spec))
    finally:
        stop_forkserver()  # at once: its own exit would hold a pipe reader ~1.5 s longer


def _sweep(args, spec) -> int:
    """The body of :func:`cmd_sweep` once the spec is read."""
    from ..parallel import ClusterError, EngineOptions
    from ..sweep.run import run_sweep
    from ..sweep.store import SweepStore

    options = EngineOptions(scheduler=args.scheduler, workers=args.workers,
                            chunk_size=args.chunk_size,
                            progress=False if args.quiet else sys.stderr.isatty())
    try:
        report = run_sweep(spec, args.out, options=options, resume=args.resume,
                           trajectories=args.trajectories)
    except KeyboardInterrupt:
        try:
            done = len(SweepStore(args.out, spec.paths).done_keys())
        except Exception:  # noqa: BLE001 - the count is a courtesy
            done = None
        where = f"{done} of {spec.n_runs} runs" if done is not None else "the finished runs"
        print(f"rollerblader sweep: interrupted; {where} are in {args.out}; continue with "
              "--resume", file=sys.stderr)
        return 130
    except ClusterError as exc:  # one line, as a lost link: exit 1
        print(f"rollerblader sweep: {exc}", file=sys.stderr)
        return 1
    if not args.quiet:
        skipped = f", {report.skipped} already in {args.out}" if report.skipped else ""
        print(f"sweep: {report.runs} runs ({report.ok} ok, {report.failed} failed"
              f"{skipped}); {report.simulated_s:.6g} simulated s in {report.wall_s:.3g} s "
              f"wall: {report.throughput:.4g} simulated s per wall s; rows in {args.out}")
    return 0


def _parse_size(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    try:
        w, h = (int(v) for v in parts)
    except ValueError:
        raise ParameterError("--size", text, "WxH in pixels, e.g. 800x600") from None
    for v in (w, h):
        if not 100 <= v <= 4000:
            raise ParameterError("--size", text, "WxH with each of W, H in 100..4000")
    return w, h


def cmd_sweep_plot(args) -> int:
    """Run ``rollerblader sweep-plot``: plot a sweep's results.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    _check_extra()
    from ..sweep.plot import plot_sweep

    size = _parse_size(args.size)
    at = {}
    for item in args.at:
        path, sep, value = item.partition("=")
        try:
            at[path] = float(value)
        except ValueError:
            raise ParameterError("--at", item, "PATH=VALUE with a number VALUE") from None
        if not sep or not path:
            raise ParameterError("--at", item, "PATH=VALUE")
    plot_sweep(args.dir, args.out, x=args.x, y=args.y, color=args.color, at=at,
               line=args.line, size=size)
    return 0
