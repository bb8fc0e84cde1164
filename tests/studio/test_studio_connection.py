"""The Analyse panel's connection fields: the geometry package's figure as a PNG, bad
queries refused naming the query field, the event loop free while a figure is drawn, and
the page drawing the fields in headless Chromium."""

import io
import json
import threading
import time
import warnings

import numpy as np
import pytest
from PIL import Image

from rollerblader.cli.geometry import DEFAULT_RANGE as CLI_DEFAULT_RANGE
from rollerblader.geometry import ShapeSlice, connection_fields
from rollerblader.geometry.plots import plot_fields
from rollerblader.model.robot import Robot

warnings.filterwarnings("ignore", message=".*httpx.*")
from starlette.testclient import TestClient  # noqa: E402

from rollerblader.studio import create_app  # noqa: E402
from rollerblader.studio.connection import DEFAULT_RANGE, GRID_RANGE  # noqa: E402

LOCAL = "http://127.0.0.1"
QUERY = {"vary": "gamma1,gamma2", "at": "d1=0.345,d2=0.345", "grid": "9"}


@pytest.fixture()
def folder(tmp_path):
    (tmp_path / "studio").mkdir()
    return tmp_path / "studio"


@pytest.fixture()
def client(folder):
    with TestClient(create_app(folder), base_url=LOCAL) as c:
        yield c


def decode(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_the_fields_are_the_geometry_packages_figure_as_a_png(client, folder, tmp_path):
    r = client.get("/api/connection-plot", params=QUERY)
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = decode(r.content)
    assert img.shape[0] > 500 and img.shape[1] > 500
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50 and img.std() > 20  # not blank
    # the picture rollerblader connection --out draws for the same slice (its default
    # gamma range, -1.2..1.2 rad), for the reference robot
    sl = ShapeSlice(("gamma1", "gamma2"), (("d1", 0.345), ("d2", 0.345)))
    plot_fields(connection_fields(Robot(), sl, (-1.2, 1.2), (-1.2, 1.2), 9), tmp_path / "r.png")
    assert np.array_equal(img, decode((tmp_path / "r.png").read_bytes()))
    # another slice, another picture; nothing is written in the studio's folder
    r2 = client.get("/api/connection-plot", params={"vary": "d1,d2", "grid": "5",
                                                    "at": "gamma1=0.3,gamma2=-0.2",
                                                    "range": "0.25:0.45,0.25:0.45"})
    assert r2.status_code == 200
    assert not np.array_equal(decode(r2.content)[:200], img[:200])
    assert list(folder.iterdir()) == []


def test_the_default_range_is_the_commands():
    assert DEFAULT_RANGE == CLI_DEFAULT_RANGE


@pytest.mark.parametrize(("query", "field", "needle"), [
    ({"vary": "gamma1,gamma1"}, "vary", "two different names"),
    ({"vary": None}, "vary", "missing"),
    ({"vary": "gamma1,x"}, "vary", "gamma1, d1, gamma2, d2"),
    ({"grid": "1000"}, "grid", f"{GRID_RANGE[0]}..{GRID_RANGE[1]}"),
    ({"grid": "3"}, "grid", f"{GRID_RANGE[0]}..{GRID_RANGE[1]}"),
    ({"grid": "9.5"}, "grid", "integer"),
    ({"at": "d1=0.345"}, "at", "d2"),
    ({"at": "d1=0.9,d2=0.345"}, "at", "at.d1: got 0.9"),
    ({"at": "d1=0.345,gamma1=0.1"}, "at", "gamma1"),
    ({"at": "d1=abc,d2=0.3"}, "at", "NAME=VALUE"),
    ({"range": "-1:1"}, "range", "ULOW:UHIGH,VLOW:VHIGH"),
    ({"range": "-2:1,-1:1"}, "range", "range.u.low"),
    ({"range": "1:-1,-1:1"}, "range", "LOW < HIGH"),
])
def test_bad_queries_are_400_naming_the_query_field(client, query, field, needle):
    q = {k: v for k, v in {**QUERY, **query}.items() if v is not None}
    r = client.get("/api/connection-plot", params=q)
    assert r.status_code == 400
    err = r.json()["error"]
    assert err["field"] == field and err["message"].startswith(field)
    assert needle in err["message"]


def test_a_failure_inside_the_figure_is_a_json_500_and_the_server_keeps_serving(folder):
    # a failure that is not the query's fault (here: the studio holds no robot, an
    # AttributeError inside connection_fields); the server answers the next request
    app = create_app(folder)
    app.state.studio.robot = None
    with TestClient(app, base_url=LOCAL, raise_server_exceptions=False) as c:
        r = c.get("/api/connection-plot", params=QUERY)
        assert r.status_code == 500 and r.json()["error"]["message"].startswith(
            "internal error")
        assert c.get("/api/gaits").status_code == 200


def test_the_event_loop_answers_while_the_fields_are_drawn(client):
    done = []

    def big_plot():
        r = client.get("/api/connection-plot", params={**QUERY, "grid": str(GRID_RANGE[1])})
        done.append((r.status_code, time.monotonic()))

    with client.websocket_connect("ws://127.0.0.1/ws") as ws:
        th = threading.Thread(target=big_plot)
        th.start()
        time.sleep(0.1)  # the plot request is in (an early ping would only pass anyway)
        ws.send_text(json.dumps({"type": "ping", "id": 1}))
        assert ws.receive_json()["type"] == "pong"
        pong = time.monotonic()
        th.join(60)
    assert done and done[0][0] == 200 and pong < done[0][1]


def test_the_page_draws_the_fields_and_shows_errors_by_the_field(page):
    page.locator("#conn-grid").fill("9")
    page.locator("#conn-draw").click()
    page.wait_for_function("window.studio.state.connection.plots >= 1", timeout=30000)
    img = page.locator("#conn-img")
    complete, width = img.evaluate("i => [i.complete, i.naturalWidth]")
    assert complete and width > 0
    shot = np.asarray(Image.open(io.BytesIO(img.screenshot())).convert("RGB")).astype(int)
    assert shot.std() > 20
    # the fixed variables follow the varied ones
    assert page.locator("#conn-at-d1").is_visible() and page.locator("#conn-at-d2").count() == 1
    # too fine a grid: the server's message under the grid field
    page.locator("#conn-grid").fill("1000")
    page.locator("#conn-draw").click()
    err = page.locator('[data-conn-error-for="grid"]')
    err.wait_for(state="visible", timeout=30000)
    assert err.inner_text().startswith("grid: got '1000'")
