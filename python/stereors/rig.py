"""The rectified stereo rig every stereors step shares.

Units: focal length and principal point in pixels, baseline in metres (any length unit
works; depths come out in the same unit). The left camera is the reference. With
cv2.stereoRectify's ``CALIB_ZERO_DISPARITY`` both principal points are equal; data sets such
as Middlebury 2014 instead give ``doffs``, the x-difference of the principal points
(cx_right - cx_left, pixels), and depth is Z = f B / (d + doffs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .kernels.validate import integer, positive_finite, real

__all__ = ["StereoRig", "focal_and_baseline"]

# cv2 matchers want numDisparities in multiples of 16.
_DISPARITY_STEP = 16


@dataclass(frozen=True)
class StereoRig:
    """A rectified stereo pair.

    Parameters
    ----------
    focal_px : float
        Focal length of the rectified cameras, pixels.
    baseline : float
        Distance between the optical centres, metres (> 0; the right camera is at +x).
    cx, cy : float
        Principal point of the rectified left (and right) image, pixels.
    width, height : int
        Image size, pixels.
    doffs : float
        x-difference of the principal points of the rectified cameras, cx_right - cx_left,
        pixels (default 0: ``CALIB_ZERO_DISPARITY``). Depth is Z = f B / (d + doffs).

    Examples
    --------
    >>> rig = StereoRig(focal_px=428.0, baseline=0.07, cx=160.0, cy=120.0, width=320, height=240)
    >>> round(rig.depth_resolution(2.0), 4)  # metres per disparity pixel at 2 m
    0.1335
    >>> rig.disparity_range(0.5, 5.0)
    (64, 5)
    >>> mb = StereoRig(focal_px=999.421, baseline=0.193001, cx=294.182, cy=252.932, width=741, height=497, doffs=32.778)
    >>> round(mb.depth(40.0), 4)  # metres: f B / (d + doffs)
    2.6504
    """

    focal_px: float
    baseline: float
    cx: float
    cy: float
    width: int
    height: int
    doffs: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "focal_px", positive_finite(self.focal_px, "focal_px"))
        object.__setattr__(self, "baseline", positive_finite(self.baseline, "baseline"))
        for name in ("cx", "cy", "doffs"):
            v = real(getattr(self, name), name)
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        for name in ("width", "height"):
            v = integer(getattr(self, name), name)
            if v <= 0:
                raise ValueError(f"{name} must be a positive integer, got {v}")
            object.__setattr__(self, name, v)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels, the order cv2 uses."""
        return (self.width, self.height)

    @property
    def Q(self) -> np.ndarray:
        """The 4x4 disparity-to-depth matrix cv2.stereoRectify returns for this rig (float64).

        ``[X Y Z W] = Q @ [x y d 1]`` gives the point in the left camera frame, in the unit of
        the baseline; ``Q[3, 3] = doffs / B`` (cv2's ``(cx - cx') / Tx`` with ``Tx = -B``).
        """
        return np.array(
            [
                [1.0, 0.0, 0.0, -self.cx],
                [0.0, 1.0, 0.0, -self.cy],
                [0.0, 0.0, 0.0, self.focal_px],
                [0.0, 0.0, 1.0 / self.baseline, self.doffs / self.baseline],
            ]
        )

    @classmethod
    def from_Q(cls, Q: Any, size: tuple[int, int]) -> StereoRig:  # noqa: N802 - cv2's name for the matrix
        """The rig of a Q matrix from cv2.stereoRectify, for images of ``size`` = (width, height).

        Principal points that differ between the cameras (``Q[3, 3] != 0``, rectified without
        ``CALIB_ZERO_DISPARITY``) become ``doffs``. Raises ``ValueError`` if Q is not 4x4, not
        finite, or has a negative baseline.
        """
        q = np.asarray(Q, dtype=np.float64) if isinstance(Q, (np.ndarray, list, tuple)) else None
        if q is None:
            raise TypeError(f"Q must be a 4x4 array, got {type(Q).__name__}")
        if q.shape != (4, 4):
            raise ValueError(f"Q must be a 4x4 matrix, got shape {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError("Q must be finite")
        if not isinstance(size, (tuple, list)) or len(size) != 2:
            raise TypeError(f"size must be a (width, height) pair, got {size!r}")
        if q[3, 2] == 0:
            raise ValueError("Q[3, 2] must be 1/baseline, got 0")
        baseline = 1.0 / q[3, 2]
        if baseline < 0:
            raise ValueError(f"Q gives a negative baseline {baseline}: are left and right swapped?")
        return cls(
            focal_px=float(q[2, 3]),
            baseline=float(baseline),
            cx=float(-q[0, 3]),
            cy=float(-q[1, 3]),
            width=integer(size[0], "size[0]"),
            height=integer(size[1], "size[1]"),
            doffs=float(q[3, 3] * baseline),
        )

    def depth(self, disparity: float) -> float:
        """Depth in metres of one disparity in pixels, f B / (d + doffs) (inf for d <= 0 or
        d + doffs <= 0: matchers mark invalid pixels with d <= 0)."""
        d = real(disparity, "disparity")
        return self.focal_px * self.baseline / (d + self.doffs) if d > 0 and d + self.doffs > 0 else math.inf

    def disparity(self, depth: float) -> float:
        """Disparity in pixels of a point at ``depth`` metres: f B / z - doffs."""
        return self.focal_px * self.baseline / positive_finite(depth, "depth") - self.doffs

    def depth_resolution(self, z: float) -> float:
        """Depth step in metres of one disparity pixel at range ``z`` metres: z^2 / (f B)
        (whatever ``doffs``, since dZ/dd = f B / (d + doffs)^2)."""
        z = positive_finite(z, "z")
        return z * z / (self.focal_px * self.baseline)

    def disparity_range(self, z_min: float, z_max: float = math.inf) -> tuple[int, int]:
        """(numDisparities, minDisparity) that cover depths from ``z_min`` to ``z_max`` metres.

        numDisparities is rounded up to a multiple of 16, as cv2's matchers require;
        ``z_max`` may be ``inf`` (disparity 0); minDisparity is never below 0.
        """
        z_min = positive_finite(z_min, "z_min")
        z_max = real(z_max, "z_max")
        if not z_max > z_min:
            raise ValueError(f"z_max must be greater than z_min = {z_min}, got {z_max}")
        fb = self.focal_px * self.baseline
        top = fb / z_min - self.doffs
        if not top < 2**31:
            raise ValueError(f"z_min = {z_min} m is too close: it needs a disparity of {top:.3g} pixels")
        d_max = math.ceil(top)
        d_min = max(0, math.floor(fb / z_max - self.doffs)) if math.isfinite(z_max) else 0
        if d_max < d_min:
            raise ValueError(f"z_min = {z_min} is beyond the rig's range (f B / doffs = {fb / self.doffs})")
        span = d_max - d_min + 1
        num = -(-span // _DISPARITY_STEP) * _DISPARITY_STEP
        return (int(num), int(d_min))


def focal_and_baseline(focal_px: Any, baseline: Any) -> tuple[float, float]:
    """Accept ``(f, B)`` as two numbers or ``(rig, None)``; return checked floats."""
    if isinstance(focal_px, StereoRig):
        if baseline is not None:
            raise TypeError("baseline must not be given when focal_px is a StereoRig")
        return focal_px.focal_px, focal_px.baseline
    if baseline is None:
        raise TypeError("baseline is required unless focal_px is a StereoRig")
    return positive_finite(focal_px, "focal_px"), positive_finite(baseline, "baseline")
