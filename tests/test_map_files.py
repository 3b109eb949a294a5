"""map_server files that cannot lie: every value in every mode read back as map_server
publishes it, the YAML + image pair replaced together (SIGKILLs during saves), yaml-cpp's
scalars, quoted names, symbolic links, and files that must not be read."""

from __future__ import annotations

import os
import random
import signal
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

import stereors._io as io
from stereors import OccupancyGrid, StereoError
from stereors.maps.map_files import decode, read_map

ALL_VALUES = np.arange(-1, 101, dtype=np.int8)


def _all_values_grid() -> OccupancyGrid:
    return OccupancyGrid(np.tile(ALL_VALUES, (3, 1)), 0.05, origin=(-1.5, 2.25), yaw=0.5)


def _trinary(v: np.ndarray) -> np.ndarray:
    """What map_server's trinary reading of the default thresholds (0.65, 0.196) makes of v."""
    p = v.astype(np.float64) / 100
    return np.where(v < 0, -1, np.where(p > 0.65, 100, np.where(p < 0.196, 0, -1))).astype(np.int8)


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
def test_every_value_round_trips_in_every_mode(tmp_path: Path, mode: str) -> None:
    g = _all_values_grid()
    back = OccupancyGrid.load(g.save(tmp_path / "m.yaml", mode=mode))
    want = _trinary(g.data) if mode == "trinary" else g.data
    np.testing.assert_array_equal(back.data, want)
    assert (back.resolution, back.origin, back.yaw) == (g.resolution, g.origin, g.yaw)
    assert (back.data[g.data < 0] == -1).all()  # unknown stays unknown


def _write_map(folder: Path, image: str, pixels: np.ndarray, extra: str = "", **fields: str) -> Path:
    cv2.imwrite(str(folder / image), pixels)
    f = {"resolution": "0.05", "origin": "[0, 0, 0]", "negate": "0", "occupied_thresh": "0.65", "free_thresh": "0.196"}
    f.update(fields)
    y = folder / "m.yaml"
    y.write_text(f"image: {image}\n" + "".join(f"{k}: {v}\n" for k, v in f.items()) + extra)
    return y


def test_reading_follows_map_server(tmp_path: Path) -> None:
    row = np.array([[0, 100, 127, 205, 254, 255]], np.uint8)
    y = _write_map(tmp_path, "a.pgm", row)
    assert OccupancyGrid.load(y).data.tolist() == [[100, -1, -1, -1, 0, 0]]
    # scale mode: an opaque 205 is free to map_server (p = 0.196 just at the threshold), and
    # in-between pixels rescale to 0..100 between the thresholds
    y = _write_map(tmp_path, "a.pgm", row, mode="scale")
    p = 1 - row[0] / 255.0
    mid = np.rint((p - 0.196) / (0.65 - 0.196) * 100)
    want = np.where(p > 0.65, 100, np.where(p < 0.196, 0, mid))
    assert OccupancyGrid.load(y).data.tolist() == [want.astype(int).tolist()]
    assert OccupancyGrid.load(y).data[0, 3] == 0
    # negate swaps black and white; raw takes the value itself and ignores negate
    y = _write_map(tmp_path, "a.pgm", row, negate="1")
    assert OccupancyGrid.load(y).data.tolist() == [[0, -1, -1, 100, 100, 100]]
    y = _write_map(tmp_path, "a.pgm", row, mode="raw", negate="1")
    assert OccupancyGrid.load(y).data.tolist() == [[0, 100, -1, -1, -1, -1]]
    # a transparent pixel is unknown in scale mode; in trinary mode its opacity is averaged in
    bgra = np.zeros((1, 2, 4), np.uint8)
    bgra[0, :, 3] = (255, 0)
    y = _write_map(tmp_path, "a.png", bgra, mode="scale")
    assert OccupancyGrid.load(y).data.tolist() == [[100, -1]]
    assert decode(bgra, negate=False, occupied_thresh=0.65, free_thresh=0.196, mode="trinary").tolist() == [[100, 100]]


def test_scalars_read_as_yaml_cpp_reads_them(tmp_path: Path) -> None:
    y = _write_map(tmp_path, "a.pgm", np.zeros((2, 2), np.uint8), resolution="5e-2", negate="true")
    m = read_map(y)
    assert m.resolution == 0.05 and m.negate is True
    for key, bad in [("resolution", "fast"), ("resolution", ".inf"), ("negate", "1.5"), ("origin", "[0, 0]")]:
        y = _write_map(tmp_path, "a.pgm", np.zeros((2, 2), np.uint8), **{key: bad})
        with pytest.raises(StereoError, match=key):
            read_map(y)
    y.write_text("image: a.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    with pytest.raises(StereoError, match="negate, occupied_thresh, free_thresh"):
        read_map(y)


@pytest.mark.parametrize("name", ["a: b", "#x", "new\nline: 1", 'quote"d', "ünï"])
def test_odd_names_save_and_load(tmp_path: Path, name: str) -> None:
    g = _all_values_grid()
    path = g.save(tmp_path / f"{name}.yaml", mode="raw")
    np.testing.assert_array_equal(OccupancyGrid.load(path).data, g.data)
    assert "line: 1" not in read_map(path).fields  # no key injected


def test_a_mixed_up_pair_is_refused(tmp_path: Path) -> None:
    a = OccupancyGrid(np.zeros((4, 4), np.int8), 0.1).save(tmp_path / "a" / "m.yaml")
    b = OccupancyGrid(np.full((4, 4), 100, np.int8), 0.1).save(tmp_path / "b" / "m.yaml")
    image = read_map(a).fields["image"]
    (a.parent / image).write_bytes((b.parent / read_map(b).fields["image"]).read_bytes())
    with pytest.raises(StereoError, match="not the image this YAML was saved with"):
        OccupancyGrid.load(a)


def test_saving_onto_a_symlink_writes_through(tmp_path: Path) -> None:
    real = tmp_path / "maps" / "real.yaml"
    OccupancyGrid(np.zeros((2, 2), np.int8), 0.1).save(real)
    link = tmp_path / "link.yaml"
    link.symlink_to(real)
    OccupancyGrid(np.full((2, 2), 100, np.int8), 0.1).save(link)
    assert link.is_symlink()
    assert (OccupancyGrid.load(real).data == 100).all() and (OccupancyGrid.load(link).data == 100).all()
    assert len(list(real.parent.glob("real.*.pgm"))) == 1  # the earlier image was removed


def test_old_images_and_stale_temporary_files_are_cleaned_up(tmp_path: Path) -> None:
    g = OccupancyGrid(np.zeros((2, 2), np.int8), 0.1)
    path = g.save(tmp_path / "m.yaml")
    stale = tmp_path / ".m.yaml.abc123.tmp"  # what a killed writer leaves
    stale.write_bytes(b"half")
    (tmp_path / "m.pgm").write_bytes(b"not ours")  # a user's own file is never touched
    io._TEMP_LISTING.clear()  # as in a new process (a folder is listed at most once a second)
    for v in (100, 0, 50):
        OccupancyGrid(np.full((2, 2), v, np.int8), 0.1).save(path)
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["m.yaml", "m.pgm", read_map(path).fields["image"]])


def test_image_outside_the_folder_needs_allow_outside(tmp_path: Path) -> None:
    OccupancyGrid(np.zeros((2, 2), np.int8), 0.1).save(tmp_path / "m.yaml")
    image = read_map(tmp_path / "m.yaml").fields["image"]
    sub = tmp_path / "sub"
    sub.mkdir()
    text = (tmp_path / "m.yaml").read_text().replace(f'"{image}"', f'"../{image}"')
    (sub / "m.yaml").write_text(text)
    with pytest.raises(StereoError, match="outside the YAML's folder"):
        OccupancyGrid.load(sub / "m.yaml")
    assert OccupancyGrid.load(sub / "m.yaml", allow_outside=True).shape == (2, 2)
    (sub / "abs.yaml").write_text(text.replace(f'"../{image}"', '"/etc/passwd"'))
    with pytest.raises(StereoError, match="outside"):
        OccupancyGrid.load(sub / "abs.yaml")


def _refused_quickly(path: Path, match: str) -> None:
    start = time.monotonic()
    with pytest.raises(StereoError, match=match):
        OccupancyGrid.load(path, allow_outside=True)
    assert time.monotonic() - start < 1.0


def test_devices_fifos_and_directories_are_refused_within_a_second(tmp_path: Path) -> None:
    fields = "resolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    y = tmp_path / "m.yaml"
    y.write_text("image: /dev/zero\n" + fields)
    _refused_quickly(y, "character device")
    fifo = tmp_path / "pipe.pgm"
    os.mkfifo(fifo)
    y.write_text("image: pipe.pgm\n" + fields)
    _refused_quickly(y, "FIFO")
    yfifo = tmp_path / "pipe.yaml"
    os.mkfifo(yfifo)
    _refused_quickly(yfifo, "FIFO")
    with pytest.raises(IsADirectoryError, match="is a directory"):
        OccupancyGrid.load(tmp_path)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        OccupancyGrid.load(tmp_path / "nope.yaml")
    (tmp_path / "big.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes(4 + 1000))
    y.write_text("image: big.pgm\n" + fields)
    _refused_quickly(y, "4 pixels but holds 5 bytes")  # read no further than the header says


def test_sigkill_during_saves_leaves_the_old_map_or_the_new(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    maps = [
        (OccupancyGrid(rng.choice(np.array([-1, 0, 100], np.int8), (120, 90)), 0.05), "trinary"),
        (OccupancyGrid(rng.integers(-1, 101, (90, 120), dtype=np.int8), 0.1, origin=(1.0, -2.0)), "raw"),
    ]
    path = maps[0][0].save(tmp_path / "m.yaml", mode=maps[0][1])
    delays = random.Random(2)
    kills = 0
    deadline = time.monotonic() + 120  # about 2 s on an idle machine
    while kills < 100 and time.monotonic() < deadline:
        pid = os.fork()
        if pid == 0:  # the child saves the two maps in turn until it is killed
            try:
                while True:
                    for g, mode in maps:
                        g.save(path, mode=mode)
            finally:
                os._exit(0)
        time.sleep(delays.uniform(0.0, 0.01))
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        kills += 1
        data = OccupancyGrid.load(path).data
        assert any(np.array_equal(data, g.data if mode == "raw" else g.data) for g, mode in maps), kills
    assert kills >= 100
    maps[1][0].save(path, mode="raw")
    assert not list(tmp_path.glob(".*.tmp")) and len(list(tmp_path.glob("m.*.pgm"))) == 1


def test_concurrent_reader_never_sees_half_a_map(tmp_path: Path) -> None:
    a, b = OccupancyGrid(np.zeros((64, 64), np.int8), 0.1), OccupancyGrid(np.full((64, 64), 100, np.int8), 0.1)
    path = a.save(tmp_path / "m.yaml")
    stop = threading.Event()

    def writer() -> None:
        while not stop.is_set():
            a.save(path)
            b.save(path)

    t = threading.Thread(target=writer)
    t.start()
    try:
        seen = 0
        for _ in range(200):
            try:
                d = OccupancyGrid.load(path).data
            except FileNotFoundError:
                continue  # the image of the YAML just read was replaced by a newer save
            assert np.array_equal(d, a.data) or np.array_equal(d, b.data)
            seen += 1
        assert seen > 0
    finally:
        stop.set()
        t.join()
