"""The docs' lists of gaits and commands are the code's: the tutorial's and cli.md's
built-in gaits, cli.md's table of commands (every subcommand, ``servo``'s included), and
the README's main command writes its plot where git ignores it."""

from __future__ import annotations

import argparse
import ast
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from rollerblader.cli.main import build_parser
from rollerblader.gaits import BUILTIN, gait_names

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def _blocks(text: str) -> list[tuple[str, str]]:
    """The fenced blocks of a Markdown text: (language, body), in order."""
    return re.findall(r"^```(\w*)\n(.*?)^```$", text, re.S | re.M)


def code_commands() -> list[str]:
    """Every command of the ``rollerblader`` parser, a group's as ``group sub``."""
    def subs(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
        acts = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        return dict(acts[0].choices) if acts else {}

    names = []
    for name, p in subs(build_parser()).items():
        inner = subs(p)
        names += [f"{name} {s}" for s in inner] if inner else [name]
    return names


def test_the_tutorials_list_of_gaits_is_the_codes():
    blocks = _blocks((DOCS / "tutorial.md").read_text())
    k = next(i for i, (lang, body) in enumerate(blocks)
             if lang == "python" and "print(gait_names())" in body)
    lang, output = blocks[k + 1]  # what the example printed
    assert lang == "text"
    assert ast.literal_eval(output.splitlines()[0]) == gait_names()


def test_cli_mds_list_of_gaits_is_the_codes():
    block = next(body for _, body in _blocks((DOCS / "cli.md").read_text())
                 if body.startswith("$ rollerblader gaits\n"))
    assert [line.split()[0] for line in block.splitlines()[1:]] == list(BUILTIN)


def test_cli_mds_table_of_commands_is_the_codes():
    text = (DOCS / "cli.md").read_text()
    table = re.search(r"^\| command \| what it does \|\n\|---\|---\|\n((?:\|.*\n)+)", text,
                      re.M).group(1)
    listed = [re.match(r"\| \[`([^`]+)`\]", row).group(1) for row in table.splitlines()]
    assert sorted(listed) == sorted(code_commands() + ["--version"])
    for name in listed:  # and each has its section
        assert re.search(rf"^##+ rollerblader {re.escape(name)}$", text, re.M), name


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="not a git checkout")
def test_the_readmes_main_command_writes_where_git_ignores():
    readme = (ROOT / "README.md").read_text()
    main = next(line for line in readme.splitlines() if "rollerblader simulate" in line
                and line.startswith("python3 -m venv"))
    plot = re.search(r"--plot (\S+)", main).group(1)
    proc = subprocess.run(["git", "check-ignore", "-q", plot], cwd=ROOT)
    assert proc.returncode == 0, f"{plot} (the README's main command's plot) is not ignored"
