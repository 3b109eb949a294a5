"""Chessboard calibration and rectification of a stereo pair.

This is the only stereors module that calls OpenCV's calibration functions; everything it
returns is a typed, frozen result, never a cv2 tuple.

Units: image coordinates, re-projection errors and focal lengths in pixels; lengths
(``square_size``, ``T``, the baseline) in the unit of ``square_size`` (give it in metres and
depths come out in metres).

Conventions are OpenCV's: the left camera is the reference; ``R, T`` map a point from the left
camera frame to the right one (``X_r = R X_l + T``), so a right camera at +x has ``T[0] < 0``.
Corners are ``(N, 2)`` float32 arrays of (x, y), row by row, ``pattern[0]`` corners per row,
with pixel centres at integer coordinates.

The procedure follows seed 001: chessboard corners with sub-pixel refinement, each camera
calibrated on its own, then the stereo pair with the intrinsics fixed, then
``cv2.stereoRectify`` with ``CALIB_ZERO_DISPARITY``. Views that are over-exposed, blurred,
where the board is not found in both images, or whose re-projection error is an outlier, are
set aside, and the result says which and why.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any, NamedTuple, Union

import cv2
import numpy as np

from ._core import StereoError
from ._validate import flag, integer, positive_finite, positive_int, real
from .rig import StereoRig

__all__ = [
    "CalibrationView",
    "RectifiedPair",
    "Rectifier",
    "RejectedView",
    "RejectionReason",
    "StereoCalibration",
    "calibrate_stereo",
    "find_corners",
    "image_sharpness",
    "saturated_fraction",
    "subpixel_window",
]

ImageInput = Union[np.ndarray, str, "os.PathLike[str]"]

# findChessboardCorners' own defaults; FAST_CHECK is left out because it misses boards in
# low-contrast views that the full search finds.
_FIND_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.001)
_CALIB_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-12)
# Pixels at or above this level count as saturated: JPEG ringing keeps clipped areas a few
# levels under 255.
SATURATION_LEVEL = 250
# The square spacing image_sharpness scores are referred to (pixels).
SHARPNESS_SPACING_PX = 32.0


# --------------------------------------------------------------------------- images


def _gray(value: Any, name: str) -> np.ndarray:
    """A uint8 gray image from a (H, W), (H, W, 1), BGR or BGRA uint8 array."""
    if not isinstance(value, np.ndarray):
        raise TypeError(f"{name} must be a numpy.ndarray, got {type(value).__name__}")
    if value.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8, got {value.dtype}")
    if value.ndim == 3 and value.shape[2] in (1, 3, 4):
        if value.shape[2] == 1:
            value = value[:, :, 0]
        else:
            code = cv2.COLOR_BGR2GRAY if value.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
            value = cv2.cvtColor(np.ascontiguousarray(value), code)
    if value.ndim != 2:
        raise TypeError(
            f"{name} must be a gray (H, W) or colour (H, W, 3|4) image, got shape {value.shape}"
        )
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
    if cols == rows:
        # A square pattern has a 90-degree ambiguity in corner order that no rule can undo
        # between the two cameras.
        raise ValueError(f"{name} must not be square (use a board like 9x6), got {cols}x{rows}")
    return cols, rows


# ------------------------------------------------------------------- corners and quality


def _neighbour_spacing(corners: np.ndarray, pattern: tuple[int, int]) -> np.ndarray:
    grid = corners.reshape(pattern[1], pattern[0], 2)
    along = np.linalg.norm(np.diff(grid, axis=1), axis=2).ravel()
    across = np.linalg.norm(np.diff(grid, axis=0), axis=2).ravel()
    return np.concatenate([along, across])


def subpixel_window(corners: np.ndarray, pattern: tuple[int, int] = (9, 6)) -> int:
    """Half-size in pixels of the ``cv2.cornerSubPix`` window for a board seen this size.

    The window must stay inside the four squares around a corner: beyond one square side it
    reaches the edges of the next squares, which pull the corner off. The half-size is 30 %
    of the smallest spacing between neighbouring corners, from 2 to 11 pixels (11 is what
    OpenCV's samples use for every board). On OpenCV's 640x480 sample pairs 30 % gives a
    stereo RMS of 0.20 px, against 0.45 px with the samples' fixed 11 and 0.36 px with 50 %.
    """
    cols, rows = _pattern(pattern)
    pts = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] != cols * rows:
        raise ValueError(f"corners must hold {cols * rows} points for a {cols}x{rows} pattern, got {pts.shape[0]}")
    spacing = float(_neighbour_spacing(pts, (cols, rows)).min())
    return int(min(11, max(2, math.floor(0.3 * spacing))))


def _canonical_order(corners: np.ndarray) -> np.ndarray:
    # findChessboardCorners may start from either end of a non-square board (a 180-degree
    # ambiguity); start from the end that makes the first-to-last direction point right
    # (down for a vertical diagonal) so that views are ordered alike.
    d = corners[-1] - corners[0]
    if d[0] < 0 or (d[0] == 0 and d[1] < 0):
        return np.ascontiguousarray(corners[::-1])
    return corners


def find_corners(image: np.ndarray, pattern: tuple[int, int] = (9, 6), *, window: int | None = None) -> np.ndarray | None:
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
    found, raw = cv2.findChessboardCorners(gray, (cols, rows), flags=_FIND_FLAGS)
    if not found or raw is None or raw.shape[0] != cols * rows:
        return None
    corners = raw.reshape(-1, 2).astype(np.float32)
    half = window if window is not None else subpixel_window(corners, (cols, rows))
    refined = cv2.cornerSubPix(gray, corners.reshape(-1, 1, 2).copy(), (half, half), (-1, -1), _SUBPIX_CRITERIA)
    return _canonical_order(refined.reshape(-1, 2))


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
    pts = None if corners is None else np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    rows, cols = _board_region(gray.shape, pts, cols_rows)
    region = gray[rows, cols]
    lo, hi = np.percentile(region, [2, 98])
    gain = 255.0 / max(float(hi - lo), 1.0)
    score = float(cv2.Laplacian(region, cv2.CV_64F).var() * gain * gain)
    if pts is not None:
        score *= float(np.median(_neighbour_spacing(pts, cols_rows))) / SHARPNESS_SPACING_PX
    return score


def saturated_fraction(image: np.ndarray, corners: np.ndarray | None = None, pattern: tuple[int, int] = (9, 6)) -> float:
    """Fraction of pixels at or above :data:`SATURATION_LEVEL` in the board region (whole image without corners)."""
    gray = _gray(image, "image")
    cols_rows = _pattern(pattern)
    pts = None if corners is None else np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    rows, cols = _board_region(gray.shape, pts, cols_rows)
    return float(np.mean(gray[rows, cols] >= SATURATION_LEVEL))


# ------------------------------------------------------------------------ results


class RejectionReason(str, Enum):
    """Why a view was left out of the calibration."""

    NOT_FOUND = "board not found"
    BLURRED = "blurred"
    OVER_EXPOSED = "over-exposed"
    OUTLIER = "outlier error"


@dataclass(frozen=True)
class RejectedView:
    """A view left out: its index in the input, the two image labels, why, and the measured value."""

    index: int
    left_name: str
    right_name: str
    reason: RejectionReason
    detail: str


def _frozen(a: Any, dtype: type, shape: tuple[int, ...] | None, name: str) -> np.ndarray:
    arr: np.ndarray = np.array(a, dtype=dtype)  # a private copy
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CalibrationView:
    """A view used in the calibration: its corners and its re-projection errors in the stereo fit (pixels)."""

    index: int
    left_name: str
    right_name: str
    left_corners: np.ndarray
    right_corners: np.ndarray
    rms_left: float
    rms_right: float

    def __post_init__(self) -> None:
        left = _frozen(self.left_corners, np.float32, None, "left_corners")
        if left.ndim != 2 or left.shape[1] != 2:
            raise ValueError(f"left_corners must have shape (N, 2), got {left.shape}")
        object.__setattr__(self, "left_corners", left)
        object.__setattr__(self, "right_corners", _frozen(self.right_corners, np.float32, left.shape, "right_corners"))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CalibrationView):
            return NotImplemented
        return (
            (self.index, self.left_name, self.right_name, self.rms_left, self.rms_right)
            == (other.index, other.left_name, other.right_name, other.rms_left, other.rms_right)
            and np.array_equal(self.left_corners, other.left_corners)
            and np.array_equal(self.right_corners, other.right_corners)
        )

    __hash__ = None  # type: ignore[assignment]


_MATRIX_SHAPES: dict[str, tuple[int, ...] | None] = {
    "K1": (3, 3),
    "D1": None,
    "K2": (3, 3),
    "D2": None,
    "R": (3, 3),
    "T": (3, 1),
    "E": (3, 3),
    "F": (3, 3),
    "R1": (3, 3),
    "R2": (3, 3),
    "P1": (3, 4),
    "P2": (3, 4),
    "Q": (4, 4),
}
# Lengths cv2 accepts for distortion vectors (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx ty]]]]).
_DISTORTION_LENGTHS = (4, 5, 8, 12, 14)


@dataclass(frozen=True, eq=False)
class StereoCalibration:
    """A calibrated and rectified stereo pair (the result of :func:`calibrate_stereo`).

    Attributes
    ----------
    image_size : (int, int)
        (width, height) of the images, pixels.
    pattern : (int, int)
        Inner corners per row and per column of the board.
    square_size : float
        Side of a board square; the unit of ``T``, the baseline and ``Q``.
    K1, D1, K2, D2 : numpy.ndarray
        Camera matrices (3x3, pixels) and distortion coefficients (1xN) of the left and
        right cameras.
    R, T, E, F : numpy.ndarray
        Rotation (3x3), translation (3x1, unit of ``square_size``), essential and
        fundamental matrices from the left camera to the right one.
    R1, R2, P1, P2, Q : numpy.ndarray
        ``cv2.stereoRectify`` output: rectifying rotations (3x3), projections (3x4) and the
        4x4 disparity-to-depth matrix.
    roi_left, roi_right : (int, int, int, int)
        (x, y, width, height) of the all-valid pixels in each rectified image.
    rms_left, rms_right, rms : float
        RMS re-projection errors (pixels) of each camera's own calibration and of the pair.
    alpha : float
        The ``stereoRectify`` scaling used (0 keeps only valid pixels, 1 keeps all source
        pixels, -1 is OpenCV's default).
    views : tuple of CalibrationView
        The views used, with corners and per-view errors.
    rejected : tuple of RejectedView
        The views left out, each with the reason.
    """

    image_size: tuple[int, int]
    pattern: tuple[int, int]
    square_size: float
    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    E: np.ndarray
    F: np.ndarray
    R1: np.ndarray
    R2: np.ndarray
    P1: np.ndarray
    P2: np.ndarray
    Q: np.ndarray
    roi_left: tuple[int, int, int, int]
    roi_right: tuple[int, int, int, int]
    rms_left: float
    rms_right: float
    rms: float
    alpha: float = 0.0
    views: tuple[CalibrationView, ...] = field(default=())
    rejected: tuple[RejectedView, ...] = field(default=())

    def __post_init__(self) -> None:
        for name, shape in _MATRIX_SHAPES.items():
            arr = _frozen(getattr(self, name), np.float64, shape, name)
            if shape is None and (arr.ndim != 2 or arr.shape[0] != 1 or arr.shape[1] not in _DISTORTION_LENGTHS):
                raise ValueError(f"{name} must have shape (1, N) with N in {_DISTORTION_LENGTHS}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
            object.__setattr__(self, name, arr)
        size = tuple(int(integer(v, "image_size")) for v in self.image_size)
        if len(size) != 2 or min(size) <= 0:
            raise ValueError(f"image_size must be a positive (width, height), got {self.image_size!r}")
        object.__setattr__(self, "image_size", size)
        object.__setattr__(self, "pattern", _pattern(tuple(self.pattern)))
        object.__setattr__(self, "square_size", positive_finite(self.square_size, "square_size"))
        for name in ("roi_left", "roi_right"):
            roi = tuple(int(integer(v, name)) for v in getattr(self, name))
            if len(roi) != 4:
                raise ValueError(f"{name} must be (x, y, width, height), got {roi!r}")
            object.__setattr__(self, name, roi)
        for name in ("rms_left", "rms_right", "rms", "alpha"):
            object.__setattr__(self, name, real(getattr(self, name), name))
        object.__setattr__(self, "views", tuple(self.views))
        object.__setattr__(self, "rejected", tuple(self.rejected))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StereoCalibration):
            return NotImplemented
        plain = ("image_size", "pattern", "square_size", "roi_left", "roi_right", "rms_left", "rms_right", "rms",
                 "alpha", "views", "rejected")
        return all(getattr(self, n) == getattr(other, n) for n in plain) and all(
            np.array_equal(getattr(self, n), getattr(other, n)) for n in _MATRIX_SHAPES
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        w, h = self.image_size
        return (
            f"StereoCalibration({w}x{h}, {len(self.views)} views used, {len(self.rejected)} rejected, "
            f"rms={self.rms:.3f} px (left {self.rms_left:.3f}, right {self.rms_right:.3f}), "
            f"baseline={self.baseline:.6g}, focal_px={self.focal_px:.2f})"
        )

    @property
    def baseline(self) -> float:
        """Distance between the optical centres, |T|, in the unit of ``square_size``."""
        return float(np.linalg.norm(self.T))

    @property
    def focal_px(self) -> float:
        """Focal length of the rectified cameras (P1[0, 0]), pixels."""
        return float(self.P1[0, 0])

    @property
    def rig(self) -> StereoRig:
        """The :class:`stereors.StereoRig` of the rectified pair (baseline in the unit of ``square_size``).

        Raises ``StereoError`` for a vertical rig or one whose right camera is on the left.
        """
        if abs(self.P2[1, 3]) > abs(self.P2[0, 3]):
            raise StereoError("the cameras are stacked vertically; StereoRig describes side-by-side pairs")
        try:
            return StereoRig.from_Q(self.Q, self.image_size)
        except ValueError as exc:
            raise StereoError(f"the rectified pair is not a left/right rig: {exc}") from exc

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the calibration atomically as OpenCV FileStorage YAML (``.yaml``/``.yml``), JSON or XML.

        The keys are those of OpenCV's stereo_calib sample (M1, D1, M2, D2, R, T, E, F, R1,
        R2, P1, P2, Q) plus image_width, image_height, the RMS errors, the ROIs, the board,
        and the views used and rejected, so ``cv2.FileStorage`` reads it and :meth:`load`
        restores an equal object. A kill during the write leaves any previous file intact.
        """
        from ._calibration_file import write_calibration

        return write_calibration(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> StereoCalibration:
        """Read a file written by :meth:`save`; ``StereoError`` names the file and the bad key."""
        from ._calibration_file import read_calibration

        return read_calibration(path)


# -------------------------------------------------------------------- calibration


@dataclass
class _Candidate:
    index: int
    left_name: str
    right_name: str
    left: np.ndarray
    right: np.ndarray


def _assess(
    gray: np.ndarray, pattern: tuple[int, int], min_sharpness: float, max_saturated: float
) -> tuple[np.ndarray | None, RejectionReason | None, str]:
    """Corners of one image, or the reason it is unusable (over-exposure first, then blur)."""
    corners = find_corners(gray, pattern)
    sat = saturated_fraction(gray, corners, pattern)
    if sat > max_saturated:
        return None, RejectionReason.OVER_EXPOSED, f"{100 * sat:.1f} % saturated pixels > {100 * max_saturated:.1f} %"
    sharp = image_sharpness(gray, corners, pattern)
    if sharp < min_sharpness:
        where = "board" if corners is not None else "board not found; image"
        return None, RejectionReason.BLURRED, f"{where} sharpness {sharp:.1f} < {min_sharpness:g}"
    if corners is None:
        return None, RejectionReason.NOT_FOUND, "no chessboard"
    return corners, None, ""


def _check_sequences(left_images: Any, right_images: Any) -> tuple[Sequence[Any], Sequence[Any]]:
    for name, seq in (("left_images", left_images), ("right_images", right_images)):
        if isinstance(seq, (str, bytes, os.PathLike, np.ndarray)) or not isinstance(seq, Sequence):
            raise TypeError(f"{name} must be a list of images or image paths, got {type(seq).__name__}")
    if len(left_images) != len(right_images):
        raise ValueError(
            f"left_images and right_images must pair up one to one, got {len(left_images)} and {len(right_images)}"
        )
    if len(left_images) == 0:
        raise ValueError("left_images and right_images must not be empty")
    return left_images, right_images


def _board_points(pattern: tuple[int, int], square_size: float) -> np.ndarray:
    cols, rows = pattern
    grid = np.zeros((rows * cols, 3), np.float32)
    grid[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_size
    return grid


@dataclass(frozen=True)
class _Fit:
    rms_left: float
    rms_right: float
    rms: float
    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    E: np.ndarray
    F: np.ndarray
    per_view: np.ndarray  # (views, 2) stereo re-projection RMS of the left and right image


def _fit(usable: list[_Candidate], board: np.ndarray, size: tuple[int, int], camera_flags: int) -> _Fit:
    """Each camera alone, then the pair with the intrinsics fixed (seed 001)."""
    objects = [board] * len(usable)
    left = [c.left.reshape(-1, 1, 2) for c in usable]
    right = [c.right.reshape(-1, 1, 2) for c in usable]
    try:
        mono = []
        for points in (left, right):
            rms, k, d, *_ = cv2.calibrateCameraExtended(
                objects, points, size, np.eye(3), np.zeros((1, 5)), flags=camera_flags, criteria=_CALIB_CRITERIA
            )
            mono.append((float(rms), np.asarray(k), np.asarray(d)))
        (rms_l, k1, d1), (rms_r, k2, d2) = mono
        rms, _, _, _, _, r, t, e, f, _, _, per_view = cv2.stereoCalibrateExtended(
            objects, left, right, k1, d1, k2, d2, size, np.eye(3), np.zeros((3, 1)),
            flags=cv2.CALIB_FIX_INTRINSIC, criteria=_CALIB_CRITERIA,
        )
    except cv2.error as exc:
        raise StereoError(f"OpenCV could not calibrate from these {len(usable)} views: {exc.err}") from exc
    return _Fit(rms_l, rms_r, float(rms), k1, d1, k2, d2, np.asarray(r), np.asarray(t), np.asarray(e),
                np.asarray(f), np.asarray(per_view).reshape(-1, 2))


def calibrate_stereo(
    left_images: Sequence[ImageInput],
    right_images: Sequence[ImageInput],
    *,
    pattern: tuple[int, int],
    square_size: float,
    alpha: float = 0.0,
    camera_flags: int = 0,
    min_sharpness: float = 100.0,
    max_saturated: float = 0.25,
    outlier_factor: float = 3.0,
    outlier_floor: float = 1.0,
    min_views: int = 3,
    drop_outliers: bool = True,
    progress: Callable[[int, int], object] | None = None,
) -> StereoCalibration:
    """Calibrate a stereo pair from views of a chessboard and rectify it.

    Each camera is calibrated on its own first, then the pair with the intrinsics fixed
    (``CALIB_FIX_INTRINSIC``; seed 001: a joint fit of all parameters may diverge), then
    ``cv2.stereoRectify`` with ``CALIB_ZERO_DISPARITY``.

    Parameters
    ----------
    left_images, right_images : sequence of numpy.ndarray or path
        The views, pair by pair: uint8 arrays (gray or BGR) or image file paths. All images
        must have the same size.
    pattern : (int, int)
        Inner corners per row and per column, e.g. (9, 6).
    square_size : float
        Side of a board square, in the unit wanted for ``T`` and depths (e.g. metres).
    alpha : float
        ``stereoRectify`` scaling: 0 (default) keeps only valid pixels (no black borders),
        1 keeps every source pixel, -1 is OpenCV's default.
    camera_flags : int
        ``cv2.CALIB_*`` flags for each camera's calibration (0: k1, k2, p1, p2, k3 free).
    min_sharpness : float
        Views whose :func:`image_sharpness` is below this are rejected as blurred.
    max_saturated : float
        Views with a larger :func:`saturated_fraction` (0..1) are rejected as over-exposed.
    outlier_factor, outlier_floor : float
        A view whose stereo re-projection error exceeds both ``outlier_factor`` times the
        median view error and ``outlier_floor`` pixels is rejected as an outlier (the worst
        one at a time, re-fitting after each).
    min_views : int
        The fewest usable pairs accepted (at least 3).
    drop_outliers : bool
        Set to False to keep every view whose board was found.
    progress : callable, optional
        Called as ``progress(done, total)`` after each view is examined.

    Returns
    -------
    StereoCalibration

    Raises
    ------
    StereoError
        When the pattern is never found or fewer than ``min_views`` pairs are usable.
    FileNotFoundError, ValueError, TypeError
        For missing or unreadable files, mismatched counts or sizes, and bad arguments.
    """
    left_images, right_images = _check_sequences(left_images, right_images)
    cols_rows = _pattern(pattern)
    square = positive_finite(square_size, "square_size")
    alpha = real(alpha, "alpha")
    if not (alpha == -1.0 or 0.0 <= alpha <= 1.0):
        raise ValueError(f"alpha must be -1 or in [0, 1], got {alpha}")
    camera_flags = integer(camera_flags, "camera_flags")
    if camera_flags < 0:
        raise ValueError(f"camera_flags must be a non-negative combination of cv2.CALIB_* flags, got {camera_flags}")
    min_sharpness = real(min_sharpness, "min_sharpness")
    max_saturated = real(max_saturated, "max_saturated")
    if not (math.isfinite(min_sharpness) and min_sharpness >= 0):
        raise ValueError(f"min_sharpness must be a finite number >= 0, got {min_sharpness}")
    if not 0.0 <= max_saturated <= 1.0:
        raise ValueError(f"max_saturated must be a fraction in [0, 1], got {max_saturated}")
    outlier_factor = positive_finite(outlier_factor, "outlier_factor")
    outlier_floor = real(outlier_floor, "outlier_floor")
    if not (math.isfinite(outlier_floor) and outlier_floor >= 0):
        raise ValueError(f"outlier_floor must be a finite number >= 0 (pixels), got {outlier_floor}")
    min_views = integer(min_views, "min_views")
    if min_views < 3:
        raise ValueError(f"min_views must be at least 3, got {min_views}")
    drop_outliers = flag(drop_outliers, "drop_outliers")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable, got {type(progress).__name__}")

    total = len(left_images)
    size: tuple[int, int] | None = None
    size_from = ""
    usable: list[_Candidate] = []
    rejected: list[RejectedView] = []
    boards_seen = 0
    for i in range(total):
        lname_arg, rname_arg = f"left_images[{i}]", f"right_images[{i}]"
        left, lname = _load_gray(left_images[i], lname_arg)
        right, rname = _load_gray(right_images[i], rname_arg)
        for gray, who in ((left, lname_arg), (right, rname_arg)):
            this = (gray.shape[1], gray.shape[0])
            if size is None:
                size, size_from = this, who
            elif this != size:
                raise ValueError(
                    f"{who} ({lname if who == lname_arg else rname}) is {this[0]}x{this[1]} but {size_from} is "
                    f"{size[0]}x{size[1]}: all images must have the same size"
                )
        lc, lwhy, ldetail = _assess(left, cols_rows, min_sharpness, max_saturated)
        rc, rwhy, rdetail = _assess(right, cols_rows, min_sharpness, max_saturated)
        boards_seen += (lc is not None) + (rc is not None)
        if lc is not None and rc is not None:
            if np.dot(rc[-1] - rc[0], lc[-1] - lc[0]) < 0:
                rc = np.ascontiguousarray(rc[::-1])  # same corner order in both images
            usable.append(_Candidate(i, lname, rname, lc, rc))
        else:
            # Report the left image's problem first, naming the image it is about.
            why, detail = (lwhy, f"left: {ldetail}") if lwhy is not None else (rwhy, f"right: {rdetail}")
            if lwhy is not None and rwhy is not None:
                detail = f"left: {ldetail}; right: {rdetail}"
            assert why is not None
            rejected.append(RejectedView(i, lname, rname, why, detail))
        if progress is not None:
            progress(i + 1, total)
    assert size is not None

    if not usable and all(r.reason is RejectionReason.NOT_FOUND for r in rejected):
        raise StereoError(
            f"the {cols_rows[0]}x{cols_rows[1]} chessboard was not found in both images of any of the {total} "
            f"views (found in {boards_seen} of {2 * total} images); check pattern (inner corners per row and "
            "column, e.g. (9, 6) for a board of 10x7 squares)"
        )
    board = _board_points(cols_rows, square)
    while True:
        if len(usable) < min_views:
            summary = "; ".join(f"view {r.index} ({r.left_name}, {r.right_name}): {r.reason.value} - {r.detail}" for r in rejected)
            raise StereoError(
                f"only {len(usable)} of {total} stereo pairs are usable, at least {min_views} are needed. "
                f"Rejected: {summary}"
            )
        fit = _fit(usable, board, size, camera_flags)
        worst_per_view = fit.per_view.max(axis=1)
        worst = int(np.argmax(worst_per_view))
        limit = max(outlier_factor * float(np.median(worst_per_view)), outlier_floor)
        if not drop_outliers or worst_per_view[worst] <= limit or len(usable) <= min_views:
            break
        c = usable.pop(worst)
        rejected.append(
            RejectedView(c.index, c.left_name, c.right_name, RejectionReason.OUTLIER,
                         f"error {worst_per_view[worst]:.3f} px > {limit:.3f} px")
        )
    r1, r2, p1, p2, q, roi1, roi2 = cv2.stereoRectify(
        fit.K1, fit.D1, fit.K2, fit.D2, size, fit.R, fit.T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=alpha
    )
    views = tuple(
        CalibrationView(c.index, c.left_name, c.right_name, c.left, c.right, float(err[0]), float(err[1]))
        for c, err in zip(usable, fit.per_view)
    )
    return StereoCalibration(
        image_size=size, pattern=cols_rows, square_size=square,
        K1=fit.K1, D1=fit.D1.reshape(1, -1), K2=fit.K2, D2=fit.D2.reshape(1, -1),
        R=fit.R, T=fit.T.reshape(3, 1), E=fit.E, F=fit.F,
        R1=r1, R2=r2, P1=p1, P2=p2, Q=q,
        roi_left=(int(roi1[0]), int(roi1[1]), int(roi1[2]), int(roi1[3])),
        roi_right=(int(roi2[0]), int(roi2[1]), int(roi2[2]), int(roi2[3])),
        rms_left=fit.rms_left, rms_right=fit.rms_right, rms=fit.rms, alpha=alpha,
        views=views, rejected=tuple(sorted(rejected, key=lambda v: v.index)),
    )


# ------------------------------------------------------------------- rectification


class RectifiedPair(NamedTuple):
    """A rectified left and right image (corresponding points share a row)."""

    left: np.ndarray
    right: np.ndarray


_INTERPOLATIONS = {"nearest": cv2.INTER_NEAREST, "linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC,
                   "lanczos": cv2.INTER_LANCZOS4}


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
        for image, (m1, m2) in zip((left, right), self._maps):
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
