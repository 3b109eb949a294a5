"""Chessboard corners and view quality: detection with sub-pixel refinement, sharpness, saturation.

Corners are (N, 2) float32 (x, y) pixels, row by row, pattern[0] corners per row, pixel
centres at integer coordinates.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from ..kernels.gray import gray_u8
from ..kernels.validate import flag, integer, positive_int
from ._edges import refine_from_edges

# findChessboardCorners' own defaults; FAST_CHECK is left out because it misses boards in
# low-contrast views that the full search finds.
_FIND_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
# Pixels at or above this level count as saturated: JPEG ringing keeps clipped areas a few
# levels under 255.
SATURATION_LEVEL = 250
# The square spacing image_sharpness scores are referred to (pixels).
SHARPNESS_SPACING_PX = 32.0


def _gray(value: Any, name: str) -> np.ndarray:
    """A uint8 gray image (:func:`gray_u8`'s rule) of at least 8 x 8 pixels."""
    if isinstance(value, np.ndarray) and value.size == 0 and value.ndim in (2, 3):
        raise ValueError(f"{name} must be at least 8x8 pixels, got shape {value.shape}")
    value = gray_u8(value, name)
    if value.shape[0] < 8 or value.shape[1] < 8:
        raise ValueError(f"{name} must be at least 8x8 pixels, got shape {value.shape}")
    return np.ascontiguousarray(value)


def _load_gray(value: Any, name: str) -> tuple[np.ndarray, str]:
    """(gray image, label) from an array or an image file path."""
    if isinstance(value, (str, os.PathLike)):
        path = Path(value)
        if not path.is_file():
            raise FileNotFoundError(f"{name}: no such image file: {str(path)!r}")
        data = path.read_bytes()
        # libjpeg decodes a cut-off JPEG without an error, greying out the missing part; a
        # complete file ends with the EOI marker (a little trailing padding is tolerated).
        if data[:2] == b"\xff\xd8" and b"\xff\xd9" not in data[-1024:]:
            raise ValueError(f"{name}: {str(path)!r} is a truncated JPEG (no end-of-image marker)")
        image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE) if data else None
        if image is None:
            raise ValueError(f"{name}: cannot read {str(path)!r} as an image (corrupt, truncated or not an image)")
        return _gray(image, f"{name} ({path})"), path.name
    if isinstance(value, np.ndarray):
        return _gray(value, name), name
    raise TypeError(f"{name} must be a uint8 image array or an image file path, got {type(value).__name__}")


def _pattern(pattern: Any, name: str = "pattern") -> tuple[int, int]:
    if not isinstance(pattern, (tuple, list)) or len(pattern) != 2:
        raise TypeError(f"{name} must be a (columns, rows) pair of inner-corner counts, got {pattern!r}")
    cols, rows = integer(pattern[0], f"{name}[0]"), integer(pattern[1], f"{name}[1]")
    if cols < 2 or rows < 2:
        raise ValueError(f"{name} must count at least 2x2 inner corners, got {cols}x{rows}")
    if cols > 1000 or rows > 1000:
        raise ValueError(f"{name} must count at most 1000 inner corners a side, got {cols}x{rows}")
    if cols == rows:
        # A square pattern has a 90-degree ambiguity in corner order that no rule can undo
        # between the two cameras.
        raise ValueError(f"{name} must not be square (use a board like 9x6), got {cols}x{rows}")
    return cols, rows


def _corners_arg(corners: Any, pattern: tuple[int, int]) -> np.ndarray:
    """``corners`` as checked (cols * rows, 2) finite float64 pixel positions."""
    if not isinstance(corners, np.ndarray):
        raise TypeError(f"corners must be a numpy.ndarray of shape (N, 2), got {type(corners).__name__}")
    if corners.dtype.kind not in "fiu":
        raise TypeError(f"corners must hold real numbers, got dtype {corners.dtype}")
    n = pattern[0] * pattern[1]
    pts = corners.astype(np.float64).reshape(-1, 2) if corners.size == 2 * n else None
    if pts is None or corners.shape[-1] != 2:
        raise ValueError(
            f"corners must hold {n} (x, y) points for a {pattern[0]}x{pattern[1]} pattern, got shape {corners.shape}"
        )
    if not np.all(np.isfinite(pts)):
        raise ValueError("corners must be finite")
    return pts


def _neighbour_spacing(corners: np.ndarray, pattern: tuple[int, int]) -> np.ndarray:
    grid = corners.reshape(pattern[1], pattern[0], 2)
    along = np.linalg.norm(np.diff(grid, axis=1), axis=2).ravel()
    across = np.linalg.norm(np.diff(grid, axis=0), axis=2).ravel()
    return np.concatenate([along, across])


def subpixel_window(corners: np.ndarray, pattern: tuple[int, int] = (9, 6)) -> int:
    """Half-size in pixels of the ``cv2.cornerSubPix`` window for a board seen this size.

    The window must stay inside the four squares around a corner: once it reaches the next
    corners, their edges pull the corner off. On large squares the half-size is 30 % of the
    smallest spacing between neighbouring corners: on OpenCV's 640x480 sample pairs that
    gives a stereo RMS of 0.20 px, against 0.30 px with 50 % and 0.45 px with the samples'
    fixed 11. On small squares (under 17 px, as on a 320x240 view) 30 % leaves too few edge
    pixels to average the noise, and the window grows to 5 pixels, but never beyond half
    the median spacing or the smallest spacing less 2 pixels (the anti-aliased edge of the
    next square): on random distorted synthetic boards at 320x240 this brings the corner
    error from 0.125 px down to that of the best fixed window (0.071 px). From 2 to 11 pixels.
    """
    cols, rows = _pattern(pattern)
    pts = _corners_arg(corners, (cols, rows))
    spacing = _neighbour_spacing(pts, (cols, rows))
    smallest = float(spacing.min())
    half = min(max(5.0, 0.3 * smallest), 0.5 * float(np.median(spacing)), smallest - 2.0)
    return int(min(11, max(2, math.floor(half))))


def _canonical_order(corners: np.ndarray) -> np.ndarray:
    # findChessboardCorners may start from either end of a non-square board (a 180-degree
    # ambiguity); start from the end that makes the first-to-last direction point right
    # (down for a vertical diagonal) so that views are ordered alike.
    d = corners[-1] - corners[0]
    if d[0] < 0 or (d[0] == 0 and d[1] < 0):
        return np.ascontiguousarray(corners[::-1])
    return corners


def find_corners(
    image: np.ndarray, pattern: tuple[int, int] = (9, 6), *, window: int | None = None, edges: bool = True
) -> np.ndarray | None:
    """Chessboard inner corners with sub-pixel refinement, or ``None`` when the board is not found.

    Parameters
    ----------
    image : numpy.ndarray
        uint8 image, gray (H, W) or BGR (H, W, 3).
    pattern : (int, int)
        Inner corners per row and per column, e.g. (9, 6) for a board of 10x7 squares.
    window : int, optional
        Half-size in pixels of the refinement window; by default chosen from the board's size
        in the image (:func:`subpixel_window`).
    edges : bool
        After ``cv2.cornerSubPix``, move each corner to the crossing of the two board lines
        through it, located from sub-pixel edge points on the squares' sides on either side
        of it. On random distorted synthetic boards this brings the corner error from
        0.07 px (the best fixed ``cornerSubPix`` window) to about 0.015 px at 320x240. Set to
        False for ``cv2.cornerSubPix`` alone.

    Returns
    -------
    numpy.ndarray or None
        (cols * rows, 2) float32 corner positions (x, y) in pixels, row by row, ordered so
        that the last corner lies to the right of the first.

    Examples
    --------
    >>> import numpy as np
    >>> find_corners(np.zeros((48, 64), np.uint8)) is None
    True
    """
    gray = _gray(image, "image")
    cols, rows = _pattern(pattern)
    if window is not None:
        window = positive_int(window, "window")
    edges = flag(edges, "edges")
    found, raw = cv2.findChessboardCorners(gray, (cols, rows), flags=_FIND_FLAGS)
    if not found or raw is None or raw.shape[0] != cols * rows:
        return None
    corners = raw.reshape(-1, 2).astype(np.float32)
    half = window if window is not None else subpixel_window(corners, (cols, rows))
    refined = cv2.cornerSubPix(gray, corners.reshape(-1, 1, 2).copy(), (half, half), (-1, -1), _SUBPIX_CRITERIA)
    refined = refined.reshape(-1, 2)
    if edges:
        refined = refine_from_edges(gray, refined, (cols, rows))
    return _canonical_order(refined)


def _board_region(shape: tuple[int, ...], corners: np.ndarray | None, pattern: tuple[int, int]) -> tuple[slice, slice]:
    if corners is None:
        return slice(None), slice(None)
    # The outer squares reach one spacing beyond the outer corners.
    pad = float(np.median(_neighbour_spacing(corners, pattern)))
    x0, y0 = np.floor(corners.min(axis=0) - pad).astype(int)
    x1, y1 = np.ceil(corners.max(axis=0) + pad).astype(int) + 1
    h, w = shape[:2]
    return slice(max(0, y0), min(h, y1)), slice(max(0, x0), min(w, x1))


def image_sharpness(image: np.ndarray, corners: np.ndarray | None = None, pattern: tuple[int, int] = (9, 6)) -> float:
    """Variance of the Laplacian of the contrast-stretched board region (whole image without corners).

    The region is stretched so that its 2nd and 98th percentiles span 0..255 before the
    Laplacian is taken, so the score measures blur rather than exposure. With corners, the
    score is also scaled to a board whose neighbouring corners are
    :data:`SHARPNESS_SPACING_PX` apart: the variance is carried by the edge pixels, whose
    share of the region falls as the squares grow, and a sharp board seen large must not
    look blurred. Sharp 640x480 views of OpenCV's 9x6 sample score 450 to 1300; a Gaussian blur
    of sigma 3 px brings them under 25.
    """
    gray = _gray(image, "image")
    cols_rows = _pattern(pattern)
    pts = None if corners is None else _corners_arg(corners, cols_rows)
    rows, cols = _board_region(gray.shape, pts, cols_rows)
    region = gray[rows, cols]
    lo, hi = np.percentile(region, [2, 98])
    gain = 255.0 / max(float(hi - lo), 1.0)
    score = float(cv2.Laplacian(region, cv2.CV_64F).var() * gain * gain)
    if pts is not None:
        score *= float(np.median(_neighbour_spacing(pts, cols_rows))) / SHARPNESS_SPACING_PX
    return score


def saturated_fraction(
    image: np.ndarray, corners: np.ndarray | None = None, pattern: tuple[int, int] = (9, 6)
) -> float:
    """Fraction of pixels at or above :data:`SATURATION_LEVEL` in the board region (whole image without corners)."""
    gray = _gray(image, "image")
    cols_rows = _pattern(pattern)
    pts = None if corners is None else _corners_arg(corners, cols_rows)
    rows, cols = _board_region(gray.shape, pts, cols_rows)
    return float(np.mean(gray[rows, cols] >= SATURATION_LEVEL))
