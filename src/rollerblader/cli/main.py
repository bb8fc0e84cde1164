"""The ``rollerblader`` command: a thin layer over the Python API.

Each group of subcommands lives in its own module with a ``register(subparsers)`` function
that adds its parsers and sets ``func`` on them; ``func(args)`` returns the exit code.
Errors of bad input (:class:`~rollerblader._validation.RollerbladerError`) print one line
on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from .._validation import RollerbladerError

# Subcommand modules, imported in this order; each adds its own subcommands.
COMMAND_MODULES = (
    "rollerblader.cli.simulate",
    "rollerblader.cli.servo",
    "rollerblader.cli.tracking",
    "rollerblader.cli.studio",
)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the usage is one ``-h`` away)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} -h)\n")


# "-0.5,0.1,2" after an option is a value (a list of numbers), not an option
_NEGATIVE_LIST = re.compile(r"^-[0-9.][0-9.eE+-]*(,[-+0-9.eE]*)+$")


def _join_negative_lists(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if (a.startswith("--") and "=" not in a and i + 1 < len(argv)
                and _NEGATIVE_LIST.match(argv[i + 1])):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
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
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(_join_negative_lists(argv))
    try:
        return int(args.func(args) or 0)
    except RollerbladerError as exc:
        print(f"rollerblader {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rollerblader {args.command}: interrupted", file=sys.stderr)
        return 130
    except SystemError as exc:  # Ctrl-C while compiled code was loading
        if isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            print(f"rollerblader {args.command}: interrupted", file=sys.stderr)
            return 130
        raise


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
