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

import cv2
import numpy as np

from .ground import OBSTACLE, GroundPlane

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
    """
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    v, u = np.nonzero((labels == OBSTACLE) & np.isfinite(disparity) & (disparity > 0))
    out = np.zeros(labels.shape, bool)
    if v.size == 0:
        return out
    fb = rig.focal_px * rig.baseline
    z = fb / disparity[v, u].astype(np.float64)
    # Only the horizontal robot-frame position is needed: each pixel's ray times its depth.
    xn, yn = (u - rig.cx) / rig.focal_px, (v - rig.cy) / rig.focal_px
    x = z * (rot[0, 0] * xn + rot[0, 1] * yn + rot[0, 2]) + t[0]
    y = z * (rot[1, 0] * xn + rot[1, 1] * yn + rot[1, 2]) + t[1]
    reach = np.hypot(x, y)
    near = reach < max_reach
    v, u, reach = v[near], u[near], reach[near]
    if v.size == 0:
        return out
    bins = np.floor(reach / bin_size).astype(np.int64)
    nb = int(bins.max()) + 1
    width = labels.shape[1]
    counts = np.bincount(u * nb + bins, minlength=width * nb).reshape(width, nb)
    # A bin's support counts its neighbours too: one surface straddling a bin boundary is not
    # a dense bin beside a sparse one.
    padded = np.pad(counts, ((0, 0), (1, 1)))
    counts = padded[:, :-2] + padded[:, 1:-1] + padded[:, 2:]
    # The densest bin within `spread` depth errors of each bin, per column.
    centre = (np.arange(nb) + 0.5) * bin_size
    reach_bins = np.ceil(spread * disparity_error * centre**2 / fb / bin_size).astype(np.int64)
    # The reach takes few distinct values, so one running max per value (a 1-row dilation;
    # counts are >= 0, so the zero border is the window clipped at the ends) beats a loop
    # over the bins. float32 holds the counts exactly.
    support = counts.astype(np.float32)
    densest = np.zeros_like(support)
    for r in np.unique(reach_bins):
        at = reach_bins == r
        kernel = np.ones((1, 2 * int(r) + 1), np.uint8)
        grown = cv2.dilate(support, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        densest[:, at] = grown[:, at]
    tail = counts < ratio * densest
    out[v, u] = tail[u, bins]
    return out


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
