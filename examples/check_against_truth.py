"""Check OpenCV against the synthetic ground truth: cv2.StereoSGBM's median disparity error
on each ready-made scene (textured, unoccluded pixels) and what cv2.stereoCalibrate recovers
from chessboard_views(). Run from the repository root:

    .venv/bin/python examples/check_against_truth.py
"""

from __future__ import annotations

import cv2
import numpy as np

from stereors import synthetic as syn


def sgbm_error(frame: syn.StereoFrame) -> tuple[float, float]:
    num, _ = frame.rig.disparity_range(0.5)
    block = 5
    matcher = cv2.StereoSGBM.create(
        0,
        max(num, 64),
        block,
        P1=8 * block * block,
        P2=32 * block * block,
        uniquenessRatio=10,
        mode=cv2.STEREO_SGBM_MODE_SGBM,
    )
    d = matcher.compute(frame.left, frame.right).astype(np.float32) / 16.0
    use = (d >= 0) & frame.textured & ~frame.occluded & np.isfinite(frame.disparity)
    err = np.abs(d - frame.disparity)[use]
    return float(np.median(err)), float(use.mean())


def calibration_errors(views: syn.ChessboardViews) -> dict[str, float]:
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    left, right = [], []
    for a, b in zip(views.left, views.right, strict=False):
        ok_a, ca = cv2.findChessboardCorners(a, views.pattern_size)
        ok_b, cb = cv2.findChessboardCorners(b, views.pattern_size)
        if ok_a and ok_b:
            left.append(cv2.cornerSubPix(a, ca, (5, 5), (-1, -1), crit))
            right.append(cv2.cornerSubPix(b, cb, (5, 5), (-1, -1), crit))
    obj = [views.object_points] * len(left)
    _, k1, d1, _, _ = cv2.calibrateCamera(obj, left, views.image_size, None, None)
    _, k2, d2, _, _ = cv2.calibrateCamera(obj, right, views.image_size, None, None)
    rms, k1, d1, k2, d2, _, t, _, _ = cv2.stereoCalibrate(
        obj, left, right, k1, d1, k2, d2, views.image_size, flags=cv2.CALIB_FIX_INTRINSIC
    )
    return {
        "views found": len(left) / len(views.left),
        "stereo rms px": rms,
        "f1 error %": 100 * (k1[0, 0] / views.K1[0, 0] - 1),
        "f2 error %": 100 * (k2[0, 0] / views.K2[0, 0] - 1),
        "baseline error %": 100 * (np.linalg.norm(t) / views.baseline - 1),
    }


def main() -> None:
    print(f"{'scene':<36}{'SGBM median |error| px':>24}{'pixels used':>13}")
    frames = {
        "plane_at(0.8)": syn.plane_at(0.8),
        "plane_at(2.0)": syn.plane_at(2.0),
        "room_with_obstacles()": syn.room_with_obstacles(),
        "room_with_obstacles(noise=2, gain 1.1)": syn.room_with_obstacles(noise=2.0, right_gain=1.1),
        "room_with_obstacles(640 x 480)": syn.room_with_obstacles(width=640, height=480),
        "table_above_lidar()": syn.table_above_lidar(),
        "gap()": syn.gap(),
    }
    for name, frame in frames.items():
        med, used = sgbm_error(frame)
        print(f"{name:<36}{med:>24.3f}{100 * used:>12.1f}%")
    print("\nchessboard_views(12) -> cv2.calibrateCamera + stereoCalibrate (CALIB_FIX_INTRINSIC):")
    for key, value in calibration_errors(syn.chessboard_views(12)).items():
        print(f"  {key:<18}{value:>10.4f}")


if __name__ == "__main__":
    main()
