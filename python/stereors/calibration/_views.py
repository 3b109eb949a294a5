"""The views of a calibration: those used (with their corners and re-projection errors) and
those left out (with the reason). Corners in pixels, stored read-only."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np

from ..kernels.validate import ReadOnlyArrays

__all__ = ["CalibrationView", "RejectedView", "RejectionReason", "frozen_array"]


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


def frozen_array(a: Any, dtype: type, shape: tuple[int, ...] | None, name: str) -> np.ndarray:
    arr: np.ndarray = np.array(a, dtype=dtype)  # a private copy
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class CalibrationView(ReadOnlyArrays):
    """A view used in the calibration: its corners and its re-projection errors in the stereo fit (pixels)."""

    index: int
    left_name: str
    right_name: str
    left_corners: np.ndarray
    right_corners: np.ndarray
    rms_left: float
    rms_right: float

    def __post_init__(self) -> None:
        left = frozen_array(self.left_corners, np.float32, None, "left_corners")
        if left.ndim != 2 or left.shape[1] != 2:
            raise ValueError(f"left_corners must have shape (N, 2), got {left.shape}")
        object.__setattr__(self, "left_corners", left)
        object.__setattr__(
            self, "right_corners", frozen_array(self.right_corners, np.float32, left.shape, "right_corners")
        )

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
