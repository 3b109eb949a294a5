"""``stereors run`` / ``stereors.run`` over recordings: the disparities equal the matcher's on
each pair for a folder, a side-by-side video and a ROS 2 bag; a killed and resumed run
equals an uninterrupted one; every pipeline writes its files, summary and map; MCAP results
read back; bad input gives one line and a non-zero exit, never a traceback."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

import stereors
from recordings import LEFT_TOPIC, RIG_FIELDS, RIGHT_TOPIC, real_pairs, write_bag, write_folder, write_video
from stereors import StereoError, sources
from stereors.batch import read_depth, read_disparity
from stereors.cli import main
from stereors.matching import resolve_matcher
from stereors.sources import Frame

N = 4
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def pairs(test_data: Path):
    return real_pairs(test_data, N)


def _gray(img: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img


def _expected(frames: list[Frame]) -> list[np.ndarray]:
    match = resolve_matcher("sgbm", num_disparities=64, block_size=5)
    return [match(_gray(f.left), _gray(f.right)) for f in frames]


def _rig_yaml(path: Path, w: int = 96, h: int = 64) -> Path:
    path.write_text(yaml.safe_dump({**RIG_FIELDS, "width": w, "height": h}))
    return path


def _read_all(folder: Path, sub: str = "disparity") -> list[np.ndarray]:
    return [read_disparity(p) for p in sorted((folder / sub).iterdir())]


def test_disparity_over_folder_video_and_bag_equals_the_matcher(tmp_path: Path, pairs, capsys) -> None:
    write_folder(tmp_path / "folder", pairs)
    video = write_video(tmp_path / "sbs.avi", [np.hstack(p) for p in pairs])
    bag = write_bag(tmp_path / "bag", pairs, kind="mcap")
    cases = [
        (["folder"], sources.open_source(tmp_path / "folder")),
        (["sbs.avi"], sources.side_by_side(video)),
        (["bag", "--topics", LEFT_TOPIC, RIGHT_TOPIC], sources.bag(bag, LEFT_TOPIC, RIGHT_TOPIC)),
    ]
    for args, src in cases:
        out = tmp_path / ("out_" + args[0])
        assert main(["run", "disparity", str(tmp_path / args[0]), *args[1:], "-o", str(out), "--no-progress"]) == 0
        expected = _expected(list(src))
        got = _read_all(out)
        assert len(got) == N
        for g, e in zip(got, expected, strict=False):
            np.testing.assert_array_equal(g, e)  # NaN where the matcher has none
        summary = json.loads((out / "summary.json").read_text())
        assert summary["frames"] == N and summary["computed"] == N
        assert (out / "summary.csv").read_text().count("\n") == N + 1
    assert "4 frames (4 computed, 0 resumed)" in capsys.readouterr().out


def test_png_carries_its_scale_and_npy_is_exact(tmp_path: Path, pairs) -> None:
    write_folder(tmp_path / "f", pairs[:2])
    assert (
        main(
            [
                "run",
                "disparity",
                str(tmp_path / "f"),
                "-o",
                str(tmp_path / "o"),
                "--format",
                "npy",
                "--matcher",
                "sad",
                "--num-disparities",
                "32",
                "--no-progress",
            ]
        )
        == 0
    )
    frames = list(sources.open_source(tmp_path / "f"))
    sad = resolve_matcher("sad", num_disparities=32, block_size=5)
    for f, path in zip(frames, sorted((tmp_path / "o" / "disparity").iterdir()), strict=False):
        assert path.suffix == ".npy"
        np.testing.assert_array_equal(np.load(path), sad(_gray(f.left), _gray(f.right)))
    from stereors.batch._png16 import png_text

    assert main(["run", "disparity", str(tmp_path / "f"), "-o", str(tmp_path / "p"), "--no-progress"]) == 0
    png = sorted((tmp_path / "p" / "disparity").iterdir())[0]
    assert png_text(png.read_bytes())["stereors:disparity_scale"] == "256"
    assert cv2.imread(str(png), cv2.IMREAD_UNCHANGED).dtype == np.uint16


def _cli(args: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "stereors.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        cwd=REPO,
    )


def test_killed_and_resumed_run_equals_an_uninterrupted_one(tmp_path: Path) -> None:
    n = 16
    args = ["run", "depth", f"synthetic:{n}", "--no-progress", "--format", "npy"]
    whole = tmp_path / "whole"
    assert main([*args, "-o", str(whole)]) == 0
    killed = tmp_path / "killed"
    proc = _cli([*args, "-o", str(killed)])
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline and len(list(killed.glob("frames/*.json"))) < 3:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    done_before = len(list((killed / "frames").glob("*.json")))
    assert 0 < done_before < n, "the run must be killed mid-way"
    assert not (killed / "summary.json").exists()
    assert main([*args, "-o", str(killed)]) == 0
    summary = json.loads((killed / "summary.json").read_text())
    assert summary["resumed"] >= done_before and summary["computed"] == n - summary["resumed"]
    for a, b in zip(sorted((whole / "depth").iterdir()), sorted((killed / "depth").iterdir()), strict=True):
        assert a.name == b.name and a.read_bytes() == b.read_bytes()
    assert not list(killed.rglob("*.tmp"))
    # Resuming with other settings is refused, not mixed in.
    assert main([*args[:-2], "-o", str(killed), "--matcher", "bm"]) == 2


def test_python_run_yields_results_in_order(tmp_path: Path) -> None:
    src = sources.synthetic(3, width=96, height=64)
    results = list(stereors.run("cloud", src, tmp_path / "c", num_disparities=16, max_depth=4.0))
    assert [r.index for r in results] == [0, 1, 2]
    pts, colors = stereors.load_ply(tmp_path / "c" / results[1].paths[0])
    assert np.array_equal(pts, results[1].data["points"]) and np.array_equal(colors, results[1].data["colors"])
    assert float(pts[:, 2].max()) <= 4.0
    again = list(stereors.run("cloud", src, tmp_path / "c", num_disparities=16, max_depth=4.0))
    assert all(r.resumed for r in again) and np.array_equal(again[1].data["points"], pts)


@pytest.mark.parametrize(
    "pipeline,expect",
    [
        ("ged", ["ged/000000.png", "ged/000000.npy"]),
        ("occupancy", ["grids/000000.yaml", "grids/000000.*.pgm", "map.yaml", "map.*.pgm", "map.png"]),
        ("objects", ["objects/000000.png"]),
        ("gap", ["gap/000000.png"]),
        (
            "terrain",
            ["terrain/000000.ply", "terrain.ply", "terrain_map.yaml", "terrain_map.*.pgm", "terrain_top_down.png"],
        ),
        ("depth", ["depth/000000.png"]),
    ],
)
def test_every_pipeline_writes_its_files(tmp_path: Path, pipeline: str, expect: list[str]) -> None:
    out = tmp_path / "o"
    assert main(["run", pipeline, "synthetic:2", "-o", str(out), "--no-progress"]) == 0
    for rel in expect:  # map images carry their content's hash in the name
        assert [p for p in out.glob(rel) if p.is_file()], rel
    rows = (out / "summary.csv").read_text().splitlines()
    assert rows[0].startswith("frame,timestamp") and len(rows) == 3


def test_depth_png_is_millimetres(tmp_path: Path) -> None:
    src = sources.synthetic(1, width=96, height=64)
    r = next(iter(stereors.run("depth", src, tmp_path, num_disparities=16)))
    back = read_depth(tmp_path / r.paths[0])
    ok = np.isfinite(r.data["depth"]) & (r.data["depth"] < 65.0)
    np.testing.assert_allclose(back[ok], r.data["depth"][ok], atol=0.0005 + 1e-6)


def test_accumulated_occupancy_equals_from_observations(tmp_path: Path) -> None:
    from stereors import OccupancyGrid

    run = stereors.run("occupancy", sources.synthetic(3, width=160, height=120), tmp_path)
    grids = [r.data["grid"] for r in run]
    expect = OccupancyGrid.from_observations(grids)
    got = OccupancyGrid.load(tmp_path / "map.yaml")
    assert np.array_equal(got.data == 100, expect.data > 65) and np.array_equal(got.data == -1, expect.data == -1)
    assert np.array_equal(run.accumulated.grid().data, expect.data)


def test_terrain_map_equals_one_mapper_fed_every_frame(tmp_path: Path) -> None:
    import math

    from stereors import TerrainMapper

    path = [(0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), (0.0, 0.0, math.pi)]
    src = sources.synthetic(path, width=128, height=96)
    list(stereors.run("terrain", src, tmp_path))
    mapper = TerrainMapper(src.rig, (0.0, 0.0, 0.3), pitch=math.radians(3.0))
    for f in src:
        mapper.add(f.left, f.right, f.pose[2])
    pts, colors = stereors.load_ply(tmp_path / "terrain.ply")
    np.testing.assert_array_equal(pts, mapper.points.astype(np.float32))
    np.testing.assert_array_equal(colors, mapper.colours[:, ::-1])


def test_mcap_results_read_back(tmp_path: Path, pairs) -> None:
    from mcap.reader import make_reader
    from rosbags.typesys import Stores, get_typestore

    bag = write_bag(tmp_path / "bag", pairs, kind="sqlite3")
    mcap_path = tmp_path / "results.mcap"
    assert (
        main(
            [
                "run",
                "cloud",
                str(bag),
                "--topics",
                LEFT_TOPIC,
                RIGHT_TOPIC,
                "-o",
                str(tmp_path / "o"),
                "--mcap",
                str(mcap_path),
                "--no-progress",
            ]
        )
        == 0
    )
    ts = get_typestore(Stores.ROS2_HUMBLE)
    src = sources.bag(bag, LEFT_TOPIC, RIGHT_TOPIC)
    expected = _expected(list(src))
    seen: dict[str, list] = {}
    with open(mcap_path, "rb") as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == "ros2"
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            seen.setdefault(channel.topic, []).append((message.log_time, ts.deserialize_cdr(message.data, schema.name)))
    assert sorted(seen) == ["/stereors/disparity", "/stereors/points"]
    stamps = [t for t, _ in seen["/stereors/disparity"]]
    assert stamps == src.stamps
    for (_, img), e in zip(seen["/stereors/disparity"], expected, strict=False):
        assert img.encoding == "32FC1" and (img.width, img.height) == (96, 64)
        np.testing.assert_array_equal(np.frombuffer(img.data.tobytes(), np.float32).reshape(64, 96), e)
    _, cloud = seen["/stereors/points"][0]
    assert [f.name for f in cloud.fields] == ["x", "y", "z", "rgb"] and cloud.width > 0
    # A ROS 2 reader (rosbags, as ros2 bag does) takes the file as a bag with standard types.
    from rosbags.highlevel import AnyReader

    with AnyReader([mcap_path], default_typestore=ts) as reader:
        assert {t: i.msgtype for t, i in reader.topics.items()} == {
            "/stereors/disparity": "sensor_msgs/msg/Image",
            "/stereors/points": "sensor_msgs/msg/PointCloud2",
        }
        assert reader.message_count == 2 * len(expected)


def test_occupancy_mcap_has_grids_and_map(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    assert (
        main(
            [
                "run",
                "occupancy",
                "synthetic:2",
                "-o",
                str(tmp_path / "o"),
                "--mcap",
                str(tmp_path / "r.mcap"),
                "--no-progress",
            ]
        )
        == 0
    )
    with open(tmp_path / "r.mcap", "rb") as fh:
        topics = [c.topic for _, c, _ in make_reader(fh).iter_messages()]
    assert topics.count("/stereors/grid") == 2 and topics.count("/stereors/map") == 1


def _bad(capfd, args: list[str], message: str) -> None:
    code = main(args)
    err = capfd.readouterr().err
    assert code != 0
    assert "Traceback" not in err and message in err, err
    assert len([line for line in err.splitlines() if line.startswith("stereors run:")]) == 1


def test_bad_input_is_one_line_and_an_error_code(tmp_path: Path, pairs, capfd) -> None:
    write_folder(tmp_path / "f", pairs)
    bag = write_bag(tmp_path / "bag", pairs[:2])
    out = str(tmp_path / "o")
    _bad(capfd, ["run", "disparity", str(tmp_path / "missing"), "-o", out], "does not exist")
    _bad(
        capfd,
        ["run", "disparity", str(bag), "--topics", "/a", "/b", "-o", out],
        "its topics: /stereo/left/camera_info (sensor_msgs/msg/CameraInfo)",
    )
    (tmp_path / "empty" / "left").mkdir(parents=True)
    (tmp_path / "empty" / "right").mkdir()
    _bad(capfd, ["run", "disparity", str(tmp_path / "empty"), "-o", out], "matches no file")
    (tmp_path / "f" / "left" / "left_0002.png").write_bytes(b"broken")
    _bad(
        capfd,
        ["run", "disparity", str(tmp_path / "f"), "-o", str(tmp_path / "o2"), "--no-progress"],
        "cannot read image",
    )
    write_folder(tmp_path / "g", pairs[:2])
    cv2.imwrite(str(tmp_path / "g" / "left" / "left_0001.png"), pairs[0][0][:32])
    cv2.imwrite(str(tmp_path / "g" / "right" / "right_0001.png"), pairs[0][1][:32])
    _bad(
        capfd,
        ["run", "disparity", str(tmp_path / "g"), "-o", str(tmp_path / "o3"), "--no-progress"],
        "every frame of a source must have one size",
    )
    rig = _rig_yaml(tmp_path / "rig.yaml", w=640, h=480)
    _bad(
        capfd,
        ["run", "depth", str(tmp_path / "g"), "--rig", str(rig), "-o", str(tmp_path / "o4")],
        "the rig is for 640x480 images but the frames of",
    )
    _bad(capfd, ["run", "depth", str(tmp_path / "g"), "-o", str(tmp_path / "o5")], "needs the rig")
    _bad(
        capfd, ["run", "disparity", str(tmp_path / "g"), "--camera-height", "1", "-o", out], "takes no --camera-height"
    )
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"\0" * 64)
    _bad(capfd, ["run", "disparity", str(junk), "-o", out], "not a video")


def test_bag_rig_from_camera_info_drives_depth(tmp_path: Path, pairs) -> None:
    bag = write_bag(tmp_path / "bag.bag", pairs, kind="ros1", right_offset_ns=2_000_000, drop_right=[2])
    run = stereors.run("depth", sources.bag(bag, LEFT_TOPIC, RIGHT_TOPIC), tmp_path / "o", report=lambda m: None)
    results = list(run)
    assert [r.index for r in results] == [0, 1, 2]
    d = results[0].data["disparity"]
    ok = np.isfinite(d)
    np.testing.assert_allclose(results[0].data["depth"][ok], 400.0 * 0.1 / d[ok], rtol=1e-6)
    assert any("had no partner" in n for n in run.summary["notes"])


def test_run_rejects_bad_arguments() -> None:
    src = sources.synthetic(1, width=64, height=48)
    with pytest.raises(StereoError, match="pipeline must be one of"):
        stereors.run("nope", src)
    with pytest.raises(ValueError, match="workers"):
        stereors.run("disparity", src, workers=0)
    with pytest.raises(TypeError, match="takes no parameter max_range"):
        stereors.run("disparity", src, max_range=3.0)


def test_calibration_rig_rectifies_every_frame(tmp_path: Path) -> None:
    src = sources.synthetic(2, width=160, height=120)
    r = src.rig
    k = np.array([[r.focal_px, 0, r.cx], [0, r.focal_px, r.cy], [0, 0, 1.0]])
    dist = np.array([[0.02, 0.0, 0.0, 0.0, 0.0]])
    rot = cv2.Rodrigues(np.array([0.0, 0.004, 0.002]))[0]
    t = np.array([[-r.baseline], [0.0], [0.0]])
    r1, r2, p1, p2, q, roi1, roi2 = cv2.stereoRectify(
        k, dist, k, dist, r.size, rot, t, flags=cv2.CALIB_ZERO_DISPARITY, alpha=0
    )
    calib = stereors.StereoCalibration(
        image_size=r.size,
        pattern=(9, 6),
        square_size=1.0,
        K1=k,
        D1=dist,
        K2=k,
        D2=dist,
        R=rot,
        T=t,
        E=np.zeros((3, 3)),
        F=np.zeros((3, 3)),
        R1=r1,
        R2=r2,
        P1=p1,
        P2=p2,
        Q=q,
        roi_left=tuple(roi1),
        roi_right=tuple(roi2),
        rms_left=0.1,
        rms_right=0.1,
        rms=0.1,
    )
    path = calib.save(tmp_path / "calib.yaml")
    assert (
        main(
            [
                "run",
                "disparity",
                "synthetic:2",
                "--rig",
                str(path),
                "-o",
                str(tmp_path / "o"),
                "--pictures",
                "--no-progress",
            ]
        )
        == 0
    )
    rectifier = stereors.Rectifier(calib)
    match = resolve_matcher("sgbm", num_disparities=64, block_size=5)
    for f, got in zip(src, _read_all(tmp_path / "o"), strict=False):
        left, right = rectifier.rectify(f.left, f.right)
        np.testing.assert_array_equal(got, match(_gray(left), _gray(right)))
    assert len(list((tmp_path / "o" / "pictures").glob("*.png"))) == 2
