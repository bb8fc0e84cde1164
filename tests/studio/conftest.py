"""Fixtures of the studio tests: a folder of gait files, the real server and headless
Chromium driven by Playwright (Debian's ``/usr/bin/chromium``)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from studio_support import CHROMIUM, CHROMIUM_ARGS, EXAMPLES, start_server, stop_server


@pytest.fixture(scope="session")
def gait_folder(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("studio")
    for f in EXAMPLES.glob("*.toml"):
        shutil.copy(f, d / f.name)
    return d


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
