"""LIDAR + stereo fusion on random tables (``synthetic.random_table``).

CI-sized: three fixed seeds from the range the methods were tuned on (0-19), all 20 with
HYPOTHESIS_PROFILE=thorough; the distributions over held-out tables are printed by
``examples/fusion_accuracy.py`` (held-out seeds 7000-7019 by default). Counting follows that script:
tabletop cells the LIDAR misses inside the camera's view, and free cells one cell away from
any obstacle and 0.2 m from the walls. Over all random tables the fusion does not yet reach
the acceptance bar (>= 90 % on average, >= 80 % on every table): tops seen at a grazing
angle (cameras a few centimetres below a top, pitched steeply down) stay largely unmapped.
The bar is asserted here on the three CI tables, whose undersides carry texture.
"""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pytest

from stereors import OccupancyGrid, StereoOccupancyMapper, synthetic
from stereors.maps.depth_tails import depth_tail_pixels
from stereors.maps.ground import OBSTACLE
from stereors.maps.overhang import overhang_cells
from stereors.maps.stereo_occupancy import ground_from_pose

THOROUGH = os.environ.get("HYPOTHESIS_PROFILE") == "thorough"
TABLE_SEEDS = range(20) if THOROUGH else (0, 1, 2)
BAR_SEEDS = (0, 1, 2)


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
    assert top >= 0.15
    assert false <= 0.08


@pytest.mark.parametrize("seed", BAR_SEEDS)
def test_dense_overhang_join_meets_the_bar_on_a_textured_random_table(seed: int) -> None:
    t = synthetic.random_table(seed).truth
    frame = synthetic.random_table(seed)
    pose = {"camera_height": t["camera_height"], "pitch": t["pitch"], "roll": t["roll"]}
    # The full-resolution preset: dense_fast matches at half resolution, whose blurred outlines
    # mark more free cells here.
    top, false, _ = _shares(frame, {**pose, "overhangs": True, "overhang_matcher": "dense"})
    print(f"table {seed}: tabletop {100 * top:.1f} %, false {100 * false:.2f} %")
    assert top >= 0.8
    assert false <= 0.05


# Tables never looked at while choosing the methods (tuning used 0-19 and 5000-5019).
HELD_OUT_SEEDS = (1001, 1003, 1005)


@pytest.mark.xfail(
    strict=True,
    reason="known gap: tops seen at a grazing angle (a few image rows) stay largely unmapped, "
    "and the dense matcher's overhang join marks free cells behind some tables",
)
def test_fusion_meets_the_acceptance_bar_on_held_out_tables() -> None:
    # The acceptance bar itself: >= 90 % of the missed tabletop on average, >= 80 % on every
    # table, <= 2 % of the free cells marked, with the best setting the library has.
    shares = []
    for seed in HELD_OUT_SEEDS:
        frame = synthetic.random_table(seed)
        t = frame.truth
        pose = {"camera_height": t["camera_height"], "pitch": t["pitch"], "roll": t["roll"]}
        top, false, _ = _shares(frame, {**pose, "overhangs": True, "overhang_matcher": "dense_fast"})
        print(f"table {seed}: tabletop {100 * top:.1f} %, false {100 * false:.2f} %")
        shares.append((top, false))
    tops, falses = np.array(shares).T
    assert tops.mean() >= 0.9
    assert tops.min() >= 0.8
    assert falses.max() <= 0.02


def test_dropping_depth_tails_removes_false_cells_and_keeps_the_top() -> None:
    frame = synthetic.random_table(0)
    t = frame.truth
    options = {"camera_height": t["camera_height"], "pitch": t["pitch"], "roll": t["roll"], "overhangs": True}
    options["overhang_matcher"] = "dense_fast"
    top, false, _ = _shares(frame, options)
    kept_top, kept_false, _ = _shares(frame, {**options, "depth_tails": False})
    print(
        f"depth tails dropped: {100 * top:.1f} % / {100 * false:.2f} %; kept: {100 * kept_top:.1f} % / {100 * kept_false:.2f} %"
    )
    assert false < kept_false
    assert top >= kept_top - 0.01


def test_uniform_bands_cover_more_of_a_grazing_uniform_tabletop() -> None:
    # A tuning table: camera 8 cm under a uniform top pitched 8.7 degrees down.
    frame = synthetic.random_table(25)
    top, false, _ = _shares(frame, {})
    plain_top, plain_false, _ = _shares(frame, {"uniform_bands": False})
    print(
        f"uniform bands: {100 * top:.1f} % / {100 * false:.2f} %; off: {100 * plain_top:.1f} % / {100 * plain_false:.2f} %"
    )
    assert top >= plain_top + 0.1
    assert false <= plain_false + 0.005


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
    # A few cells: the segments that pass are stretched by up to a cell (a pixel's patch).
    assert strict <= 6
    assert strict <= 0.5 * loose


def test_depth_tails_are_the_sparse_spread_in_front_of_a_dense_far_wall() -> None:
    rig = synthetic.seed000_rig()
    ground = ground_from_pose(rig, 0.3, 0.0)
    fb = rig.focal_px * rig.baseline
    rng = np.random.default_rng(1)
    # A wall 2.9 m ahead, 3 % of its pixels 0.8 px off (0.2 m in front: within two depth
    # errors), and a box face 1.5 m ahead in columns 200-239.
    d = np.full((rig.height, rig.width), fb / 2.9, np.float32)
    d += rng.normal(0.0, 0.05, d.shape).astype(np.float32)
    off = rng.random(d.shape) < 0.03
    d[off] += np.float32(0.8)
    d[100:140, 200:240] = np.float32(fb / 1.5)
    off[100:140, 200:240] = False
    labels = np.full(d.shape, OBSTACLE, np.uint8)
    tails = depth_tail_pixels(labels, d, ground)
    assert not tails[100:140, 200:240].any()  # the box is a surface of its own
    assert tails[off].mean() > 0.9
    assert tails[~off].mean() < 0.01


def test_depth_tails_ignore_points_beyond_their_reach() -> None:
    # A matcher may leave disparities of a thousandth of a pixel (kilometres away): the bins
    # stop at max_reach instead of growing with them, and those points are left alone.
    rig = synthetic.seed000_rig()
    ground = ground_from_pose(rig, 0.3, 0.0)
    d = np.full((rig.height, rig.width), rig.focal_px * rig.baseline / 2.0, np.float32)
    d[::7, ::5] = np.float32(1e-4)
    labels = np.full(d.shape, OBSTACLE, np.uint8)
    tails = depth_tail_pixels(labels, d, ground, max_reach=6.0)
    assert not tails[::7, ::5].any()
    assert tails.mean() < 0.01
