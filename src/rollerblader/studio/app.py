"""The studio's web application (Starlette): the page, a small JSON API and one WebSocket.

HTTP (JSON in and out; a bad request gets ``{"error": {"field", "message"}}``):

* ``GET /``: the page; ``GET /static/...``: its script and style sheet.
* ``GET /api/gaits``: the built-in gaits and the gait files in the folder.
* ``GET /api/gait?builtin=NAME`` or ``?file=PATH``: a gait as a table (``Gait.to_dict``).
* ``POST /api/validate`` ``{gait}``: the gait checked by the gait-file reader.
* ``POST /api/save`` ``{path, gait}``: write the gait to ``path`` inside the folder.
* ``POST /api/simulate`` ``{gait, cycles}``: the same answer as the WebSocket's.
* ``GET /api/sweeps``: the sweep folders inside the folder, with their varied parameters
  and figure columns.
* ``GET /api/sweep-plot?dir=NAME&x=PATH&y=PATH&color=COLUMN`` (and ``at=PATH=VALUE``,
  ``line=1``, ``size=WxH``): the sweep's plot as a PNG, drawn in a worker thread.
* ``GET /api/connection-plot?vary=U,V&at=NAME=VALUE,NAME=VALUE&grid=N`` (and
  ``range=ULOW:UHIGH,VLOW:VHIGH``): the two-blade connection fields' figure for the
  studio's robot as a PNG, computed and drawn in a worker thread (grid 5..41).

WebSocket ``/ws`` (text frames of JSON, every request with an ``id``; each request gets
exactly one reply carrying its ``id``):

* ``{"type": "simulate", "id", "gait", "cycles"}`` -> ``{"type": "result", ...}``;
* ``{"type": "drive", "id", "command": {forward, turn, brake}}`` -> ``{"type": "drive", ...}``;
* ``{"type": "drive_reset", "id"}`` -> ``{"type": "drive_reset"}``;
* ``{"type": "ping", "id"}`` -> ``{"type": "pong"}``;
* any failure -> ``{"type": "error", "id", "field", "message"}``; a request overtaken by a
  newer one of its kind before it ran -> ``{"type": "skipped", "id"}``.

Simulations run in worker threads (at most ``WORKERS`` at a time over all connections),
never on the event loop. A message over the size limit closes that connection (code
1009); bad JSON or an unknown request is answered with an error; neither affects any
other connection.
"""

from __future__ import annotations

import asyncio
import json
import logging
from importlib import resources
from pathlib import Path

import anyio
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.websockets import WebSocket, WebSocketDisconnect

from .._validation import ParameterError, RollerbladerError
from ..gaits import BUILTIN, get_gait
from ..model.robot import Robot
from .connection import ConnectionRequest, connection_plot_png, query_field
from .engine import Command, Drive, parse_gait, run_gait
from .sweeps import PlotRequest, list_sweeps, sweep_plot_png
from .workspace import PathRefused, Workspace

MAX_BODY = 256 * 1024       # bytes of an HTTP request body
MAX_MESSAGE = 256 * 1024    # bytes of a WebSocket message
WORKERS = 2
log = logging.getLogger("rollerblader.studio")


def static_dir() -> Path:
    """The folder of the page's files, shipped in the package."""
    return Path(str(resources.files("rollerblader.studio") / "static"))


def _error(exc: Exception) -> dict:
    if isinstance(exc, ParameterError):
        return {"field": exc.field, "message": str(exc)}
    return {"field": None, "message": str(exc)}


def _error_response(exc: Exception) -> JSONResponse:
    status = 403 if isinstance(exc, PathRefused) else 400
    return JSONResponse({"error": _error(exc)}, status_code=status)


LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")


def _host_of(value: str) -> str:
    """The host part of a Host header or of an Origin's authority (port dropped)."""
    value = value.strip().lower()
    if "://" in value:
        value = value.split("://", 1)[1]
    value = value.split("/", 1)[0]
    if value.startswith("["):
        return value[1:value.find("]")] if "]" in value else value
    return value.rsplit(":", 1)[0] if value.count(":") == 1 else value


class LocalOnly:
    """ASGI middleware for a tool without authentication: requests must name one of
    ``hosts`` in their Host header (defeats DNS rebinding), and a request a browser sends
    from another site's page (its Origin header names another host) is refused, for the
    WebSocket as for HTTP (defeats cross-site requests). ``hosts`` None: any host.

    Parameters
    ----------
    app : ASGI application
        The application to wrap.
    hosts : tuple of str or None
        Host names allowed in the Host header; None allows any.
    """

    def __init__(self, app, hosts: tuple[str, ...] | None):
        self.app = app
        self.hosts = None if hosts is None else {h.lower() for h in hosts}

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1"): v.decode("latin-1")
                   for k, v in scope.get("headers") or []}
        host = _host_of(headers.get("host", ""))
        origin = headers.get("origin")
        problem = None
        if self.hosts is not None and host not in self.hosts:
            problem = f"host {host!r} is not served here (allowed: {sorted(self.hosts)})"
        elif origin is not None and origin != "null" and _host_of(origin) != host:
            problem = f"requests from the page of another site ({origin}) are refused"
        elif origin == "null":
            problem = "requests from an opaque origin are refused"
        if problem is None:
            return await self.app(scope, receive, send)
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            return await send({"type": "websocket.close", "code": 1008, "reason": problem})
        return await JSONResponse({"error": {"field": "origin", "message": problem}},
                                  status_code=403)(scope, receive, send)


class BodyLimit:
    """ASGI middleware refusing HTTP request bodies over ``limit`` bytes with 413, whether
    they announce their length or not.

    Parameters
    ----------
    app : ASGI application
        The application to wrap.
    limit : int
        Largest request body [bytes].
    """

    def __init__(self, app, limit: int):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        length = headers.get(b"content-length")
        too_big = JSONResponse({"error": {"field": "body", "message":
                                          f"request body over {self.limit} bytes refused"}},
                               status_code=413)
        try:
            if length is not None and int(length) > self.limit:
                return await too_big(scope, receive, send)
        except ValueError:
            return await JSONResponse({"error": {"field": "content-length", "message":
                                                 "bad Content-Length"}}, 400)(scope, receive,
                                                                              send)
        seen = 0

        class _TooBig(Exception):
            pass

        async def limited():
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > self.limit:
                    raise _TooBig
            return msg

        started = False

        async def tracking_send(msg):
            nonlocal started
            if msg["type"] == "http.response.start":
                started = True
            await send(msg)

        try:
            await self.app(scope, limited, tracking_send)
        except _TooBig:
            if not started:
                await too_big(scope, receive, send)


async def _json_body(request: Request) -> dict:
    # only JSON: a browser cannot send this type to another site without asking it first
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype != "application/json":
        raise RollerbladerError(f"request body: content type {ctype or 'none'!r} refused, "
                                "expected 'application/json'")
    try:
        data = json.loads(await request.body())
    except (ValueError, UnicodeDecodeError, RecursionError):
        raise RollerbladerError("request body: not valid JSON") from None
    if not isinstance(data, dict):
        raise RollerbladerError("request body: expected a JSON object")
    return data


class _Session:
    """One WebSocket connection: a receive loop and one worker task, with one pending slot
    per kind of request (a newer request replaces an older one that has not started)."""

    def __init__(self, ws: WebSocket, studio: Studio):
        self.ws, self.studio = ws, studio
        self.pending: dict[str, dict] = {}
        self.wake = asyncio.Event()
        self.drive = Drive(studio.robot)
        self.send_lock = asyncio.Lock()

    async def send(self, msg: dict) -> None:
        try:
            text = json.dumps(msg, allow_nan=False)
        except (TypeError, ValueError) as exc:  # e.g. a non-finite number: say so instead
            text = json.dumps({"type": "error", "id": msg.get("id"), "field": None,
                               "message": f"internal error: reply not sendable ({exc})"})
        async with self.send_lock:
            await self.ws.send_text(text)

    async def run(self) -> None:
        worker = asyncio.create_task(self.work())
        try:
            while True:
                msg = await self.ws.receive()
                if msg["type"] == "websocket.disconnect":
                    return
                text = msg.get("text")
                if text is None:
                    data = msg.get("bytes") or b""
                    if len(data) > self.studio.max_message:
                        await self.refuse(len(data))
                        return
                    await self.send({"type": "error", "id": None, "field": None,
                                     "message": "binary messages are not accepted: send "
                                     "JSON text"})
                    continue
                if len(text) > self.studio.max_message:
                    await self.refuse(len(text))
                    return
                await self.dispatch(text)
        except (WebSocketDisconnect, RuntimeError, OSError):
            return  # the client went away (or broke the protocol): drop this connection
        finally:
            worker.cancel()

    async def refuse(self, size: int) -> None:
        await self.send({"type": "error", "id": None, "field": None, "message":
                         f"message of {size} bytes refused (at most "
                         f"{self.studio.max_message}); closing"})
        await self.ws.close(code=1009)

    async def dispatch(self, text: str) -> None:
        try:
            req = json.loads(text)
        except (ValueError, RecursionError):  # RecursionError: absurdly nested arrays
            await self.send({"type": "error", "id": None, "field": None,
                             "message": "not valid JSON"})
            return
        if not isinstance(req, dict):
            await self.send({"type": "error", "id": None, "field": None,
                             "message": "expected a JSON object with a type"})
            return
        kind, rid = req.get("type"), req.get("id")
        if kind == "ping":
            await self.send({"type": "pong", "id": rid})
            return
        slot = {"simulate": "design", "drive": "drive", "drive_reset": "reset"}.get(kind)
        if slot is None:
            await self.send({"type": "error", "id": rid, "field": "type", "message":
                             f"type: got {kind!r}, expected one of ['simulate', 'drive', "
                             "'drive_reset', 'ping']"})
            return
        old = self.pending.get(slot)
        self.pending[slot] = req  # before any await: the worker never sees the old one
        self.wake.set()
        if old is not None:
            await self.send({"type": "skipped", "id": old.get("id")})

    async def work(self) -> None:
        while True:
            await self.wake.wait()
            self.wake.clear()
            while self.pending:
                # a reset acts before any drive request that came after it
                key = next(k for k in ("reset", "design", "drive") if k in self.pending)
                reply = await self.execute(self.pending.pop(key))
                try:
                    await self.send(reply)
                except (WebSocketDisconnect, RuntimeError, OSError):
                    return

    async def execute(self, req: dict) -> dict:
        rid, kind = req.get("id"), req.get("type")
        try:
            if kind == "simulate":
                gait = parse_gait(req.get("gait"))
                cycles = req.get("cycles", 5.0)
                out = await anyio.to_thread.run_sync(run_gait, gait, cycles, self.studio.robot,
                                                     limiter=self.studio.limiter)
                return {"type": "result", "id": rid, **out}
            if kind == "drive_reset":
                self.drive.reset()
                return {"type": "drive_reset", "id": rid}
            command = Command.from_dict(req.get("command"))
            out = await anyio.to_thread.run_sync(self.drive.step, command,
                                                 limiter=self.studio.limiter)
            return {"type": "drive", "id": rid, **out}
        except RollerbladerError as exc:
            return {"type": "error", "id": rid, **_error(exc)}
        except Exception as exc:  # never let one request take the connection down
            log.exception("studio request failed")
            return {"type": "error", "id": rid, "field": None,
                    "message": f"internal error: {type(exc).__name__}: {exc}"}


async def _png_response(studio: Studio, request: Request, parse, draw,
                        fallback: str | None, field_of=None) -> Response:
    """A figure's route: the query read by ``parse`` (on the event loop: it is quick), the
    PNG drawn by ``draw(parsed)`` in a worker thread (the studio's limiter). A
    ParameterError is 400 (403 for a refused path) naming ``field_of(exc)`` (default: its
    field); another RollerbladerError is 400 naming ``fallback``; anything else is a JSON
    500 naming ``fallback`` and the server keeps running."""
    try:
        req = parse(request.query_params)
        png = await anyio.to_thread.run_sync(draw, req, limiter=studio.limiter)
    except ParameterError as exc:
        status = 403 if isinstance(exc, PathRefused) else 400
        field = field_of(exc) if field_of else exc.field
        return JSONResponse({"error": {"field": field, "message": str(exc)}},
                            status_code=status)
    except RollerbladerError as exc:
        return JSONResponse({"error": {"field": fallback, "message": str(exc)}},
                            status_code=400)
    except Exception as exc:  # one failed figure: one reply, the server stays up
        log.exception("studio figure failed: %s", request.url.path)
        return JSONResponse({"error": {"field": fallback, "message": "internal error: "
                                       f"{type(exc).__name__}: {exc}"}}, status_code=500)
    return Response(png, media_type="image/png", headers={"Cache-Control": "no-store"})


class Studio:
    """Configuration shared by the routes.

    Parameters
    ----------
    workspace : Workspace
        The folder gait files are read from and written to.
    robot : Robot
        The simulated robot.
    max_body, max_message : int
        Size limits [bytes] of an HTTP body and of a WebSocket message.
    """

    def __init__(self, workspace: Workspace, robot: Robot, max_body: int, max_message: int):
        self.workspace, self.robot = workspace, robot
        self.max_body, self.max_message = max_body, max_message
        self._limiter: anyio.CapacityLimiter | None = None

    @property
    def limiter(self) -> anyio.CapacityLimiter:
        if self._limiter is None:  # created inside the event loop
            self._limiter = anyio.CapacityLimiter(WORKERS)
        return self._limiter


def create_app(directory: str | Path, *, robot: Robot | None = None,
               max_body: int = MAX_BODY, max_message: int = MAX_MESSAGE,
               hosts: tuple[str, ...] | None = LOOPBACK_HOSTS) -> Starlette:
    """The studio as an ASGI application.

    Parameters
    ----------
    directory : str or Path
        The folder the page may load gait files from and save them to (nothing outside).
    robot : Robot, optional
        The robot simulated; the reference robot by default.
    max_body : int
        Largest HTTP request body [bytes]; larger ones get status 413.
    max_message : int
        Largest WebSocket message [bytes]; a larger one closes that connection.
    hosts : tuple of str or None
        Host names the requests may address (the Host header); None accepts any (a server
        on a non-loopback address). Requests from other sites' pages are refused always.

    Returns
    -------
    starlette.applications.Starlette
    """
    studio = Studio(Workspace(Path(directory)), robot or Robot(), int(max_body),
                    int(max_message))
    ws_root = studio.workspace

    async def index(request: Request) -> Response:
        return FileResponse(static_dir() / "index.html", headers={"Cache-Control": "no-store"})

    async def gaits(request: Request) -> Response:
        builtin = [{"name": n, "description": f().description} for n, f in BUILTIN.items()]
        return JSONResponse({"builtin": builtin, "files": ws_root.list_gaits(),
                             "dir": str(ws_root.root)})

    async def gait(request: Request) -> Response:
        try:
            if "builtin" in request.query_params:
                g = get_gait(request.query_params["builtin"])
                return JSONResponse({"gait": g.to_dict(), "source": "builtin"})
            if "file" in request.query_params:
                name = request.query_params["file"]
                g = parse_gait(ws_root.read_table(name))  # validated as any gait file
                return JSONResponse({"gait": g.to_dict(), "source": name})
            raise ParameterError("query", dict(request.query_params), "builtin=NAME or "
                                 "file=PATH")
        except RollerbladerError as exc:
            return _error_response(exc)

    async def validate(request: Request) -> Response:
        try:
            data = await _json_body(request)
            parse_gait(data.get("gait"))
            return JSONResponse({"ok": True})
        except RollerbladerError as exc:
            return _error_response(exc)

    async def save(request: Request) -> Response:
        try:
            data = await _json_body(request)
            path = ws_root.resolve(data.get("path"))
            g = parse_gait(data.get("gait"))
            ws_root.save(data["path"], g)
            return JSONResponse({"saved": path.relative_to(ws_root.root).as_posix()})
        except RollerbladerError as exc:
            return _error_response(exc)

    async def simulate_http(request: Request) -> Response:
        try:
            data = await _json_body(request)
            g = parse_gait(data.get("gait"))
            out = await anyio.to_thread.run_sync(run_gait, g, data.get("cycles", 5.0),
                                                 studio.robot, limiter=studio.limiter)
            return JSONResponse({"type": "result", **out})
        except RollerbladerError as exc:
            return _error_response(exc)

    async def sweeps(request: Request) -> Response:
        found = await anyio.to_thread.run_sync(list_sweeps, ws_root, limiter=studio.limiter)
        return JSONResponse({"sweeps": found, "dir": str(ws_root.root)},
                            headers={"Cache-Control": "no-store"})

    async def sweep_plot(request: Request) -> Response:
        # no sweep there, no finished runs, a broken part file: about the folder
        return await _png_response(studio, request, PlotRequest.from_query,
                                   lambda req: sweep_plot_png(ws_root, req), "dir")

    async def connection_plot(request: Request) -> Response:
        return await _png_response(studio, request, ConnectionRequest.from_query,
                                   lambda req: connection_plot_png(studio.robot, req), None,
                                   field_of=query_field)

    async def ws(websocket: WebSocket) -> None:
        await websocket.accept()
        await _Session(websocket, studio).run()

    routes = [Route("/", index), Route("/api/gaits", gaits), Route("/api/gait", gait),
              Route("/api/validate", validate, methods=["POST"]),
              Route("/api/save", save, methods=["POST"]),
              Route("/api/simulate", simulate_http, methods=["POST"]),
              Route("/api/sweeps", sweeps), Route("/api/sweep-plot", sweep_plot),
              Route("/api/connection-plot", connection_plot),
              WebSocketRoute("/ws", ws),
              Mount("/static", StaticFiles(directory=static_dir()), name="static")]
    app = Starlette(routes=routes)
    app.state.studio = studio
    app.add_middleware(BodyLimit, limit=studio.max_body)
    app.add_middleware(LocalOnly, hosts=hosts)
    return app
