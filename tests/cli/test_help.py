"""Every command documents itself: a description, and a help text for every option that
shows its default where it has one; --version; no abbreviated options; a mistyped option
is reported by the subcommand that got it, with its usage."""

import argparse
import re

import pytest

from rollerblader import __version__
from rollerblader.cli.main import build_parser, main


def _walk(parser, path=()):
    """(command path, parser) for the top parser and every subcommand, recursively."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, path + (name,))


PARSERS = list(_walk(build_parser()))
SUBCOMMANDS = [(p, sub) for p, sub in PARSERS if p]


def test_the_walk_finds_every_command_group():
    names = {p[0] for p, _ in SUBCOMMANDS}
    assert {"simulate", "gaits", "equations", "servo", "calibrate", "track", "render",
            "compare"} <= names
    assert ("servo", "emulate") in {p for p, _ in SUBCOMMANDS}


@pytest.mark.parametrize("path, parser", SUBCOMMANDS, ids=[" ".join(p) for p, _ in SUBCOMMANDS])
def test_every_subcommand_has_a_description(path, parser):
    assert parser.description and len(parser.description) > 20, path


def _options(parser):
    for action in parser._actions:
        if action.option_strings and not isinstance(action, (argparse._HelpAction,
                                                             argparse._VersionAction)):
            yield action


@pytest.mark.parametrize("path, parser", SUBCOMMANDS, ids=[" ".join(p) for p, _ in SUBCOMMANDS])
def test_every_option_has_help_showing_its_default(path, parser):
    text = " ".join(parser.format_help().split())  # help as printed, rewrapped
    for action in _options(parser):
        assert action.help and action.help != argparse.SUPPRESS, (path, action.dest)
        d = action.default
        if d is None or d is False or d == argparse.SUPPRESS or d == []:
            continue
        shown = " ".join(parser._get_formatter()._expand_help(action).split())
        assert shown in text, (path, action.dest)
        # the default as the user would type it: 1.0 may be written 1, 0.08 as is
        forms = {str(d), repr(d)}
        if isinstance(d, float):
            forms.add(f"{d:g}")
        if d == ".":
            forms.add("the current folder")
        assert any(re.search(rf"default:? {re.escape(f)}(?![\w.])", shown) for f in forms), \
            (path, action.option_strings[0], shown)


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"rollerblader {__version__}"
    with pytest.raises(SystemExit) as exc:  # the parser's own --version says the same
        main(["--version", "--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"rollerblader {__version__}"


@pytest.mark.parametrize("argv", [["--version"], ["--help"]])
def test_version_and_help_load_no_numerical_library(argv):
    """They start fast because they import neither NumPy, SciPy, Matplotlib nor Numba
    (the start-up time itself is benchmarks/bench_startup.py's)."""
    import subprocess
    import sys

    code = ("import sys\nfrom rollerblader.cli.main import main\n"
            f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            "heavy = sorted(m for m in ('numpy', 'scipy', 'matplotlib', 'numba', 'sympy') "
            "if m in sys.modules)\nprint('HEAVY', heavy, file=sys.stderr)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "HEAVY []" in proc.stderr, proc.stderr


@pytest.mark.parametrize("argv, sub, suggestion", [
    (["simulate", "symmetric", "--cyclez", "3"], "rollerblader simulate", "--cycles"),
    (["servo", "play", "gait1", "--dry-run", "--cycle", "2"], "rollerblader servo play",
     "--cycles"),
    (["compare", "a.csv", "b.csv", "--plott", "x.png"], "rollerblader compare", "--plot"),
])
def test_a_mistyped_option_is_reported_by_its_subcommand_with_usage(capsys, argv, sub,
                                                                    suggestion):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: {sub} ")
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"{sub}: error: unknown option {argv[-2]}")
    assert f"did you mean {suggestion}?" in last


@pytest.mark.parametrize("argv", [
    ["simulate", "symmetric", "--cyc", "3"],  # argparse would take this for --cycles
    ["simulate", "symmetric", "--qui"],
    ["servo", "check", "gait1", "--volt", "6"],
])
def test_abbreviated_options_are_refused(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "unknown option" in capsys.readouterr().err
