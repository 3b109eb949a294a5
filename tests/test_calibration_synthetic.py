"""Calibration against ground truth: chessboard views rendered from a known rig (calibration_views.py)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import stereors.calibration as calibration
from calibration_views import PATTERN, SQUARE, known_rig, render, stereo_views
from stereors.calibration import Rectifier, StereoCalibration, calibrate_stereo, find_corners


@pytest.fixture(scope="module")
def synthetic() -> tuple[object, list[np.ndarray], list[np.ndarray], StereoCalibration]:
    rig, lefts, rights = stereo_views(20, seed=0)
    return rig, lefts, rights, calibrate_stereo(lefts, rights, pattern=PATTERN, square_size=SQUARE)


def test_every_view_is_used(synthetic) -> None:
    *_, calib = synthetic
    assert len(calib.views) == 20 and calib.rejected == ()
    assert calib.rms < 0.2


def test_focal_lengths_within_half_a_percent(synthetic) -> None:
    rig, *_, calib = synthetic
    for ours, truth in ((calib.K1, rig.K1), (calib.K2, rig.K2)):
        for i in (0, 1):
            assert abs(ours[i, i] / truth[i, i] - 1) < 0.005, (ours[i, i], truth[i, i])


def test_principal_points_within_two_pixels(synthetic) -> None:
    rig, *_, calib = synthetic
    for ours, truth in ((calib.K1, rig.K1), (calib.K2, rig.K2)):
        assert np.abs(ours[:2, 2] - truth[:2, 2]).max() < 2.0


def test_baseline_within_half_a_percent_and_rotation_within_a_tenth_of_a_degree(synthetic) -> None:
    rig, *_, calib = synthetic
    truth = float(np.linalg.norm(rig.T))
    angle = float(np.rad2deg(np.linalg.norm(cv2.Rodrigues(calib.R @ rig.R.T)[0])))
    print(
        f"synthetic truth: baseline {calib.baseline:.6f} vs {truth:.6f} m, rotation error {angle:.4f} deg, "
        f"f1 {calib.K1[0, 0]:.2f} vs {rig.K1[0, 0]:.2f}, c1 {calib.K1[:2, 2]} vs {rig.K1[:2, 2]}"
    )
    assert abs(calib.baseline / truth - 1) < 0.005
    assert angle < 0.1
    assert calib.rig.baseline == pytest.approx(calib.baseline, rel=1e-9)


def test_rectification_puts_true_corners_on_one_row(synthetic) -> None:
    rig, *_, calib = synthetic
    # Ground-truth image positions of a board 0.5 m in front, seen by both cameras.
    board = np.zeros((54, 3))
    board[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * SQUARE
    rvec, tvec = np.zeros(3), np.array([-0.13, -0.06, 0.5])
    left, _ = cv2.projectPoints(board, rvec, tvec, rig.K1, rig.D1)
    right, _ = cv2.projectPoints(board, cv2.Rodrigues(rig.R)[0], rig.R @ tvec + rig.T.ravel(), rig.K2, rig.D2)
    rect = Rectifier(calib)
    gap = rect.rectify_points(left.reshape(-1, 2))[:, 1] - rect.rectify_points(right.reshape(-1, 2), "right")[:, 1]
    assert np.abs(gap).max() < 0.3


def test_corner_order_does_not_depend_on_which_end_cv2_starts_from(monkeypatch) -> None:
    rig = known_rig()
    image = render(
        np.array([0.2, -0.3, 0.1]), np.array([[-0.1], [-0.06], [0.5]]), rig.K1, rig.D1, np.random.default_rng(1)
    )
    straight = find_corners(image)
    assert straight is not None
    real_find = cv2.findChessboardCorners

    def reversed_find(*args, **kwargs):
        found, corners = real_find(*args, **kwargs)
        return found, corners[::-1].copy()

    monkeypatch.setattr(cv2, "findChessboardCorners", reversed_find)
    assert np.array_equal(find_corners(image), straight)


def test_the_window_follows_the_board_size() -> None:
    rig = known_rig()
    rng = np.random.default_rng(2)
    board = np.zeros((54, 3))
    board[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * SQUARE
    errors = {}
    # Far away: squares of about 10 px, where a fixed 11 px half-window reaches the next corners.
    rvec, tvec = np.array([0.3, 0.2, 0.05]), np.array([[-0.1], [-0.06], [1.3]])
    image = render(rvec, tvec, rig.K1, rig.D1, rng)
    truth = cv2.projectPoints(board, rvec, tvec, rig.K1, rig.D1)[0].reshape(-1, 2)
    for window in (None, 11):
        found = find_corners(image, window=window)
        assert found is not None
        if np.linalg.norm(found[0] - truth[0]) > np.linalg.norm(found[0] - truth[-1]):
            found = found[::-1]
        errors[window] = float(np.sqrt(np.mean(np.sum((found - truth) ** 2, axis=1))))
    assert calibration.subpixel_window(truth, PATTERN) < 5
    assert errors[None] < 0.15 and errors[None] < errors[11] / 2, errors


def test_sharpness_does_not_depend_on_how_large_the_board_appears() -> None:
    rig = known_rig()
    rng = np.random.default_rng(4)
    scores, blurred = [], []
    for z in (0.25, 0.5, 1.0):  # neighbouring corners about 52, 26 and 13 px apart
        image = render(np.array([0.1, 0.1, 0.0]), np.array([[-0.1], [-0.06], [z]]), rig.K1, np.zeros((1, 5)), rng)
        corners = find_corners(image)
        assert corners is not None
        scores.append(calibration.image_sharpness(image, corners))
        blurred.append(calibration.image_sharpness(cv2.GaussianBlur(image, (0, 0), 3.0), corners))
    assert max(scores) < 1.5 * min(scores), scores
    assert min(scores) > 10 * 100 > 4 * max(blurred), (scores, blurred)


def test_alpha_trades_valid_pixels_for_field_of_view(synthetic) -> None:
    _, lefts, rights, calib = synthetic
    wide = calibrate_stereo(lefts, rights, pattern=PATTERN, square_size=SQUARE, alpha=1.0)
    assert calib.alpha == 0.0 and wide.alpha == 1.0
    assert wide.focal_px < calib.focal_px  # alpha=1 zooms out to keep every source pixel
    w, h = calib.image_size
    for roi in (calib.roi_left, calib.roi_right):
        assert roi[2] * roi[3] > 0.95 * w * h  # alpha=0: (nearly) the whole image is valid
    np.testing.assert_allclose(wide.rig.Q, wide.Q, rtol=1e-12, atol=1e-12)
    # An all-white image rectified with alpha=1 shows black borders; with alpha=0 its centre
    # region (the ROI) is all valid.
    white = np.full((h, w), 255, np.uint8)
    assert (Rectifier(wide).rectify(white, white).left == 0).mean() > 0.02
    x, y, rw, rh = calib.roi_left
    assert np.all(Rectifier(calib).rectify(white, white).left[y : y + rh, x : x + rw] > 0)
