"""Test configuration: headless plotting, the package's own data only, and the ``cli``
fixture every folder's command-line tests share."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402


@pytest.fixture
def cli(capsys, monkeypatch, tmp_path):
    """``cli(*argv)`` -> (exit status, stdout, stderr): the command run in-process, in
    ``tmp_path``, as a user would run it."""
    from rollerblader.cli.main import main

    monkeypatch.chdir(tmp_path)

    def run(*argv):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse errors
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run
