"""Re-matching a GED map's edge pixels where the disparity jumps, with shiftable windows.

On a nearly uniform obstacle face the matcher's window centred on the outline holds the
background's texture as well, and the outline reads a disparity the face does not have (the
background's, or one spread a pixel or two either way). The edge pixels whose neighbourhood
holds a disparity jump, or no disparity at all, are matched again with the shiftable-window
SAD of Bobick and Intille / Fusiello et al. (:func:`stereors.kernels.shiftable.shiftable_disparity`),
over the disparities found around them, so one of the windows lies on the pixel's own side
of the discontinuity. Disparities in pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

from ..kernels.shiftable import shiftable_disparity

__all__ = ["rematch_outline"]


def rematch_outline(
    left: np.ndarray,
    right: np.ndarray,
    disparity: np.ndarray,
    edges: np.ndarray,
    *,
    reference: str,
    block_size: int,
    num_disparities: int,
    jump: float = 1.0,
    agree: float = 0.25,
) -> np.ndarray:
    """``disparity`` with the edge pixels at a disparity jump matched again.

    Parameters
    ----------
    left, right : numpy.ndarray
        The rectified uint8 gray pair the disparity came from.
    disparity : numpy.ndarray
        float32 (H, W) disparity of the ``reference`` view, pixels, NaN invalid.
    edges : numpy.ndarray
        bool (H, W) edge pixels of the reference view.
    reference : {"left", "right"}
        The view ``disparity`` belongs to (the right view is matched as the mirrored pair).
    block_size : int
        Odd window side, pixels; the neighbourhood searched for a jump is the window's.
    num_disparities : int
        Disparities the matcher searched (the re-match stays within 0 to this - 1, and below
        the image width).
    jump : float
        An edge pixel is matched again where the valid disparities of its window span more
        than this, or where it has none itself but its window has some, pixels.
    agree : float
        The re-match is kept only within this of a valid disparity of the pixel's window
        (so it picks one of the surfaces the window shows), else the pixel keeps its own, pixels.

    Returns
    -------
    numpy.ndarray
        float32 (H, W): ``disparity`` with those edge pixels replaced by their shiftable-window
        disparity, searched from the window's least valid disparity - 1 to its largest + 1,
        where it agrees with one of the window's.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> right = rng.integers(0, 256, (30, 60), dtype=np.uint8)
    >>> left = np.roll(right, 5, axis=1)
    >>> d = np.full((30, 60), 5.0, np.float32); d[15, 30] = np.nan   # a hole on an edge
    >>> e = np.zeros((30, 60), bool); e[15, 30] = True
    >>> out = rematch_outline(left, right, d, e, reference="left", block_size=5, num_disparities=16)
    >>> round(float(out[15, 30]))
    5
    """
    r = block_size // 2
    kernel = np.ones((2 * r + 1, 2 * r + 1), np.uint8)
    valid = np.isfinite(disparity)
    high = cv2.dilate(np.where(valid, disparity, -1.0).astype(np.float32), kernel)
    low = -cv2.dilate(np.where(valid, -disparity, -1e9).astype(np.float32), kernel)
    seen = high >= 0
    pick = edges & seen & (((high - low) > jump) | ~valid)
    ys, xs = np.nonzero(pick)
    out = disparity.copy()
    if ys.size == 0:
        return out
    top = min(num_disparities, disparity.shape[1]) - 1
    lo = np.clip(np.floor(low[ys, xs]) - 1, 0, top).astype(np.int64)
    hi = np.clip(np.ceil(high[ys, xs]) + 1, 0, top).astype(np.int64)
    if reference == "right":
        # The right view's disparity is the left view's of the mirrored pair.
        w = disparity.shape[1]
        mirrored = np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1])
        d, _ = shiftable_disparity(*mirrored, ys, w - 1 - xs, lo, hi, block_size)
    else:
        d, _ = shiftable_disparity(left, right, ys, xs, lo, hi, block_size)
    # Keep a re-match only where it reads a surface the window shows (within `agree` of a
    # valid disparity there): where the windows' costs are flat (a uniform face) the least
    # one is sensor noise, and the cell minimum would take the nearest such value.
    padded = np.pad(np.where(valid, disparity, np.nan), r, constant_values=np.nan)
    gap = np.full(ys.size, np.inf, np.float32)
    for dy in range(2 * r + 1):
        for dx in range(2 * r + 1):
            gap = np.fmin(gap, np.abs(padded[ys + dy, xs + dx] - d))
    out[ys, xs] = np.where(gap <= agree, d, disparity[ys, xs])
    return out
