"""OccupancyGrid: geometry, map_server files (the real TurtleBot3 map), real LIDAR logs,
fusion, and bad input."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from stereors import OccupancyGrid, read_hokuyo_log, read_scan_csv
from stereors.maps.map_files import read_pgm


def test_cell_geometry_round_trips():
    g = OccupancyGrid.empty((10, 20), resolution=0.1, origin=(-1.0, 2.0))
    i, j = g.world_to_cell(*g.cell_to_world(np.arange(10)[:, None].repeat(20, 1), np.arange(20)[None].repeat(10, 0)))
    assert (i == np.arange(10)[:, None]).all() and (j == np.arange(20)[None]).all()
    assert g.world_to_cell(-1.0, 2.0) == (0, 0) and g.world_to_cell(-1.001, 2.0) == (0, -1)
    assert g.extent == pytest.approx((-1.0, 1.0, 2.0, 3.0))


def test_turtlebot_map_loads_and_saves_back_the_same(test_data, tmp_path):
    src = test_data / "ros_map_turtlebot3_world" / "map.yaml"
    g = OccupancyGrid.load(src)
    assert g.shape == (384, 384) and g.resolution == 0.05 and g.origin == (-10.0, -10.0)
    assert set(np.unique(g.data)) == {-1, 0, 100}
    # PGM row 0 is the top of the map: our row 0 (lowest y) is its last row.
    pixels = read_pgm(src.with_name("map.pgm"))
    assert ((pixels[::-1] == 0) == (g.data == 100)).all()
    out = g.save(tmp_path / "copy.yaml")
    (image,) = tmp_path.glob("copy.*.pgm")
    np.testing.assert_array_equal(read_pgm(image), pixels)
    import yaml

    original = yaml.safe_load(src.read_text())
    saved = yaml.safe_load(out.read_text())
    for key, value in original.items():
        assert saved[key] == (value if key != "image" else image.name), key
    again = OccupancyGrid.load(out)
    np.testing.assert_array_equal(again.data, g.data)
    assert (again.resolution, again.origin, again.yaw) == (g.resolution, g.origin, g.yaw)
    assert not list(tmp_path.glob("*.tmp"))


def test_map_file_errors_name_the_input(tmp_path, test_data):
    y = tmp_path / "m.yaml"
    tail = "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    y.write_text("image: missing.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n" + tail)
    with pytest.raises(FileNotFoundError, match="missing.pgm"):
        OccupancyGrid.load(y)
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        OccupancyGrid.load(tmp_path / "nope.yaml")
    (tmp_path / "short.pgm").write_bytes(b"P5\n10 10\n255\n" + bytes(50))
    y.write_text("image: short.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n" + tail)
    with pytest.raises(ValueError, match="10 x 10 = 100 pixels but holds 50"):
        OccupancyGrid.load(y)
    (tmp_path / "ok.pgm").write_bytes(b"P5\n2 2\n255\n" + bytes(4))
    for bad, match in [
        ("resolution: -1\norigin: [0, 0, 0]", "resolution"),
        ("resolution: 0.05\norigin: 3", "origin"),
        ("resolution: 0.05\norigin: [0, 0, 0]\nmode: fancy", "mode"),
        ("resolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.9", "free_thresh"),
        ("origin: [0, 0, 0]", "lacks resolution"),
    ]:
        y.write_text("image: ok.pgm\n" + bad + "\n" + ("" if "thresh" in bad else tail))
        with pytest.raises(ValueError, match=match):
            OccupancyGrid.load(y)
    (tmp_path / "img.pgm").write_bytes(b"P6\n2 2\n255\n" + bytes(12))
    y.write_text("image: img.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n" + tail)
    with pytest.raises(ValueError, match="not an 8-bit PGM"):
        OccupancyGrid.load(y)


def test_saving_never_leaves_half_a_map(tmp_path, monkeypatch):
    g = OccupancyGrid(np.array([[0, 100], [-1, 0]], np.int8), 0.1)
    path = g.save(tmp_path / "m.yaml")
    before = sorted((p.name, p.read_bytes()) for p in tmp_path.iterdir())
    import stereors._io as io

    def crash(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(io.os, "replace", crash)
    with pytest.raises(OSError):
        OccupancyGrid(np.full((5, 5), 100, np.int8), 0.1).save(path)
    assert sorted((p.name, p.read_bytes()) for p in tmp_path.iterdir()) == before
    assert not list(tmp_path.glob("*.tmp"))


def _cells_on_lines(occupied: np.ndarray, lines: int) -> float:
    remaining = occupied.astype(np.uint8)
    total, covered = int(remaining.sum()), 0
    for _ in range(lines):
        found = cv2.HoughLines(remaining * 255, 1, np.pi / 180, 8)
        if found is None or len(found) == 0:
            break
        rho, theta = found[0, 0]
        p = np.argwhere(remaining)
        on = p[np.abs(p[:, 1] * np.cos(theta) + p[:, 0] * np.sin(theta) - rho) <= 1.0]
        covered += len(on)
        remaining[on[:, 0], on[:, 1]] = 0
    return covered / total


def test_hokuyo_log_builds_a_map_of_straight_walls(test_data, tmp_path):
    log = read_hokuyo_log(test_data / "lidar2d_breezyslam_mines" / "exp1.dat")
    assert len(log) == 756 and log.ranges.shape == (756, 682) and log.angles.shape == (682,)
    assert np.nanmax(log.ranges) <= 5.6 and np.nanmin(log.ranges) >= 0.07
    # The rover stands still for its first 15 scans: dead reckoning is exact there.
    assert np.allclose(log.poses[:15], log.poses[0], atol=0.01)
    g = OccupancyGrid.from_scans(log.ranges[:15], log.poses[:15], angles=log.angles, resolution=0.05, max_range=5.6)
    occupied = g.data > 65
    assert occupied.sum() > 100
    assert _cells_on_lines(occupied, 6) > 0.65  # most returns lie on six wall lines
    # A scatter of as many cells is far from straight: the measure can fail.
    rng = np.random.default_rng(0)
    scatter = np.zeros_like(occupied)
    scatter.flat[rng.choice(scatter.size, occupied.sum(), replace=False)] = True
    assert _cells_on_lines(scatter, 6) < 0.3
    again = OccupancyGrid.load(g.save(tmp_path / "mines.yaml", mode="raw"))
    np.testing.assert_array_equal(again.data, g.data)
    assert again.origin == pytest.approx(g.origin) and again.resolution == g.resolution


def test_pythonrobotics_scan_reads_and_maps(test_data):
    angles, ranges = read_scan_csv(test_data / "lidar2d_pythonrobotics_scan" / "lidar01.csv")
    assert angles.shape == ranges.shape == (154,) and 0.26 <= ranges.min() and ranges.max() <= 1.13
    g = OccupancyGrid.from_scans([(angles, ranges)], [(0.0, 0.0, 0.0)], resolution=0.02)
    i, j = g.world_to_cell(ranges * np.cos(angles), ranges * np.sin(angles))
    # Every return's cell is occupied, the sensor's own cell is free.
    assert (g.data[i, j] > 50).mean() > 0.95
    assert g.data[g.world_to_cell(0.0, 0.0)] < 50


def test_fusion_of_grids_and_its_errors():
    lidar = OccupancyGrid(np.array([[0, 0, -1, 100]], np.int8), 0.05)
    camera = OccupancyGrid(np.array([[-1, 100, 100, -1]], np.int8), 0.05)
    np.testing.assert_array_equal(OccupancyGrid.fuse(lidar, camera).data, [[0, 100, 100, 100]])
    with pytest.raises(ValueError, match="same shape"):
        OccupancyGrid.fuse(lidar, OccupancyGrid(np.zeros((2, 4), np.int8), 0.05))
    with pytest.raises(ValueError, match="same resolution"):
        OccupancyGrid.fuse(lidar, OccupancyGrid(camera.data, 0.1))
    with pytest.raises(ValueError, match="same origin"):
        OccupancyGrid.fuse(lidar, OccupancyGrid(camera.data, 0.05, (1.0, 0.0)))
    with pytest.raises(TypeError, match="camera_grid"):
        OccupancyGrid.fuse(lidar, camera.data)


def test_grid_and_scan_bad_input():
    with pytest.raises(TypeError, match="data"):
        OccupancyGrid(np.zeros((2, 2), np.uint8), 0.1)
    with pytest.raises(ValueError, match="data values"):
        OccupancyGrid(np.full((2, 2), 101, np.int8), 0.1)
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid(np.zeros((2, 2), np.int8), 0.0)
    with pytest.raises(ValueError, match="origin"):
        OccupancyGrid(np.zeros((2, 2), np.int8), 0.1, (math.nan, 0.0))
    scan = ([0.0, 0.1], [1.0, 1.0])
    with pytest.raises(ValueError, match=r"poses must be finite, got \[nan, 0.0, 0.0\] for scan 0"):
        OccupancyGrid.from_scans([scan], [(math.nan, 0.0, 0.0)])
    with pytest.raises(ValueError, match="poses must have shape"):
        OccupancyGrid.from_scans([scan, scan], [(0.0, 0.0, 0.0)])
    with pytest.raises(TypeError, match="angles are required"):
        OccupancyGrid.from_scans(np.ones((1, 2)), [(0.0, 0.0, 0.0)])
    with pytest.raises(ValueError, match="angles must have shape"):
        OccupancyGrid.from_scans(np.ones((1, 2)), [(0.0, 0.0, 0.0)], angles=[0.0])
    with pytest.raises(ValueError, match="clamp"):
        OccupancyGrid.from_scans([scan], [(0.0, 0.0, 0.0)], clamp=(1.0, 2.0))
    with pytest.raises(ValueError, match="hit"):
        OccupancyGrid.from_scans([scan], [(0.0, 0.0, 0.0)], hit=-1.0)
    with pytest.raises(TypeError, match="scans"):
        OccupancyGrid.from_scans("scans", [(0.0, 0.0, 0.0)])


def test_log_readers_reject_bad_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        read_hokuyo_log(tmp_path / "none.dat")
    (tmp_path / "short.dat").write_text("1 2 3\n")
    with pytest.raises(ValueError, match="line 1"):
        read_hokuyo_log(tmp_path / "short.dat")
    (tmp_path / "bad.csv").write_text("0.1,0.5\nzero,1\n")
    with pytest.raises(ValueError, match="line 2"):
        read_scan_csv(tmp_path / "bad.csv")


def test_observations_integrate_in_log_odds_and_check_their_grids():
    occupied = OccupancyGrid(np.array([[100, -1, 0]], np.int8), 0.05)
    free = OccupancyGrid(np.array([[0, -1, 0]], np.int8), 0.05)
    g = OccupancyGrid.from_observations([occupied] * 3 + [free])
    # 3 x 0.85 - 1.5 = 1.05 in log-odds: 74 %, still occupied; one free pass alone is 18 %.
    assert g.data[0, 0] == 74 and g.data[0, 1] == -1 and g.data[0, 2] < 19.6
    with pytest.raises(ValueError, match=r"grids\[1\] must have the shape"):
        OccupancyGrid.from_observations([occupied, OccupancyGrid(np.zeros((2, 3), np.int8), 0.05)])
    with pytest.raises(TypeError, match=r"grids\[0\]"):
        OccupancyGrid.from_observations([occupied.data])
    with pytest.raises(TypeError, match="non-empty"):
        OccupancyGrid.from_observations([])
