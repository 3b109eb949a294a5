"""ASGI middleware in front of every route: the token check (HTTP and WebSocket alike), a
same-origin check on WebSocket handshakes, bounds on request headers and bodies, and the
headers that keep the page to its own origin (no framing, no sniffing, no referrer carrying
the token)."""

from __future__ import annotations

import json
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any
from urllib.parse import urlsplit

from ._auth import COOKIE, TokenCheck

__all__ = ["Guard"]

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

_SECURITY_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"no-referrer"),
    (b"cache-control", b"no-store"),
    (
        b"content-security-policy",
        b"default-src 'self'; img-src 'self' blob: data:; connect-src 'self'; script-src 'self'; "
        b"style-src 'self'; frame-ancestors 'none'",
    ),
]


def _headers(scope: Scope) -> dict[str, str]:
    return {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers", [])}


def _same_origin(headers: dict[str, str]) -> bool:
    """A browser's WebSocket handshake names the page's origin: it must be this server (a page
    of another site must not drive the station with the user's cookie). Non-browser clients
    send no Origin."""
    origin = headers.get("origin")
    if origin is None:
        return True
    return urlsplit(origin).netloc.lower() == headers.get("host", "").lower()


async def _reply(send: Send, status: int, message: str) -> None:
    body = json.dumps({"error": message}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers + _SECURITY_HEADERS})
    await send({"type": "http.response.body", "body": body})


class Guard:
    """Wraps the station's ASGI app; see the module docstring. ``max_body`` and ``max_headers``
    are in bytes."""

    def __init__(
        self, app: ASGIApp, check: TokenCheck, *, max_body: int, max_headers: int, secure_cookie: bool = False
    ) -> None:
        self.app, self.check, self.max_body, self.max_headers = app, check, int(max_body), int(max_headers)
        self.secure_cookie = secure_cookie

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        kind = scope["type"]
        if kind not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        header_bytes = sum(len(k) + len(v) + 4 for k, v in scope.get("headers", []))
        if header_bytes > self.max_headers:
            if kind == "websocket":
                await receive()
                await send({"type": "websocket.close", "code": 1009, "reason": "headers too large"})
            else:
                await _reply(send, 431, f"request headers too large (at most {self.max_headers} bytes)")
            return
        headers = _headers(scope)
        accepted, from_query = self.check.accepts(scope.get("query_string", b""), headers)
        if kind == "websocket":
            if not accepted or not _same_origin(headers):
                await receive()  # the websocket.connect message
                await send({"type": "websocket.close", "code": 1008, "reason": "token required"})
                return
            await self.app(scope, receive, send)
            return
        if not accepted:
            await _reply(send, 401, "this station needs its token: open the link printed by `stereors serve`")
            return
        length = headers.get("content-length")
        if scope.get("method") in ("POST", "PUT", "PATCH"):
            if length is None or not length.isdigit():
                await _reply(send, 411, "a request body needs a Content-Length")
                return
        if length is not None and (not length.isdigit() or int(length) > self.max_body):
            await _reply(send, 413, f"request body too large (at most {self.max_body} bytes)")
            return
        cookie = None
        if from_query:
            token = self.check.candidates(scope.get("query_string", b""), {})[0]
            flags = "; HttpOnly; SameSite=Strict; Path=/" + ("; Secure" if self.secure_cookie else "")
            cookie = f"{COOKIE}={token}{flags}".encode("latin-1")

        async def send_with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                extra = list(_SECURITY_HEADERS)
                if cookie is not None:
                    extra.append((b"set-cookie", cookie))
                present = {k.lower() for k, _ in message.get("headers", [])}
                message["headers"] = list(message.get("headers", [])) + [(k, v) for k, v in extra if k not in present]
            await send(message)

        await self.app(scope, receive, send_with_headers)
