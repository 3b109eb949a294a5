"""The built-in matchers, each a frozen dataclass: its fields are its settings, calling it
matches a rectified uint8 gray pair and returns the left view's disparity as float32 pixels
with NaN where invalid. Being plain data, every one pickles (to a process pool or a Dask
worker) and compares by value.

cv2's matchers search numDisparities in multiples of 16 and windows of 5..255 (StereoBM);
:func:`cv_disparities` and :func:`bm_block` hold those two rules for all of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np

from ..errors import StereoError
from ..kernels.subpixel import refine_disparity
from .sad import sad_disparity

__all__ = [
    "BlockMatcher",
    "SadMatcher",
    "SemiGlobalMatcher",
    "bm_block",
    "cv_disparities",
    "from_cv2_disparity",
]

_DISP_SCALE = 16.0  # cv2 matchers return disparity in 1/16 pixel


def cv_disparities(num_disparities: int) -> int:
    """``num_disparities`` rounded up to the multiple of 16 that cv2's matchers require."""
    return -(-int(num_disparities) // 16) * 16


def bm_block(block_size: int) -> int:
    """``block_size`` made odd and clipped to the 5..255 pixels cv2.StereoBM accepts."""
    return min(255, max(5, int(block_size) | 1))


def from_cv2_disparity(raw: np.ndarray, min_disparity: int = 0) -> np.ndarray:
    """cv2's int16 fixed-point disparity (1/16 px) as float32 pixels, NaN where cv2 marked
    the pixel invalid (below ``min_disparity``)."""
    d = raw.astype(np.float32) / np.float32(_DISP_SCALE)
    d[raw < min_disparity * 16] = np.nan
    return d


@dataclass(frozen=True)
class SadMatcher:
    """Winner-take-all SAD block matching (:func:`stereors.sad_disparity`), with parabola
    sub-pixel fitting when ``subpixel``."""

    num_disparities: int
    block_size: int
    subpixel: bool = True

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return sad_disparity(
            left, right, num_disparities=self.num_disparities, block_size=self.block_size, subpixel=self.subpixel
        )


@dataclass(frozen=True)
class BlockMatcher:
    """cv2.StereoBM (``implementation="cv2"``) or its drop-in :class:`stereors.StereoBM`
    (``"stereors"``, the same numbers), numDisparities rounded up to 16 and the block made a
    valid StereoBM window."""

    num_disparities: int
    block_size: int
    implementation: Literal["cv2", "stereors"] = "cv2"
    uniqueness_ratio: int = 15
    speckle_window_size: int = 0
    speckle_range: int = 0

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        factory: Any
        if self.implementation == "cv2":
            factory = cv2.StereoBM.create
        else:
            from ..cv.stereo_bm import StereoBM

            factory = StereoBM.create
        bm = factory(numDisparities=cv_disparities(self.num_disparities), blockSize=bm_block(self.block_size))
        bm.setUniquenessRatio(self.uniqueness_ratio)
        bm.setSpeckleWindowSize(self.speckle_window_size)
        bm.setSpeckleRange(self.speckle_range)
        return from_cv2_disparity(_cv_compute(bm, left, right, self.num_disparities))


def _cv_compute(
    matcher: Any, left: np.ndarray, right: np.ndarray, num_disparities: int, *, check_width: bool = False
) -> np.ndarray:
    """``matcher.compute`` with cv2's own failures reported as StereoError; ``check_width``
    refuses an image narrower than the disparity search first (cv2's SGBM then asks for a
    negative buffer size)."""
    n = cv_disparities(num_disparities)
    if check_width and left.shape[1] <= n:
        raise StereoError(
            f"the images are {left.shape[1]} pixels wide: too narrow for num_disparities = {n} "
            "(match a wider image or a shorter depth range)"
        )
    try:
        return matcher.compute(left, right)
    except cv2.error as exc:
        if isinstance(exc, StereoError):
            raise
        raise StereoError(f"the matcher refused the pair: {' '.join(str(getattr(exc, 'err', exc)).split())}") from None


@dataclass(frozen=True)
class SemiGlobalMatcher:
    """cv2.StereoSGBM (``implementation="cv2"``) or its drop-in :class:`stereors.StereoSGBM`
    (``"stereors"``, the same numbers) with P1 = 8 b², P2 = 32 b² (b = ``block_size``)."""

    num_disparities: int
    block_size: int
    implementation: Literal["cv2", "stereors"] = "cv2"
    mode: int = cv2.STEREO_SGBM_MODE_SGBM_3WAY
    uniqueness_ratio: int = 10
    disp12_max_diff: int = 0
    speckle_window_size: int = 0
    speckle_range: int = 0

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        factory: Any
        if self.implementation == "cv2":
            factory = cv2.StereoSGBM.create
        else:
            from ..cv.stereo_sgbm import StereoSGBM

            factory = StereoSGBM.create
        b = self.block_size
        sgbm = factory(
            minDisparity=0,
            numDisparities=cv_disparities(self.num_disparities),
            blockSize=b,
            P1=8 * b * b,
            P2=32 * b * b,
            disp12MaxDiff=self.disp12_max_diff,
            uniquenessRatio=self.uniqueness_ratio,
            speckleWindowSize=self.speckle_window_size,
            speckleRange=self.speckle_range,
            mode=self.mode,
        )
        return from_cv2_disparity(_cv_compute(sgbm, left, right, self.num_disparities, check_width=True))


@dataclass(frozen=True)
class Refined:
    """``matcher``'s disparity refined by :func:`stereors.kernels.refine_disparity` (removes
    the pull towards whole pixels)."""

    matcher: object

    def __call__(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return refine_disparity(left, right, self.matcher(left, right))  # type: ignore[operator]
