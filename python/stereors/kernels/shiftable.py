"""Shiftable-window SAD disparities of chosen pixels (the kernel is rust/src/matching/shiftable.rs).

A matching window centred on a pixel at a depth discontinuity holds both surfaces. The
shiftable (multiple) window method of Bobick and Intille ("Large occlusion stereo") and
Fusiello, Roberto and Trucco ("Efficient stereo with multiple windows") takes for each
disparity the least SAD over nine windows that all contain the pixel: centred on it, and
shifted by ``block_size // 2`` so the pixel sits at each corner and the middle of each side.
Units: pixels, left reference (left pixel x matches right pixel x - d).
"""

from __future__ import annotations

import numpy as np

from .. import _core
from .validate import image_u8, odd_block, same_shape

__all__ = ["shiftable_disparity"]


def _pixels(value: object, name: str) -> np.ndarray:
    arr = np.asarray(value)
    if not np.issubdtype(arr.dtype, np.integer) and not (arr.size == 0 and arr.dtype == np.float64):
        raise TypeError(f"{name} must be an array of integers, got dtype {arr.dtype}")
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.dtype == np.uint64 and arr.size and int(arr.max()) > np.iinfo(np.int64).max:
        raise ValueError(f"{name} holds values beyond int64, got {int(arr.max())}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def shiftable_disparity(
    left: np.ndarray,
    right: np.ndarray,
    ys: np.ndarray,
    xs: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    block_size: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Shiftable-window SAD disparity of the left-view pixels (``ys[i]``, ``xs[i]``).

    Parameters
    ----------
    left, right : numpy.ndarray
        The rectified uint8 gray pair, (H, W).
    ys, xs : numpy.ndarray
        1-D integer row and column of each pixel, inside the image.
    lo, hi : numpy.ndarray
        1-D integer: each pixel's disparities searched, ``lo[i]`` to ``hi[i]`` inclusive
        (0 <= lo <= hi < the image width, at most 1024 of them), pixels.
    block_size : int
        Odd window side (1-255), pixels.

    Returns
    -------
    disparity : numpy.ndarray
        float32 (N,) the disparity of least cost (the smallest of equal ones) refined by a
        parabola through its neighbours' costs, pixels; NaN where no window fits in both
        images for any disparity of the range.
    cost : numpy.ndarray
        float32 (N,) the winning window's mean absolute difference, grey levels (NaN likewise).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> right = rng.integers(0, 256, (20, 40), dtype=np.uint8)
    >>> left = np.roll(right, 4, axis=1)  # everything 4 px further right in the left view
    >>> d, c = shiftable_disparity(left, right, np.array([10]), np.array([20]), np.array([0]), np.array([8]), 5)
    >>> round(float(d[0])), float(c[0])
    (4, 0.0)
    """
    left_u8, right_u8 = image_u8(left, "left"), image_u8(right, "right")
    same_shape(left_u8, "left", right_u8, "right")
    arrays = [_pixels(v, n) for v, n in ((ys, "ys"), (xs, "xs"), (lo, "lo"), (hi, "hi"))]
    for arr, name in zip(arrays[1:], ("xs", "lo", "hi"), strict=True):
        if arr.shape != arrays[0].shape:
            raise ValueError(f"ys and {name} must have the same length, got {arrays[0].size} and {arr.size}")
    b = odd_block(block_size, "block_size", maximum=255)
    y, x, a, z = arrays
    return _core.shiftable_disparity(left_u8, right_u8, y, x, a, z, b)
