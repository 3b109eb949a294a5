"""Stereo calibration on random distorted board sets (``synthetic.random_board_views``).

CI-sized: one fixed seed per image size (never used while choosing the method), fewer and
coarser-rendered views than ``examples/calibration_accuracy.py`` uses; ten seeds at each
size with HYPOTHESIS_PROFILE=thorough. The bars are the truth's: f within 0.3 %, baseline
within 0.5 %, rotation within 0.1 degrees; the peer is plain cv2 on the same views: corners
refined by ``cv2.cornerSubPix`` with a fixed window, each camera calibrated, then the pair
with the intrinsics fixed.
"""

from __future__ import annotations

import functools
import os

import cv2
import numpy as np
import pytest

from stereors import synthetic
from stereors.calibration import calibrate_stereo, find_corners

THOROUGH = os.environ.get("HYPOTHESIS_PROFILE") == "thorough"
SETS = (
    [(s, size) for s in range(1000, 1010) for size in synthetic.BOARD_SIZES]
    if THOROUGH
    else [(3000, (320, 240)), (3001, (640, 480)), (3002, (1280, 720))]
)
FIXED_HALF_WINDOWS = (2, 3, 4, 5, 6, 7)
_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
_FIND = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE


def _rotation_deg(r: np.ndarray, truth: np.ndarray) -> float:
    return float(np.degrees(np.linalg.norm(cv2.Rodrigues(r @ truth.T)[0])))


def _in_true_order(corners: np.ndarray, truth: np.ndarray) -> np.ndarray:
    # cv2 may list the board from any of its corners, either way round.
    grid = corners.reshape(6, 9, 2)
    options = [grid, grid[::-1], grid[:, ::-1], grid[::-1, ::-1]]
    return min((g.reshape(-1, 2) for g in options), key=lambda c: float(np.abs(c - truth).sum()))


def _plain_corners(views: synthetic.ChessboardViews) -> dict[int, list[tuple[np.ndarray, np.ndarray] | None]]:
    """Per fixed half-window, per view, the (left, right) corners cornerSubPix finds, in true order."""
    out: dict[int, list[tuple[np.ndarray, np.ndarray] | None]] = {h: [] for h in FIXED_HALF_WINDOWS}
    for l, r, tl, tr in zip(views.left, views.right, views.left_corners, views.right_corners, strict=True):
        raw = [cv2.findChessboardCorners(image, (9, 6), flags=_FIND) for image in (l, r)]
        for half in FIXED_HALF_WINDOWS:
            if not (raw[0][0] and raw[1][0]):
                out[half].append(None)
                continue
            a, b = (
                _in_true_order(cv2.cornerSubPix(image, found.copy(), (half, half), (-1, -1), _SUBPIX).reshape(-1, 2), t)
                for image, (_, found), t in zip((l, r), raw, (tl, tr), strict=True)
            )
            out[half].append((a, b))
    return out


def _plain_cv2_rotation(views: synthetic.ChessboardViews, corners: list) -> float:
    lefts = [c[0].reshape(-1, 1, 2).astype(np.float32) for c in corners if c is not None]
    rights = [c[1].reshape(-1, 1, 2).astype(np.float32) for c in corners if c is not None]
    objects = [views.object_points] * len(lefts)
    _, k1, d1, _, _ = cv2.calibrateCamera(objects, lefts, views.image_size, None, None, criteria=_CRITERIA)
    _, k2, d2, _, _ = cv2.calibrateCamera(objects, rights, views.image_size, None, None, criteria=_CRITERIA)
    out = cv2.stereoCalibrate(
        objects, lefts, rights, k1, d1, k2, d2, views.image_size, flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CRITERIA
    )
    return _rotation_deg(out[5], views.R)


def _rms(found: list[np.ndarray], truth: list[np.ndarray]) -> float:
    return float(
        np.sqrt(np.mean(np.concatenate([np.sum((f - t) ** 2, axis=1) for f, t in zip(found, truth, strict=True)])))
    )


@functools.cache
def _views(seed: int, size: tuple[int, int]) -> synthetic.ChessboardViews:
    # Fewer rays per pixel on the larger sizes, whose squares span more pixels.
    return synthetic.random_board_views(seed, size, n=12, supersample=3 if size[0] <= 320 else 2)


@pytest.mark.parametrize(("seed", "size"), SETS)
def test_random_board_set_meets_the_bars_and_beats_plain_cv2(seed: int, size: tuple[int, int]) -> None:
    views = _views(seed, size)
    calib = calibrate_stereo(
        views.left, views.right, pattern=(9, 6), square_size=views.square, drop_outliers=False, min_sharpness=0.0
    )
    rot = _rotation_deg(calib.R, views.R)
    f_err = max(abs(k[i, i] / kt[i, i] - 1) for k, kt in ((calib.K1, views.K1), (calib.K2, views.K2)) for i in (0, 1))
    b_err = abs(calib.baseline / views.baseline - 1)
    plain = _plain_corners(views)
    rot_cv2 = _plain_cv2_rotation(views, plain[2])
    # Corner accuracy (the corners the calibration used) on the views every method found.
    assert [v.index for v in calib.views] == list(range(len(views.left)))
    ok = [i for i in range(len(views.left)) if plain[2][i] is not None]
    truth = [views.left_corners[i] for i in ok] + [views.right_corners[i] for i in ok]
    ours = [calib.views[i].left_corners for i in ok] + [calib.views[i].right_corners for i in ok]
    rms = _rms([_in_true_order(c, t) for c, t in zip(ours, truth, strict=True)], truth)
    rms_fixed = {h: _rms([plain[h][i][0] for i in ok] + [plain[h][i][1] for i in ok], truth) for h in plain}  # type: ignore[index]
    print(
        f"set {seed} {size}: rotation {rot:.3f} deg (plain cv2 5x5 {rot_cv2:.3f}), f {100 * f_err:.3f} %, "
        f"baseline {100 * b_err:.3f} %, corner RMS {rms:.4f} px (best fixed window {min(rms_fixed.values()):.4f})"
    )
    assert f_err < 0.003
    assert b_err < 0.005
    assert rot < 0.1
    assert rot <= rot_cv2
    assert rms <= min(rms_fixed.values())


def test_joint_refinement_and_edges_can_be_turned_off() -> None:
    views = _views(*SETS[0])
    kwargs = {"pattern": (9, 6), "square_size": views.square, "drop_outliers": False, "min_sharpness": 0.0}
    left, right = views.left[:6], views.right[:6]
    fixed = calibrate_stereo(left, right, joint=False, **kwargs)
    joint = calibrate_stereo(left, right, **kwargs)
    plain = calibrate_stereo(left, right, edges=False, **kwargs)
    assert joint.rms <= fixed.rms
    # Each camera's own calibration is the same either way; only the pair's fit changes.
    assert joint.rms_left == fixed.rms_left
    # Without the board-line refinement the corners are cornerSubPix's alone.
    np.testing.assert_array_equal(plain.views[0].left_corners, find_corners(left[0], edges=False))
    assert joint.rms < plain.rms
    with pytest.raises(TypeError, match="joint"):
        calibrate_stereo(left, right, joint="yes", **kwargs)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="edges"):
        calibrate_stereo(left, right, edges=1, **kwargs)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="edges"):
        find_corners(left[0], edges="no")  # type: ignore[arg-type]
