"""``stereors live`` on a synthetic source with --frames and --record (the recording read
back as a source, rig included), and the Foxglove stream received by a WebSocket client on
loopback."""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import time

import numpy as np
import pytest

from stereors import OccupancyGrid, StereoBM, sources
from stereors.cli import main
from stereors.live import LEFT_TOPIC, RIGHT_TOPIC, Pipeline, paced


def test_live_command_records_inputs_and_results_that_read_back(tmp_path, capsys):
    out = tmp_path / "live.mcap"
    code = main(
        ["live", "synthetic:3", "--steps", "depth", "occupancy", "--param", "numDisparities=32", "--param",
         "blockSize=9", "--frames", "2", "--record", str(out), "--quiet", "-o", str(tmp_path / "out")]
    )  # fmt: skip
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "stopped (" in printed and "recording:" in printed
    assert out.is_file() and not list(tmp_path.glob(".*.tmp"))
    # The output folder: the summary, the matcher file the drop-in reads, the map.
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["frames_processed"] >= 2 and summary["matcher_params"]["numDisparities"] == 32
    assert StereoBM.load(tmp_path / "out" / "matcher.yml").getBlockSize() == 9
    assert OccupancyGrid.load(tmp_path / "out" / "map.yaml").shape == (240, 240)
    replay = sources.bag(out, LEFT_TOPIC, RIGHT_TOPIC)
    frames = list(replay)
    assert len(frames) >= 2
    rig = sources.synthetic(1).rig
    assert (replay.rig.width, replay.rig.height) == (rig.width, rig.height)
    assert replay.rig.focal_px == pytest.approx(rig.focal_px) and replay.rig.baseline == pytest.approx(rig.baseline)
    original = {f.index: f for f in sources.synthetic(3)}
    # Every recorded pair is one of the source's frames, byte for byte.
    for f in frames:
        assert any(np.array_equal(f.left, o.left) and np.array_equal(f.right, o.right) for o in original.values())
    from mcap.reader import make_reader

    with open(out, "rb") as fh:
        topics = {ch.topic for ch in make_reader(fh).get_summary().channels.values()}
    assert {"/stereors/disparity", "/stereors/depth", "/stereors/map", "/stereo/left/camera_info"} <= topics


def test_live_command_reports_a_dead_camera_without_a_traceback(tmp_path, capsys):
    argv = ["live", "camera:/nonexistent/a.avi,/nonexistent/b.avi", "--rig", _rig_file(tmp_path), "--duration", "1"]
    code = main([*argv, "-o", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 1
    assert "cannot open camera" in captured.err and "Traceback" not in captured.err + captured.out


def _rig_file(folder) -> str:
    rig = sources.synthetic(1).rig
    path = folder / "rig.yaml"
    path.write_text(
        f"focal_px: {rig.focal_px}\nbaseline: {rig.baseline}\ncx: {rig.cx}\ncy: {rig.cy}\n"
        f"width: {rig.width}\nheight: {rig.height}\n"
    )
    return str(path)


def test_live_command_rejects_bad_matcher_parameters(tmp_path, capsys):
    code = main(["live", "synthetic:2", "--param", "numDisparities=20", "--frames", "1", "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "numDisparities must be" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


# -- a minimal WebSocket client (RFC 6455), enough to read what a Foxglove server sends ------


def _recv_exact(sock: socket.socket, n: int) -> bytes:
    buf = b""
    while len(buf) < n:
        chunk = sock.recv(n - len(buf))
        if not chunk:
            raise ConnectionError("the server closed the connection")
        buf += chunk
    return buf


def _frame(sock: socket.socket) -> tuple[int, bytes]:
    b0, b1 = _recv_exact(sock, 2)
    n = b1 & 0x7F
    if n == 126:
        n = struct.unpack(">H", _recv_exact(sock, 2))[0]
    elif n == 127:
        n = struct.unpack(">Q", _recv_exact(sock, 8))[0]
    return b0 & 0x0F, _recv_exact(sock, n)


def _send_text(sock: socket.socket, text: str) -> None:
    data, mask = text.encode(), os.urandom(4)
    head = bytes([0x81]) + (
        bytes([0x80 | len(data)]) if len(data) < 126 else bytes([0x80 | 126]) + struct.pack(">H", len(data))
    )
    sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))


def test_foxglove_stream_reaches_a_client_on_loopback():
    pytest.importorskip("foxglove", reason="foxglove-sdk is the optional extra 'foxglove'")
    from stereors.live import FoxgloveBridge

    src = paced(sources.synthetic(1, width=160, height=120), fps=20, loop=True, frames=200)
    steps = ["depth", "occupancy", "ged", "objects", "gap"]
    pipeline = Pipeline(src, steps=steps, matcher_params={"numDisparities": 32, "blockSize": 9})
    bridge = FoxgloveBridge(pipeline.rig, port=0)
    results: dict[int, object] = {}
    pipeline.subscribe(lambda r: results.__setitem__(r.stamp_ns, r))  # before the bridge sends it
    pipeline.subscribe(bridge)
    try:
        with socket.create_connection(("127.0.0.1", bridge.port), timeout=5) as sock:
            key = base64.b64encode(os.urandom(16)).decode()
            sock.sendall(
                (
                    f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{bridge.port}\r\nUpgrade: websocket\r\n"
                    f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                    "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n"
                ).encode()
            )
            head = b""
            while b"\r\n\r\n" not in head:
                head += sock.recv(1)
            assert head.startswith(b"HTTP/1.1 101")
            channels: dict[str, dict] = {}
            end = time.monotonic() + 10
            while len(channels) < 10 and time.monotonic() < end:
                op, payload = _frame(sock)
                if op == 1:
                    msg = json.loads(payload)
                    if msg.get("op") == "advertise":
                        channels.update({c["topic"]: c for c in msg["channels"]})
            assert {c["schemaName"] for c in channels.values()} >= {
                "foxglove.CompressedImage", "foxglove.RawImage", "foxglove.PointCloud", "foxglove.Grid",
                "foxglove.SceneUpdate"
            }  # fmt: skip
            assert {channels[t]["encoding"] for t in ("/stereors/ged", "/stereors/objects", "/stereors/gap")} == {
                "json"
            }
            wanted = {1: "/stereors/left/compressed", 2: "/stereors/map", 3: "/stereors/points",
                      4: "/stereors/objects/scene", 5: "/stereors/gap", 6: "/stereors/ged", 7: "/stereors/objects"}  # fmt: skip
            subs = [{"id": k, "channelId": channels[t]["id"]} for k, t in wanted.items()]
            _send_text(sock, json.dumps({"op": "subscribe", "subscriptions": subs}))
            pipeline.start()
            got: dict[int, tuple[int, bytes]] = {}
            end = time.monotonic() + 15
            while len(got) < len(wanted) and time.monotonic() < end:
                op, payload = _frame(sock)
                if op == 2 and payload[0] == 1:  # binary "message data": subscription id, log time, message
                    sub_id, log_time = struct.unpack("<IQ", payload[1:13])
                    got[sub_id] = (log_time, payload[13:])
            assert set(got) == set(wanted) and all(len(body) > 0 for _, body in got.values())
            # The JSON channels carry the values of the frame they are stamped with.
            gap_time, gap = got[5][0], json.loads(got[5][1])
            assert gap["found"] == results[gap_time].gap.found and gap["reason"] == results[gap_time].gap.reason
            ged_time, ged = got[6][0], json.loads(got[6][1])
            np.testing.assert_array_equal(np.array(ged["min_depth_m"]), results[ged_time].ged.min_depth)
            obj_time, objects = got[7][0], json.loads(got[7][1])
            assert [o["bbox_px"] for o in objects["objects"]] == [list(o.bbox) for o in results[obj_time].objects]
    finally:
        pipeline.stop()
        bridge.close()
    assert bridge.messages > 0
