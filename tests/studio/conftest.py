"""Fixtures of the studio tests: a folder of gait files, the real server (the
``rollerblader studio`` command in a subprocess) and headless Chromium driven by
Playwright (Debian's ``/usr/bin/chromium``)."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "gaits"
URL_LINE = re.compile(r"at (http://\S+/) ")


def rollerblader_cmd() -> list[str]:
    return [sys.executable, "-m", "rollerblader.cli.main"]


@pytest.fixture(scope="session")
def gait_folder(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("studio")
    for f in EXAMPLES.glob("*.toml"):
        shutil.copy(f, d / f.name)
    return d


def start_server(folder: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    """``rollerblader studio --port 0 --dir folder`` in a subprocess; returns it and the
    URL it prints once it accepts connections."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(rollerblader_cmd() + ["studio", "--port", "0", "--dir",
                                                   str(folder), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        m = URL_LINE.search(line)
        if m:
            return proc, m.group(1)
    proc.kill()
    raise RuntimeError("studio did not start: " + proc.stderr.read())


def stop_server(proc: subprocess.Popen) -> tuple[int, str]:
    """Ctrl-C (SIGINT) the server; returns its exit status and stderr."""
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return proc.returncode, err


@pytest.fixture(scope="session")
def server(gait_folder):
    proc, url = start_server(gait_folder)
    yield url
    stop_server(proc)


@pytest.fixture(scope="session")
def browser_context(tmp_path_factory):
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install -y chromium); the "
                    "browser tests need Debian's chromium")
    from playwright.sync_api import sync_playwright

    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(profile), executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
            viewport={"width": 1400, "height": 1000})
        yield ctx
        ctx.close()


@pytest.fixture()
def page(browser_context, server):
    pg = browser_context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(server)
    pg.wait_for_function("window.studio && window.studio.state.results > 0", timeout=20000)
    yield pg
    pg.close()
    assert not errors, f"errors in the page: {errors}"
