"""Where the synthetic stereo rig stands: a rectified `StereoRig` plus its pose above a floor.

World frame (metres, radians; ROS REP 103): x forward, y left, z up, the floor is z = 0.
Camera frame (OpenCV's optical frame): x right, y down, z forward. The rig's position is the
midpoint between the two optical centres (a turret turns about it); the left camera is the
reference of every depth and disparity map, the right one sits ``baseline`` metres to its
right. Pitch > 0 tilts the rig down; yaw > 0 turns it left (counter-clockwise seen from above).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kernels.validate import integer, positive_finite, real
from ..rig import StereoRig

__all__ = ["StereoCamera", "seed000_rig", "rig_with_fov", "SEED000_FOCAL_PX", "SEED000_BASELINE"]

SEED000_FOCAL_PX = 428.0  # at 320 px wide (the Logitech C270 pair of "Grid-Edge-Depth Map Building")
SEED000_BASELINE = 0.07  # metres

# Camera axes (columns) in the world frame for yaw = pitch = 0: right = -y, down = -z, forward = +x.
_OPTICAL_TO_WORLD = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


# Larger sides than OpenCV's image functions take (they index pixels with int32, and many
# with a short) are a mistake, not a scene to render.
MAX_IMAGE_SIDE = 32768


def image_size(width: object, height: object) -> tuple[int, int]:
    """``(width, height)`` checked as whole numbers of pixels in [1, MAX_IMAGE_SIDE]."""
    w, h = integer(width, "width"), integer(height, "height")
    for name, v in (("width", w), ("height", h)):
        if not 0 < v <= MAX_IMAGE_SIDE:
            raise ValueError(f"{name} must be an image size in [1, {MAX_IMAGE_SIDE}] pixels, got {v}")
    return w, h


def seed000_rig(width: int = 320, height: int = 240, *, baseline: float = SEED000_BASELINE) -> StereoRig:
    """The rig of "Grid-Edge-Depth Map Building": f = 428 px at 320 px wide (f scales with the width), B = 7 cm.

    The principal point is the image centre, ((width - 1) / 2, (height - 1) / 2) pixels.
    """
    w, h = image_size(width, height)
    return StereoRig(
        focal_px=SEED000_FOCAL_PX * w / 320.0,
        baseline=positive_finite(baseline, "baseline"),
        cx=(w - 1) / 2.0,
        cy=(h - 1) / 2.0,
        width=w,
        height=h,
    )


def rig_with_fov(width: int, height: int, vertical_fov: float, *, baseline: float = SEED000_BASELINE) -> StereoRig:
    """A centred rig whose vertical field of view is ``vertical_fov`` radians (0 < fov < pi)."""
    w, h = image_size(width, height)
    fov = positive_finite(vertical_fov, "vertical_fov")
    if fov >= math.pi:
        raise ValueError(f"vertical_fov must be below pi radians, got {fov}")
    return StereoRig(
        focal_px=(h / 2.0) / math.tan(fov / 2.0),
        baseline=positive_finite(baseline, "baseline"),
        cx=(w - 1) / 2.0,
        cy=(h - 1) / 2.0,
        width=w,
        height=h,
    )


@dataclass(frozen=True)
class StereoCamera:
    """A rectified stereo rig placed in the world.

    Parameters
    ----------
    rig : StereoRig
        Intrinsics (pixels) and baseline (metres) of the rectified pair.
    x, y : float
        Position of the rig's centre on the floor plane, metres.
    camera_height : float
        Height of the optical centres above the floor, metres (> 0).
    pitch : float
        Downward tilt, radians, in (-pi/2, pi/2).
    yaw : float
        Heading, radians, counter-clockwise from the world x axis.
    roll : float
        Turn about the optical axis, radians, in (-pi/2, pi/2).
    """

    rig: StereoRig
    x: float = 0.0
    y: float = 0.0
    camera_height: float = 0.3
    pitch: float = 0.0
    yaw: float = 0.0
    roll: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.rig, StereoRig):
            raise TypeError(f"rig must be a stereors.StereoRig, got {type(self.rig).__name__}")
        for name in ("x", "y", "yaw", "pitch", "roll"):
            v = real(getattr(self, name), name)
            if not math.isfinite(v):
                raise ValueError(f"{name} must be finite, got {v}")
            object.__setattr__(self, name, v)
        if not -math.pi / 2 < self.pitch < math.pi / 2:
            raise ValueError(f"pitch must be in (-pi/2, pi/2) radians, got {self.pitch}")
        if not -math.pi / 2 < self.roll < math.pi / 2:
            raise ValueError(f"roll must be in (-pi/2, pi/2) radians, got {self.roll}")
        object.__setattr__(self, "camera_height", positive_finite(self.camera_height, "camera_height"))

    @property
    def rotation(self) -> np.ndarray:
        """3x3 matrix taking camera-frame vectors to the world frame (same for both cameras)."""
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        pitch = np.array([[1.0, 0.0, 0.0], [0.0, cp, sp], [0.0, -sp, cp]])
        yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        roll = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
        return yaw @ _OPTICAL_TO_WORLD @ pitch @ roll

    @property
    def centre(self) -> np.ndarray:
        return np.array([self.x, self.y, self.camera_height])

    @property
    def left_origin(self) -> np.ndarray:
        """Left optical centre in the world, metres."""
        return self.centre - 0.5 * self.rig.baseline * self.rotation[:, 0]

    @property
    def right_origin(self) -> np.ndarray:
        """Right optical centre in the world, metres."""
        return self.centre + 0.5 * self.rig.baseline * self.rotation[:, 0]

    def to_left_camera(self, points: np.ndarray) -> np.ndarray:
        """World points (3,) or (N, 3) in the left camera frame (N, 3), metres."""
        try:
            p = np.asarray(points, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"points must be an (N, 3) array of metres, got {type(points).__name__}") from None
        if p.ndim not in (1, 2) or p.shape[-1] != 3:
            raise ValueError(f"points must have shape (3,) or (N, 3), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError("points must be finite")
        return (p.reshape(-1, 3) - self.left_origin) @ self.rotation

    def project_left(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel coordinates (u, v) and depth z (metres) of world points in the left image."""
        c = self.to_left_camera(points)
        z = c[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.rig.focal_px * c[:, 0] / z + self.rig.cx
            v = self.rig.focal_px * c[:, 1] / z + self.rig.cy
        return u, v, z
