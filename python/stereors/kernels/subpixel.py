"""Sub-pixel refinement of a disparity map (the kernel is rust/src/post/refine.rs).

Matchers that fit a parabola to whole-pixel costs pull disparities towards whole pixels
("pixel locking"): on a surface facing the camera the error is a steady bias of up to a few
tenths of a pixel, which averaging does not remove. :func:`refine_disparity` starts from each
finite disparity and aligns a window of the left image with the linearly interpolated right
row by Gauss-Newton steps on the sum of squared differences. Units: pixels; NaN stays NaN.
"""

from __future__ import annotations

import numpy as np

from .. import _core
from .validate import array_2d, image_u8, integer, positive_finite, positive_int, same_shape

__all__ = ["refine_disparity"]


def refine_disparity(
    left: np.ndarray,
    right: np.ndarray,
    disparity: np.ndarray,
    *,
    window: tuple[int, int] = (7, 5),
    iterations: int = 5,
    max_step: float = 0.5,
    max_shift: float = 1.0,
) -> np.ndarray:
    """Refine ``disparity`` (float32 pixels, left reference) to sub-pixel precision.

    Parameters
    ----------
    left, right : numpy.ndarray
        The rectified uint8 gray pair the disparity was computed from, (H, W).
    disparity : numpy.ndarray
        float32 (H, W) starting disparity, pixels; NaN where unknown.
    window : (int, int)
        Odd width and height of the alignment window, pixels (at most 511).
    iterations : int
        Gauss-Newton steps per pixel (0 to 100).
    max_step : float
        Largest change per step, pixels.
    max_shift : float
        A pixel whose refined value ends farther than this from the start keeps the start.

    Returns
    -------
    numpy.ndarray
        float32 (H, W) refined disparity, pixels.

    Examples
    --------
    >>> x = np.arange(80.0)
    >>> row = lambda s: 128 + 60 * np.sin(0.7 * (x - s)) + 40 * np.cos(0.31 * (x - s))
    >>> right = np.tile(row(0.0), (9, 1)).round().astype(np.uint8)
    >>> left = np.tile(row(4.4), (9, 1)).round().astype(np.uint8)
    >>> d = refine_disparity(left, right, np.full((9, 80), 4.0, np.float32))
    >>> round(float(d[4, 40]), 1)
    4.4
    """
    l = image_u8(left, "left")
    r = image_u8(right, "right")
    d = array_2d(disparity, "disparity", (np.float32,))
    same_shape(l, "left", r, "right")
    same_shape(l, "left", d, "disparity")
    if not isinstance(window, (tuple, list)) or len(window) != 2:
        raise TypeError(f"window must be a (width, height) pair of odd ints, got {window!r}")
    wx, wy = positive_int(window[0], "window[0]"), positive_int(window[1], "window[1]")
    if wx % 2 == 0 or wy % 2 == 0 or max(wx, wy) > 511:
        raise ValueError(f"window must hold odd sizes from 1 to 511 pixels, got {tuple(window)}")
    it = integer(iterations, "iterations")
    if not 0 <= it <= 100:
        raise ValueError(f"iterations must be from 0 to 100, got {it}")
    step = positive_finite(max_step, "max_step")
    shift = positive_finite(max_shift, "max_shift")
    return _core.refine_disparity(l, r, d, wx // 2, wy // 2, it, step, shift)
