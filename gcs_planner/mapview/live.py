"""The live map's server: the page on 127.0.0.1 and the vehicle's latest state as
Server-Sent Events at ``/events`` (stdlib ``ThreadingHTTPServer``, docs/map.md).

The flight loop never waits for the page: whatever follows the telemetry ``publish``es
into a ``LatestState`` (one lock, held for an assignment), and each browser's stream reads
the newest state from it at its own pace, at least ``period_s`` apart.
"""

from __future__ import annotations

import errno
import json
import threading
from dataclasses import dataclass
from functools import cache
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any

from gcs_planner.errors import InputError
from gcs_planner.mapview.page import PageExtra

__all__ = ["LatestState", "LiveServer", "live_extra", "live_js", "LOOPBACK", "PERIOD_S"]

LOOPBACK = "127.0.0.1"
PERIOD_S = 0.25  # an event at least this often (4 Hz: "at least twice a second")


class LatestState:
    """The newest state of the vehicle, shared between the one writer (the telemetry
    follower) and the server's readers; ``publish`` never blocks for long."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._state: dict[str, Any] | None = None
        self._version = 0
        self._closed = False

    def publish(self, state: dict[str, Any]) -> None:
        """The new state (a fresh dict the caller does not change afterwards)."""
        with self._cond:
            self._state, self._version = state, self._version + 1
            self._cond.notify_all()

    def latest(self) -> tuple[int, dict[str, Any] | None]:
        """(how many states were published, the newest; None before the first)."""
        with self._cond:
            return self._version, self._state

    def wait_newer(self, version: int, timeout_s: float) -> tuple[int, dict[str, Any] | None]:
        """The newest state once there is one newer than ``version``, or after
        ``timeout_s``, or at once when closed."""
        with self._cond:
            self._cond.wait_for(lambda: self._closed or self._version > version, timeout_s)
            return self._version, self._state

    def close(self) -> None:
        """No more states: the streams end."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    @property
    def closed(self) -> bool:
        with self._cond:
            return self._closed


@cache
def live_js() -> str:
    """static/live.js: the vehicle marker, its trail and the readout, fed by /events."""
    return (resources.files("gcs_planner.mapview").joinpath("static", "live.js")
            .read_text(encoding="utf-8"))


def live_extra(events: str = "/events", *, period_s: float = PERIOD_S) -> PageExtra:
    """The page's live layer (static/live.js) and where its events come from."""
    return PageExtra("live", {"events": events, "period_s": period_s}, live_js())


@dataclass
class _Site:
    page: bytes
    state: LatestState
    period_s: float
    stopping: threading.Event


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - stdlib's name
        """Quiet: the operator's terminal shows the flight, not every request."""

    def do_GET(self) -> None:  # noqa: N802 - stdlib's name
        path = self.path.split("?", 1)[0]
        site = self.server.site
        if path in ("/", "/index.html"):
            self._send(200, "text/html; charset=utf-8", site.page)
        elif path == "/events":
            self._events(site)
        elif path == "/state":
            _, state = site.state.latest()
            self._send(200, "application/json", json.dumps(state).encode())
        elif path == "/favicon.ico":
            self._send(204, "image/x-icon", b"")
        else:
            self._send(404, "text/plain; charset=utf-8", b"not found\n")

    def _send(self, code: int, kind: str, body: bytes) -> None:
        self.send_response(code)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        if body:
            self.wfile.write(body)

    def _events(self, site: _Site) -> None:
        """The stream: the newest state whenever there is a newer one, and again every
        ``period_s`` at least; an ``end`` event when the server stops."""
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        seen = -1
        try:
            self.wfile.write(b"retry: 1000\n\n")
            while not site.stopping.is_set():
                version, state = site.state.wait_newer(seen, site.period_s)
                if site.stopping.is_set() or site.state.closed:
                    break
                seen = version
                if state is not None:
                    line = json.dumps(state, separators=(",", ":"), allow_nan=False)
                    self.wfile.write(f"data: {line}\n\n".encode())
                    self.wfile.flush()
                    site.stopping.wait(site.period_s / 4)  # at most 4 events a period
            self.wfile.write(b"event: end\ndata: {}\n\n")
            self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError):
            return  # the browser went away


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    # SO_REUSEADDR: the port of a stopped map can be taken again at once (its closed
    # streams wait in TIME_WAIT); Linux still refuses one another socket listens on
    allow_reuse_address = True

    def __init__(self, address: tuple[str, int], site: _Site) -> None:
        self.site = site
        super().__init__(address, _Handler)


class LiveServer:
    """Serves ``page`` at / and ``state`` at /events on ``host``:``port`` (0: a free port)
    from ``start`` until ``stop`` (or the ``with`` block's end)."""

    def __init__(self, page: str, state: LatestState, *, host: str = LOOPBACK, port: int = 0,
                 period_s: float = PERIOD_S, field: str = "--map-port") -> None:
        self.state, self.host, self.port, self.field = state, host, port, field
        self._site = _Site(page.encode("utf-8"), state, period_s, threading.Event())
        self._server: _Server | None = None
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        """Where the page is (the port bound, once started)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    def start(self) -> LiveServer:
        """Listen; InputError naming ``--map-port`` when the port is taken or not allowed."""
        try:
            self._server = _Server((self.host, self.port), self._site)
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                why = "is in use: give another --map-port, or none for a free one"
            elif err.errno == errno.EACCES:
                why = "is not allowed here (below 1024?): give another --map-port"
            else:
                why = f"cannot be listened on at {self.host}: {err.strerror or err}"
            raise InputError(f"port {self.port} {why}", field=self.field) from None
        self.port = int(self._server.server_address[1])
        self._thread = threading.Thread(target=self._server.serve_forever,
                                        kwargs={"poll_interval": 0.1}, name="live-map",
                                        daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """End every stream (each says ``end``), stop listening, free the port."""
        self._site.stopping.set()
        self.state.close()
        server, self._server = self._server, None
        if server is not None:
            server.shutdown()
            server.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def __enter__(self) -> LiveServer:
        return self.start() if self._server is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()
