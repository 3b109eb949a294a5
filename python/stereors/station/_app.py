"""The station's routes (Starlette): the page and its static files, the matcher panel's JSON
API, the downloads, and the WebSocket stream.

Stream protocol (``/ws``): the server sends a JSON text message ``{"type": "stats", ...}``
twice a second whether or not frames arrive (so the page can say "no frames since ..."), and
per rendered result a JSON ``{"type": "frame", "index", "views": {name: description}}``
followed by one binary message per view: one byte ``n``, the view name in ``n`` ASCII bytes,
then the JPEG or PNG. The client may send small text messages (anything over the size limit
closes the connection with code 1009, a flood with 1008); their content is ignored.
"""

from __future__ import annotations

import importlib.resources
import json
import math
import time
from typing import Any

import anyio
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from ._adapter import jsonable, matcher_choices, parameter_dicts, stats_dict
from ._downloads import map_zip, matcher_file, point_cloud_ply
from ._hub import ViewHub
from ._views import VIEWS, colour_bar_png, snapshot_png

__all__ = ["STATIC_TYPES", "build_app", "static_files"]

STATIC_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8", ".css": "text/css"}
_STATS_PERIOD_S = 0.5
_POLL_S = 0.03
_SEND_TIMEOUT_S = 10.0  # a client that takes longer to take one frame is dropped
_MAX_CLIENT_MESSAGES = 50  # per 10 s
# One connection streams at most this long; the page reconnects by itself, so no server loop
# runs without an end.
_MAX_STREAM_S = 6 * 3600.0


def static_files() -> dict[str, tuple[str, bytes]]:
    """name -> (content type, bytes) of the files shipped in ``stereors/station/static``: the
    only files the server sends, read once, so no request path can reach anything else."""
    folder = importlib.resources.files("stereors.station") / "static"
    out = {}
    for entry in folder.iterdir():
        suffix = "." + entry.name.rsplit(".", 1)[-1] if "." in entry.name else ""
        if entry.is_file() and suffix in STATIC_TYPES:
            out[entry.name] = (STATIC_TYPES[suffix], entry.read_bytes())
    return out


def _message(exc: BaseException) -> str:
    """An exception's message (a KeyError's ``str`` is the repr of its argument)."""
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    return str(exc)


def _error(message: str, status: int = 400) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


def _download(body: bytes, media_type: str, filename: str) -> Response:
    return Response(body, media_type=media_type, headers={"content-disposition": f'attachment; filename="{filename}"'})


def _rig_dict(rig: Any) -> dict[str, Any]:
    fields = ("focal_px", "baseline", "cx", "cy", "width", "height")
    return jsonable({k: getattr(rig, k, None) for k in fields})


def build_app(hub: ViewHub, *, title: str = "stereors station") -> Starlette:
    """The station's ASGI app over ``hub`` (wrap it in :class:`stereors.station._guard.Guard`)."""
    pipeline = hub.pipeline
    files = static_files()
    colour_bar = colour_bar_png()

    def page(request: Request) -> Response:
        media, body = files["index.html"]
        return Response(body.replace(b"{{title}}", title.encode()), media_type=media)

    def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in files:
            return _error(f"no such file: {name!r}", 404)
        media, body = files[name]
        return Response(body, media_type=media)

    def colourbar(request: Request) -> Response:
        return Response(colour_bar, media_type="image/png")

    def matcher_state() -> dict[str, Any]:
        name, params = pipeline.matcher_settings()
        return jsonable(
            {
                "name": name,
                "params": dict(params),
                "choices": matcher_choices(pipeline),
                "parameters": parameter_dicts(pipeline.matcher_parameters(name)),
            }
        )

    def state(request: Request) -> Response:
        steps = [str(s) for s in pipeline.steps]
        return JSONResponse(
            {
                "title": title,
                "views": list(VIEWS),
                "steps": steps,
                "rig": _rig_dict(pipeline.rig),
                "matcher": matcher_state(),
                "max_depth_m": hub.max_depth,
            }
        )

    def stats(request: Request) -> Response:
        return JSONResponse(stats_dict(pipeline.stats()))

    def parameters(request: Request) -> Response:
        name = request.path_params["name"]
        try:
            return JSONResponse({"name": name, "parameters": parameter_dicts(pipeline.matcher_parameters(name))})
        except (ValueError, TypeError, KeyError) as exc:
            return _error(_message(exc), 404)

    async def set_matcher(request: Request) -> Response:
        try:
            body = json.loads(await request.body())
        except (json.JSONDecodeError, UnicodeDecodeError):
            return _error('the body must be JSON: {"name": MATCHER, "params": {NAME: VALUE, ...}}')
        if not isinstance(body, dict) or not isinstance(body.get("name"), str):
            return _error('the body must be a JSON object with "name" (a matcher name) and "params" (an object)')
        params = body.get("params", {})
        if not isinstance(params, dict):
            return _error('"params" must be a JSON object of parameter names and values')
        if any(isinstance(v, float) and not math.isfinite(v) for v in params.values()):
            return _error("parameter values must be finite numbers")
        try:
            pipeline.set_matcher(body["name"], params)
        except (ValueError, TypeError, KeyError) as exc:
            return JSONResponse({"error": _message(exc), "matcher": matcher_state()}, status_code=400)
        return JSONResponse({"ok": True, "matcher": matcher_state()})

    def save_matcher(request: Request) -> Response:
        name, _ = pipeline.matcher_settings()
        return _download(matcher_file(pipeline), "application/x-yaml", f"stereors_{name}.yml")

    def latest_or_error() -> Any:
        result = pipeline.latest()
        if result is None:
            raise LookupError("no frame has arrived yet")
        return result

    def download_map(request: Request) -> Response:
        try:
            return _download(map_zip(latest_or_error()), "application/zip", "stereors_map.zip")
        except (LookupError, ValueError) as exc:
            return _error(str(exc), 404)

    def download_cloud(request: Request) -> Response:
        try:
            body = point_cloud_ply(latest_or_error(), pipeline.rig, max_depth=hub.max_depth)
        except (LookupError, ValueError) as exc:
            return _error(str(exc), 404)
        return _download(body, "application/octet-stream", "stereors_cloud.ply")

    def download_snapshot(request: Request) -> Response:
        bundle = hub.current()
        if bundle is None:
            return _error("no frame has arrived yet", 404)
        return _download(snapshot_png(bundle), "image/png", f"stereors_snapshot_{bundle.index}.png")

    async def stream(ws: WebSocket) -> None:
        await ws.accept()
        if not hub.enter():
            await ws.close(code=1013, reason=f"at most {hub.max_clients} viewers at once")
            return
        try:
            async with anyio.create_task_group() as tg:
                tg.start_soon(_drain, ws, tg.cancel_scope)
                await _send_frames(ws, hub)
                tg.cancel_scope.cancel()
        except (WebSocketDisconnect, anyio.ClosedResourceError, OSError, TimeoutError):
            pass
        finally:
            hub.leave()

    routes = [
        Route("/", page),
        Route("/static/{name}", static),
        Route("/api/colorbar.png", colourbar),
        Route("/api/state", state),
        Route("/api/stats", stats),
        Route("/api/matcher", set_matcher, methods=["POST"]),
        Route("/api/matcher/{name}/parameters", parameters),
        Route("/download/matcher.yml", save_matcher),
        Route("/download/map.zip", download_map),
        Route("/download/cloud.ply", download_cloud),
        Route("/download/snapshot.png", download_snapshot),
        WebSocketRoute("/ws", stream),
    ]
    return Starlette(routes=routes)


async def _drain(ws: WebSocket, scope: anyio.CancelScope) -> None:
    """Read (and ignore) what the client sends until it leaves or floods."""
    window_start, count = time.monotonic(), 0
    while True:
        message = await ws.receive()
        if message["type"] == "websocket.disconnect":
            scope.cancel()
            return
        now = time.monotonic()
        if now - window_start > 10.0:
            window_start, count = now, 0
        count += 1
        if count > _MAX_CLIENT_MESSAGES:
            await ws.close(code=1008, reason="too many messages")
            scope.cancel()
            return


async def _send_frames(ws: WebSocket, hub: ViewHub) -> None:
    """Stats twice a second, and each new bundle (the latest only) as it is rendered; ends
    when the client leaves or the server stops."""
    last_seq, next_stats = -1, 0.0
    end = time.monotonic() + _MAX_STREAM_S
    while not hub.stopping:
        now = time.monotonic()
        if now > end:
            await ws.close(code=1001, reason="stream time limit; reconnect")
            return
        if now >= next_stats:
            payload = stats_dict(hub.pipeline.stats())
            payload.update(type="stats", render_error=hub.error, viewers=hub.clients, server_time=time.time())
            with anyio.fail_after(_SEND_TIMEOUT_S):
                await ws.send_text(json.dumps(payload))
            next_stats = now + _STATS_PERIOD_S
        seq, bundle = hub.latest()
        if bundle is None or seq == last_seq:
            await anyio.sleep(_POLL_S)
            continue
        last_seq = seq
        header = {"type": "frame", "index": bundle.index, "timestamp": bundle.timestamp, "views": bundle.meta}
        with anyio.fail_after(_SEND_TIMEOUT_S):
            await ws.send_text(json.dumps(header))
            for name, (_mime, data) in bundle.images.items():
                tag = name.encode("ascii")
                await ws.send_bytes(bytes([len(tag)]) + tag + data)
