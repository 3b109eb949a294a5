"""point_cloud of a real pair equals reproject_image_to_3d on the valid pixels; save_ply
writes it so that plyfile reads back the same points."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from plyfile import PlyData

from stereors import StereoRig, compute_disparity, load_ply, point_cloud, reproject_image_to_3d, save_ply


@pytest.fixture(scope="module")
def real(test_data: Path) -> tuple[np.ndarray, np.ndarray, StereoRig]:
    folder = test_data / "middlebury_v2_eval_tsukuba"
    left = cv2.imread(str(folder / "imL.png"), cv2.IMREAD_COLOR)[60:188, 80:272]
    right = cv2.imread(str(folder / "imR.png"), cv2.IMREAD_COLOR)[60:188, 80:272]
    d = compute_disparity(
        cv2.cvtColor(left, cv2.COLOR_BGR2GRAY),
        cv2.cvtColor(right, cv2.COLOR_BGR2GRAY),
        num_disparities=32,
        block_size=5,
    )
    rig = StereoRig(focal_px=615.0, baseline=0.1, cx=95.5, cy=63.5, width=192, height=128)
    return d, left, rig


def test_points_equal_reproject_on_valid_pixels(real) -> None:
    d, left, rig = real
    pts, colors = point_cloud(d, rig, left, max_depth=np.inf)
    valid = np.isfinite(d) & (d > 0)
    assert 0.3 < valid.mean() < 1.0
    ref = cv2.reprojectImageTo3D(np.where(valid, d, 0).astype(np.float32), rig.Q)[valid]
    np.testing.assert_array_equal(pts, reproject_image_to_3d(np.where(valid, d, 0).astype(np.float32), rig.Q)[valid])
    np.testing.assert_allclose(pts, ref, rtol=1e-6)
    assert np.array_equal(colors, left[valid][:, ::-1])


def test_max_depth_keeps_the_near_points(real) -> None:
    d, left, rig = real
    everything, _ = point_cloud(d, rig)
    pts, _ = point_cloud(d, rig, max_depth=12.0, min_depth=9.0)
    z = everything[:, 2]
    assert 0 < len(pts) < len(everything)
    assert np.array_equal(pts, everything[(z > 9.0) & (z <= 12.0)])


def test_ply_round_trip_through_plyfile(tmp_path: Path, real) -> None:
    d, left, rig = real
    pts, colors = point_cloud(d, rig, left)
    path = save_ply(tmp_path / "c.ply", pts, colors)
    ply = PlyData.read(str(path))
    assert not ply.text and ply.byte_order == "<"
    v = ply["vertex"].data
    assert np.array_equal(np.stack([v["x"], v["y"], v["z"]], axis=1), pts)
    assert np.array_equal(np.stack([v["red"], v["green"], v["blue"]], axis=1), colors)
    back, back_colors = load_ply(path)
    assert np.array_equal(back, pts) and np.array_equal(back_colors, colors)
    assert [p.name for p in tmp_path.iterdir()] == ["c.ply"]  # no temporary left behind
    plain = save_ply(tmp_path / "plain.ply", pts)
    assert load_ply(plain)[1] is None


def test_bad_input(tmp_path: Path, real) -> None:
    d, left, rig = real
    with pytest.raises(ValueError, match="rig's size"):
        point_cloud(d[:10], rig)
    with pytest.raises(TypeError, match="float32"):
        point_cloud(np.zeros(d.shape, np.int16), rig)
    with pytest.raises(ValueError, match="finite"):
        save_ply(tmp_path / "x.ply", np.array([[0.0, np.nan, 1.0]]))
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="not a readable PLY"):
        load_ply(bad)
