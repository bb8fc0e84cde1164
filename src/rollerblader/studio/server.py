"""Serving the studio with uvicorn on a socket bound here (so a port in use is a one-line
error, and ``port=0`` picks a free one)."""

from __future__ import annotations

import errno
import ipaddress
import socket
import sys
import threading
import webbrowser
from collections.abc import Callable
from pathlib import Path

from .._validation import ParameterError, RollerbladerError
from .app import LOOPBACK_HOSTS, MAX_MESSAGE, create_app

LOOPBACK_NAMES = ("localhost",)


def is_loopback(host: str) -> bool:
    """Whether ``host`` names this machine only (127.0.0.0/8, ::1, localhost).

    Parameters
    ----------
    host : str
        A host name or address.
    """
    if host in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port``.

    Parameters
    ----------
    host : str
        Address to bind (an IP address or a name).
    port : int
        Port in 0..65535 (0: any free port).

    Raises
    ------
    RollerbladerError
        When the port is in use or the address cannot be bound.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ParameterError("--port", port, "an integer in 0..65535")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror:
        raise ParameterError("--host", host, "an address or name of this machine") from None
    family, _, _, _, addr = infos[0]
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(addr)
        sock.listen(128)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise RollerbladerError(f"--port: {port} is already in use on {host}; choose "
                                    "another with --port (0 picks a free one)") from None
        raise RollerbladerError(f"--host {host} --port {port}: cannot listen there "
                                f"({exc.strerror})") from None
    sock.set_inheritable(True)
    return sock


def serve(directory: str | Path = ".", host: str = "127.0.0.1", port: int = 8000, *,
          open_browser: bool = False, on_ready: Callable[[str], None] | None = None,
          log_level: str = "warning") -> None:
    """Serve the studio until interrupted (Ctrl-C raises ``KeyboardInterrupt`` after a
    clean shutdown).

    Parameters
    ----------
    directory : str or Path
        The studio's folder (gait files are read and written only inside it).
    host : str
        Address to listen on; anything but loopback prints a warning (no authentication).
    port : int
        TCP port (0: any free one).
    open_browser : bool
        Open the page in the default browser once the server is up.
    on_ready : callable, optional
        Called with the page's URL once the server accepts connections.
    log_level : str
        uvicorn's log level.
    """
    import uvicorn

    loopback = is_loopback(host)
    # on loopback, only requests addressed to this machine's names; elsewhere any name
    app = create_app(directory, hosts=(*LOOPBACK_HOSTS, host) if loopback else None)
    if not loopback:
        print(f"rollerblader studio: warning: listening on {host}, reachable from other "
              "machines; the studio has no authentication and anyone who can reach it can "
              "read and write gait files in its folder", file=sys.stderr)
    sock = bind(host, port)
    actual = sock.getsockname()[1]
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{actual}/"
    config = uvicorn.Config(app, log_level=log_level, lifespan="off", ws_max_size=MAX_MESSAGE,
                            timeout_graceful_shutdown=2, access_log=False)
    server = uvicorn.Server(config)

    def announce() -> None:
        while not server.started and not server.should_exit:
            threading.Event().wait(0.02)
        if not server.started:
            return
        print(f"rollerblader studio: serving {app.state.studio.workspace.root} at {url} "
              "(Ctrl-C to stop)", flush=True)
        if on_ready is not None:
            on_ready(url)
        if open_browser:
            webbrowser.open(url)

    threading.Thread(target=announce, daemon=True).start()
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
