"""The SAD block matcher of "Grid-Edge-Depth Map Building" (winner-take-all, left image as reference).

Disparities are in pixels (float32); NaN marks pixels whose window, or whose window shifted
by any searched disparity, leaves the image.
"""

from __future__ import annotations

import numpy as np

from .. import _core
from ..kernels.validate import flag, image_u8, integer, odd_block, positive_int, same_shape

__all__ = ["sad_disparity"]

MAX_BLOCK_SIZE = 255


def sad_disparity(
    left: np.ndarray,
    right: np.ndarray,
    *,
    num_disparities: int = 48,
    block_size: int = 25,
    min_disparity: int = 0,
    subpixel: bool = False,
) -> np.ndarray:
    """Dense disparity by sum-of-absolute-differences block matching.

    For each left pixel (x, y) the disparity d in ``[min_disparity, min_disparity +
    num_disparities)`` that minimises the SAD over a ``block_size`` x ``block_size`` window
    between ``left(x, y)`` and ``right(x - d, y)`` wins; ties go to the smaller d.

    Parameters
    ----------
    left, right : numpy.ndarray
        Rectified uint8 images of equal shape: gray (H, W) or (H, W, 1), or BGR / BGRA
        (converted as cv2.cvtColor does, :func:`stereors.kernels.gray.gray_u8`).
    num_disparities : int
        Number of disparities searched (> 0), pixels.
    block_size : int
        Odd window side, 1 to 255 pixels, no larger than the image.
    min_disparity : int
        Smallest disparity searched, pixels (may be negative).
    subpixel : bool
        Refine the winner by the vertex of the parabola through the costs at d - 1, d, d + 1
        (when both neighbours are in the searched range).

    Returns
    -------
    numpy.ndarray
        float32 (H, W) disparity in pixels, NaN where invalid.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> right = rng.integers(0, 256, (40, 80), dtype=np.uint8)
    >>> left = np.roll(right, 5, axis=1)          # everything 5 px closer in the left view
    >>> d = sad_disparity(left, right, num_disparities=16, block_size=5)
    >>> float(np.nanmedian(d))
    5.0
    """
    left = image_u8(left, "left")
    right = image_u8(right, "right")
    same_shape(left, "left", right, "right")
    n = positive_int(num_disparities, "num_disparities")
    b = odd_block(block_size, "block_size", maximum=MAX_BLOCK_SIZE)
    if b > min(left.shape):
        raise ValueError(f"block_size must fit in the image of shape {left.shape}, got {b}")
    m = integer(min_disparity, "min_disparity")
    if abs(m) + n > 2**30:
        raise ValueError(f"min_disparity + num_disparities must stay within 2**30, got {m} and {n}")
    return _core.sad_disparity(left, right, n, b, m, flag(subpixel, "subpixel"))
