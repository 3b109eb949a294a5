"""The control station's server without a browser: who may connect (a loopback bind is open,
any other bind refuses every HTTP and WebSocket request without the token), that a bad
matcher setting returns an error and changes nothing, that no path reaches outside the
page's own folder, and that oversized requests and messages are refused.

The non-loopback server binds 0.0.0.0, but the tests connect to 127.0.0.1 only."""

from __future__ import annotations

import io
import json
import threading
import zipfile
from http.client import HTTPConnection

import pytest

from station_client import first_message_of_type, http, http_json, post_json, ws_connect
from stereors import StereoBM
from stereors.live import Pipeline, paced
from stereors.maps.occupancy import OccupancyGrid
from stereors.sources import StereoSource, synthetic
from stereors.station import Station


@pytest.fixture(scope="module")
def pipeline():
    # Four rendered frames replayed from memory at 20 fps: a camera's stream, cheaply.
    src = synthetic(4, width=160, height=120)
    with Pipeline(paced(src, 20.0, loop=True), src.rig, steps=["depth", "occupancy"], matcher="bm") as p:
        assert p.wait_next(-1, timeout=60) is not None, p.stats().error
        yield p


@pytest.fixture(scope="module")
def open_station(pipeline):
    with Station(pipeline, host="127.0.0.1", port=0) as s:
        yield s


@pytest.fixture(scope="module")
def guarded_station(pipeline):
    with Station(pipeline, host="0.0.0.0", port=0) as s:
        yield s


def base(station: Station) -> str:
    return f"http://127.0.0.1:{station.port}"


def wsurl(station: Station, query: str = "") -> str:
    return f"ws://127.0.0.1:{station.port}/ws{query}"


def test_a_loopback_bind_needs_no_token_and_serves_the_page(open_station):
    assert open_station.token is None and open_station.url == f"http://127.0.0.1:{open_station.port}/"
    status, headers, body = http(base(open_station) + "/")
    assert status == 200 and b"/static/station.js" in body and headers["content-type"].startswith("text/html")
    assert "default-src 'self'" in headers["content-security-policy"] and headers["x-frame-options"] == "DENY"
    status, state = http_json(base(open_station) + "/api/state")
    assert status == 200 and state["steps"] == ["disparity", "depth", "occupancy"] and state["rig"]["width"] == 160
    assert state["matcher"]["name"] == "bm" and state["matcher"]["parameters"]
    with ws_connect(wsurl(open_station)) as ws:
        stats = first_message_of_type(ws, "stats")
        assert "fps" in stats and "frames_dropped" in stats


def test_without_the_token_every_http_and_websocket_request_is_refused(guarded_station):
    token = guarded_station.token
    assert token and len(token) >= 40, "a non-loopback bind generates a token"
    assert f"?token={token}" in guarded_station.url
    paths = ["/", "/static/station.js", "/api/state", "/api/stats", "/api/colorbar.png", "/download/map.zip",
             "/download/cloud.ply", "/download/snapshot.png", "/download/matcher.yml", "/nowhere"]  # fmt: skip
    for path in paths:
        for headers, query in (({}, ""), ({}, "?token=" + "x" * len(token)), ({"Authorization": "Bearer wrong"}, "")):
            status, _, body = http(base(guarded_station) + path + query, headers=headers)
            assert status == 401, (path, query, headers, status)
            assert "token" in json.loads(body)["error"]
    status, _ = post_json(base(guarded_station) + "/api/matcher", {"name": "bm", "params": {}})
    assert status == 401
    for query in ("", "?token=wrong"):
        with pytest.raises(Exception) as refused:  # websockets' InvalidStatus: the handshake got HTTP 403
            ws_connect(wsurl(guarded_station, query))
        assert "403" in str(refused.value)


def test_with_the_token_requests_are_accepted_by_query_header_or_cookie(guarded_station):
    token = guarded_station.token
    status, headers, _ = http(base(guarded_station) + "/?token=" + token)
    assert status == 200
    cookie = headers["set-cookie"]
    assert cookie.startswith(f"stereors_token={token}") and "HttpOnly" in cookie and "SameSite=Strict" in cookie
    assert http(base(guarded_station) + "/api/state", headers={"Authorization": f"Bearer {token}"})[0] == 200
    assert http(base(guarded_station) + "/static/station.js", headers={"Cookie": f"stereors_token={token}"})[0] == 200
    with ws_connect(wsurl(guarded_station, "?token=" + token)) as ws:
        assert first_message_of_type(ws, "stats")["type"] == "stats"
    with ws_connect(wsurl(guarded_station), additional_headers={"Cookie": f"stereors_token={token}"}) as ws:
        assert first_message_of_type(ws, "stats")["type"] == "stats"
    # A page of another site must not open the stream with the user's cookie.
    with pytest.raises(Exception) as refused:
        ws_connect(wsurl(guarded_station, "?token=" + token), origin="http://evil.example")
    assert "403" in str(refused.value)


def test_a_bad_matcher_parameter_returns_an_error_and_changes_nothing(open_station, pipeline):
    before = pipeline.matcher_settings()
    url = base(open_station) + "/api/matcher"
    names = [p["name"] for p in http_json(base(open_station) + "/api/state")[1]["matcher"]["parameters"]]
    assert "blockSize" in names and "numDisparities" in names
    for params, word in (
        ({"blockSize": 4}, "blockSize"),  # even
        ({"blockSize": "nine"}, "blockSize"),
        ({"numDisparities": -16}, "numDisparities"),
        ({"noSuchParameter": 3}, "noSuchParameter"),
    ):
        status, reply = post_json(url, {"name": "bm", "params": params})
        assert status == 400, (params, reply)
        assert word in reply["error"], reply
        assert pipeline.matcher_settings() == before
        assert (reply["matcher"]["name"], reply["matcher"]["params"]) == (before[0], json.loads(json.dumps(before[1])))
    status, reply = post_json(url, {"name": "no_such_matcher", "params": {}})
    assert status == 400 and "no_such_matcher" in reply["error"] and pipeline.matcher_settings() == before
    for body in (b"not json", b"[1, 2]", b'{"name": 3}', b'{"name": "bm", "params": [1]}'):
        status, _, raw = http(url, method="POST", body=body, headers={"Content-Type": "application/json"})
        assert status == 400 and json.loads(raw)["error"], body
    assert pipeline.matcher_settings() == before


def test_a_good_matcher_parameter_is_applied_and_saved_as_filestorage(open_station, pipeline, tmp_path):
    import cv2

    name, params = pipeline.matcher_settings()
    block = 11 if params.get("blockSize") != 11 else 13
    try:
        status, reply = post_json(base(open_station) + "/api/matcher", {"name": name, "params": {"blockSize": block}})
        assert status == 200 and reply["matcher"]["params"]["blockSize"] == block
        assert pipeline.matcher_settings()[1]["blockSize"] == block
        status, headers, body = http(base(open_station) + "/download/matcher.yml")
        assert status == 200 and "attachment" in headers["content-disposition"]
        path = tmp_path / "matcher.yml"
        path.write_bytes(body)
        loaded = StereoBM.load(path)  # what the drop-in reads back
        assert loaded.getBlockSize() == block
        assert loaded.getNumDisparities() == params["numDisparities"]
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
        try:  # and what cv2 itself reads
            bm = cv2.StereoBM.create()
            bm.read(fs.getFirstTopLevelNode())
            assert bm.getBlockSize() == block
        finally:
            fs.release()
    finally:
        pipeline.set_matcher(name, params)


def test_static_files_come_only_from_the_page_folder(open_station):
    for ok in ("/static/station.js", "/static/station.css", "/static/index.html"):
        assert http(base(open_station) + ok)[0] == 200, ok
    for path in ("/static/../__init__.py", "/static/..%2F_app.py", "/static/%2e%2e%2f%2e%2e%2fcli%2fserve.py",
                 "/static/__init__.py", "/static/_app.py", "/static/..", "/static/%2e%2e", "/static//etc/passwd",
                 "/static/..%5c_app.py", "/static/station.js%00.png"):  # fmt: skip
        status, _, body = http(base(open_station) + path)
        assert status == 404, (path, status)
        assert b"import" not in body and b"root:" not in body
    # A raw request line with a dot-dot path (urllib would normalise nothing, but be explicit).
    conn = HTTPConnection("127.0.0.1", open_station.port, timeout=10)
    try:
        conn.request("GET", "/static/../../../../etc/passwd")
        r = conn.getresponse()
        assert r.status == 404 and b"root:" not in r.read()
    finally:
        conn.close()


def test_oversized_requests_and_messages_are_refused(open_station, pipeline):
    before = pipeline.matcher_settings()
    big = json.dumps({"name": "bm", "params": {"blockSize": 9}, "pad": "x" * 100_000}).encode()
    status, _, body = http(base(open_station) + "/api/matcher", method="POST", body=big,
                           headers={"Content-Type": "application/json"})  # fmt: skip
    assert status == 413 and "too large" in json.loads(body)["error"]
    assert pipeline.matcher_settings() == before
    # A body without a length (chunked) is refused before it is read.
    conn = HTTPConnection("127.0.0.1", open_station.port, timeout=10)
    try:
        conn.request("POST", "/api/matcher", body=iter([b'{"name": "bm"}']), encode_chunked=True)
        assert conn.getresponse().status == 411
    finally:
        conn.close()
    # An over-long header block is refused by the HTTP parser.
    status, _, _ = http(base(open_station) + "/api/stats", headers={"X-Padding": "y" * 40_000})
    assert status == 431
    from websockets.exceptions import ConnectionClosed

    with ws_connect(wsurl(open_station), max_size=None) as ws:
        first_message_of_type(ws, "stats")
        ws.send("z" * 200_000)
        with pytest.raises(ConnectionClosed) as closed:
            for _ in range(1000):
                ws.recv(timeout=10)
        assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009  # message too big


def test_downloads_give_the_map_the_cloud_and_a_snapshot(open_station, tmp_path):
    import cv2

    from stereors.cloud import load_ply

    status, headers, body = http(base(open_station) + "/download/map.zip")
    assert status == 200 and headers["content-type"] == "application/zip", body
    with zipfile.ZipFile(io.BytesIO(body)) as z:
        names = sorted(z.namelist())
        # the YAML and the one image it names (saved under a content-hash name)
        assert len(names) == 2 and "stereors_map.yaml" in names, names
        assert any(n.startswith("stereors_map.") and n.endswith(".pgm") for n in names), names
        z.extractall(tmp_path)
    grid = OccupancyGrid.load(tmp_path / "stereors_map.yaml")
    assert grid.resolution > 0 and grid.data.size > 0
    # The synthetic source's camera mounting gives the floor: the map has known cells.
    assert int((grid.data >= 0).sum()) > 10, "the occupancy map is all unknown"
    status, _, body = http(base(open_station) + "/download/cloud.ply")
    assert status == 200
    (tmp_path / "cloud.ply").write_bytes(body)
    points, colours = load_ply(tmp_path / "cloud.ply")
    assert len(points) > 100 and colours is not None and float(points[:, 2].max()) <= 5.0
    status, _, body = http(base(open_station) + "/download/snapshot.png")
    assert status == 200
    import numpy as np

    img = cv2.imdecode(np.frombuffer(body, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.shape[0] >= 240 and img.std() > 5


class StallingSource(StereoSource):
    """A camera that delivers a few frames and then none (bounded: it gives up after 30 s or
    when released)."""

    def __init__(self, frames, rig):
        super().__init__()
        self._frames, self._rig, self.release = frames, rig, threading.Event()

    @property
    def rig(self):
        return self._rig

    def _read(self, start, stop, wanted):
        yield from enumerate(self._frames)
        self.release.wait(30)


def test_a_source_that_stops_keeps_the_page_up_and_says_since_when(tmp_path):
    src = synthetic(2, width=160, height=120)
    stalling = StallingSource(list(src), src.rig)
    pipeline = Pipeline(stalling, stalling.rig, steps=["depth"], stall_timeout=0.5)
    try:
        with pipeline, Station(pipeline, host="127.0.0.1", port=0) as station:
            with ws_connect(wsurl(station)) as ws:
                for _ in range(60):  # stats come twice a second: at most 30 s
                    stats = first_message_of_type(ws, "stats")
                    if stats["error"] and "no frames since" in stats["error"]:
                        break
                else:
                    raise AssertionError(f"no 'no frames since' in the stats: {stats}")
                assert stats["source_alive"] is False or stats["frames_in"] == 2
            status, _, body = http(base(station) + "/")
            assert status == 200 and b"station.js" in body
            assert http(base(station) + "/download/snapshot.png")[0] == 200  # the last frame is still there
    finally:
        stalling.release.set()
