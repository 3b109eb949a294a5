"""The calibration result types: frozen dataclasses holding read-only float64 matrices.

Lengths are in the unit of ``square_size``; errors and focal lengths in pixels.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import StereoError
from ..kernels.validate import ReadOnlyArrays, integer, positive_finite, real
from ..rig import StereoRig
from ._corners import _pattern
from ._file import read_calibration, write_calibration
from ._views import CalibrationView, RejectedView, frozen_array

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
class StereoCalibration(ReadOnlyArrays):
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
            arr = frozen_array(getattr(self, name), np.float64, shape, name)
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
        plain = (
            "image_size",
            "pattern",
            "square_size",
            "roi_left",
            "roi_right",
            "rms_left",
            "rms_right",
            "rms",
            "alpha",
            "views",
            "rejected",
        )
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
        return write_calibration(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> StereoCalibration:
        """Read a file written by :meth:`save`; ``StereoError`` names the file and the bad key."""
        return read_calibration(path, cls)
