"""Stereo calibration on random distorted board sets (``synthetic.random_board_views``).

CI-sized: a fixed list of held-out seeds (never used while choosing the method), fewer and
coarser-rendered views than ``examples/calibration_accuracy.py`` uses; more seeds and all
three image sizes with HYPOTHESIS_PROFILE=thorough. The reference is plain cv2 on the same
views: corners refined by ``cv2.cornerSubPix`` with a fixed 5 x 5 window, each camera
calibrated, then the pair with the intrinsics fixed.
"""

from __future__ import annotations

import functools
import os

import cv2
import numpy as np
import pytest

from stereors import synthetic
from stereors.calibration import calibrate_stereo

THOROUGH = os.environ.get("HYPOTHESIS_PROFILE") == "thorough"
SETS = (
    [(s, size) for s in range(1000, 1010) for size in synthetic.BOARD_SIZES]
    if THOROUGH
    else [(1003, (320, 240)), (1007, (320, 240))]
)
_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)
_SUBPIX = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)


def _rotation_deg(r: np.ndarray, truth: np.ndarray) -> float:
    return float(np.degrees(np.linalg.norm(cv2.Rodrigues(r @ truth.T)[0])))


def _plain_cv2(views: synthetic.ChessboardViews) -> tuple[np.ndarray, np.ndarray]:
    lefts, rights = [], []
    for l, r in zip(views.left, views.right, strict=True):
        found = []
        for image in (l, r):
            ok, raw = cv2.findChessboardCorners(
                image, (9, 6), flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
            )
            found.append(cv2.cornerSubPix(image, raw, (2, 2), (-1, -1), _SUBPIX) if ok else None)
        if found[0] is None or found[1] is None:
            continue
        a, b = found
        if np.dot((b[-1] - b[0]).ravel(), (a[-1] - a[0]).ravel()) < 0:
            b = b[::-1].copy()
        lefts.append(a)
        rights.append(b)
    objects = [views.object_points] * len(lefts)
    _, k1, d1, _, _ = cv2.calibrateCamera(objects, lefts, views.image_size, None, None, criteria=_CRITERIA)
    _, k2, d2, _, _ = cv2.calibrateCamera(objects, rights, views.image_size, None, None, criteria=_CRITERIA)
    out = cv2.stereoCalibrate(
        objects, lefts, rights, k1, d1, k2, d2, views.image_size, flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CRITERIA
    )
    return out[5], out[6]


@functools.cache
def _views(seed: int, size: tuple[int, int]) -> synthetic.ChessboardViews:
    return synthetic.random_board_views(seed, size, n=12, supersample=2)


def _set_errors(seed: int, size: tuple[int, int]) -> tuple[float, float, float, float, float]:
    views = _views(seed, size)
    kwargs = {"pattern": (9, 6), "square_size": views.square, "drop_outliers": False, "min_sharpness": 0.0}
    calib = calibrate_stereo(views.left, views.right, **kwargs)
    fixed = calibrate_stereo(views.left, views.right, joint=False, **kwargs)
    r_cv2, _ = _plain_cv2(views)
    rot = _rotation_deg(calib.R, views.R)
    rot_fixed, rot_cv2 = _rotation_deg(fixed.R, views.R), _rotation_deg(r_cv2, views.R)
    f_err = max(abs(k[i, i] / kt[i, i] - 1) for k, kt in ((calib.K1, views.K1), (calib.K2, views.K2)) for i in (0, 1))
    b_err = abs(calib.baseline / views.baseline - 1)
    print(
        f"set {seed} {size}: rotation {rot:.3f} deg (intrinsics fixed {rot_fixed:.3f}, plain cv2 {rot_cv2:.3f}), "
        f"f {100 * f_err:.3f} %, baseline {100 * b_err:.3f} %"
    )
    return rot, rot_fixed, rot_cv2, f_err, b_err


def test_calibration_of_random_board_sets_beats_plain_cv2() -> None:
    errs = np.array([_set_errors(seed, size) for seed, size in SETS])
    rot, _, rot_cv2, f_err, b_err = errs.T
    assert rot.mean() < rot_cv2.mean()
    assert np.all(rot < 0.4)
    assert np.all(f_err < 0.006)
    assert np.all(b_err < 0.006)


def test_joint_refinement_can_be_turned_off_and_keeps_the_fixed_fit() -> None:
    views = _views(*SETS[0])
    kwargs = {"pattern": (9, 6), "square_size": views.square, "drop_outliers": False, "min_sharpness": 0.0}
    left, right = views.left[:6], views.right[:6]
    fixed = calibrate_stereo(left, right, joint=False, **kwargs)
    joint = calibrate_stereo(left, right, **kwargs)
    assert joint.rms <= fixed.rms
    # Each camera's own calibration is the same either way; only the pair's fit changes.
    assert joint.rms_left == fixed.rms_left
    with pytest.raises(TypeError, match="joint"):
        calibrate_stereo(left, right, joint="yes", **kwargs)  # type: ignore[arg-type]
