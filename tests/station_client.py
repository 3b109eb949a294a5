"""Small loopback-only HTTP and WebSocket clients for the station tests (stdlib urllib and
websockets' sync client), every call with a timeout."""

from __future__ import annotations

import json
import urllib.error
import urllib.request
from typing import Any

TIMEOUT_S = 10.0


def http(
    url: str, *, method: str = "GET", body: bytes | None = None, headers: dict[str, str] | None = None
) -> tuple[int, dict[str, str], bytes]:
    """(status, headers, body) of one request to a 127.0.0.1 URL."""
    assert url.startswith("http://127.0.0.1:"), url  # tests talk to this machine only
    req = urllib.request.Request(url, data=body, method=method, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=TIMEOUT_S) as r:
            return r.status, {k.lower(): v for k, v in r.headers.items()}, r.read()
    except urllib.error.HTTPError as e:
        return e.code, {k.lower(): v for k, v in e.headers.items()}, e.read()


def http_json(url: str, **kwargs: Any) -> tuple[int, Any]:
    status, _, body = http(url, **kwargs)
    return status, json.loads(body)


def post_json(url: str, payload: Any, headers: dict[str, str] | None = None) -> tuple[int, Any]:
    data = json.dumps(payload).encode()
    return http_json(url, method="POST", body=data, headers={"Content-Type": "application/json", **(headers or {})})


def ws_connect(url: str, **kwargs: Any) -> Any:
    from websockets.sync.client import connect

    assert url.startswith("ws://127.0.0.1:"), url
    return connect(url, open_timeout=TIMEOUT_S, close_timeout=2, **kwargs)


def first_message_of_type(ws: Any, kind: str, limit: int = 200) -> dict[str, Any]:
    """The first JSON message of ``kind`` within ``limit`` messages (binary ones skipped)."""
    for _ in range(limit):
        message = ws.recv(timeout=TIMEOUT_S)
        if isinstance(message, str):
            data = json.loads(message)
            if data.get("type") == kind:
                return data
    raise AssertionError(f"no {kind!r} message in {limit} messages")
