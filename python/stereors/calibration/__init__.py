"""Chessboard calibration and rectification of a stereo pair.

This package is the only part of stereors that calls OpenCV's calibration functions; everything it
returns is a typed, frozen result, never a cv2 tuple.

Units: image coordinates, re-projection errors and focal lengths in pixels; lengths
(``square_size``, ``T``, the baseline) in the unit of ``square_size`` (give it in metres and
depths come out in metres).

Conventions are OpenCV's: the left camera is the reference; ``R, T`` map a point from the left
camera frame to the right one (``X_r = R X_l + T``), so a right camera at +x has ``T[0] < 0``.
Corners are ``(N, 2)`` float32 arrays of (x, y), row by row, ``pattern[0]`` corners per row,
with pixel centres at integer coordinates.

The procedure follows "Stereo vision in modular robots" [1]_: chessboard corners with sub-pixel
refinement, each camera calibrated on its own, then the stereo pair with the intrinsics fixed, then
``cv2.stereoRectify`` with ``CALIB_ZERO_DISPARITY``. Views that are over-exposed, blurred,
where the board is not found in both images, or whose re-projection error is an outlier, are
set aside, and the result says which and why.

References
----------
.. [1] "Stereo vision in self-reconfigurable modular robots" (the calibration procedure: each
   camera alone, then the pair with the intrinsics fixed; rejecting blurred and over-exposed
   views).
.. [2] Z. Zhang, "A Flexible New Technique for Camera Calibration", IEEE Transactions on
   Pattern Analysis and Machine Intelligence, 2000.
.. [3] "Design of a Terrain Mapping System for Low-cost Exploration Robots based on Stereo
   Vision" (Zhang calibration of a stereo turret with a chessboard).
"""

from ._calibrate import calibrate_stereo
from ._corners import (
    SATURATION_LEVEL,
    SHARPNESS_SPACING_PX,
    find_corners,
    image_sharpness,
    saturated_fraction,
    subpixel_window,
)
from ._rectify import RectifiedPair, Rectifier
from ._result import StereoCalibration
from ._views import CalibrationView, RejectedView, RejectionReason
from .datasets import read_calib_txt, read_dataset_calibration, read_kitti_calib
from .rig_files import load_rig

__all__ = [
    "load_rig",
    "SATURATION_LEVEL",
    "SHARPNESS_SPACING_PX",
    "CalibrationView",
    "RectifiedPair",
    "Rectifier",
    "RejectedView",
    "RejectionReason",
    "StereoCalibration",
    "calibrate_stereo",
    "find_corners",
    "image_sharpness",
    "read_calib_txt",
    "read_dataset_calibration",
    "read_kitti_calib",
    "saturated_fraction",
    "subpixel_window",
]
