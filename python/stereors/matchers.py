"""The stereo matchers the mapping pipelines can use, by name.

A matcher takes a rectified uint8 gray pair, ``num_disparities`` and ``block_size`` and
returns the left-view disparity as float32 pixels with NaN where invalid. Built in:

* ``"sad"`` - stereors' SAD block matcher (seed 000), with sub-pixel refinement;
* ``"sad_integer"`` - the same without sub-pixel refinement (the paper's whole pixels);
* ``"stereors_bm"`` - :class:`stereors.StereoBM`, the drop-in with cv2.StereoBM's numbers;
* ``"cv2_bm"`` - cv2.StereoBM (numDisparities rounded up to a multiple of 16, blockSize
  clipped to 5..255);
* ``"stereors_sgbm"`` - :class:`stereors.StereoSGBM` with the settings of ``"cv2_sgbm"``;
* ``"cv2_sgbm"`` - cv2.StereoSGBM, 3-way mode, P1 = 8 b^2, P2 = 32 b^2.

:func:`register_matcher` adds another.
"""

from __future__ import annotations

from typing import Callable

import math

import cv2
import numpy as np

from . import _core
from ._validate import array_2d, real, same_shape
from .disparity import sad_disparity

__all__ = ["Matcher", "MATCHERS", "register_matcher", "get_matcher", "from_cv2_disparity", "right_disparity", "left_right_check", "drop_speckles"]

Matcher = Callable[[np.ndarray, np.ndarray, int, int], np.ndarray]


def from_cv2_disparity(raw: np.ndarray, min_disparity: int = 0) -> np.ndarray:
    """cv2's int16 fixed-point disparity (1/16 px) as float32 pixels, NaN where cv2 marked
    the pixel invalid (below ``min_disparity``)."""
    d = raw.astype(np.float32) / 16.0
    d[raw < min_disparity * 16] = np.nan
    return d


def _sad(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    return sad_disparity(left, right, num_disparities=n, block_size=b, subpixel=True)


def _sad_integer(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    return sad_disparity(left, right, num_disparities=n, block_size=b, subpixel=False)


def _cv2_bm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    bm = cv2.StereoBM.create(numDisparities=-(-n // 16) * 16, blockSize=min(255, max(5, b)))
    return from_cv2_disparity(bm.compute(left, right))


def _cv2_sgbm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    sgbm = cv2.StereoSGBM.create(
        minDisparity=0,
        numDisparities=-(-n // 16) * 16,
        blockSize=b,
        P1=8 * b * b,
        P2=32 * b * b,
        mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
    )
    return from_cv2_disparity(sgbm.compute(left, right))


def _stereors_bm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    from .stereo_bm import StereoBM

    bm = StereoBM.create(numDisparities=-(-n // 16) * 16, blockSize=min(255, max(5, b)))
    return from_cv2_disparity(bm.compute(left, right))


def _stereors_sgbm(left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    from .stereo_sgbm import StereoSGBM

    sgbm = StereoSGBM.create(
        minDisparity=0,
        numDisparities=-(-n // 16) * 16,
        blockSize=b,
        P1=8 * b * b,
        P2=32 * b * b,
        mode=StereoSGBM.MODE_SGBM_3WAY,
    )
    return from_cv2_disparity(sgbm.compute(left, right))


MATCHERS: dict[str, Matcher] = {
    "sad": _sad,
    "sad_integer": _sad_integer,
    "stereors_bm": _stereors_bm,
    "cv2_bm": _cv2_bm,
    "stereors_sgbm": _stereors_sgbm,
    "cv2_sgbm": _cv2_sgbm,
}


def register_matcher(name: str, matcher: Matcher) -> None:
    """Make ``matcher(left, right, num_disparities, block_size) -> float32 disparity`` (NaN
    invalid) available to the pipelines as ``name``."""
    if not isinstance(name, str) or not name:
        raise TypeError(f"name must be a non-empty str, got {name!r}")
    if not callable(matcher):
        raise TypeError(f"matcher must be callable, got {type(matcher).__name__}")
    MATCHERS[name] = matcher


def get_matcher(name: str) -> Matcher:
    if not isinstance(name, str):
        raise TypeError(f"matcher must be a str naming a matcher, got {type(name).__name__}")
    if name not in MATCHERS:
        raise ValueError(f"matcher must be one of {sorted(MATCHERS)}, got {name!r}")
    return MATCHERS[name]


def right_disparity(matcher: Matcher, left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
    """The right view's disparity with any left-reference matcher: match the mirrored pair
    (the mirrored right image is the left image of a rig with the same baseline), mirror back."""
    flipped = matcher(np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1]), n, b)
    return np.ascontiguousarray(flipped[:, ::-1])


def left_right_check(left_disparity: np.ndarray, right_disparity: np.ndarray, tolerance: float = 1.0) -> np.ndarray:
    """``left_disparity`` with NaN where it disagrees with the right view's disparity at the
    matched pixel (x - round(d), rounding half away from zero) by more than ``tolerance``
    pixels, or where that pixel is outside the image: occlusions and mismatches, which a
    single view cannot tell from surfaces. Where the right view has no disparity at the
    matched pixel (e.g. the strip at its right border that a block matcher cannot search) the
    left value cannot be checked and is kept. Rust kernel (rust/src/lr_check.rs).

    Both maps are float32 (H, W) pixels with NaN invalid; ``tolerance`` >= 0 pixels.
    """
    left = array_2d(left_disparity, "left_disparity", (np.float32,))
    right = array_2d(right_disparity, "right_disparity", (np.float32,))
    same_shape(left, "left_disparity", right, "right_disparity")
    tol = real(tolerance, "tolerance")
    if not (tol >= 0 and math.isfinite(tol)):
        raise ValueError(f"tolerance must be a finite number of pixels >= 0, got {tol}")
    return _core.left_right_check(left, right, tol)


def drop_speckles(disparity: np.ndarray, max_size: int, max_diff: float) -> np.ndarray:
    """``disparity`` (float32 pixels, NaN invalid) with NaN over each connected blob of at most
    ``max_size`` pixels whose neighbours differ by at most ``max_diff`` pixels within it
    (:func:`stereors.filterSpeckles` on the 1/16-pixel map): isolated patches of a wrong
    disparity."""
    from .disparity_post import filterSpeckles

    raw = np.where(np.isfinite(disparity), np.rint(np.clip(disparity, -2047, 2047) * 16), -32768).astype(np.int16)
    filterSpeckles(raw, -32768, int(max_size), int(round(max_diff * 16)))
    return np.where(raw == -32768, np.float32(np.nan), raw.astype(np.float32) / 16).astype(np.float32)
