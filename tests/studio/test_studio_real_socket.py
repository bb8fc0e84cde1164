"""Misbehaving clients against the real server (uvicorn in its own process, real TCP)."""

import base64
import json
import os
import socket
import urllib.error
import urllib.request

import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

from rollerblader import get_gait

# the studio's sockets and event loop, in real time
pytestmark = pytest.mark.realtime

SYM = get_gait("symmetric").to_dict()


def ws_url(server):
    return server.replace("http://", "ws://") + "ws"


def simulate_over(server) -> dict:
    with connect(ws_url(server), max_size=None) as ws:
        ws.send(json.dumps({"type": "simulate", "id": 1, "gait": SYM, "cycles": 1}))
        return json.loads(ws.recv(timeout=20))


def test_a_huge_websocket_message_is_refused_and_the_server_keeps_serving(server):
    with connect(ws_url(server), max_size=None) as ws:
        ws.send("x" * (400 * 1024))
        with pytest.raises(ConnectionClosed) as exc:
            ws.recv(timeout=20)
        assert exc.value.rcvd is not None and exc.value.rcvd.code == 1009
    assert simulate_over(server)["type"] == "result"


def test_abrupt_tcp_drops_mid_handshake_and_mid_request_do_no_harm(server):
    host, port = server[len("http://"):].rstrip("/").split(":")
    key = base64.b64encode(os.urandom(16)).decode()
    # half a handshake, then gone
    with socket.create_connection((host, int(port))) as s:
        s.sendall(b"GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n")
    # a full handshake and the start of a frame, then gone
    with socket.create_connection((host, int(port))) as s:
        s.sendall((f"GET /ws HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\n"
                   f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                   "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        assert s.recv(1024).startswith(b"HTTP/1.1 101")
        s.sendall(b"\x81\xfe\x10\x00")  # a masked text frame of 4096 bytes, never sent
    # a request whose reply goes nowhere
    with connect(ws_url(server)) as ws:
        ws.send(json.dumps({"type": "simulate", "id": 1, "gait": SYM, "cycles": 20}))
        ws.socket.shutdown(socket.SHUT_RDWR)
    assert simulate_over(server)["type"] == "result"


def test_an_oversized_http_body_gets_413(server):
    body = json.dumps({"path": "big.toml", "gait": {"name": "x" * (300 * 1024)}}).encode()
    req = urllib.request.Request(server + "api/save", data=body,
                                 headers={"Content-Type": "application/json"})
    with pytest.raises(urllib.error.HTTPError) as exc:
        urllib.request.urlopen(req, timeout=20)
    assert exc.value.code == 413
    assert simulate_over(server)["type"] == "result"
