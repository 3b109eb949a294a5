"""Drop the depth-noise tail a dense surface throws along the viewing rays.

Stereo depth error grows as z^2 / (f B) times the disparity error, so a large surface far
away (a wall at the edge of the mapped range) spreads its points along each viewing ray,
and its many rows give even the tail of that spread enough points per cell to be marked.
Along one image column (one bearing), a point whose horizontal distance lies within
``spread`` depth errors of a far denser concentration of points is that concentration's
noise, not a surface of its own (the uncertainty-aware reading of stereo range, as in
Matthies and Shafer, "Error modeling in stereo navigation", IEEE Journal of Robotics and
Automation, 1987). Metres and pixels; the robot frame is :mod:`stereors.stereo_occupancy`'s.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..kernels.validate import array_2d, positive_finite, real, same_shape
from .ground import GroundPlane

__all__ = ["depth_tail_pixels"]


def depth_tail_pixels(
    labels: np.ndarray,
    disparity: np.ndarray,
    ground: GroundPlane,
    *,
    bin_size: float = 0.05,
    disparity_error: float = 0.5,
    spread: float = 2.0,
    ratio: float = 0.15,
    max_reach: float = 20.0,
) -> np.ndarray:
    """bool (H, W): obstacle pixels that are the depth-noise tail of a denser surface on their ray.

    Parameters
    ----------
    labels, disparity : numpy.ndarray
        uint8 labels (``OBSTACLE`` pixels are examined) and float32 disparity, pixels, (H, W).
    ground : GroundPlane
        The rig and the camera's pose above the floor.
    bin_size : float
        Width of the distance bins along each column, metres.
    disparity_error : float
        Typical disparity error, pixels: the depth error at distance r is
        r^2 / (f B) times it.
    spread : float
        How many depth errors around a bin are searched for a denser one.
    ratio : float
        A bin holding fewer than this share of the densest bin within reach is a tail.
    max_reach : float
        Points farther than this (horizontal distance, metres) are neither examined nor
        counted: the bins stop there, whatever tiny disparities a matcher leaves.

    Returns
    -------
    numpy.ndarray
        bool (H, W), True on the tail pixels. The kernel is Rust
        (rust/src/mapping/depth_tails.rs).

    Raises
    ------
    TypeError, ValueError
        Naming the argument: labels not uint8 or disparity not float32 (H, W) of one shape,
        ground not a GroundPlane, bin_size or max_reach not > 0 (or more than 1e6 bins),
        disparity_error, spread or ratio negative or not finite.
    """
    lab = array_2d(labels, "labels", (np.uint8,))
    d = array_2d(disparity, "disparity", (np.float32,))
    same_shape(lab, "labels", d, "disparity")
    if not isinstance(ground, GroundPlane):
        raise TypeError(f"ground must be a GroundPlane, got {type(ground).__name__}")
    size = positive_finite(bin_size, "bin_size")
    reach = positive_finite(max_reach, "max_reach")
    if reach / size > 1e6:
        raise ValueError(f"max_reach must be at most 1e6 bins of bin_size = {size} m, got {reach} m")
    error, sigmas, share = (
        _non_negative(disparity_error, "disparity_error", "pixels"),
        _non_negative(spread, "spread", "depth errors"),
        _non_negative(ratio, "ratio", "a share"),
    )
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    return _core.depth_tail_pixels(
        lab,
        d,
        (rig.focal_px, rig.baseline, rig.cx, rig.cy),
        rot[:2].tolist(),
        t[:2].tolist(),
        size,
        error,
        sigmas,
        share,
        reach,
    )


def _non_negative(value: object, name: str, unit: str) -> float:
    v = real(value, name)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name} must be a finite number >= 0 ({unit}), got {v}")
    return v


def mixed_pixels(disparity: np.ndarray, *, radius: int = 2, jump: float = 2.0) -> np.ndarray:
    """bool (H, W): pixels on a vertical depth edge, whose disparity may mix both sides.

    A matcher's window straddling a near object's left or right outline gives disparities
    between the object's and the background's (the "flying pixels" of range imaging), which
    project to points in the free space between the two. Along a row, a pixel is dropped
    when the disparities within ``radius`` pixels of it span more than ``jump`` pixels.
    Only rows are looked at: a surface seen at a grazing angle (a floor, an underside)
    changes its disparity quickly down the columns and is not an edge.
    """
    d = np.where(np.isfinite(disparity), disparity, np.nan).astype(np.float32)
    hi = np.full(d.shape, -np.inf, np.float32)
    lo = np.full(d.shape, np.inf, np.float32)
    w = d.shape[1]
    for k in range(-radius, radius + 1):
        src = slice(max(0, k), w + min(0, k))
        dst = slice(max(0, -k), w - max(0, k))
        part = d[:, src]
        hi[:, dst] = np.fmax(hi[:, dst], part)
        lo[:, dst] = np.fmin(lo[:, dst], part)
    return np.isfinite(d) & (hi - lo > jump)
