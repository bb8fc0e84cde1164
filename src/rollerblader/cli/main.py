"""The ``rollerblader`` command: a thin layer over the Python API.

Each group of subcommands lives in its own module with a ``register(subparsers)`` function
that adds its parsers and sets ``func`` on them; ``func(args)`` returns the exit code.
Errors of bad input (:class:`~rollerblader._validation.RollerbladerError`) print one line
on stderr and exit with status 2; Ctrl-C exits with status 130.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import re
import sys

from .._validation import ParameterError, RollerbladerError

PROG = "rollerblader"

# Subcommand modules, imported in this order; each adds its own subcommands. For a module
# that needs an optional extra: the commands it adds and the extra, so that the commands
# still exist (and say what to install) when a third-party package of the extra is missing.
COMMAND_MODULES: dict[str, tuple[tuple[str, ...], str | None]] = {
    "rollerblader.cli.simulate": (("simulate", "gaits", "equations"), None),
    "rollerblader.cli.servo": (("servo",), "hardware"),
    "rollerblader.cli.tracking": (("calibrate", "track", "render", "compare"), "tracking"),
    "rollerblader.cli.studio": (("studio",), "studio"),
    "rollerblader.cli.sweep": (("sweep", "sweep-plot"), "sweep"),
    "rollerblader.cli.geometry": (("connection",), None),
    "rollerblader.cli.fitting": (("fit",), None),
    "rollerblader.cli.synthesis": (("synthesize", "synthesize-family"), None),
    "rollerblader.cli.control": (("plan", "follow", "teleop"), None),
}


class HelpFormatter(argparse.HelpFormatter):
    """Shows an option's default when it has a meaningful one and its help does not."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        d = action.default
        if "default" not in text and action.option_strings \
                and not (d is None or d is False or d == argparse.SUPPRESS
                         or (isinstance(d, (list, tuple)) and not d)):
            text += " (default: %(default)s)"
        return text


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors, no abbreviated options, options' defaults in their
    help, and unknown options reported by the subcommand that got them (with its usage)."""

    def __init__(self, *args, **kwargs):
        kwargs["allow_abbrev"] = False
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} -h)\n")

    def parse_known_args(self, args=None, namespace=None):
        ns, extras = super().parse_known_args(args, namespace)
        if extras and self.prog != PROG and not self._subparsers:
            self._unrecognized(extras)
        return ns, extras

    def _unrecognized(self, extras: list[str]):
        known = [s for a in self._actions for s in a.option_strings]
        first = extras[0]
        if first.startswith("-"):
            extras = [first]
        hint = ""
        if first.startswith("-"):
            close = difflib.get_close_matches(first.split("=")[0], known, n=1, cutoff=0.6)
            if close:
                hint = f"; did you mean {close[0]}?"
        what = "unknown option" if first.startswith("-") else "unexpected argument"
        self.exit(2, f"{self.format_usage()}{self.prog}: error: {what} "
                     f"{' '.join(extras)}{hint} (see {self.prog} -h)\n")


# "-0.5,0.1,2" or "-0.6:0.6,0.2:0.5" after an option is a value (numbers), not an option
_NEGATIVE_LIST = re.compile(r"^-[0-9.][0-9.eE+-]*([,:][-+0-9.eE]*)+$")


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


def _missing_extra(sub, names: tuple[str, ...], extra: str, missing: str) -> None:
    """Commands whose module needs a third-party package that is not installed: they
    exist, and say which extra to install."""
    text = (f"needs the optional '{extra}' extra (the Python package {missing!r} is not "
            f"installed): pip install 'rollerblader[{extra}]'")

    def run(args):
        raise RollerbladerError(text)

    for name in names:
        p = sub.add_parser(name, help=f"(not installed: {text})", description=text)
        p.set_defaults(func=run)
        # whatever follows the command is ignored: the command cannot run anyway
        p.parse_known_args = (lambda args=None, namespace=None, _p=p:
                              _Parser.parse_known_args(_p, [], namespace))


def build_parser() -> argparse.ArgumentParser:
    """The ``rollerblader`` argument parser with every command group.

    Raises
    ------
    ImportError
        A module of the package itself fails to import (a bug, never hidden); only a
        missing third-party package of an optional extra is tolerated, and the commands
        that need it then say which extra to install.
    """
    from .. import __version__

    parser = _Parser(
        prog=PROG,
        description="Model, simulate, drive and track the ROLLERBLADER robot "
                    "(Chitta, Heger and Kumar, ICRA 2004).")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (commands, extra) in COMMAND_MODULES.items():
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if extra is None or not exc.name or exc.name.split(".")[0] == "rollerblader":
                raise
            _missing_extra(sub, commands, extra, exc.name)
            continue
        module.register(sub)
    return parser


_API_FIELD = re.compile(r"^[a-z][a-z0-9_]*(\.[a-z][a-z0-9_]*)*$")


def _command_parser(parser: argparse.ArgumentParser, argv: list[str]):
    """The (sub)parser that handled ``argv`` (``servo play`` -> the play parser)."""
    current = parser
    for token in argv:
        subs = [a for a in current._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            break
        if token in subs[0].choices:
            current = subs[0].choices[token]
    return current


def as_flag(error: ParameterError, parser: argparse.ArgumentParser) -> ParameterError:
    """``error`` about an API field (``tracker.max_speed``, ``marker.side``, ``cycles``)
    renamed to the option of ``parser`` that sets it (``--max-speed``, ``--marker-side``,
    ``--cycles``), so that the limits live in the API alone; unchanged when no option
    matches, or when the field is one of a file's (its name has the file's name).

    Parameters
    ----------
    error : ParameterError
        The API's error.
    parser : argparse.ArgumentParser
        The (sub)command's parser.
    """
    if not _API_FIELD.match(error.field):
        return error
    options = {s for a in parser._actions for s in a.option_strings}
    parts = error.field.split(".")
    for candidate in ("-".join(parts[-2:]), parts[-1]):
        flag = "--" + candidate.replace("_", "-")
        if flag in options:
            return error.renamed(flag)
    return error


def _interrupted(command: str) -> int:
    print(f"{PROG} {command}: interrupted", file=sys.stderr)
    return 130


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is so that every output is cleaned up as after
    Ctrl-C (commands with their own SIGTERM handling, such as ``servo play``, replace it)."""


def _raise_terminated(signum, frame) -> None:
    raise Terminated()


def _terminate_as_interrupt() -> None:
    """Make SIGTERM unwind like Ctrl-C (only in the main thread, and only where nobody has
    set a handler of their own)."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread() and \
            signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
        signal.signal(signal.SIGTERM, _raise_terminated)


def _stopped(command: str, exc: KeyboardInterrupt) -> int:
    """The exit status (and one line) for Ctrl-C (130) or SIGTERM (143)."""
    if isinstance(exc, Terminated):
        print(f"rollerblader {command}: terminated", file=sys.stderr)
        return 143
    return _interrupted(command)


def main(argv: list[str] | None = None) -> int:
    """Run the ``rollerblader`` command with ``argv`` (default: ``sys.argv[1:]``).

    Parameters
    ----------
    argv : list of str, optional
        The arguments.

    Returns
    -------
    int
        The exit status: 0 done, 1 a failure the command reports (e.g. a lost link),
        2 bad input, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
    """
    if argv is None:  # the command line itself (not a test or a program calling main)
        from .. import _numba_cache

        _numba_cache.REPORT = True  # a first run says how long its compilation took
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv == ["--version"]:  # at once: the version needs no command module
        from .. import __version__

        print(f"{PROG} {__version__}")
        return 0
    _terminate_as_interrupt()
    try:
        parser = build_parser()
        args = parser.parse_args(_join_negative_lists(argv))
    except KeyboardInterrupt:
        return _interrupted(argv[0] if argv else "")
    try:
        code = int(args.func(args) or 0)
        if code == 0:  # after the command's own output, never after an error's line
            from .._numba_cache import report_compile_time

            report_compile_time()
        return code
    except RollerbladerError as exc:
        command = _command_parser(parser, argv)  # e.g. "rollerblader servo play"
        if isinstance(exc, ParameterError):
            exc = as_flag(exc, command)
        print(f"{command.prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        return _stopped(args.command, exc)
    except SystemError as exc:  # Ctrl-C or SIGTERM while compiled code was loading
        cause = exc.__cause__ or exc.__context__
        if isinstance(cause, KeyboardInterrupt):
            return _stopped(args.command, cause)
        raise
    except BrokenPipeError:  # the reader of standard output (head, less) has gone
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
