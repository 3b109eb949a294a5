"""The stereo occupancy grid: ground plane, obstacle rule, back-projection, 2D grid.

For one rectified pair: disparity (optionally bilateral pre-smoothing and the WLS
post-filter), the ground plane fitted in the disparity map (or the camera height and pitch
when given), each pixel labelled floor / obstacle by the residual rule (equation 11), the
obstacle pixels back-projected (z = f B / d, x = (u - cx) z / f, y = (v - cy) z / f) into the
robot frame (x forward, y left, z up, origin on the floor below the left camera) and counted
into a 2D grid: occupied where enough points between ``min_height`` and ``max_height`` fall,
unknown elsewhere (the paper's two values), or free along the rays to floor pixels with
``free_rays``. Metres and radians throughout.

References
----------
.. [1] J. Vyroubalová, "LIDAR and stereo camera data fusion in mobile robot mapping" (the
   ground plane in the disparity map, the obstacle rule, back-projection, the 2D grid).
.. [2] C. Tomasi and R. Manduchi, "Bilateral Filtering for Gray and Color Images", ICCV 1998.
.. [3] D. Min et al., "Fast Global Image Smoothing Based on Weighted Least Squares", IEEE
   Transactions on Image Processing, 2014.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from ..errors import boundary
from ..kernels.gray import gray_u8
from ..kernels.smoothing import bilateral_smooth, wls_filter
from ..kernels.validate import flag, odd_block, positive_finite, positive_int, real
from ..matching.registry import build_matcher, drop_speckles, left_right_check, resolve_matcher, right_disparity
from ..rig import StereoRig
from .depth_tails import depth_tail_pixels, mixed_pixels
from .ground import FREE, GroundFit, fit_ground_plane, ground_from_pose
from .occupancy import OccupancyGrid, occupancy_from_stereo
from .overhang import overhang_cells
from .underside_runs import underside_run_cells
from .uniform_bands import uniform_band_disparity

__all__ = [
    "StereoOccupancyConfig",
    "StereoOccupancyMapper",
    "StereoOccupancy",
    "occupancy_from_stereo",
    "ground_from_pose",
]


# Share of the image, from the bottom, the ground fit falls back on when the lower half holds
# no floor plane.
_FLOOR_ROWS_FALLBACK = 0.25


@dataclass(frozen=True, eq=False)
class StereoOccupancy:
    """What :meth:`StereoOccupancyMapper.compute` made: the grid and its intermediate steps."""

    grid: OccupancyGrid
    disparity: np.ndarray
    labels: np.ndarray
    ground: GroundFit


@dataclass(frozen=True)
class StereoOccupancyConfig:
    """The settings of :class:`StereoOccupancyMapper` (see its Parameters), validated when made. Frozen:
    ``dataclasses.replace(config, name=value)`` makes a changed copy."""

    resolution: float = 0.05
    max_range: float = 3.0
    matcher: str = "cv2_sgbm"
    num_disparities: int = 48
    block_size: int = 5
    lr_check: float | None = 1.0
    speckle_size: int = 100
    speckle_range: float = 1.0
    bilateral: bool = False
    wls: bool = False
    low: float = 1.0
    high: float = math.inf
    min_height: float = 0.05
    max_height: float = 2.0
    min_points: int = 6
    free_rays: bool = False
    closing: int = 3
    overhangs: bool = False
    overhang_matcher: str | None = None
    depth_tails: bool = True
    edge_jump: float | None = 2.0
    underside_runs: bool = True
    uniform_bands: bool = True

    def __post_init__(self) -> None:
        (
            resolution,
            max_range,
            matcher,
            num_disparities,
            block_size,
            lr_check,
            speckle_size,
            speckle_range,
            bilateral,
            wls,
            low,
            high,
            min_height,
            max_height,
            min_points,
            free_rays,
            closing,
            overhangs,
            overhang_matcher,
            depth_tails,
            edge_jump,
            underside_runs,
            uniform_bands,
        ) = (
            self.resolution,
            self.max_range,
            self.matcher,
            self.num_disparities,
            self.block_size,
            self.lr_check,
            self.speckle_size,
            self.speckle_range,
            self.bilateral,
            self.wls,
            self.low,
            self.high,
            self.min_height,
            self.max_height,
            self.min_points,
            self.free_rays,
            self.closing,
            self.overhangs,
            self.overhang_matcher,
            self.depth_tails,
            self.edge_jump,
            self.underside_runs,
            self.uniform_bands,
        )
        object.__setattr__(self, "resolution", positive_finite(resolution, "resolution"))
        object.__setattr__(self, "max_range", positive_finite(max_range, "max_range"))
        object.__setattr__(self, "matcher", "cv2_sgbm" if matcher is None else matcher)
        resolve_matcher(self.matcher)  # an unknown name or object fails here, not at the first frame
        object.__setattr__(self, "num_disparities", positive_int(num_disparities, "num_disparities"))
        object.__setattr__(self, "block_size", odd_block(block_size, "block_size", maximum=255))
        object.__setattr__(self, "lr_check", None if lr_check is None else positive_finite(lr_check, "lr_check"))
        if isinstance(speckle_size, bool) or not isinstance(speckle_size, int) or speckle_size < 0:
            raise ValueError(f"speckle_size must be an integer >= 0 (pixels), got {speckle_size!r}")
        object.__setattr__(self, "speckle_size", speckle_size)
        object.__setattr__(self, "speckle_range", positive_finite(speckle_range, "speckle_range"))
        object.__setattr__(self, "bilateral", flag(bilateral, "bilateral"))
        object.__setattr__(self, "wls", flag(wls, "wls"))
        object.__setattr__(self, "low", real(low, "low"))
        object.__setattr__(self, "high", real(high, "high"))
        if math.isnan(self.low) or math.isnan(self.high) or self.high < self.low:
            raise ValueError(f"high must be >= low = {self.low}, got {self.high}")
        object.__setattr__(self, "min_height", real(min_height, "min_height"))
        object.__setattr__(self, "max_height", real(max_height, "max_height"))
        if not self.min_height < self.max_height:
            raise ValueError(f"max_height must be above min_height = {self.min_height}, got {self.max_height}")
        object.__setattr__(self, "min_points", positive_int(min_points, "min_points"))
        object.__setattr__(self, "free_rays", flag(free_rays, "free_rays"))
        c = closing if not isinstance(closing, bool) else None
        if c is None or not isinstance(c, int) or c < 0:
            raise ValueError(f"closing must be an integer >= 0 (cells), got {closing!r}")
        object.__setattr__(self, "closing", c)
        object.__setattr__(self, "overhangs", flag(overhangs, "overhangs"))
        if overhang_matcher is not None:
            resolve_matcher(overhang_matcher)
        object.__setattr__(self, "depth_tails", flag(depth_tails, "depth_tails"))
        object.__setattr__(self, "edge_jump", None if edge_jump is None else positive_finite(edge_jump, "edge_jump"))
        object.__setattr__(self, "underside_runs", flag(underside_runs, "underside_runs"))
        object.__setattr__(self, "uniform_bands", flag(uniform_bands, "uniform_bands"))


class StereoOccupancyMapper:
    """Vyroubalová's chain for one rectified pair: disparity -> ground plane -> obstacle rule ->
    back-projection -> occupancy grid.

    Parameters
    ----------
    rig : StereoRig
        The rectified rig.
    config : StereoOccupancyConfig, optional
        The settings below (all but the pose) as one frozen, validated value (the defaults
        when omitted); any of them given as keywords override the config's.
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
        A name from :data:`stereors.matching.MATCHERS`. The default ``"cv2_sgbm"`` (block 5)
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
        Bilateral pre-smoothing of both images (Vyroubalová's recommendation; off by default).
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
    overhang_matcher : str, optional
        A registered matcher whose disparity (speckles and left-right check as configured)
        the overhang join uses instead of ``matcher``'s. ``"dense_fast"``
        (:class:`stereors.DenseStereo`) measures far more points on a nearly uniform
        underside than cv2's SGBM: on 20 held-out random tables
        (``examples/fusion_accuracy.py``, seeds 7000-7019) it brings the tabletop share the
        fusion marks from 77 % to 88 % on average (worst table 26 % to 31 %; with the
        underside runs), at the price of more false cells (3.2 % instead of 0.9 %, above
        the 2 % bar) and a second, slower matcher run, so it is not the default; neither
        meets 90 % on average.
    depth_tails : bool
        Drop the obstacle pixels that are the depth-noise tail of a far denser surface on
        their viewing ray (:func:`stereors.maps.depth_tails.depth_tail_pixels`) before the
        grid and the overhang join: a wall just past ``max_range`` otherwise marks cells
        tenths of a metre in front of it. On by default.
    edge_jump : float or None
        In the disparity of ``overhang_matcher`` (when it is another matcher), pixels on a
        left or right outline of a nearer object are dropped when the disparities within
        two pixels along their row span more than this many pixels
        (:func:`stereors.maps.depth_tails.mixed_pixels`): a dense matcher's estimate there
        mixes the object and the background, and the point falls in the free space between
        them. ``None`` keeps them. (cv2's SGBM, left-right checked, places most outline
        pixels right: the main chain keeps them.)
    underside_runs : bool
        Also cover the cells under the rows of a surface seen from below that the matcher
        leaves unmatched or smeared: down each image column from a measured point above the
        camera (the last one before unmatched rows, or the top of a near face: a front edge),
        the rows on or behind it up to the first row seen clearly past the plane at its
        height (:func:`stereors.maps.underside_runs.underside_run_cells`, on ``matcher``'s
        disparity). A nearly uniform underside, or one seen at a grazing angle, gives the
        matcher only its front edge; the rest of the top is known from where the view passes
        under its back edge. On by default: on held-out random tables
        (``examples/fusion_accuracy.py``) it raises the tabletop share of the defaults from
        63 % to 77 % on average (worst table 18 % to 26 %), false cells 0.6 % to 0.9 %.
    uniform_bands : bool
        With ``underside_runs``, walk the columns a second time on a disparity that knows
        more of a nearly uniform surface seen from below
        (:func:`stereors.maps.uniform_bands.uniform_band_disparity`): a horizontal-baseline
        matcher measures nothing along a horizontal edge, so a uniform tabletop edge a few
        rows tall is filled with the background its window carries in. Across each flat run
        of a row between two measured ends nearer than what the matcher found inside, the
        disparity is the ends' linear interpolation (a plane's disparity is affine along a
        row), and the flat rows under a flat face, down to the first textured row, are
        unknown rather than the background. The cells of both walks are marked. On by
        default: on the tuning tables (seeds 0-59) it raises the tabletop share from 71.5 %
        to 78.2 % (0-39) and 75.6 % to 78.0 % (40-59), with false cells 1.53 % to 1.53 % and
        0.69 % to 0.73 %. The fill is a Rust kernel (about 10 ms a frame at 320x240); the
        second walk, started only near the pixels the bands changed, costs about what the
        underside runs' own walk does.
    """

    Config = StereoOccupancyConfig  # the settings' type

    def __init__(
        self,
        rig: StereoRig,
        config: StereoOccupancyConfig | None = None,
        *,
        camera_height: float | None = None,
        pitch: float | None = None,
        roll: float = 0.0,
        **options: Any,
    ) -> None:
        # The settings live in one frozen StereoOccupancyConfig; keywords override the given config's.
        config = StereoOccupancyConfig() if config is None else config
        if not isinstance(config, StereoOccupancyConfig):
            raise TypeError(f"config must be a StereoOccupancyConfig, got {type(config).__name__}")
        object.__setattr__(self, "config", dataclasses.replace(config, **options) if options else config)
        if not isinstance(rig, StereoRig):
            raise TypeError(f"rig must be a StereoRig, got {type(rig).__name__}")
        self.rig = rig
        self._fixed_ground = None
        if camera_height is not None and pitch is not None:
            self._fixed_ground = ground_from_pose(rig, camera_height, pitch, roll)
        elif camera_height is not None or pitch is not None:
            raise ValueError("give both camera_height and pitch, or neither (then both come from the ground fit)")

    def __getattr__(self, name: str) -> Any:
        # The settings read as attributes (mapper.num_disparities), from the config.
        config = self.__dict__.get("config")
        if config is not None and name in type(config).__dataclass_fields__:
            return getattr(config, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        if name in StereoOccupancyConfig.__dataclass_fields__:
            raise AttributeError(
                f"{name} is a setting of the frozen StereoOccupancyConfig: make the mapper with "
                f"StereoOccupancyMapper(rig, config=dataclasses.replace(mapper.config, {name}=...))"
            )
        object.__setattr__(self, name, value)

    def _disparity(self, matcher: Any, lg: np.ndarray, rg: np.ndarray, *, edges: bool = False) -> np.ndarray:
        """The matcher's left disparity, speckles dropped and left-right checked (as configured)."""

        def matched(left: np.ndarray, right: np.ndarray) -> np.ndarray:
            d = build_matcher(matcher, self.num_disparities, self.block_size)(left, right)
            return drop_speckles(d, self.speckle_size, self.speckle_range) if self.speckle_size else d

        disparity = matched(lg, rg)
        if self.lr_check is not None:
            disparity = left_right_check(disparity, right_disparity(matched, lg, rg), self.lr_check)
        if edges and self.edge_jump is not None:
            disparity = np.where(mixed_pixels(disparity, jump=self.edge_jump), np.float32(np.nan), disparity)
        return disparity

    @boundary("StereoOccupancyMapper.compute_all")
    def compute_all(
        self,
        left: np.ndarray,
        right: np.ndarray,
        *,
        like: OccupancyGrid | None = None,
        pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> StereoOccupancy:
        """The grid with its disparity, labels and ground fit (``like`` and ``pose`` as in
        :func:`occupancy_from_stereo`). When no ground is found and no pose was given, the
        grid is all unknown and ``ground.reason`` says why."""

        lg, rg = gray_u8(left, "left"), gray_u8(right, "right")
        if lg.shape != (self.rig.height, self.rig.width):
            raise ValueError(
                f"left must be {self.rig.width}x{self.rig.height} like the rig, got {lg.shape[1]}x{lg.shape[0]}"
            )
        if rg.shape != lg.shape:
            raise ValueError(f"left and right must have the same size, got {lg.shape} and {rg.shape}")
        if self.bilateral:
            lg, rg = bilateral_smooth(lg), bilateral_smooth(rg)
        disparity = self._disparity(self.matcher, lg, rg)
        if self.wls:
            disparity = wls_filter(disparity, lg)
        if self._fixed_ground is not None:
            fit = GroundFit(True, self._fixed_ground, "camera height and pitch given", 0)
        else:
            fit = fit_ground_plane(disparity, self.rig)
            if fit.plane is None:
                # A wall close behind a table can fill most of the lower half of the view;
                # the floor is still the bottom rows.
                low_fit = fit_ground_plane(disparity, self.rig, lower_fraction=_FLOOR_ROWS_FALLBACK)
                fit = low_fit if low_fit.plane is not None else fit
        if fit.plane is None:
            empty = occupancy_from_stereo(
                np.zeros(disparity.shape, np.uint8),
                disparity,
                ground_from_pose(self.rig, 1.0, 0.0),
                resolution=self.resolution,
                max_range=self.max_range,
                like=like,
                pose=pose,
            )
            return StereoOccupancy(empty, disparity, np.zeros(disparity.shape, np.uint8), fit)
        labels = fit.plane.classify(disparity, low=self.low, high=self.high)
        if self.depth_tails:
            labels = np.where(
                depth_tail_pixels(labels, disparity, fit.plane, max_reach=2.0 * self.max_range), np.uint8(FREE), labels
            )
        grid = occupancy_from_stereo(
            labels,
            disparity,
            fit.plane,
            resolution=self.resolution,
            max_range=self.max_range,
            min_height=self.min_height,
            max_height=self.max_height,
            min_points=self.min_points,
            free_rays=self.free_rays,
            like=like,
            pose=pose,
        )
        # The grid and limits both surface-from-below steps mark cells in.
        cells_of_grid: dict[str, Any] = {
            "origin": grid.origin,
            "resolution": grid.resolution,
            "shape": grid.shape,
            "pose": pose,
            "min_height": self.min_height,
            "max_height": self.max_height,
            "max_range": self.max_range,
        }
        if self.overhangs:
            over_d, over_labels = disparity, labels
            if self.overhang_matcher is not None and self.overhang_matcher != self.matcher:
                over_d = self._disparity(self.overhang_matcher, lg, rg, edges=True)
                over_labels = fit.plane.classify(over_d, low=self.low, high=self.high)
                if self.depth_tails:
                    tails = depth_tail_pixels(over_labels, over_d, fit.plane, max_reach=2.0 * self.max_range)
                    over_labels = np.where(tails, np.uint8(FREE), over_labels)
            under = overhang_cells(over_labels, over_d, fit.plane, **cells_of_grid)
            grid = OccupancyGrid(np.where(under, np.int8(100), grid.data), grid.resolution, grid.origin, grid.frame)
        if self.underside_runs:
            runs = underside_run_cells(labels, disparity, fit.plane, **cells_of_grid)
            if self.uniform_bands:
                runs |= self._band_runs(lg, disparity, labels, fit.plane, cells_of_grid)
            grid = OccupancyGrid(np.where(runs, np.int8(100), grid.data), grid.resolution, grid.origin, grid.frame)
        if self.closing:
            k = 2 * self.closing + 1
            occ = cv2.morphologyEx((grid.data == 100).astype(np.uint8), cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
            grid = OccupancyGrid(np.where(occ > 0, np.int8(100), grid.data), grid.resolution, grid.origin, grid.frame)
        return StereoOccupancy(grid, disparity, labels, fit)

    def _band_runs(
        self, lg: np.ndarray, disparity: np.ndarray, labels: np.ndarray, plane: Any, cells_of_grid: dict[str, Any]
    ) -> np.ndarray:
        """The underside runs again on the disparity with uniform bands filled (their ends'
        disparity) and the flat rows under them unknown; all False when no band is filled."""
        band, carried = uniform_band_disparity(
            lg,
            disparity,
            labels,
            plane,
            first_column=self.num_disparities + self.block_size // 2,
            block=self.block_size,
        )
        filled = np.isfinite(band)
        if not (filled.any() or carried.any()):
            return np.zeros(cells_of_grid["shape"], bool)
        band_d = np.where(filled, band, np.where(carried, np.float32(np.nan), disparity))
        band_labels = np.where(filled, plane.classify(band_d, low=self.low, high=self.high), labels)
        # Elsewhere the walk is the first one's: start it only near the pixels the bands
        # changed (12 rows above or below, two columns beside: a run is cut to its neighbours').
        changed = cv2.dilate((filled | carried).astype(np.uint8), np.ones((25, 5), np.uint8)) > 0
        band_labels[~changed] = FREE
        return underside_run_cells(band_labels, band_d, plane, **cells_of_grid)

    def compute(self, left: np.ndarray, right: np.ndarray, **kwargs: Any) -> OccupancyGrid:
        """The occupancy grid of one pair (see :meth:`compute_all`)."""
        return self.compute_all(left, right, **kwargs).grid
