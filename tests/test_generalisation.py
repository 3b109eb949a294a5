"""Accuracy on random scenes (synthetic.random_table / random_board_views; the GED on random rooms: tests/test_ged_random_rooms.py).

A handful of seeds by default and in ``ci``, many more with HYPOTHESIS_PROFILE=thorough; the
distributions over held-out seeds are printed by examples/ged_accuracy.py,
examples/fusion_accuracy.py and examples/calibration_accuracy.py. The bounds here are what
the methods reach on these seeds with a margin: they fail when a change makes the maps or
the calibration worse on scenes drawn at random.
"""

from __future__ import annotations

import math
import os

import cv2
import numpy as np
import pytest

from stereors import OccupancyGrid, StereoOccupancyMapper, synthetic
from stereors.calibration import find_corners

THOROUGH = os.environ.get("HYPOTHESIS_PROFILE") == "thorough"
TABLE_SEEDS = range(20) if THOROUGH else (2, 9, 15)


def _tabletop_share(seed: int, overhangs: bool) -> tuple[float, float]:
    frame = synthetic.random_table(seed)
    t = frame.truth
    scan, fp = t["lidar"], t["footprint"]
    lidar = OccupancyGrid.from_scans(
        [scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape, max_range=scan.max_range
    )
    left_y = float(frame.camera.left_origin[1])
    mapper = StereoOccupancyMapper(
        frame.rig, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"], overhangs=overhangs
    )
    fused = (
        OccupancyGrid.fuse(lidar, mapper.compute(frame.left, frame.right, like=lidar, pose=(0.0, left_y, 0.0))).data
        == 100
    )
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
    return float(fused[table].mean()), float(fused[free].mean())


@pytest.mark.parametrize("seed", TABLE_SEEDS)
def test_fusion_marks_a_random_tabletop_the_lidar_misses(seed: int) -> None:
    top, false = _tabletop_share(seed, overhangs=True)
    plain_top, _ = _tabletop_share(seed, overhangs=False)
    print(
        f"table {seed}: tabletop {100 * top:.1f} % (without overhangs {100 * plain_top:.1f} %), false {100 * false:.2f} %"
    )
    assert top >= plain_top
    # SGBM's points alone do not reach the 90 % bar on random tables (nearly uniform
    # undersides; see tests/test_fusion_random.py for the dense matcher's join).
    assert top >= 0.4
    assert false <= 0.06


def test_corner_refinement_is_as_good_as_the_best_fixed_window_at_320x240() -> None:
    views = synthetic.random_board_views(3, (320, 240), n=4, supersample=2)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
    ours, fixed = [], {half: [] for half in (2, 3, 5)}
    for image, truth in zip(
        views.left + views.right, np.concatenate([views.left_corners, views.right_corners]), strict=False
    ):
        found = find_corners(image)
        assert found is not None
        ours.append(_same_order(found, truth) - truth)
        _, raw = cv2.findChessboardCorners(
            image, (9, 6), flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
        )
        for half in fixed:
            refined = cv2.cornerSubPix(image, raw.copy(), (half, half), (-1, -1), criteria).reshape(-1, 2)
            fixed[half].append(_same_order(refined, truth) - truth)
    rms = {k: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) for k, v in {"ours": ours, **fixed}.items()}
    print(rms)
    assert rms["ours"] <= 1.02 * min(rms[h] for h in fixed)
    assert rms["ours"] < rms[2]  # cv2 with a 5 x 5 window


def _same_order(corners: np.ndarray, truth: np.ndarray) -> np.ndarray:
    grid = corners.reshape(6, 9, 2)
    options = [grid, grid[::-1], grid[:, ::-1], grid[::-1, ::-1]]
    return min((g.reshape(-1, 2) for g in options), key=lambda c: float(np.abs(c - truth).sum()))
