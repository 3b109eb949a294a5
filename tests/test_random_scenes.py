"""The seeded random scene generator: deterministic, inside its stated ranges, truthful."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from stereors import synthetic
from stereors.maps.ground import ground_from_pose

SEEDS = (0, 1, 2)


@pytest.mark.parametrize("seed", SEEDS)
def test_rooms_are_drawn_inside_the_stated_ranges(seed: int) -> None:
    frame = synthetic.random_room(seed, supersample=1)
    t = frame.truth
    assert math.radians(-2) <= t["pitch"] <= math.radians(10)
    assert abs(t["roll"]) <= math.radians(2)
    assert 2 <= len(t["obstacles"]) <= 7
    assert set(t["weak_texture"]) <= set(t["obstacles"])
    for o in frame.objects:
        if o.kind == "obstacle":
            assert o.nearest_depth > 0.6, o  # nearer than f B / 48 no 48-disparity search sees it
    cam = frame.camera
    assert (cam.left_origin[2], cam.pitch, cam.roll) == (t["camera_height"], t["pitch"], t["roll"])
    assert 0.2 - 0.002 <= t["camera_height"] <= 0.6 + 0.002


def test_a_seed_names_one_scene() -> None:
    a, b = synthetic.random_room(5, supersample=1), synthetic.random_room(5, supersample=1)
    c = synthetic.random_room(6, supersample=1)
    assert np.array_equal(a.left, b.left) and np.array_equal(a.right, b.right)
    assert a.truth["contrast"] == b.truth["contrast"]
    assert not np.array_equal(a.left, c.left)


def test_textures_reach_from_strong_to_nearly_uniform() -> None:
    contrasts = [
        c
        for s in range(12)
        for c in synthetic.random_room(s, width=64, height=48, supersample=1).truth["contrast"].values()
    ]
    assert min(contrasts) < synthetic.WEAK_CONTRAST and max(contrasts) > 0.5


@pytest.mark.parametrize("roll_deg", [-2.0, 1.5])
def test_a_rolled_camera_sees_the_floor_ground_from_pose_predicts(roll_deg: float) -> None:
    rig = synthetic.seed000_rig()
    floor = synthetic.Scene((synthetic.SceneObject("floor", (synthetic.Plane(),), "floor"),))
    cam = synthetic.StereoCamera(rig, camera_height=0.4, pitch=math.radians(8.0), roll=math.radians(roll_deg))
    frame = synthetic.render_stereo(floor, cam, supersample=1)
    # The height is the left optical centre's, which the roll lifts or lowers.
    plane = ground_from_pose(rig, float(cam.left_origin[2]), math.radians(8.0), math.radians(roll_deg))
    seen = np.isfinite(frame.disparity)
    assert seen.sum() > 10000
    np.testing.assert_allclose(plane.expected_disparity()[seen], frame.disparity[seen], atol=1e-3)


@pytest.mark.parametrize("seed", SEEDS)
def test_tables_stand_above_the_lidar_and_in_view(seed: int) -> None:
    frame = synthetic.random_table(seed, supersample=1)
    t = frame.truth
    assert 0.6 <= t["table_top"] <= 0.8
    table = frame.object("table")
    near = table.centre[0] - table.size[0] / 2
    assert 1.0 - 1e-9 <= near <= 2.0 + 1e-9
    assert frame.mask("table").sum() > 200  # the camera sees the table
    # The LIDAR passes under the top: of the table it sees only the legs (a few cells).
    lidar_cells = synthetic.obstacle_footprint(
        synthetic.Scene((frame.scene["table"],)), t["room_bounds"], z_min=t["lidar_height"], z_max=t["lidar_height"]
    )
    assert (lidar_cells.grid == 100).sum() < 0.2 * (t["table"].grid == 100).sum()


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
def test_board_views_show_the_true_corners(size: tuple[int, int]) -> None:
    views = synthetic.random_board_views(7, size, n=3, supersample=2)
    w, h = size
    assert views.image_size == size and views.left[0].shape == (h, w)
    assert np.all((views.left_corners > 0) & (views.left_corners < [w - 1, h - 1]))
    assert 0.05 <= views.baseline <= 0.121
    assert views.D1[0] < 0 or views.D1[0] == 0
    found, corners = cv2.findChessboardCorners(views.left[0], (9, 6))
    assert found
    assert np.abs(same_order(corners.reshape(-1, 2), views.left_corners[0]) - views.left_corners[0]).max() < 1.5


def same_order(corners: np.ndarray, truth: np.ndarray, pattern: tuple[int, int] = (9, 6)) -> np.ndarray:
    """``corners`` in the truth's order: cv2 may list a board from any corner, either way round."""
    grid = corners.reshape(pattern[1], pattern[0], 2)
    options = [grid, grid[::-1], grid[:, ::-1], grid[::-1, ::-1]]
    return min((g.reshape(-1, 2) for g in options), key=lambda c: float(np.abs(c - truth).sum()))


def test_bad_arguments_are_named() -> None:
    with pytest.raises(ValueError, match="seed"):
        synthetic.random_room(-1)
    with pytest.raises(TypeError, match="size"):
        synthetic.random_board_views(0, 320)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="roll"):
        synthetic.StereoCamera(synthetic.seed000_rig(), roll=2.0)
