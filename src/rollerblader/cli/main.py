"""The ``rollerblader`` command: a thin layer over the Python API.

Each group of subcommands lives in its own module with a ``register(subparsers)`` function
that adds its parsers and sets ``func`` on them; ``func(args)`` returns the exit code.
Errors of bad input (:class:`~rollerblader._validation.RollerbladerError`) print one line
on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .._validation import RollerbladerError

# Subcommand modules, imported in this order; each adds its own subcommands.
COMMAND_MODULES = (
    "rollerblader.cli.simulate",
    "rollerblader.cli.servo",
    "rollerblader.cli.tracking",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rollerblader",
        description="Model, simulate, drive and track the ROLLERBLADER robot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.startswith("rollerblader"):
                continue  # that part of the package is not there (yet)
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except RollerbladerError as exc:
        print(f"rollerblader {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rollerblader {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
