"""Surfaces seen from below (a tabletop above a camera mounted under it): join the points.

A camera below a horizontal surface sees its underside at a grazing angle: one image row
covers many centimetres of the surface, a nearly uniform underside gives no disparity
between its front edge and its back edge, and the points that are measured fall in
scattered rows of cells, too few per cell to mark it. Along one image column, two
measured obstacle points above the camera at nearly the same height (within
``height_tolerance``) and not far apart horizontally belong to one surface seen from below
(nothing can stand between them: it would hide one of them), provided the segment that
joins them is nearly level (a far wall's neighbouring rows are close in height too, but
their depth noise makes steep, short segments): every cell under it is covered. Metres;
the robot frame is :mod:`stereors.stereo_occupancy`'s.
"""

from __future__ import annotations

import math

import numpy as np

from .ground import OBSTACLE, GroundPlane

__all__ = ["overhang_cells"]


def overhang_cells(
    labels: np.ndarray,
    disparity: np.ndarray,
    ground: GroundPlane,
    *,
    origin: tuple[float, float],
    resolution: float,
    shape: tuple[int, int],
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    min_height: float = 0.05,
    max_height: float = 2.0,
    max_range: float = 3.0,
    above_camera: float = 0.03,
    height_tolerance: float = 0.015,
    max_gap: float = 0.8,
    max_slope: float = 0.03,
) -> np.ndarray:
    """bool (rows, cols) grid cells covered by surfaces seen from below.

    Parameters
    ----------
    labels, disparity : numpy.ndarray
        uint8 labels (``OBSTACLE`` pixels are used) and float32 disparity, pixels, (H, W).
    ground : GroundPlane
        The rig and the camera's pose above the floor.
    origin, resolution, shape :
        The grid: world (x, y) of cell (0, 0)'s corner (metres), cell side (metres) and
        (rows, cols).
    pose : (x, y, yaw)
        The robot frame's origin in the grid's frame, metres and radians.
    min_height, max_height, max_range : float
        As in :func:`stereors.stereo_occupancy.occupancy_from_stereo`, metres.
    above_camera : float
        How far above the camera a point must lie to be on a surface seen from below, metres.
    height_tolerance : float
        Largest height difference of two points on one surface, metres.
    max_gap : float
        Longest horizontal segment joined, metres.
    max_slope : float
        Largest height difference per metre of horizontal length of a joined segment. Two
        neighbouring rows of a wall far away lie less than ``height_tolerance`` apart in
        height too, and depth noise spreads them along the viewing ray; a surface seen from
        below spreads its rows far apart at nearly one height.
    """
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    c, s = math.cos(pose[2]), math.sin(pose[2])
    to_map = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rot, t = to_map @ rot, to_map @ t + np.array([pose[0], pose[1], 0.0])
    v, u = np.nonzero((labels == OBSTACLE) & np.isfinite(disparity) & (disparity > 0))
    out = np.zeros(shape, bool)
    if v.size < 2:
        return out
    z = rig.focal_px * rig.baseline / disparity[v, u].astype(np.float64)
    cam = np.stack([(u - rig.cx) * z / rig.focal_px, (v - rig.cy) * z / rig.focal_px, z], axis=1)
    pts = cam @ rot.T + t
    reach = np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])
    keep = (pts[:, 2] > ground.camera_height + above_camera) & (pts[:, 2] >= min_height) & (pts[:, 2] <= max_height)
    keep &= reach <= max_range
    u, v, pts, reach = u[keep], v[keep], pts[keep], reach[keep]
    if u.size < 2:
        return out
    order = np.lexsort((v, u))  # by column, then row: neighbours along each image column
    u, pts, reach = u[order], pts[order], reach[order]
    a, b = pts[:-1], pts[1:]
    same = (u[:-1] == u[1:]) & (np.abs(a[:, 2] - b[:, 2]) <= height_tolerance)
    # Seen from below, the higher of two image rows on one surface is the nearer point.
    same &= reach[:-1] < reach[1:]
    length = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    same &= (length <= max_gap) & (np.abs(a[:, 2] - b[:, 2]) <= max_slope * length)
    # A long segment must continue a surface at both ends: the last point under a surface's
    # back edge and the first point of the wall behind it, at the same height across the
    # occluded rows between them, are level too, but the wall's own next row is not.
    before, after = np.r_[False, same[:-1]], np.r_[same[1:], False]
    same &= (length <= 2 * resolution) | (before & after)
    a, b, length = a[same], b[same], length[same]
    # A pixel sees a patch, not a point: on a surface lift metres above the camera, r metres
    # away, one image row spans r^2 / (f lift) metres along the ray. Each segment is
    # stretched by half a row at both ends (at most a cell), so the cells that hold only
    # the last strip of a surface's outline are covered too.
    if a.shape[0]:
        ray = (b[:, :2] - a[:, :2]) / np.maximum(length, 1e-9)[:, None]
        lift = np.maximum(0.5 * (a[:, 2] + b[:, 2]) - ground.camera_height, above_camera)
        reach_a = np.hypot(a[:, 0] - pose[0], a[:, 1] - pose[1])
        reach_b = np.hypot(b[:, 0] - pose[0], b[:, 1] - pose[1])
        half_a = np.minimum(reach_a**2 / (2 * rig.focal_px * lift), resolution)
        half_b = np.minimum(reach_b**2 / (2 * rig.focal_px * lift), resolution)
        a = np.column_stack([a[:, :2] - ray * half_a[:, None], a[:, 2]])
        b = np.column_stack([b[:, :2] + ray * half_b[:, None], b[:, 2]])
        length = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    steps = np.maximum(1, np.ceil(length / (0.5 * resolution))).astype(int)
    idx = np.repeat(np.arange(a.shape[0]), steps + 1)
    frac = np.concatenate([np.linspace(0.0, 1.0, n + 1) for n in steps]) if steps.size else np.zeros(0)
    xy = a[idx, :2] + (b[idx, :2] - a[idx, :2]) * frac[:, None]
    cols = np.floor((xy[:, 0] - origin[0]) / resolution).astype(np.int64)
    rows = np.floor((xy[:, 1] - origin[1]) / resolution).astype(np.int64)
    inside = (rows >= 0) & (rows < shape[0]) & (cols >= 0) & (cols < shape[1])
    out[rows[inside], cols[inside]] = True
    return out
