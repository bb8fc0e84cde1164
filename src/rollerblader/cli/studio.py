"""``rollerblader studio``: the gait studio, a local web page (docs/studio.md)."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``studio`` to the ``rollerblader`` command.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``rollerblader`` command's subparsers.
    """
    p = sub.add_parser("studio", help="serve the gait studio, a local web page to design, "
                       "watch and drive gaits", description="Serve the gait studio on "
                       "http://HOST:PORT/ until Ctrl-C. It reads and writes gait files only "
                       "inside DIR; it has no authentication, so it listens on 127.0.0.1 "
                       "unless --host says otherwise.")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default "
                   "127.0.0.1; another one prints a warning)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000; 0 picks "
                   "a free one)")
    p.add_argument("--open", action="store_true", help="open the page in the default browser")
    p.add_argument("--dir", default=".", metavar="DIR", help="folder of gait files to load "
                   "and save (default: the current folder)")
    p.set_defaults(func=cmd_studio)


def cmd_studio(args) -> int:
    """Run ``rollerblader studio``: serve the gait studio until Ctrl-C.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    """
    try:
        from ..studio import serve
    except ModuleNotFoundError as exc:  # the studio extra is not installed
        from .._validation import RollerbladerError

        raise RollerbladerError(f"the studio needs {exc.name}: pip install "
                                "'rollerblader[studio]'") from None
    serve(args.dir, args.host, args.port, open_browser=args.open)
    return 0
