"""Fixtures of the studio tests: a folder of gait files, the real server and headless
Chromium driven by Playwright (Debian's ``/usr/bin/chromium``)."""

from __future__ import annotations

import json
import shutil
import urllib.request
from pathlib import Path

import pytest
from studio_support import CHROMIUM, CHROMIUM_ARGS, EXAMPLES, start_server, stop_server

from rollerblader import get_gait


@pytest.fixture(scope="session")
def gait_folder(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("studio")
    for f in EXAMPLES.glob("*.toml"):
        shutil.copy(f, d / f.name)
    return d


@pytest.fixture(scope="session")
def server(gait_folder):
    proc, url = start_server(gait_folder)
    # the first simulation in a fresh process may compile the kernels (about 30 s when
    # their cache is stale): do it here, not inside a page's timeout
    body = json.dumps({"gait": get_gait("symmetric").to_dict(), "cycles": 1}).encode()
    req = urllib.request.Request(url + "api/simulate", data=body,
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=600) as r:
        assert r.status == 200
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
    pg.wait_for_function("window.studio && window.studio.state.results > 0", timeout=60000)
    yield pg
    pg.close()
    assert not errors, f"errors in the page: {errors}"
