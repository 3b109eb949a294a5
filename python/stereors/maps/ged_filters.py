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

import math

import cv2
import numpy as np

from ..errors import StereoError
from ..kernels.validate import array_2d, integer, real, same_shape

# Rows of a Sobel outline (its width at a step edge).
_OUTLINE_ROWS = 2
# Rows a face must rise at its disparity to be carried: not one noisy floor pixel.
_FACE_ROWS = 3

__all__ = ["epipolar_texture", "face_tops", "obstacle_feet", "supported_edges"]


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


def face_tops(
    disparity: np.ndarray,
    face: np.ndarray,
    edges: np.ndarray,
    rows: int,
    tolerance: float,
    smooth: np.ndarray | None = None,
) -> np.ndarray:
    """``disparity`` with the upper outline of each face given the face's disparity.

    Going up each column from a face that rises over at least 3 (``smooth``) pixels, over at most
    ``rows`` pixels that are neither face nor edge, the first run of edge pixels met (at most
    two rows: a Sobel outline's width) is the face's upper outline: its pixels whose disparity
    is invalid or more than ``tolerance`` pixels below the face's topmost one take that
    disparity. A face pixel more than ``tolerance`` below the face's disparity does not
    continue it (it is the background the window carried in). On a nearly uniform face no
    edge lies between the face's last measured row and its outline, so the outline is
    found; the edges of the background beyond the first run are not touched.

    Parameters
    ----------
    disparity : numpy.ndarray
        float32 (H, W) pixels, NaN invalid.
    face : numpy.ndarray
        bool (H, W): pixels whose disparity is an obstacle's (e.g. above the floor).
    edges : numpy.ndarray
        bool (H, W) edge pixels.
    rows : int
        Largest gap between a face's topmost measured pixel and its outline, pixels (>= 0).
    tolerance : float
        Disparity, pixels: an outline pixel within it of the face keeps its own.
    smooth : numpy.ndarray, optional
        bool (H, W): the face pixels that count toward its 3 rows (e.g. those of little
        texture: a textured face measures its own outline); all when omitted.

    Returns
    -------
    numpy.ndarray
        float32 (H, W), a new array; only edge pixels differ from ``disparity``.

    Examples
    --------
    >>> d = np.full((8, 1), 5.0, np.float32); d[5:, 0] = 12.0; d[3:5, 0] = np.nan  # face from row 5
    >>> face = d > 10; e = np.zeros((8, 1), bool); e[1:3, 0] = True   # its outline at rows 1-2
    >>> face_tops(d, face, e, 3, 1.0)[:, 0].tolist()
    [5.0, 12.0, 12.0, nan, nan, 12.0, 12.0, 12.0]
    >>> face_tops(d, face, e, 1, 1.0)[:, 0].tolist()  # the gap (rows 3-4) is wider than 1 row
    [5.0, 5.0, 5.0, nan, nan, 12.0, 12.0, 12.0]
    >>> face_tops(d, d > 1, e, 3, 1.0)[:, 0].tolist()  # the background read at 5 px ends the face
    [5.0, 12.0, 12.0, nan, nan, 12.0, 12.0, 12.0]
    """
    d = array_2d(disparity, "disparity", (np.float32, np.float64), allow_channel=False)
    face = array_2d(face, "face", (np.bool_,), allow_channel=False)
    edges = array_2d(edges, "edges", (np.bool_,), allow_channel=False)
    same_shape(d, "disparity", face, "face")
    same_shape(d, "disparity", edges, "edges")
    if smooth is not None:
        smooth = array_2d(smooth, "smooth", (np.bool_,), allow_channel=False)
        same_shape(d, "disparity", smooth, "smooth")
    rows = integer(rows, "rows")
    tolerance = real(tolerance, "tolerance")
    if rows < 0:
        raise StereoError(f"rows must be an integer >= 0 (pixels), got {rows}")
    if not math.isfinite(tolerance) or tolerance < 0:
        raise StereoError(f"tolerance must be a finite number >= 0 (pixels), got {tolerance}")
    out = np.array(d, dtype=np.float32, copy=True)
    h, w = out.shape
    face = face & np.isfinite(out)
    carried = np.full(w, np.nan, np.float32)  # the face disparity carried up each column
    gap = np.zeros(w, np.int32)  # pixels crossed since the face that are neither it nor an edge
    run = np.zeros(w, np.int32)  # outline rows given the face's disparity
    streak = np.zeros(w, np.int32)  # rows of the face below, at its disparity
    with np.errstate(invalid="ignore"):
        for y in range(h - 1, -1, -1):
            row, edge = out[y], edges[y]
            active = np.isfinite(carried) & (streak >= _FACE_ROWS)
            # A face pixel not farther than the carried face continues it (or starts one).
            same = face[y] & ~(active & (row < carried - tolerance))
            # An edge met within the gap (or continuing the run) is the outline.
            outline = active & edge & ~same & (gap <= rows) & (run < _OUTLINE_ROWS)
            take = outline & ~(row >= carried - tolerance)
            row[take] = carried[take]
            run += outline
            gap += active & ~same & ~edge
            # The run ends at its first non-edge pixel, the search at a gap wider than rows.
            ended = active & ~same & (((run > 0) & ~edge) | (gap > rows) | (run >= _OUTLINE_ROWS))
            carried[ended] = np.nan
            grown = streak + 1 if smooth is None else np.where(smooth[y], streak + 1, 0)
            streak = np.where(same, grown, np.where(active & ~ended, streak, 0))
            carried[~same & ~active] = np.nan
            carried[same] = row[same]
            gap[same | ended], run[same | ended] = 0, 0
    return out
