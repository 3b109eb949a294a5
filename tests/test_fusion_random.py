"""LIDAR + stereo fusion on random tables (``synthetic.random_table``), held-out seeds.

CI-sized: a fixed list of seeds never used while choosing the methods (tuning used seeds
below 1000), more with HYPOTHESIS_PROFILE=thorough. The distributions over 20 tables are
printed by ``examples/fusion_accuracy.py``. Counting follows that script: tabletop cells the
LIDAR misses inside the camera's view, and free cells one cell away from any obstacle and
0.2 m from the walls.
"""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pytest

from stereors import OccupancyGrid, StereoOccupancyMapper, synthetic
from stereors.maps.ground import OBSTACLE
from stereors.maps.overhang import overhang_cells
from stereors.maps.stereo_occupancy import ground_from_pose

THOROUGH = os.environ.get("HYPOTHESIS_PROFILE") == "thorough"
TABLE_SEEDS = range(1000, 1020) if THOROUGH else (1001, 1003, 1005)


def _shares(frame: synthetic.StereoFrame, options: dict) -> tuple[float, float, bool]:
    t = frame.truth
    scan, fp = t["lidar"], t["footprint"]
    lidar = OccupancyGrid.from_scans(
        [scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape, max_range=scan.max_range
    )
    left_y = float(frame.camera.left_origin[1])
    mapper = StereoOccupancyMapper(frame.rig, **options)
    res = mapper.compute_all(frame.left, frame.right, like=lidar, pose=(0.0, left_y, 0.0))
    fused = OccupancyGrid.fuse(lidar, res.grid).data == 100
    rows, cols = np.mgrid[0 : fp.grid.shape[0], 0 : fp.grid.shape[1]]
    x, y = lidar.cell_to_world(rows, cols)
    bearing = np.arctan2(y - left_y, x)
    rig = frame.rig
    first = mapper.num_disparities + mapper.block_size // 2
    view = (bearing > -math.atan((rig.width - 1 - rig.cx) / rig.focal_px)) & (
        bearing < math.atan((rig.cx - first) / rig.focal_px)
    )
    view &= np.hypot(x, y - left_y) < mapper.max_range
    table = (t["table"].grid == 100) & view & (lidar.data != 100)
    x0, x1, y0, y1 = t["room_bounds"]
    inside = (x > x0 + 0.2) & (x < x1 - 0.2) & (y > y0 + 0.2) & (y < y1 - 0.2)
    free = view & inside & ~(cv2.dilate((fp.grid == 100).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    return float(fused[table].mean()), float(fused[free].mean()), res.ground.plane is not None


@pytest.fixture(scope="module", params=TABLE_SEEDS)
def table(request: pytest.FixtureRequest) -> synthetic.StereoFrame:
    return synthetic.random_table(request.param)


def test_dense_overhang_join_covers_more_of_a_random_tabletop(table: synthetic.StereoFrame) -> None:
    t = table.truth
    pose = {"camera_height": t["camera_height"], "pitch": t["pitch"], "roll": t["roll"]}
    plain_top, plain_false, _ = _shares(table, pose)
    top, false, _ = _shares(table, {**pose, "overhangs": True, "overhang_matcher": "dense_fast"})
    print(
        f"table {t['seed']}: tabletop {100 * top:.1f} % (plain {100 * plain_top:.1f} %), "
        f"false {100 * false:.2f} % (plain {100 * plain_false:.2f} %)"
    )
    assert top >= plain_top
    assert top >= 0.5
    assert false <= 0.12


def test_the_fitted_ground_finds_the_floor_of_a_random_table_room(table: synthetic.StereoFrame) -> None:
    top, false, found = _shares(table, {})
    print(f"table {table.truth['seed']}: fitted ground, tabletop {100 * top:.1f} %, false {100 * false:.2f} %")
    assert found
    assert false <= 0.08


def _wall_seen_from_below(far: float) -> tuple[np.ndarray, np.ndarray, object]:
    """Disparity of a fronto-parallel wall ``far`` metres ahead, with depth noise of 1 px."""
    rig = synthetic.seed000_rig()
    ground = ground_from_pose(rig, 0.3, 0.0)
    rng = np.random.default_rng(0)
    d = np.full((rig.height, rig.width), rig.focal_px * rig.baseline / far, np.float32)
    d += rng.normal(0.0, 1.0, d.shape).astype(np.float32)
    return np.full(d.shape, OBSTACLE, np.uint8), d, ground


def test_overhang_join_leaves_a_noisy_far_wall_alone() -> None:
    labels, d, ground = _wall_seen_from_below(2.5)
    kw = {"origin": (0.0, -3.0), "resolution": 0.05, "shape": (120, 60)}

    def stray(**extra: float) -> int:
        # Cells more than 0.4 m in front of the wall: segments along the viewing rays.
        under = overhang_cells(labels, d, ground, **kw, **extra)  # type: ignore[arg-type]
        return int(np.sum((np.nonzero(under)[1] + 0.5) * 0.05 < 2.1))

    strict, loose = stray(), stray(max_slope=1e9)
    assert strict <= 5
    assert strict < loose
