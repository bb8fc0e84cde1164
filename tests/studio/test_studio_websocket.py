"""The WebSocket protocol, in process: replies, errors, stale requests, misbehaving
clients; and the drive's interim mapping, checked against the model."""

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollerblader import Robot, RollerbladerError, get_gait
from rollerblader.simulation import simulate

warnings.filterwarnings("ignore", message=".*httpx.*")
from starlette.testclient import TestClient  # noqa: E402
from starlette.websockets import WebSocketDisconnect  # noqa: E402

from rollerblader.studio import Command, Drive, create_app, drive_gait  # noqa: E402
from rollerblader.studio.engine import parse_gait  # noqa: E402

# the studio's sockets and event loop, in real time
pytestmark = pytest.mark.realtime

LOCAL = "http://127.0.0.1:8000"
WS_URL = "ws://127.0.0.1:8000/ws"

SYM = get_gait("symmetric").to_dict()


@pytest.fixture()
def client(tmp_path):
    with TestClient(create_app(tmp_path, max_message=8192), base_url=LOCAL) as c:
        yield c


def ask(ws, msg):
    ws.send_text(json.dumps(msg))
    return ws.receive_json()


def test_a_simulate_request_gets_the_result_with_its_id(client):
    with client.websocket_connect(WS_URL) as ws:
        m = ask(ws, {"type": "simulate", "id": 7, "gait": SYM, "cycles": 2})
    assert m["type"] == "result" and m["id"] == 7
    ref = simulate(Robot(), get_gait("symmetric"), cycles=2)
    assert m["end"]["x"] == float(ref.q[-1, 0])


def test_an_invalid_gait_is_an_error_naming_the_field_and_the_connection_stays(client):
    bad = json.loads(json.dumps(SYM))
    bad["right"]["d"]["offset"] = 0.7
    with client.websocket_connect(WS_URL) as ws:
        m = ask(ws, {"type": "simulate", "id": 1, "gait": bad})
        assert m == {"type": "error", "id": 1, "field": "gait.right.d",
                     "message": m["message"]}
        assert "0.15..0.6 m" in m["message"]
        assert ask(ws, {"type": "simulate", "id": 2, "gait": "nope"})["field"] == "gait"
        assert ask(ws, {"type": "bogus", "id": 3})["field"] == "type"
        assert ask(ws, {"type": "ping", "id": 4}) == {"type": "pong", "id": 4}


def test_bad_json_and_binary_frames_are_answered_not_fatal(client):
    with client.websocket_connect(WS_URL) as ws:
        ws.send_text("{not json")
        assert "not valid JSON" in ws.receive_json()["message"]
        ws.send_text("[1, 2]")
        assert ws.receive_json()["type"] == "error"
        ws.send_text("[" * 4000 + "]" * 4000)
        assert ws.receive_json()["type"] == "error"
        ws.send_bytes(b"\x00\x01")
        assert "binary" in ws.receive_json()["message"]
        assert ask(ws, {"type": "ping", "id": 1})["type"] == "pong"


def test_a_huge_message_closes_that_connection_only(client):
    with client.websocket_connect(WS_URL) as ws:
        ws.send_text(json.dumps({"type": "simulate", "id": 1, "gait": {"name": "x" * 10000}}))
        m = ws.receive_json()
        assert m["type"] == "error" and "refused" in m["message"]
        with pytest.raises(WebSocketDisconnect) as exc:
            ws.receive_json()
        assert exc.value.code == 1009
    with client.websocket_connect(WS_URL) as ws:
        assert ask(ws, {"type": "simulate", "id": 2, "gait": SYM})["type"] == "result"


def test_an_abrupt_close_mid_request_leaves_the_server_serving(client):
    for _ in range(3):
        with client.websocket_connect(WS_URL) as ws:
            ws.send_text(json.dumps({"type": "simulate", "id": 1,
                                     "gait": get_gait("asymmetric").to_dict(),
                                     "cycles": 50}))
        # closed before the reply
    with client.websocket_connect(WS_URL) as ws:
        assert ask(ws, {"type": "simulate", "id": 9, "gait": SYM})["id"] == 9


def test_every_request_gets_one_reply_stale_ones_skipped_the_newest_computed(client):
    ids = list(range(100, 130))
    with client.websocket_connect(WS_URL) as ws:
        for i in ids:
            g = json.loads(json.dumps(SYM))
            g["left"]["gamma"]["amplitude"] = 0.2 + 0.002 * (i - 100)
            g["right"]["gamma"]["amplitude"] = -g["left"]["gamma"]["amplitude"]
            ws.send_text(json.dumps({"type": "simulate", "id": i, "gait": g}))
        replies = {}
        while len(replies) < len(ids):
            m = ws.receive_json()
            assert m["id"] not in replies
            replies[m["id"]] = m["type"]
    assert set(replies) == set(ids)
    assert replies[ids[-1]] == "result"
    assert set(replies.values()) <= {"result", "skipped"}
    assert list(replies.values()).count("skipped") > 0


def test_the_event_loop_is_not_blocked_while_a_simulation_runs(client):
    with client.websocket_connect(WS_URL) as ws:
        ws.send_text(json.dumps({"type": "simulate", "id": 1, "cycles": 50,
                                 "gait": get_gait("gait1").to_dict()}))
        ws.send_text(json.dumps({"type": "ping", "id": 2}))
        order = [ws.receive_json()["type"], ws.receive_json()["type"]]
    # the ping is answered while the 50-cycle run is still in its worker thread
    assert order == ["pong", "result"]


# -- the drive -----------------------------------------------------------------------------
def test_driving_forward_in_pieces_is_the_continuous_symmetric_gait():
    d = Drive()
    pieces = [d.step(Command(forward=1.0)) for _ in range(4)]
    ref = simulate(Robot(), get_gait("symmetric"), cycles=2)
    assert d.pose == pytest.approx(ref.q[-1, :3], abs=1e-9)
    x = np.concatenate([p["samples"]["x"] for p in pieces])
    assert x[-1] > 3.0 and np.all(np.diff(x) >= -1e-9)
    assert pieces[0]["gait"]["gamma1_amplitude"] == 0.3
    assert pieces[0]["gait"]["gamma2_amplitude"] == -0.3


def test_backward_is_the_mirror_of_forward_and_left_turns_counter_clockwise():
    fwd, back, left, right = Drive(), Drive(), Drive(), Drive()
    for _ in range(2):
        fwd.step(Command(forward=1.0))
        back.step(Command(forward=-1.0))
        left.step(Command(turn=1.0))
        right.step(Command(turn=-1.0))
    assert back.pose[0] == pytest.approx(-fwd.pose[0], abs=1e-9)
    assert abs(back.pose[1]) < 1e-9 and abs(back.pose[2]) < 1e-9
    # turning in place: O stays put (docs/conventions.md, Reference gaits: antisymmetric), theta grows to the left
    assert np.hypot(*left.pose[:2]) < 1e-8
    assert left.pose[2] > 1.0 and right.pose[2] == pytest.approx(-left.pose[2], abs=1e-9)


def test_coasting_rolls_on_one_blade_at_constant_body_velocity_and_brake_stops():
    d = Drive()
    d.step(Command(forward=1.0))
    d.step(Command(forward=1.0))
    xi0 = d.xi.copy()
    pose0 = d.pose.copy()
    piece = d.step(Command())
    assert piece["gait"]["name"] == "coast"
    s = piece["samples"]
    assert set(s["contact1"]) == {0} and set(s["contact2"]) == {1}
    # on the right blade at gamma2 = 0 the only constraint is xi_y = 0: xi stays constant
    assert np.allclose(s["xi_x"], xi0[0], atol=1e-6) and np.allclose(s["xi_y"], 0, atol=1e-6)
    assert piece["achieved"][0] == pytest.approx(xi0[0], rel=1e-6)
    # xi_theta = 0 here, so it rolls straight on along its heading
    dist = math.hypot(d.pose[0] - pose0[0], d.pose[1] - pose0[1])
    assert dist == pytest.approx(xi0[0] * piece["duration"], rel=1e-6)
    d.step(Command(brake=True))
    stopped = d.pose.copy()
    d.step(Command())
    assert d.pose == pytest.approx(stopped, abs=1e-12)


def test_the_commanded_velocity_is_the_gaits_mean_velocity_from_rest():
    d = Drive()
    piece = d.step(Command(forward=0.5))
    g = drive_gait(Command(forward=0.5), 0)
    assert g.period == pytest.approx(2.0)
    ref = simulate(Robot(), get_gait("symmetric"), cycles=1)
    # a slower period covers the same path: half the speed
    assert piece["commanded"][0] == pytest.approx(ref.q[-1, 0] / 2.0, rel=1e-8)


def test_bad_commands_are_parameter_errors_over_the_socket(client):
    with client.websocket_connect(WS_URL) as ws:
        m = ask(ws, {"type": "drive", "id": 1, "command": {"forward": 2}})
        assert m["type"] == "error" and m["field"] == "command.forward"
        m = ask(ws, {"type": "drive", "id": 2, "command": {"speed": 1}})
        assert m["field"] == "command.speed"
        m = ask(ws, {"type": "drive", "id": 3, "command": {"forward": 1}})
        assert m["type"] == "drive" and m["pose"][0] > 0
        assert ask(ws, {"type": "drive_reset", "id": 4})["type"] == "drive_reset"
        m = ask(ws, {"type": "drive", "id": 5, "command": {"forward": 1}})
        assert m["samples"]["t"][0] == 0.0


json_values = st.recursive(
    st.none() | st.booleans() | st.floats(allow_nan=False) | st.integers() | st.text(max_size=8),
    lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=8), kids,
                                                              max_size=4), max_leaves=20)
GAIT_KEYS = st.sampled_from(["name", "period", "left", "right", "type", "gamma", "d", "down",
                             "offset", "amplitude", "phase", "phases", "kind", "duration",
                             "d_start", "d_end"])


def gait_like():
    leaf = json_values
    table = st.recursive(st.dictionaries(GAIT_KEYS, leaf, max_size=5),
                         lambda kids: st.dictionaries(GAIT_KEYS, kids | leaf, max_size=5),
                         max_leaves=12)
    return st.one_of(table, json_values)


@settings(max_examples=300, deadline=None)
@given(data=gait_like())
def test_anything_the_page_might_send_as_a_gait_is_a_gait_or_a_package_error(data):
    # never a TypeError, KeyError, ... that the server would turn into "internal error"
    try:
        gait = parse_gait(data)
    except RollerbladerError as exc:
        assert str(exc)
    else:
        assert gait.period > 0
