"""Ground truth of the synthetic scenes, checked independently of the renderer's code path:
closed-form geometry, cv2 (StereoSGBM, stereoRectify, findChessboardCorners,
stereoCalibrate, connected components) and metamorphic relations."""

from __future__ import annotations

import doctest
import math

import cv2
import numpy as np
import pytest

import stereors
from stereors import synthetic as syn
from stereors.synthetic import Box, Material, Plane, Scene, SceneObject, StereoCamera


def _sgbm(frame):
    num, _ = frame.rig.disparity_range(0.5)
    block = 5
    matcher = cv2.StereoSGBM.create(
        minDisparity=0,
        numDisparities=max(num, 64),
        blockSize=block,
        P1=8 * block * block,
        P2=32 * block * block,
        uniquenessRatio=10,
        mode=cv2.STEREO_SGBM_MODE_SGBM,
    )
    return matcher.compute(frame.left, frame.right).astype(np.float32) / 16.0


def _median_error(frame):
    d = _sgbm(frame)
    use = (d >= 0) & frame.textured & ~frame.occluded & np.isfinite(frame.disparity)
    assert use.mean() > 0.5  # most of the image takes part
    return float(np.median(np.abs(d - frame.disparity)[use]))


def _back_project(frame):
    """World points of every left pixel from the true depth, by the pinhole model alone."""
    r, cam = frame.rig, frame.camera
    v, u = np.mgrid[0 : r.height, 0 : r.width].astype(np.float64)
    z = frame.depth.astype(np.float64)
    pc = np.stack([(u - r.cx) / r.focal_px * z, (v - r.cy) / r.focal_px * z, z], axis=-1)
    return pc @ cam.rotation.T + cam.left_origin


@pytest.mark.parametrize("distance", [0.7, 1.5, 4.0])
def test_fronto_parallel_plane_disparity_is_fb_over_z_everywhere(distance):
    frame = syn.plane_at(distance)
    expected = 428.0 * 0.07 / distance
    assert np.all(np.isfinite(frame.disparity))
    np.testing.assert_allclose(frame.disparity, expected, rtol=1e-6)
    np.testing.assert_allclose(frame.depth, distance, rtol=1e-6)
    assert frame.truth["disparity"] == pytest.approx(expected)


def test_focal_length_scales_with_width():
    frame = syn.plane_at(2.0, width=640, height=480)
    assert frame.rig.focal_px == 856.0 and frame.left.shape == (480, 640)
    np.testing.assert_allclose(frame.disparity, 856.0 * 0.07 / 2.0, rtol=1e-6)


def test_q_is_what_stereo_rectify_gives():
    rig = syn.room_with_obstacles().rig
    k = np.array([[rig.focal_px, 0, rig.cx], [0, rig.focal_px, rig.cy], [0, 0, 1.0]])
    d = np.zeros((1, 5))
    t = np.array([[-rig.baseline], [0.0], [0.0]])
    q = cv2.stereoRectify(k, d, k, d, rig.size, np.eye(3), t, flags=cv2.CALIB_ZERO_DISPARITY, alpha=-1)[4]
    np.testing.assert_allclose(rig.Q, q, atol=1e-9)


@pytest.mark.parametrize("distance", [0.8, 2.0])
def test_sgbm_on_plane_matches_ground_truth(distance):
    assert _median_error(syn.plane_at(distance)) < 0.5


def test_sgbm_on_room_matches_ground_truth():
    assert _median_error(syn.room_with_obstacles()) < 0.5


def test_sgbm_on_noisy_room_with_gain_difference_matches_ground_truth():
    assert _median_error(syn.room_with_obstacles(noise=2.0, right_gain=1.1, seed=3)) < 0.5


def test_true_depth_back_projects_onto_the_floor_and_walls():
    # Every pixel of the floor must come back to z = 0 and of the back wall to x = 3.5 m.
    for frame in (syn.room_with_obstacles(), *syn.turret_sweep((0.0, 2.0, math.pi))):
        pts = _back_project(frame)
        floor, back = frame.mask("floor"), frame.mask("back wall")
        assert floor.sum() > 1000
        np.testing.assert_allclose(pts[floor][:, 2], 0.0, atol=1e-6)
        if back.any():
            np.testing.assert_allclose(pts[back][:, 0], syn.ROOM_BOUNDS[1], atol=1e-6)


def test_box_pixels_lie_on_the_box_surface_and_truth_gives_its_nearest_depth():
    frame = syn.room_with_obstacles()
    pts = _back_project(frame)
    box = frame.scene["chair 1"].parts[0]
    local = (pts[frame.mask("chair 1")] - np.array(box.centre)) @ box.frame.T
    half = np.array(box.size) / 2
    on_face = np.isclose(np.abs(local), half, atol=1e-6).any(axis=1)
    assert np.all(np.abs(local) <= half + 1e-6) and np.all(on_face)
    chair = frame.object("chair 1")
    # The chair stands square to the camera 1.5 m ahead: its front face is 1.3 m ahead and its
    # top front edge (45 cm up) is the nearest to the down-tilted camera.
    cam_axis = frame.camera.rotation[:, 2]
    front = np.array([1.3, 0.35, 0.45]) - frame.camera.left_origin
    assert chair.nearest_depth == pytest.approx(float(front @ cam_axis), abs=1e-9)
    assert 0 <= chair.visible_depth - chair.nearest_depth < 0.02
    # Nearest point: the front face (x = 1.3 m, y in [0.25, 0.45] m) at the camera's height.
    origin = frame.camera.left_origin
    assert origin == pytest.approx([0.0, 0.035, 0.3])
    assert chair.range == pytest.approx(math.hypot(1.3, 0.25 - 0.035), abs=1e-9)
    assert chair.pixels == int(frame.mask("chair 1").sum()) > 500


def test_lidar_scan_of_a_box_returns_the_known_range():
    box = Box.on_floor(2.0, 0.5, (0.4, 0.6, 0.5))
    scene = Scene((SceneObject("box", (box,)),))
    scan = syn.lidar_scan(scene, (0.0, 0.0, 0.0), fov=math.pi / 2, resolution=math.radians(1.0), max_range=8.0)
    angles, ranges = scan
    # Front face x = 1.8 m, spanning y in [0.2, 0.8]: beams between those bearings hit it.
    on_face = (np.tan(angles) * 1.8 > 0.2 + 1e-9) & (np.tan(angles) * 1.8 < 0.8 - 1e-9)
    assert on_face.sum() >= 15
    np.testing.assert_allclose(ranges[on_face], 1.8 / np.cos(angles[on_face]), rtol=1e-12)
    assert np.all(np.isinf(ranges[np.tan(angles) * 1.8 < 0.15]))  # nothing else in the scene
    # Turning the scanner turns the scan: yaw pi/2 sees the box at bearing a - pi/2.
    turned = syn.lidar_scan(scene, (0.0, 0.0, math.pi / 4), fov=math.pi / 2, resolution=math.radians(1.0))
    np.testing.assert_allclose(turned.ranges[:-45], ranges[45:], rtol=1e-9)


def test_lidar_sees_table_legs_not_the_table_top():
    frame = syn.table_above_lidar()
    scan = frame.truth["lidar"]
    pts = scan.points()
    table = frame.scene["table"]
    legs = [p for p in table.parts if isinstance(p, syn.Cylinder)]
    hits_leg = np.zeros(len(pts), bool)
    for leg in legs:
        hits_leg |= np.isclose(np.hypot(pts[:, 0] - leg.base[0], pts[:, 1] - leg.base[1]), leg.radius, atol=1e-6)
    assert hits_leg.sum() >= 4  # every leg returns beams...
    top = table.parts[0]
    local = (np.c_[pts, np.full(len(pts), 0.5)] - np.array(top.centre)) @ top.frame.T
    under_top = (np.abs(local[:, 0]) < top.size[0] / 2) & (np.abs(local[:, 1]) < top.size[1] / 2)
    assert np.all(hits_leg[under_top])  # ...and only legs return from under the top
    fp, lfp = frame.truth["footprint"], frame.truth["lidar_footprint"]
    cell = lambda x, y: (int((y - fp.origin[1]) / fp.resolution), int((x - fp.origin[0]) / fp.resolution))  # noqa: E731
    centre = cell(top.centre[0], top.centre[1])
    assert fp.grid[centre] == 100 and lfp.grid[centre] == 0
    leg_cell = cell(legs[0].base[0], legs[0].base[1])
    assert fp.grid[leg_cell] == 100 and lfp.grid[leg_cell] == 100
    assert (lfp.grid == 100).sum() < (fp.grid == 100).sum() / 5


def test_chessboard_views_calibrate_to_the_true_rig():
    views = syn.chessboard_views(10)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    left, right = [], []
    for a, b, truth in zip(views.left, views.right, views.left_corners, strict=False):
        ok_a, ca = cv2.findChessboardCorners(a, views.pattern_size)
        ok_b, cb = cv2.findChessboardCorners(b, views.pattern_size)
        assert ok_a and ok_b
        ca = cv2.cornerSubPix(a, ca, (5, 5), (-1, -1), crit)
        cb = cv2.cornerSubPix(b, cb, (5, 5), (-1, -1), crit)
        nearest = np.linalg.norm(ca.reshape(-1, 2)[:, None] - truth[None], axis=2).min(axis=1)
        assert nearest.max() < 0.5  # detected corners sit on the true ones
        left.append(ca)
        right.append(cb)
    obj = [views.object_points] * len(left)
    _, k1, d1, _, _ = cv2.calibrateCamera(obj, left, views.image_size, None, None)
    _, k2, d2, _, _ = cv2.calibrateCamera(obj, right, views.image_size, None, None)
    rms, k1, d1, k2, d2, _, t, _, _ = cv2.stereoCalibrate(
        obj, left, right, k1, d1, k2, d2, views.image_size, flags=cv2.CALIB_FIX_INTRINSIC
    )
    assert rms < 0.5
    assert k1[0, 0] == pytest.approx(views.K1[0, 0], rel=0.01)
    assert k2[0, 0] == pytest.approx(views.K2[0, 0], rel=0.01)
    assert float(np.linalg.norm(t)) == pytest.approx(views.baseline, rel=0.01)
    assert views.baseline == pytest.approx(0.07, rel=0.001)


def test_gap_edges_are_where_the_truth_says():
    frame = syn.gap(width=0.33, near_edge=0.27)
    t = frame.truth
    assert t["gap_width"] == pytest.approx(0.33) and t["far_edge"] - t["near_edge"] == pytest.approx(0.33)
    names = [o.name for o in frame.scene.objects]
    col = frame.rig.width // 2
    ids = frame.object_ids[:, col]
    near_row, far_row = t["near_edge_row"], t["far_edge_row"]
    assert 0 < far_row < near_row < frame.rig.height - 1  # the near edge 27 cm away is in view
    assert ids[math.ceil(near_row) + 1] == names.index("near platform")
    # Just beyond the near edge the view drops into the gap (its floor or the far face).
    assert ids[math.floor(near_row) - 1] in (names.index("gap floor"), names.index("far platform"))
    assert ids[math.floor(far_row) - 1] == names.index("far platform")
    pts = _back_project(frame)
    tops = frame.mask("near platform") & (pts[..., 2] > 0.299)
    # Horizontal distance of the near platform's top ends at the near edge.
    assert pts[tops][:, 0].max() == pytest.approx(0.27, abs=0.005)
    camera_z = frame.camera.camera_height
    assert camera_z - 0.3 == pytest.approx(0.255) and frame.camera.pitch == pytest.approx(math.radians(5))
    assert t["near_edge_range"] == pytest.approx(math.hypot(0.27, 0.255), abs=1e-9)


def test_blob_centroids_and_sizes_match_the_truth():
    frame = syn.blobs()
    for image, key in ((frame.left, "left_xy"), (frame.right, "right_xy")):
        n, _, stats, centroids = cv2.connectedComponentsWithStats((image > 128).astype(np.uint8))
        assert n - 1 == len(frame.truth["blobs"])
        for blob in frame.truth["blobs"]:
            k = int(np.argmin(np.linalg.norm(centroids[1:] - blob[key], axis=1))) + 1
            assert np.linalg.norm(centroids[k] - blob[key]) < 0.3
            px = frame.rig.focal_px * blob["size"] / blob["depth"]
            area = math.pi * px * px if blob["shape"] == "disc" else px * px
            assert stats[k, cv2.CC_STAT_AREA] == pytest.approx(area, rel=0.08)
    for blob in frame.truth["blobs"]:
        assert blob["disparity"] == pytest.approx(frame.rig.focal_px * 0.07 / blob["depth"])
    assert not frame.textured.any()  # blobs and background are textureless


def test_turret_sweep_turns_the_camera_not_the_room():
    frames = syn.turret_sweep((0.0, math.pi / 2))
    assert [f.truth["yaw"] for f in frames] == [0.0, math.pi / 2]
    assert frames[0].scene is frames[1].scene or frames[0].scene == frames[1].scene
    np.testing.assert_allclose(
        frames[1].camera.rotation[:, 2],
        [0.0, 1.0 * math.cos(frames[1].camera.pitch), -math.sin(frames[1].camera.pitch)],
        atol=1e-12,
    )
    assert frames[1].mask("left wall").mean() > 0.2  # looking left, the left wall fills the view


def test_seed_changes_texture_not_truth_and_is_deterministic():
    a, b, c = syn.room_with_obstacles(), syn.room_with_obstacles(), syn.room_with_obstacles(seed=1)
    np.testing.assert_array_equal(a.left, b.left)
    np.testing.assert_array_equal(a.disparity, c.disparity)
    assert np.mean(a.left != c.left) > 0.5


def test_noise_and_gain():
    clean = syn.plane_at(1.5, seed=5)
    noisy = syn.plane_at(1.5, noise=3.0, right_gain=1.2, seed=5)
    diff = noisy.left_bgr.astype(float) - clean.left_bgr
    unclipped = (clean.left_bgr > 10) & (clean.left_bgr < 245)
    assert np.std(diff[unclipped]) == pytest.approx(3.0, rel=0.1)
    ratio = noisy.right_bgr.astype(float)[clean.right_bgr < 180].mean() / clean.right_bgr[clean.right_bgr < 180].mean()
    assert ratio == pytest.approx(1.2, rel=0.02)


def test_supersampling_antialiases_edges():
    black, white = Material((0.0, 0.0, 0.0), None), Material((1.0, 1.0, 1.0), None, emissive=True)
    scene = Scene.of(Plane((3.0, 0, 0), (-1, 0, 0), black), Box((1.5, 0.03, 0.3), (0.1, 0.2, 0.2), 0.3, white))
    cam = StereoCamera(syn.seed000_rig(64, 48), camera_height=0.3)
    hard = syn.render_stereo(scene, cam, supersample=1).left
    soft = syn.render_stereo(scene, cam, supersample=4).left
    assert set(np.unique(hard)) <= {0, 255}
    between = (soft > 10) & (soft < 245)
    assert between.sum() > 20
    assert np.abs(soft.astype(int) - hard).max() > 100


def test_textureless_surfaces_are_marked():
    plain = Material((0.5, 0.5, 0.5), None)
    scene = Scene.of(Plane((2.0, 0, 0), (-1, 0, 0), plain), Box((1.0, 0.0, 0.3), (0.2, 0.2, 0.2), 0, Material()))
    frame = syn.render_stereo(scene, StereoCamera(syn.seed000_rig(64, 48), camera_height=0.3))
    box = frame.object_ids == 1
    assert np.array_equal(frame.textured, box) and box.any()


def test_occlusion_mask_marks_the_strip_hidden_behind_a_box():
    frame = syn.plane_at(2.0)
    wall = Plane((2.0, 0, 0), (-1, 0, 0), Material())
    box = Box((1.0, 0.0, 1.0), (0.1, 0.2, 0.2), 0, Material())
    frame = syn.render_stereo(Scene.of(wall, box), frame.camera)
    rows = frame.object_ids[:, :] == 1
    y = int(np.argmax(rows.any(axis=1))) + 5
    xs = np.nonzero(frame.object_ids[y] == 1)[0]
    # The right camera cannot see the wall just left of the box: d_box - d_wall = 15 px of it.
    strip = frame.occluded[y, xs.min() - 14 : xs.min() - 1]
    assert strip.sum() >= 12 and not frame.occluded[y, xs].any()
    assert not frame.occluded[y, xs.max() + 1 :].any()


@pytest.mark.parametrize("module", ["ready_made", "lidar", "__init__"])
def test_docstring_examples(module):
    mod = stereors.synthetic if module == "__init__" else getattr(stereors.synthetic, module)
    result = doctest.testmod(mod)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("shift", [9, 15])
def test_texture_is_fixed_in_the_world_right_view_is_the_left_shifted(shift):
    # A plane at a whole-pixel disparity: the right image is the left one moved by it.
    frame = syn.plane_at(428.0 * 0.07 / shift)
    diff = np.abs(frame.left[:, shift:].astype(int) - frame.right[:, :-shift])
    assert diff.max() <= 1 and diff.mean() < 0.01
    assert np.abs(frame.left[:, 1:].astype(int) - frame.left[:, :-1]).mean() > 5  # not a flat image
