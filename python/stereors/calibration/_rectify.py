"""Rectification of image pairs with maps computed once from a StereoCalibration."""

# Annotations are evaluated here (no `from __future__ import annotations`): a NamedTuple's
# generated __new__ lives outside this module, where the string "np.ndarray" cannot be resolved
# by tools that read signatures (pdoc, typing.get_type_hints).
from typing import Any, NamedTuple

import cv2
import numpy as np

from ..errors import boundary
from ._result import StereoCalibration


class RectifiedPair(NamedTuple):
    """A rectified left and right image (corresponding points share a row)."""

    left: np.ndarray
    right: np.ndarray


_INTERPOLATIONS = {
    "nearest": cv2.INTER_NEAREST,
    "linear": cv2.INTER_LINEAR,
    "cubic": cv2.INTER_CUBIC,
    "lanczos": cv2.INTER_LANCZOS4,
}


class Rectifier:
    """Rectifies image pairs of a calibrated rig with maps computed once.

    Parameters
    ----------
    calibration : StereoCalibration
    interpolation : {"linear", "nearest", "cubic", "lanczos"}
        How ``cv2.remap`` samples the source images.

    Examples
    --------
    ``left_r, right_r = Rectifier(calib).rectify(left, right)``
    """

    @boundary("Rectifier(calibration)")
    def __init__(self, calibration: StereoCalibration, *, interpolation: str = "linear") -> None:
        if not isinstance(calibration, StereoCalibration):
            raise TypeError(f"calibration must be a StereoCalibration, got {type(calibration).__name__}")
        if interpolation not in _INTERPOLATIONS:
            raise ValueError(f"interpolation must be one of {sorted(_INTERPOLATIONS)}, got {interpolation!r}")
        self._calibration = calibration
        self._interpolation = _INTERPOLATIONS[interpolation]
        c = calibration
        # Fixed-point maps: half the memory of float maps and the fast path of cv2.remap.
        self._maps = tuple(
            cv2.initUndistortRectifyMap(k, d, r, p, c.image_size, cv2.CV_16SC2)
            for k, d, r, p in ((c.K1, c.D1, c.R1, c.P1), (c.K2, c.D2, c.R2, c.P2))
        )

    @property
    def calibration(self) -> StereoCalibration:
        return self._calibration

    def _check(self, image: Any, name: str) -> np.ndarray:
        if not isinstance(image, np.ndarray):
            raise TypeError(f"{name} must be a numpy.ndarray, got {type(image).__name__}")
        if not image.dtype.isnative:
            image = image.astype(image.dtype.newbyteorder("="))  # cv2 reads native byte order only
        if image.dtype not in (np.uint8, np.uint16, np.float32):
            raise TypeError(f"{name} must have dtype uint8, uint16 or float32, got {image.dtype}")
        if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] not in (1, 3, 4)):
            raise TypeError(f"{name} must be an (H, W) or (H, W, 1|3|4) image, got shape {image.shape}")
        w, h = self._calibration.image_size
        if image.shape[:2] != (h, w):
            raise ValueError(
                f"{name} must be {w}x{h} pixels like the calibration images, got {image.shape[1]}x{image.shape[0]}"
            )
        return image

    def rectify(self, left: np.ndarray, right: np.ndarray) -> RectifiedPair:
        """Rectified copies of a left and right image (same size, dtype and channels; black outside)."""
        left = self._check(left, "left")
        right = self._check(right, "right")
        out = []
        for image, (m1, m2) in zip((left, right), self._maps, strict=False):
            rect = cv2.remap(image, m1, m2, self._interpolation, borderMode=cv2.BORDER_CONSTANT)
            out.append(rect.reshape(image.shape))
        return RectifiedPair(out[0], out[1])

    def rectify_points(self, points: Any, camera: str = "left") -> np.ndarray:
        """Where pixel positions (N, 2) of the raw ``camera`` image land in its rectified image."""
        if camera not in ("left", "right"):
            raise ValueError(f"camera must be 'left' or 'right', got {camera!r}")
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] == 0:
            raise ValueError(f"points must have shape (N, 2) with N >= 1, got {pts.shape}")
        c = self._calibration
        k, d, r, p = (c.K1, c.D1, c.R1, c.P1) if camera == "left" else (c.K2, c.D2, c.R2, c.P2)
        return cv2.undistortPoints(pts.reshape(-1, 1, 2), k, d, R=r, P=p).reshape(-1, 2)
