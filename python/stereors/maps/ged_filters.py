"""Which edge depths of a GED map to trust: texture along the epipolar line, the feet of
obstacles that a floor model would remove, and the support of neighbouring edge pixels.

A stereo matcher measures a shift along the image rows, so an edge pixel whose matching
window holds no intensity change along the row (a horizontal outline, a nearly uniform face)
gets whatever disparity the matcher carries in from its neighbours: on a uniform obstacle
face a semi-global matcher spreads the nearer floor's disparity upwards (the aperture problem
of stereo, e.g. Scharstein and Szeliski's taxonomy). The base of an obstacle standing on the
floor has the floor's disparity there, so a floor test alone removes it; above it the
obstacle's face rises at a constant disparity while the floor's disparity falls. And an
obstacle that reaches only a sliver of a grid cell shows few edge pixels in that cell,
though many in the next one: support counted in a window around each pixel, not in the cell.
Disparities in pixels.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["epipolar_texture", "obstacle_feet", "supported_edges"]


def epipolar_texture(image: np.ndarray, block_size: int) -> np.ndarray:
    """Mean absolute horizontal gradient (along the epipolar line) over a ``block_size`` window.

    Parameters
    ----------
    image : numpy.ndarray
        uint8 (H, W) gray reference image.
    block_size : int
        Odd window side, pixels (the matcher's).

    Returns
    -------
    numpy.ndarray
        float32 (H, W), grey levels per pixel (the central difference (I[x+1] - I[x-1]) / 2
        smoothed over 3 rows as Sobel does, then averaged over the window).

    Examples
    --------
    >>> img = np.zeros((9, 9), np.uint8); img[:, 5:] = 80   # a vertical step of 80
    >>> t = epipolar_texture(img, 3); round(float(t[4, 4]), 2), float(t[4, 1])
    (26.67, 0.0)
    >>> float(epipolar_texture(img.T.copy(), 3)[4, 4])       # a horizontal step: nothing along rows
    0.0
    """
    gx = cv2.Sobel(image, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE) / 8.0
    return cv2.blur(np.abs(gx), (block_size, block_size), borderType=cv2.BORDER_REPLICATE)


def obstacle_feet(
    disparity: np.ndarray, obstacle: np.ndarray, rows: int, tolerance: float, count: int = 1
) -> np.ndarray:
    """Pixels with at least ``count`` obstacle pixels of nearly the same disparity among the
    ``rows`` pixels above them in their column.

    A surface standing on the floor keeps its disparity going up the image, the floor's falls:
    a pixel the floor test calls floor is an obstacle's foot when the face above it rises at
    its disparity (within ``tolerance`` pixels) over at least ``count`` of the ``rows`` pixels
    above, not where one noisy floor pixel above happens to read as an obstacle.

    Parameters
    ----------
    disparity : numpy.ndarray
        float32 (H, W) pixels, NaN invalid.
    obstacle : numpy.ndarray
        bool (H, W): pixels above the floor.
    rows : int
        Rows searched upwards (>= 1).
    tolerance : float
        Largest disparity difference, pixels.
    count : int
        Fewest agreeing obstacle pixels above (>= 1).

    Returns
    -------
    numpy.ndarray
        bool (H, W), never set on an obstacle pixel.

    Examples
    --------
    >>> d = np.full((6, 1), 10.0, np.float32); d[4:, 0] = [10.2, 12.0]
    >>> ob = np.zeros((6, 1), bool); ob[:4] = True
    >>> obstacle_feet(d, ob, 2, 0.5)[:, 0].tolist()
    [False, False, False, False, True, False]
    >>> obstacle_feet(d, ob, 2, 0.5, count=3)[:, 0].tolist()  # only 2 rows searched
    [False, False, False, False, False, False]
    """
    agree = np.zeros(disparity.shape, np.int32)
    with np.errstate(invalid="ignore"):
        for k in range(1, min(rows, disparity.shape[0] - 1) + 1):
            above, below = disparity[:-k], disparity[k:]
            agree[k:] += obstacle[:-k] & (np.abs(above - below) <= tolerance)
    return (agree >= count) & ~obstacle


def supported_edges(disparity: np.ndarray, edges: np.ndarray, radius: int, count: int, tolerance: float) -> np.ndarray:
    """Edge pixels with at least ``count`` edge pixels (themselves included) of nearly the same
    disparity within ``radius`` pixels (a square window).

    Parameters
    ----------
    disparity : numpy.ndarray
        float32 (H, W) pixels, NaN invalid.
    edges : numpy.ndarray
        bool (H, W) edge pixels.
    radius : int
        Window half-side, pixels (>= 0).
    count : int
        Fewest agreeing edge pixels (>= 1).
    tolerance : float
        Largest disparity difference that agrees, pixels.

    Returns
    -------
    numpy.ndarray
        bool (H, W): the supported edge pixels with a disparity.

    Examples
    --------
    >>> d = np.full((5, 5), 8.0, np.float32); d[0, 4] = 20.0
    >>> e = np.zeros((5, 5), bool); e[2, 1:4] = True; e[0, 4] = True
    >>> supported_edges(d, e, 1, 2, 1.0).astype(int)[[0, 2]]
    array([[0, 0, 0, 0, 0],
           [0, 1, 1, 1, 0]])
    """
    h, w = disparity.shape
    d = np.where(edges, disparity, np.nan).astype(np.float32)
    valid = np.isfinite(d)
    padded = np.pad(d, radius, constant_values=np.nan)
    agree = np.zeros((h, w), np.int32)
    with np.errstate(invalid="ignore"):
        for dy in range(2 * radius + 1):
            for dx in range(2 * radius + 1):
                agree += np.abs(padded[dy : dy + h, dx : dx + w] - d) <= tolerance
    return valid & (agree >= count)
