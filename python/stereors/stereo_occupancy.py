"""Seed 002's stereo occupancy grid: ground plane, obstacle rule, back-projection, 2D grid.

For one rectified pair: disparity (optionally bilateral pre-smoothing and the WLS
post-filter), the ground plane fitted in the disparity map (or the camera height and pitch
when given), each pixel labelled floor / obstacle by the residual rule (equation 11), the
obstacle pixels back-projected (z = f B / d, x = (u - cx) z / f, y = (v - cy) z / f) into the
robot frame (x forward, y left, z up, origin on the floor below the left camera) and counted
into a 2D grid: occupied where enough points between ``min_height`` and ``max_height`` fall,
unknown elsewhere (the paper's two values), or free along the rays to floor pixels with
``free_rays``. Metres and radians throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from . import _core
from ._validate import array_2d, flag, odd_block, positive_finite, positive_int, real, same_shape
from .disparity_filter import bilateral_smooth, wls_filter
from .ground import OBSTACLE, GroundFit, GroundPlane, fit_ground_plane, ground_from_pose
from .matchers import drop_speckles, get_matcher, left_right_check, right_disparity
from .occupancy import OccupancyGrid
from .overhang import overhang_cells
from .rig import StereoRig

__all__ = ["StereoOccupancyMapper", "StereoOccupancy", "occupancy_from_stereo", "ground_from_pose"]


def _pose(pose: Any) -> tuple[float, float, float]:
    if not isinstance(pose, (tuple, list, np.ndarray)) or len(pose) != 3:
        raise TypeError(f"pose must be (x, y, yaw) in metres and radians, got {pose!r}")
    p = tuple(real(v, "pose") for v in pose)
    if not all(math.isfinite(v) for v in p):
        raise ValueError(f"pose must be finite, got {p}")
    return p  # type: ignore[return-value]


def occupancy_from_stereo(
    labels: np.ndarray,
    disparity: np.ndarray,
    ground: GroundPlane,
    *,
    resolution: float = 0.05,
    max_range: float = 3.0,
    min_height: float = 0.05,
    max_height: float = 2.0,
    min_points: int = 3,
    free_rays: bool = False,
    like: OccupancyGrid | None = None,
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> OccupancyGrid:
    """Project labelled pixels into a 2D grid (the kernel is Rust: rust/src/stereo_grid.rs).

    Parameters
    ----------
    labels : numpy.ndarray
        uint8 (H, W) labels of :meth:`GroundPlane.classify` (``OBSTACLE`` pixels are projected,
        ``FREE`` ones open rays with ``free_rays``), or a bool mask of obstacle pixels.
    disparity : numpy.ndarray
        float32 (H, W) disparity in pixels, NaN invalid.
    ground : GroundPlane
        Gives the rig and the camera's pose above the floor.
    resolution : float
        Cell side, metres.
    max_range : float
        Farthest point used, horizontal metres from the camera.
    min_height, max_height : float
        Heights above the floor an obstacle point must lie between, metres (the robot's
        height bounds what it can bump into).
    min_points : int
        Points a cell needs to be occupied (isolated mismatches stay unknown).
    free_rays : bool
        Mark cells between the camera and each floor pixel free.
    like : OccupancyGrid, optional
        Produce a grid over the same cells as ``like`` (e.g. the LIDAR map), with ``pose``
        = (x, y, yaw) of the robot frame's origin in that grid's frame. Without it, the grid
        is in the robot frame and covers 0..max_range ahead and +-max_range to the sides.

    Returns
    -------
    OccupancyGrid
        int8 100 occupied, 0 free, -1 unknown.
    """
    d = array_2d(disparity, "disparity", (np.float32,))
    if isinstance(labels, np.ndarray) and labels.dtype == np.bool_:
        labels = np.where(labels, np.uint8(OBSTACLE), np.uint8(0))
    lab = array_2d(labels, "labels", (np.uint8,))
    same_shape(lab, "labels", d, "disparity")
    if not isinstance(ground, GroundPlane):
        raise TypeError(f"ground must be a GroundPlane, got {type(ground).__name__}")
    res = positive_finite(resolution, "resolution")
    reach = positive_finite(max_range, "max_range")
    lo, hi = real(min_height, "min_height"), real(max_height, "max_height")
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"max_height must be finite and above min_height = {lo}, got {hi}")
    k = positive_int(min_points, "min_points")
    x, y, yaw = _pose(pose)
    rot, t = ground.camera_to_robot()
    c, s = math.cos(yaw), math.sin(yaw)
    to_map = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rot = to_map @ rot
    t = to_map @ t + np.array([x, y, 0.0])
    if like is None:
        cells = int(math.ceil(reach / res))
        grid = OccupancyGrid.empty((2 * cells, cells), resolution=res, origin=(0.0, -cells * res), frame="robot")
        if (x, y, yaw) != (0.0, 0.0, 0.0):
            grid = OccupancyGrid.empty((2 * cells, cells), resolution=res, origin=(x, y - cells * res), frame="map")
    else:
        if not isinstance(like, OccupancyGrid):
            raise TypeError(f"like must be an OccupancyGrid, got {type(like).__name__}")
        if not math.isclose(like.resolution, res, rel_tol=1e-9):
            raise ValueError(f"resolution must equal like.resolution = {like.resolution} m, got {res}")
        grid = OccupancyGrid.empty(like.shape, resolution=res, origin=like.origin, frame=like.frame)
    rig = ground.rig
    data = _core.stereo_grid(
        d, lab, (rig.focal_px, rig.baseline, rig.cx, rig.cy), rot.tolist(), t.tolist(), (lo, hi), reach,
        grid.origin, res, grid.shape, k, flag(free_rays, "free_rays"),
    )
    return OccupancyGrid(data, res, grid.origin, grid.frame)


@dataclass(frozen=True, eq=False)
class StereoOccupancy:
    """What :meth:`StereoOccupancyMapper.compute` made: the grid and its intermediate steps."""

    grid: OccupancyGrid
    disparity: np.ndarray
    labels: np.ndarray
    ground: GroundFit


class StereoOccupancyMapper:
    """Seed 002's chain for one rectified pair: disparity -> ground plane -> obstacle rule ->
    back-projection -> occupancy grid.

    Parameters
    ----------
    rig : StereoRig
        The rectified rig.
    camera_height, pitch : float, optional
        The camera's height above the floor (metres) and downward tilt (radians). When
        either is missing, both come from the ground-plane fit of each pair.
    roll : float
        With them, the camera's turn about its optical axis, radians (as
        :func:`stereors.ground.ground_from_pose`).
    resolution : float
        Cell side, metres.
    max_range : float
        Farthest point mapped, horizontal metres (depth error grows as z^2 / (f B)).
    matcher : str
        A name from :data:`stereors.matchers.MATCHERS`. The default ``"cv2_sgbm"`` (block 5)
        is the one that meets the table test (>= 90 % of a tabletop the LIDAR misses, <= 2 %
        false cells); ``"sad"`` with block 11 reaches 81 % and 1.7 % (worst of seeds 0-4).
    num_disparities, block_size : int
        Matcher search range and window.
    speckle_size, speckle_range : int, float
        Blobs of at most ``speckle_size`` pixels whose disparity differs from their
        surroundings (neighbours within ``speckle_range`` pixels of each other) are dropped
        from both views before the left-right check: the patches a matcher carries from a
        near edge onto the background, which would project to obstacles in free space.
        ``speckle_size=0`` turns it off.
    lr_check : float or None
        Left-right consistency tolerance, pixels: disparities the right view's disparity does
        not confirm are dropped (they are occlusions and mismatches, which otherwise project
        to streaks along the viewing rays). ``None`` skips the check (one matcher run
        instead of two).
    bilateral : bool
        Bilateral pre-smoothing of both images (seed 002's recommendation; off by default).
    wls : bool
        WLS post-filter of the disparity guided by the left image (off by default).
    low, high : float
        Thresholds of the residual rule on measured - floor disparity, pixels.
    min_height, max_height, min_points, free_rays :
        As in :func:`occupancy_from_stereo`.
    closing : int
        Cells of morphological closing applied to the occupied cells (0 = none): joins the
        sparse rows of points a far, flat surface (a tabletop) projects to.
    overhangs : bool
        Also mark the cells under surfaces seen from below (the underside of a tabletop above
        the camera), joining the points measured on them along each image column
        (:func:`stereors.overhang.overhang_cells`): at a grazing angle they are too sparse,
        and on a uniform underside too few, to fill the cells on their own.
    """

    def __init__(
        self,
        rig: StereoRig,
        *,
        camera_height: float | None = None,
        pitch: float | None = None,
        roll: float = 0.0,
        resolution: float = 0.05,
        max_range: float = 3.0,
        matcher: str = "cv2_sgbm",
        num_disparities: int = 48,
        block_size: int = 5,
        lr_check: float | None = 1.0,
        speckle_size: int = 100,
        speckle_range: float = 1.0,
        bilateral: bool = False,
        wls: bool = False,
        low: float = 1.0,
        high: float = math.inf,
        min_height: float = 0.05,
        max_height: float = 2.0,
        min_points: int = 6,
        free_rays: bool = False,
        closing: int = 3,
        overhangs: bool = False,
    ) -> None:
        if not isinstance(rig, StereoRig):
            raise TypeError(f"rig must be a StereoRig, got {type(rig).__name__}")
        self.rig = rig
        self._fixed_ground = None
        if camera_height is not None and pitch is not None:
            self._fixed_ground = ground_from_pose(rig, camera_height, pitch, roll)
        elif camera_height is not None or pitch is not None:
            raise ValueError("give both camera_height and pitch, or neither (then both come from the ground fit)")
        self.resolution = positive_finite(resolution, "resolution")
        self.max_range = positive_finite(max_range, "max_range")
        self._match = get_matcher(matcher)
        self.num_disparities = positive_int(num_disparities, "num_disparities")
        self.block_size = odd_block(block_size, "block_size", maximum=255)
        self.lr_check = None if lr_check is None else positive_finite(lr_check, "lr_check")
        if isinstance(speckle_size, bool) or not isinstance(speckle_size, int) or speckle_size < 0:
            raise ValueError(f"speckle_size must be an integer >= 0 (pixels), got {speckle_size!r}")
        self.speckle_size = speckle_size
        self.speckle_range = positive_finite(speckle_range, "speckle_range")
        self.bilateral = flag(bilateral, "bilateral")
        self.wls = flag(wls, "wls")
        self.low, self.high = real(low, "low"), real(high, "high")
        if math.isnan(self.low) or math.isnan(self.high) or self.high < self.low:
            raise ValueError(f"high must be >= low = {self.low}, got {self.high}")
        self.min_height, self.max_height = real(min_height, "min_height"), real(max_height, "max_height")
        if not self.min_height < self.max_height:
            raise ValueError(f"max_height must be above min_height = {self.min_height}, got {self.max_height}")
        self.min_points = positive_int(min_points, "min_points")
        self.free_rays = flag(free_rays, "free_rays")
        c = closing if not isinstance(closing, bool) else None
        if c is None or not isinstance(c, int) or c < 0:
            raise ValueError(f"closing must be an integer >= 0 (cells), got {closing!r}")
        self.closing = c
        self.overhangs = flag(overhangs, "overhangs")

    def _matched(self, left: np.ndarray, right: np.ndarray, n: int, b: int) -> np.ndarray:
        d = self._match(left, right, n, b)
        return drop_speckles(d, self.speckle_size, self.speckle_range) if self.speckle_size else d

    def compute_all(
        self, left: np.ndarray, right: np.ndarray, *, like: OccupancyGrid | None = None,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> StereoOccupancy:
        """The grid with its disparity, labels and ground fit (``like`` and ``pose`` as in
        :func:`occupancy_from_stereo`). When no ground is found and no pose was given, the
        grid is all unknown and ``ground.reason`` says why."""
        from .ged import _gray

        lg, rg = _gray(left, "left"), _gray(right, "right")
        if lg.shape != (self.rig.height, self.rig.width):
            raise ValueError(f"left must be {self.rig.width}x{self.rig.height} like the rig, got {lg.shape[1]}x{lg.shape[0]}")
        if rg.shape != lg.shape:
            raise ValueError(f"left and right must have the same size, got {lg.shape} and {rg.shape}")
        if self.bilateral:
            lg, rg = bilateral_smooth(lg), bilateral_smooth(rg)
        disparity = self._matched(lg, rg, self.num_disparities, self.block_size)
        if self.lr_check is not None:
            other = right_disparity(self._matched, lg, rg, self.num_disparities, self.block_size)
            disparity = left_right_check(disparity, other, self.lr_check)
        if self.wls:
            disparity = wls_filter(disparity, lg)
        if self._fixed_ground is not None:
            fit = GroundFit(True, self._fixed_ground, "camera height and pitch given", 0)
        else:
            fit = fit_ground_plane(disparity, self.rig)
        if fit.plane is None:
            empty = occupancy_from_stereo(np.zeros(disparity.shape, np.uint8), disparity, ground_from_pose(self.rig, 1.0, 0.0),
                                          resolution=self.resolution, max_range=self.max_range, like=like, pose=pose)
            return StereoOccupancy(empty, disparity, np.zeros(disparity.shape, np.uint8), fit)
        labels = fit.plane.classify(disparity, low=self.low, high=self.high)
        grid = occupancy_from_stereo(
            labels, disparity, fit.plane, resolution=self.resolution, max_range=self.max_range,
            min_height=self.min_height, max_height=self.max_height, min_points=self.min_points,
            free_rays=self.free_rays, like=like, pose=pose,
        )
        if self.overhangs:
            under = overhang_cells(labels, disparity, fit.plane, origin=grid.origin, resolution=grid.resolution,
                                   shape=grid.shape, pose=pose, min_height=self.min_height, max_height=self.max_height,
                                   max_range=self.max_range)
            grid = OccupancyGrid(np.where(under, np.int8(100), grid.data), grid.resolution, grid.origin, grid.frame)
        if self.closing:
            k = 2 * self.closing + 1
            occ = cv2.morphologyEx((grid.data == 100).astype(np.uint8), cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
            grid = OccupancyGrid(np.where(occ > 0, np.int8(100), grid.data), grid.resolution, grid.origin, grid.frame)
        return StereoOccupancy(grid, disparity, labels, fit)

    def compute(self, left: np.ndarray, right: np.ndarray, **kwargs: Any) -> OccupancyGrid:
        """The occupancy grid of one pair (see :meth:`compute_all`)."""
        return self.compute_all(left, right, **kwargs).grid
