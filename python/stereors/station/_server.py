"""The station's web server: uvicorn serving the guarded app on one listening socket, with
every size and time bounded (headers, bodies, WebSocket messages, keep-alive, connections)."""

from __future__ import annotations

import socket
import threading
import time
from typing import Any

from ..errors import CannotListenError
from ._app import build_app
from ._auth import TokenCheck, check_token_text, generate_token, is_loopback, token_needed
from ._guard import Guard
from ._hub import ViewHub

__all__ = ["Station"]

MAX_BODY_BYTES = 16 * 1024  # matcher settings are a few hundred bytes
MAX_MESSAGE_BYTES = 64 * 1024  # the page sends nothing large over the WebSocket
MAX_HEADER_BYTES = 16 * 1024
MAX_CONNECTIONS = 64


class Station:
    """A control-station web server for a running :class:`stereors.live.Pipeline`.

    Parameters
    ----------
    pipeline : stereors.live.Pipeline
        The pipeline to show and tune (started by the caller).
    host : str
        Address to bind; ``127.0.0.1`` (loopback) by default. Any other address (``0.0.0.0``
        for every interface) requires a token on every request.
    port : int
        TCP port; 0 picks a free one (see :attr:`port` after :meth:`bind`).
    token : str, optional
        The token to require; generated (``secrets``) when the host is not loopback and none
        is given. A token given with a loopback host is required too.
    max_fps : float
        Most frames per second sent to the page.
    max_depth : float
        Far end of the depth colour bar and of the point cloud, metres.
    """

    def __init__(
        self,
        pipeline: Any,
        *,
        host: str = "127.0.0.1",
        port: int = 8000,
        token: str | None = None,
        max_fps: float = 12.0,
        max_depth: float = 5.0,
        max_clients: int = 8,
        title: str = "stereors station",
    ) -> None:
        if not isinstance(host, str) or not host.strip():
            raise ValueError(f"host must be an address or name, got {host!r}")
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"port must be an int in 0..65535, got {port!r}")
        if token is not None:
            check_token_text(token)
        self.host, self.requested_port = host.strip(), port
        self.token = token if token is not None else (generate_token() if token_needed(host, None) else None)
        self.hub = ViewHub(pipeline, max_fps=max_fps, max_depth=max_depth, max_clients=max_clients)
        self.app = Guard(
            build_app(self.hub, title=title),
            TokenCheck(self.token),
            max_body=MAX_BODY_BYTES,
            max_headers=MAX_HEADER_BYTES,
        )
        self._socket: socket.socket | None = None
        self._server: Any = None
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The bound port (after :meth:`bind`), else the requested one."""
        return int(self._socket.getsockname()[1]) if self._socket is not None else self.requested_port

    @property
    def url(self) -> str:
        """The page's address, with the token when one is required. A wildcard bind shows the
        machine's host name (use any of its addresses)."""
        host = self.host
        if host in ("0.0.0.0", "::", ""):
            host = socket.gethostname()
        if ":" in host:
            host = f"[{host}]"
        query = f"?token={self.token}" if self.token else ""
        return f"http://{host}:{self.port}/{query}"

    def bind(self) -> socket.socket:
        """Open the listening socket (so ``port=0`` has a real port before serving)."""
        if self._socket is None:
            family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
            sock = socket.socket(family, socket.SOCK_STREAM)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                sock.bind((self.host, self.requested_port))
            except OSError as exc:
                sock.close()
                why = exc.strerror or exc
                raise CannotListenError(f"cannot listen on {self.host}:{self.requested_port}: {why}") from None
            sock.listen(MAX_CONNECTIONS)
            sock.set_inheritable(True)
            self._socket = sock
        return self._socket

    def _config(self) -> Any:
        import uvicorn

        return uvicorn.Config(
            self.app,
            lifespan="off",
            ws="websockets-sansio",
            ws_max_size=MAX_MESSAGE_BYTES,
            ws_ping_interval=20.0,
            ws_ping_timeout=20.0,
            h11_max_incomplete_event_size=MAX_HEADER_BYTES,
            limit_concurrency=MAX_CONNECTIONS,
            timeout_keep_alive=5,
            timeout_graceful_shutdown=3,
            log_level="warning",
            access_log=False,
            server_header=False,
        )

    def serve(self) -> None:
        """Serve until interrupted (Ctrl-C) or :meth:`stop`; the rendering thread runs meanwhile."""
        import uvicorn

        sock = self.bind()
        self._server = uvicorn.Server(self._config())
        self.hub.start()
        try:
            self._server.run(sockets=[sock])
        finally:
            self.hub.stop()
            self.close()

    def start(self, timeout: float = 10.0) -> Station:
        """Serve in a background thread (tests, notebooks); returns once the server listens."""
        self.bind()
        self._thread = threading.Thread(target=self.serve, name="stereors-station", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not (self._server is not None and self._server.started):
            if time.monotonic() > deadline or not self._thread.is_alive():
                raise RuntimeError("the station's server did not start")
            time.sleep(0.02)
        return self

    def stop(self, timeout: float = 10.0) -> None:
        """Ask the server to finish and wait for it (at most ``timeout`` seconds)."""
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        self.hub.stop()

    def snapshot(self) -> bytes | None:
        """The newest frame's views side by side (PNG), or None before the first frame."""
        from ._views import snapshot_png

        bundle = self.hub.current()
        return None if bundle is None else snapshot_png(bundle)

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def __enter__(self) -> Station:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def loopback_only(self) -> bool:
        return is_loopback(self.host)
