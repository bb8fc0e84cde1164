"""Fixtures of the fitting tests: the CLI run in-process (synthetic experiments are in
fitting_data.py, a module of its own: every test folder has a conftest, so ``from
conftest import`` would find another folder's)."""

from __future__ import annotations

import pytest

from rollerblader.cli.main import main


@pytest.fixture
def cli(capsys, monkeypatch, tmp_path):
    """``cli(*argv)`` -> (exit status, stdout, stderr), run in ``tmp_path``."""
    monkeypatch.chdir(tmp_path)

    def run(*argv):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse errors
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run
