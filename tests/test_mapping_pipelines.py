"""The grid-edge-depth and stereo occupancy pipelines against ground truth: WLS on real Middlebury pairs, the ground
plane, the GED map, the stereo occupancy grid and its fusion with a LIDAR grid."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import stereors
from stereors import GEDMapper, OccupancyGrid, StereoOccupancyMapper, fit_ground_plane, synthetic, wls_filter
from stereors.cli.demo import true_cell_depths
from stereors.kernels.grid import edge_depth, grid_reduce
from stereors.kernels.smoothing import bilateral_smooth
from stereors.maps.ground import FREE, OBSTACLE
from stereors.maps.stereo_occupancy import ground_from_pose
from stereors.matching import from_cv2_disparity

MIDDLEBURY = [("tsukuba", 16, 32), ("venus", 8, 32), ("teddy", 4, 64), ("cones", 4, 64)]


def _bad_rate(d, gt, mask):
    e = np.abs(np.nan_to_num(d, nan=1e9) - gt)
    return float((e[mask] > 1.0).mean())


def test_wls_lowers_stereobm_bad_pixels_on_middlebury(test_data):
    before, after = [], []
    for name, scale, nd in MIDDLEBURY:
        folder = test_data / f"middlebury_v2_eval_{name}"
        left, right = (cv2.imread(str(folder / f), cv2.IMREAD_GRAYSCALE) for f in ("imL.png", "imR.png"))
        gt = cv2.imread(str(folder / "groundtruth.png"), cv2.IMREAD_UNCHANGED)
        gt = (gt[..., 0] if gt.ndim == 3 else gt).astype(np.float32) / scale
        mask = (cv2.imread(str(folder / "nonocc.png"), cv2.IMREAD_GRAYSCALE) > 0) & (gt > 0)
        d = from_cv2_disparity(cv2.StereoBM.create(numDisparities=nd, blockSize=15).compute(left, right))
        b, a = _bad_rate(d, gt, mask), _bad_rate(wls_filter(d, left), gt, mask)
        before.append(b)
        after.append(a)
        assert a < b + 0.01, (name, b, a)  # never worse by more than a point
    # Bad pixels (error > 1 px or no disparity, non-occluded): 20.5 % -> 15.6 % on average.
    assert np.mean(after) < np.mean(before) - 0.04, (before, after)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ground_plane_recovers_height_and_pitch(seed):
    frame = synthetic.table_above_lidar(seed=seed)
    mapper = StereoOccupancyMapper(frame.rig)
    fit = mapper.compute_all(frame.left, frame.right).ground
    plane = fit.require()
    assert abs(plane.camera_height - frame.camera.camera_height) < 0.02
    assert abs(math.degrees(plane.pitch - frame.camera.pitch)) < 1.0
    assert abs(plane.roll) < math.radians(1.0)
    # On the true disparity the fit is exact; the floor's pixels are all FREE under the rule.
    exact = fit_ground_plane(frame.disparity, frame.rig, threshold=0.1).require()
    assert abs(exact.camera_height - 0.5) < 2e-3 and abs(math.degrees(exact.pitch) - 2.0) < 0.05
    labels = exact.classify(frame.disparity)
    floor = frame.mask("floor") & np.isfinite(frame.disparity)
    assert (labels[floor] == FREE).mean() > 0.99
    assert (labels[frame.mask("table")] == OBSTACLE).mean() > 0.6


def test_ground_fit_sets_a_wall_aside_and_finds_the_floor_under_it():
    # A tuning table: a wall 0.5-2 m behind the table fills most of the lower image of a camera
    # pitched 1.3 degrees up; the floor is the bottom fifth. The wall's plane reads as a camera
    # pitched 89 degrees; with its inliers set aside the next plane is the floor.
    frame = synthetic.random_table(33)
    t = frame.truth
    plane = StereoOccupancyMapper(frame.rig).compute_all(frame.left, frame.right).ground.require()
    assert abs(plane.camera_height - t["camera_height"]) < 0.03
    assert abs(math.degrees(plane.pitch - t["pitch"])) < 0.5
    # A wall alone (no floor under it) is still no floor.
    v = np.arange(240, dtype=np.float32)[:, None].repeat(320, 1)
    wall = (12.0 + 1e-3 * (v - 119.5)).astype(np.float32)
    assert not fit_ground_plane(wall, frame.rig).found


def test_ground_plane_from_pose_matches_the_fit():
    frame = synthetic.table_above_lidar()
    g = ground_from_pose(frame.rig, 0.5, math.radians(2.0))
    fitted = fit_ground_plane(frame.disparity, frame.rig, threshold=0.1).require()
    np.testing.assert_allclose(g.expected_disparity(), fitted.expected_disparity(), atol=0.01)


def test_no_ground_is_a_result_not_an_exception():
    frame = synthetic.room_with_obstacles()
    for d, why in [
        (np.full((240, 320), np.nan, np.float32), "valid disparities"),
        (np.full((240, 320), 7.0, np.float32), "not a floor|degenerate|no plane"),
    ]:
        fit = fit_ground_plane(d, frame.rig)
        assert not fit.found and fit.plane is None
        assert pytest.importorskip("re").search(why, fit.reason), fit.reason
        with pytest.raises(ValueError, match="no ground plane found"):
            fit.require()
    blank = np.zeros((240, 320), np.uint8)
    result = StereoOccupancyMapper(frame.rig).compute_all(blank, blank)
    assert not result.ground.found and (result.grid.data == -1).all()


def test_ged_mapper_follows_seed_000_steps():
    frame = synthetic.room_with_obstacles()
    ged = GEDMapper.as_published(frame.rig, reference="left", equalize=False, matcher="sad_integer").compute(
        frame.left, frame.right
    )
    # The same steps by hand with the foundation functions.
    from stereors import disparity_to_depth, sad_disparity, sobel_edges

    d = sad_disparity(frame.left, frame.right, num_disparities=48, block_size=25)
    np.testing.assert_array_equal(ged.disparity, d)
    ed = edge_depth(disparity_to_depth(d, frame.rig), sobel_edges(frame.left), far=5.0)
    np.testing.assert_array_equal(ged.edge_depth, ed)
    np.testing.assert_array_equal(ged.min_depth, np.minimum(grid_reduce(ed, 5, 5), 5.0))
    assert (ged.occupied == (ged.min_depth < 5.0)).all()
    assert not ged.measured[:, 0].any() and ged.measured[:, 1:].all()


def test_ged_right_reference_is_the_mirrored_pair():
    frame = synthetic.room_with_obstacles()
    right = GEDMapper(frame.rig, reference="right").compute(frame.left, frame.right)
    mirrored = GEDMapper(frame.rig, reference="left").compute(frame.right[:, ::-1].copy(), frame.left[:, ::-1].copy())
    np.testing.assert_array_equal(right.disparity, mirrored.disparity[:, ::-1])
    np.testing.assert_array_equal(right.measured, mirrored.measured[:, ::-1])
    # Sobel thinning keeps the left one of two equal maxima, so mirrored edges may move by a
    # pixel: with the plain minimum the cells are still the same.
    right = GEDMapper.as_published(frame.rig, reference="right").compute(frame.left, frame.right)
    mirrored = GEDMapper.as_published(frame.rig, reference="left").compute(
        frame.right[:, ::-1].copy(), frame.left[:, ::-1].copy()
    )
    np.testing.assert_array_equal(right.min_depth, mirrored.min_depth[:, ::-1])


@pytest.mark.parametrize("seed", [0, 1])
def test_ged_cells_against_the_truth(seed):
    """The paper's plain pipeline (no floor removal, no left-right check): a measured floor, not the
    accuracy bar, which GEDMapper.for_robot meets (below)."""
    frame = synthetic.room_with_obstacles(seed=seed)
    truth = true_cell_depths(frame)
    ged = GEDMapper(frame.rig, reference="left").compute(frame.left, frame.right)
    near = (truth < 2.0) & ged.measured
    rel = np.abs(ged.min_depth[near] - truth[near]) / truth[near]
    assert near.sum() >= 10
    # Measured: 42-58 % of these cells within 5 % (floor edges, matching-window fattening
    # across cell borders and mismatches break the rest); the acceptance asks for all.
    assert (rel < 0.05).mean() >= 0.4, np.round(rel, 3)
    assert (ged.min_depth[~ged.occupied] == 5.0).all()
    img = ged.plot()
    assert img.ndim == 3 and img.shape[2] == 3


def _room(seed: int, pitch_deg: float):
    base = synthetic.room_with_obstacles(seed=seed)
    camera = synthetic.StereoCamera(base.rig, camera_height=0.3, pitch=math.radians(pitch_deg))
    return synthetic.render_stereo(base.scene, camera, seed=seed)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("pitch_deg", [-2.0, 0.0, 3.0, 4.0])
def test_ged_meets_the_accuracy_bar_with_the_robot_settings(seed, pitch_deg):
    """The GED accuracy bar: obstacle cells within 2 m average within 2 cm of the true
    nearest depth and each is within 5 %; empty cells report far. SAD matcher as the paper.
    Only the image columns the matcher cannot search (the first 48 + 12) are left out. At
    5-6 degrees of pitch one cell per frame fails (its obstacle shows only the 2-3 rows where
    it meets the floor, which the floor removal drops): examples/ged_accuracy.py."""
    frame = _room(seed, pitch_deg)
    truth = true_cell_depths(frame)
    ged = GEDMapper.for_robot(frame.rig, camera_height=0.3, pitch=math.radians(pitch_deg), reference="left").compute(
        frame.left, frame.right
    )
    near = truth < 2.0
    near[:, 0] = False  # x < 60 px: no disparity can be searched there
    err = np.abs(ged.min_depth[near] - truth[near])
    assert near.sum() >= 10
    assert err.mean() < 0.02, np.round(err, 3)
    assert (err / truth[near]).max() < 0.05, np.round(err / truth[near], 3)
    empty = np.isinf(truth) & ged.measured
    assert (ged.min_depth[empty] == ged.far).all()


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_fusion_marks_the_tabletop_the_lidar_misses(seed):
    frame = synthetic.table_above_lidar(seed=seed)
    scan, fp = frame.truth["lidar"], frame.truth["footprint"]
    lidar = OccupancyGrid.from_scans(
        [scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape, max_range=scan.max_range
    )
    stereo = StereoOccupancyMapper(frame.rig).compute(
        frame.left, frame.right, like=lidar, pose=(0.0, frame.rig.baseline / 2, 0.0)
    )
    fused = OccupancyGrid.fuse(lidar, stereo)
    table = (
        synthetic.obstacle_footprint(
            synthetic.Scene(tuple(o for o in frame.scene.objects if o.name == "table")), frame.truth["room_bounds"]
        ).grid
        == 100
    )
    assert (lidar.data[table] == 100).mean() == 0.0
    assert (fused.data[table] == 100).mean() >= 0.9
    # Truly free cells in the camera's view (3 m, +-20.5 deg), one cell (5 cm) off any obstacle.
    rows, cols = np.mgrid[0 : fp.grid.shape[0], 0 : fp.grid.shape[1]]
    x, y = lidar.cell_to_world(rows, cols)
    y = y - frame.rig.baseline / 2
    view = (np.abs(np.arctan2(y, x)) < math.atan(frame.rig.width / 2 / frame.rig.focal_px)) & (np.hypot(x, y) < 3.0)
    near = cv2.dilate((fp.grid == 100).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    false = (fused.data[view & ~near] == 100).mean()
    assert false <= 0.02, false


def test_bilateral_and_wls_options_run_in_the_chain():
    frame = synthetic.table_above_lidar()
    smooth = bilateral_smooth(frame.left)
    assert smooth.shape == frame.left.shape and smooth.dtype == np.uint8
    assert np.abs(smooth.astype(int) - frame.left).mean() > 0.5
    res = StereoOccupancyMapper(frame.rig, bilateral=True, wls=True).compute_all(frame.left, frame.right)
    plain = StereoOccupancyMapper(frame.rig).compute_all(frame.left, frame.right)
    assert res.ground.found and abs(res.ground.plane.camera_height - 0.5) < 0.02
    # The WLS filter fills the holes the left-right check left.
    assert np.isfinite(res.disparity).mean() > np.isfinite(plain.disparity).mean() + 0.05


def test_pipeline_bad_input():
    frame = synthetic.plane_at(2.0)
    with pytest.raises(TypeError, match="rig"):
        GEDMapper("rig")
    with pytest.raises(ValueError, match="matcher"):
        GEDMapper(frame.rig, matcher="magic")
    with pytest.raises(ValueError, match="reference"):
        GEDMapper(frame.rig, reference="up")
    with pytest.raises(ValueError, match="block_size"):
        GEDMapper(frame.rig, block_size=4)
    with pytest.raises(ValueError, match="far"):
        GEDMapper(frame.rig, far=-1.0)
    m = GEDMapper(frame.rig)
    with pytest.raises(TypeError, match="left"):
        m.compute(frame.left.astype(np.float32), frame.right)
    with pytest.raises(ValueError, match="left must be 320x240"):
        m.compute(frame.left[:100], frame.right[:100])
    with pytest.raises(ValueError, match="same size"):
        m.compute(frame.left, frame.right[:, :300])
    with pytest.raises(ValueError, match="both camera_height and pitch"):
        StereoOccupancyMapper(frame.rig, camera_height=0.5)
    with pytest.raises(ValueError, match="closing"):
        StereoOccupancyMapper(frame.rig, closing=-1)
    with pytest.raises(TypeError, match="disparity"):
        fit_ground_plane(frame.disparity.astype(np.float64), frame.rig)
    with pytest.raises(ValueError, match="lower_fraction"):
        fit_ground_plane(frame.disparity, frame.rig, lower_fraction=1.5)
    with pytest.raises(TypeError, match="rig"):
        fit_ground_plane(frame.disparity, None)
    with pytest.raises(TypeError, match="guide"):
        wls_filter(frame.disparity, frame.left.astype(np.float32))
    with pytest.raises(ValueError, match="same shape"):
        wls_filter(frame.disparity, frame.left[:10])
    with pytest.raises(ValueError, match="lam"):
        wls_filter(frame.disparity, frame.left, lam=math.inf)
    with pytest.raises(ValueError, match="attenuation"):
        wls_filter(frame.disparity, frame.left, attenuation=2.0)
    g = ground_from_pose(frame.rig, 1.0, 0.0)
    with pytest.raises(ValueError, match="high"):
        g.classify(frame.disparity, low=2.0, high=1.0)
    with pytest.raises(ValueError, match="max_height"):
        OccupancyGrid.from_stereo(np.ones((240, 320), bool), frame.disparity, g, min_height=1.0, max_height=0.5)
    with pytest.raises(TypeError, match="camera_height and pitch"):
        OccupancyGrid.from_stereo(np.ones((240, 320), bool), frame.disparity, frame.rig)
    with pytest.raises(ValueError, match="labels and disparity"):
        OccupancyGrid.from_stereo(np.ones((24, 32), bool), frame.disparity, g)
    with pytest.raises(ValueError, match="pose must be finite"):
        OccupancyGrid.from_stereo(np.ones((240, 320), bool), frame.disparity, g, pose=(math.nan, 0.0, 0.0))


def test_ged_rectifies_with_a_calibration():
    frame = synthetic.room_with_obstacles()
    r = frame.rig
    k = np.array([[r.focal_px, 0, r.cx], [0, r.focal_px, r.cy], [0, 0, 1.0]])
    d = np.zeros((1, 5))
    t = np.array([[-r.baseline], [0.0], [0.0]])
    r1, r2, p1, p2, q, roi1, roi2 = cv2.stereoRectify(
        k, d, k, d, r.size, np.eye(3), t, flags=cv2.CALIB_ZERO_DISPARITY, alpha=0
    )
    calib = stereors.StereoCalibration(
        image_size=r.size,
        pattern=(9, 6),
        square_size=1.0,
        K1=k,
        D1=d,
        K2=k,
        D2=d,
        R=np.eye(3),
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
    # An ideal rig's rectification is the identity: the same map as without a calibration.
    with_calib = GEDMapper(calib, reference="left").compute(frame.left, frame.right)
    plain = GEDMapper(r, reference="left").compute(frame.left, frame.right)
    np.testing.assert_array_equal(with_calib.min_depth, plain.min_depth)
    with pytest.raises(ValueError, match="like the calibration images"):
        GEDMapper(calib).compute(frame.left[:200], frame.right[:200])


def test_ged_cleanup_options_are_off_by_default_and_run():
    frame = synthetic.room_with_obstacles()
    plain = GEDMapper(frame.rig, reference="left")
    assert not plain.bilateral and not plain.wls
    base = plain.compute(frame.left, frame.right)
    cleaned = GEDMapper(frame.rig, reference="left", bilateral=True, wls=True).compute(frame.left, frame.right)
    # WLS fills holes next to valid disparities (the blind border strip stays out of reach).
    assert np.isfinite(cleaned.disparity).mean() > np.isfinite(base.disparity).mean() + 0.02
    assert cleaned.min_depth.shape == (5, 5) and not np.array_equal(cleaned.disparity, base.disparity)


def test_drop_speckles_drops_small_patches_only():
    from stereors.matching import drop_speckles

    d = np.full((40, 40), 10.0, np.float32)
    d[5:9, 5:9] = 30.0  # a 16-pixel patch
    d[20:40, 20:40] = 20.0  # a 400-pixel surface
    d[0, 0] = np.nan
    out = drop_speckles(d, 100, 1.0)
    assert np.isnan(out[5:9, 5:9]).all() and (out[20:, 20:] == 20.0).all() and out[15, 15] == 10.0
    assert np.isnan(out[0, 0])
    np.testing.assert_array_equal(drop_speckles(d, 10, 1.0)[5:9, 5:9], 30.0)
    with pytest.raises(ValueError, match="speckle_size"):
        StereoOccupancyMapper(synthetic.plane_at(2.0).rig, speckle_size=-1)


def test_every_builtin_matcher_runs_and_stereors_bm_equals_cv2_bm():
    from stereors.matching import MATCHERS, get_matcher, register_matcher

    frame = synthetic.room_with_obstacles()
    out = {name: get_matcher(name)(48, 15)(frame.left, frame.right) for name in MATCHERS}
    for name, d in out.items():
        assert d.dtype == np.float32 and d.shape == frame.left.shape, name
        valid = np.isfinite(d) & np.isfinite(frame.disparity)
        assert (np.abs(d[valid] - frame.disparity[valid]) < 1).mean() > 0.7, name
    np.testing.assert_array_equal(out["stereors_bm"], out["cv2_bm"])
    np.testing.assert_array_equal(out["stereors_sgbm"], out["cv2_sgbm"])
    with pytest.raises(TypeError, match="callable"):
        register_matcher("x", 3)
    with pytest.raises(ValueError, match="matcher must be one of"):
        get_matcher("nope")
