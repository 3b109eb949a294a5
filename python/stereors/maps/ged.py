"""The grid-edge-depth (GED) obstacle map.

The steps, in the paper's order: histogram equalisation, gray, rectification (when given a
calibration), disparity (SAD by default), depth Z = f B / d, Sobel edges of the reference
image, edge-depth substitution (depth on edge pixels, ``far`` elsewhere), and the rows x cols
grid of per-cell minimum depth: the nearest obstacle edge in each cell. Depths in metres.

References
----------
.. [1] "Grid-Edge-Depth Map Building Employing SAD with Sobel Edge Detector" (the GED map: SAD
   matching, Sobel edges, edge-depth substitution, the 5 x 5 grid of minimum depth).
.. [2] J. Vyroubalová, "LIDAR and stereo camera data fusion in mobile robot mapping" (the
   optional ground plane, bilateral pre-smoothing and WLS post-filter).
.. [3] D. Min et al., "Fast Global Image Smoothing Based on Weighted Least Squares", IEEE
   Transactions on Image Processing, 2014 (the WLS solver).
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from .. import _core
from .._io import write_image
from ..calibration import Rectifier, StereoCalibration
from ..errors import boundary
from ..kernels.depth import disparity_to_depth
from ..kernels.edges import sobel_edges
from ..kernels.gray import gray_u8
from ..kernels.grid import edge_depth, grid_reduce
from ..kernels.smoothing import bilateral_smooth, wls_filter
from ..kernels.validate import flag, integer, odd_block, positive_finite, positive_int, real
from ..matching.registry import build_matcher, drop_speckles, left_right_check, resolve_matcher, right_disparity
from ..rig import StereoRig
from .ged_cells import cell_low_percentile, search_reach
from .ged_filters import epipolar_texture, face_tops, obstacle_feet, supported_edges
from .ged_outline import rematch_outline
from .ground import FREE, OBSTACLE, GroundFit, GroundPlane, fit_ground_plane, ground_from_pose

__all__ = ["GEDConfig", "GEDMapper", "GEDMap"]

# Disparity agreement between an obstacle's foot and the face above it, pixels.
_FOOT_TOLERANCE = 0.5
# Least rise above the floor's disparity of an obstacle's foot, pixels.
_FOOT_MARGIN = 0.25
# Rise beyond the floor's margin of a face whose outline may take its disparity, pixels: a
# patch of floor measured just over the margin near an obstacle is no face.
_FACE_MARGIN = 1.0
# Largest epipolar texture (mean |horizontal gradient|, grey levels per pixel) of a face whose
# outline may take its disparity: a textured face measures its own outline (random rooms'
# nearly uniform faces read 1-6, the ready-made living room's textured ones 7-30).
_FACE_TEXTURE = 11.0


@dataclass(frozen=True, eq=False)
class GEDMap:
    """A grid-edge-depth map and the images it was made from.

    Attributes
    ----------
    min_depth : numpy.ndarray
        float64 (rows, cols): per cell, the nearest edge depth in metres, ``far`` where no
        edge nearer than ``far`` was found.
    occupied : numpy.ndarray
        bool (rows, cols): the cell holds an obstacle edge nearer than ``far``.
    edge_depth, disparity, depth : numpy.ndarray
        float32 (H, W) images of the reference view: edge-depth (metres, ``far`` off edges),
        disparity (pixels, NaN invalid), depth (metres, inf invalid).
    edges : numpy.ndarray
        bool (H, W) Sobel edges of the reference image.
    image : numpy.ndarray
        uint8 (H, W) the rectified, equalised reference image.
    far : float
        The "nothing found" value, metres.
    coverage : numpy.ndarray
        float64 (rows, cols): fraction of the cell's pixels with a valid disparity.
    measured : numpy.ndarray
        bool (rows, cols): the matcher's search reaches at least half of the cell (not the
        ``num_disparities + block_size // 2`` image columns on the side of the reference view
        that the other camera cannot see, :func:`stereors.maps.ged_cells.search_reach`). An
        unmeasured cell is blind: ``far`` there says nothing. A measured cell's ``far`` means
        no edge depth survived the matching and its filters.
    ground : GroundFit or None
        The ground-plane fit when the mapper removes the floor, else None.
    """

    min_depth: np.ndarray
    occupied: np.ndarray
    edge_depth: np.ndarray
    disparity: np.ndarray
    depth: np.ndarray
    edges: np.ndarray
    image: np.ndarray
    far: float
    coverage: np.ndarray
    measured: np.ndarray
    ground: GroundFit | None = None

    def plot(self, path: str | os.PathLike[str] | None = None) -> np.ndarray:
        """The grid over the reference image with the distance written in each cell, a colour
        bar in metres and unmeasured cells hatched (BGR, :func:`stereors.figures.ged_picture`);
        written to ``path`` atomically when given."""
        from ..figures import ged_picture

        img = ged_picture(self)
        if path is not None:
            write_image(path, img)
        return img


def _outline_disparity(disparity: np.ndarray, edges: np.ndarray, radius: int) -> np.ndarray:
    """``disparity`` with each edge pixel's value replaced by the largest valid one within
    ``radius`` pixels (a square window); NaN stays NaN where the window holds no value."""
    k = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    nearest = cv2.dilate(np.nan_to_num(disparity, nan=-1.0), k)
    out = disparity.copy()
    out[edges] = np.where(nearest[edges] >= 0, nearest[edges], np.nan)
    return out


@dataclass(frozen=True)
class GEDConfig:
    """The settings of :class:`GEDMapper` (see its Parameters), validated when made. Frozen:
    ``dataclasses.replace(config, name=value)`` makes a changed copy."""

    num_disparities: int = 48
    block_size: int = 5
    rows: int = 5
    cols: int = 5
    far: float = 5.0
    equalize: bool = True
    reference: str = "right"
    matcher: str = "stereors_sgbm"
    min_edge_pixels: int = 3
    cell_percentile: float = 1.0
    speckle_size: int = 100
    speckle_range: float = 1.0
    edge_threshold: float | None = 0.02
    ground: str | GroundPlane = "keep"
    ground_tolerance: float = 1.5
    lr_check: float | None = 1.0
    bilateral: bool = False
    wls: bool = False
    outline_radius: int = 0
    edge_texture: float | None = None
    foot_rows: int = 15
    support_radius: int = 0
    shiftable_jump: float | None = None
    top_rows: int = 0

    def __post_init__(self) -> None:
        (
            num_disparities,
            block_size,
            rows,
            cols,
            far,
            equalize,
            reference,
            matcher,
            min_edge_pixels,
            cell_percentile,
            speckle_size,
            speckle_range,
            edge_threshold,
            ground,
            ground_tolerance,
            lr_check,
            bilateral,
            wls,
            outline_radius,
        ) = (
            self.num_disparities,
            self.block_size,
            self.rows,
            self.cols,
            self.far,
            self.equalize,
            self.reference,
            self.matcher,
            self.min_edge_pixels,
            self.cell_percentile,
            self.speckle_size,
            self.speckle_range,
            self.edge_threshold,
            self.ground,
            self.ground_tolerance,
            self.lr_check,
            self.bilateral,
            self.wls,
            self.outline_radius,
        )
        object.__setattr__(self, "num_disparities", positive_int(num_disparities, "num_disparities"))
        object.__setattr__(self, "block_size", odd_block(block_size, "block_size", maximum=255))
        object.__setattr__(self, "rows", positive_int(rows, "rows"))
        object.__setattr__(self, "cols", positive_int(cols, "cols"))
        object.__setattr__(self, "far", positive_finite(far, "far"))
        object.__setattr__(self, "equalize", flag(equalize, "equalize"))
        if reference not in ("right", "left"):
            raise ValueError(f"reference must be 'right' or 'left', got {reference!r}")
        object.__setattr__(self, "reference", reference)
        object.__setattr__(self, "matcher", "stereors_sgbm" if matcher is None else matcher)
        resolve_matcher(self.matcher)  # an unknown name or object fails here, not at the first frame
        object.__setattr__(self, "min_edge_pixels", positive_int(min_edge_pixels, "min_edge_pixels"))
        object.__setattr__(self, "cell_percentile", real(cell_percentile, "cell_percentile"))
        if not 0 <= self.cell_percentile <= 100:
            raise ValueError(f"cell_percentile must be from 0 to 100, got {self.cell_percentile}")
        object.__setattr__(self, "speckle_size", integer(speckle_size, "speckle_size"))
        if self.speckle_size < 0:
            raise ValueError(f"speckle_size must be >= 0 pixels, got {self.speckle_size}")
        object.__setattr__(self, "speckle_range", positive_finite(speckle_range, "speckle_range"))
        if edge_threshold is not None:
            t = positive_finite(edge_threshold, "edge_threshold") if edge_threshold != 0 else 0.0
            object.__setattr__(self, "edge_threshold", t)
        else:
            object.__setattr__(self, "edge_threshold", None)
        if not isinstance(ground, GroundPlane) and ground not in ("keep", "remove"):
            raise ValueError(f"ground must be 'keep', 'remove' or a GroundPlane, got {ground!r}")
        object.__setattr__(self, "ground", ground)
        object.__setattr__(self, "ground_tolerance", positive_finite(ground_tolerance, "ground_tolerance"))
        object.__setattr__(self, "lr_check", None if lr_check is None else positive_finite(lr_check, "lr_check"))
        object.__setattr__(self, "bilateral", flag(bilateral, "bilateral"))
        object.__setattr__(self, "wls", flag(wls, "wls"))
        if isinstance(outline_radius, bool) or not isinstance(outline_radius, int) or outline_radius < 0:
            raise ValueError(f"outline_radius must be an integer >= 0 (pixels), got {outline_radius!r}")
        object.__setattr__(self, "outline_radius", outline_radius)
        for name in ("foot_rows", "support_radius", "top_rows"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be an integer >= 0 (pixels), got {value!r}")
        if self.shiftable_jump is not None:
            object.__setattr__(self, "shiftable_jump", positive_finite(self.shiftable_jump, "shiftable_jump"))
        if self.edge_texture is not None:
            t = positive_finite(self.edge_texture, "edge_texture") if self.edge_texture != 0 else 0.0
            object.__setattr__(self, "edge_texture", t)


class GEDMapper:
    """The grid-edge-depth map of a stereo pair.

    The defaults are the settings measured best on real scenes (bench/accuracy_real.py over
    Middlebury, ETH3D and KITTI pairs): the semi-global matcher with a 5 px window, a 1 px
    left-right check, small speckles dropped, a Sobel threshold of 0.02, and the cell value a
    robust low percentile of the cell's edge depths. :meth:`as_published` gives seed 000's
    own settings (SAD 25 px, plain minimum), :meth:`for_robot` a mounted camera's with the
    floor removed.

    Parameters
    ----------
    rig : StereoRig or StereoCalibration
        A rectified rig (the pair is taken as rectified), or a calibration: then each pair is
        rectified with :class:`~stereors.Rectifier` first and its rig is used.
    config : GEDConfig, optional
        The settings below as one frozen, validated value (the defaults when omitted); any of
        them given as keywords override the config's. ``mapper.config`` holds them, and
        ``mapper.num_disparities`` etc. read them.
    num_disparities : int
        Disparities searched (the paper's 48: nearest measurable depth f B / 48).
    block_size : int
        Odd matching window side, pixels (5; the paper's SAD used 25).
    rows, cols : int
        Grid size (5 x 5).
    far : float
        Value of cells and pixels with nothing nearer, metres (the paper's 500 cm).
    equalize : bool
        Histogram-equalise both images first (the paper's first step).
    reference : {"right", "left"}
        The view whose edges are used and whose disparity map is computed. The paper takes
        the right image's edges; with ``"right"`` the disparity is computed for the right view
        (matching the mirrored pair), so its edges and depths line up pixel for pixel.
    matcher : str
        A name from :data:`stereors.matching.MATCHERS`: ``"stereors_sgbm"`` (default:
        :class:`stereors.StereoSGBM`, 3-way, P1 = 8 b^2, P2 = 32 b^2), ``"sad"`` (the paper's
        SAD, refined to sub-pixel), ``"sad_integer"`` (the paper's whole pixels),
        ``"cv2_bm"``, ``"cv2_sgbm"``, or any registered one.
    min_edge_pixels : int
        The cell value is never below the ``min_edge_pixels``-th smallest edge depth of the
        cell (3): 1 with ``cell_percentile=0`` is the paper's plain minimum; larger values
        ignore up to ``min_edge_pixels - 1`` isolated outliers (mismatched pixels) at the
        cost of reporting a cell whose obstacle shows fewer edge pixels than that as ``far``.
    cell_percentile : float
        The cell value is this percentile (0-100) of the cell's edge depths nearer than
        ``far`` (1: the nearest surface decides as long as it shows 1 % of the cell's edges),
        :func:`stereors.maps.ged_cells.cell_low_percentile`; 0 is the ``min_edge_pixels``-th
        smallest.
    speckle_size : int
        Disparity blobs of at most this many pixels (differing by at most
        ``speckle_range`` px inside) are dropped before the depths (100; 0 keeps them):
        small islands of a wrong disparity, :func:`stereors.matching.drop_speckles`.
    speckle_range : float
        Largest disparity step inside one blob, pixels (1).
    edge_threshold : float, optional
        Sobel threshold in MATLAB's units (0.02, so the faint texture of a surface counts, not
        only its outline; ``None``: MATLAB's automatic one, the paper's).
    ground : {"keep", "remove"} or GroundPlane
        ``"keep"`` (the paper): every edge counts, the floor's texture included. ``"remove"``:
        fit the ground plane to the disparity (Vyroubalová, :func:`stereors.maps.ground.fit_ground_plane`)
        and drop edge pixels within ``ground_tolerance`` pixels of the floor's disparity, so
        a textured floor is not reported as an obstacle; when no ground is found every edge
        is kept and ``GEDMap.ground`` says why. A :class:`~stereors.maps.ground.GroundPlane`
        (e.g. :func:`stereors.maps.stereo_occupancy.ground_from_pose` of the camera's mounting
        height and pitch) removes the floor with that plane instead of fitting one.
    ground_tolerance : float
        Disparity margin above the floor plane still counted as floor, pixels.
    bilateral : bool
        Bilateral pre-smoothing (Tomasi and Manduchi) of both images before matching (off, as in the paper).
    wls : bool
        Edge-aware WLS post-filter (Min et al.) of the disparity, guided by the reference image
        (off, as in the paper); it fills holes, so cells become "measured" where it reaches.
    lr_check : float, optional
        Left-right consistency tolerance, pixels (1; ``None``, the paper: no check). With it the
        other view's disparity is computed too and reference disparities it does not confirm
        are dropped: mismatches and the pixels a wide window drags across a depth edge,
        which otherwise become the minimum of a cell (the GED takes the nearest value).
    outline_radius : int
        Pixels (0: off, the paper). An edge pixel takes the largest disparity (the nearest
        surface) within this many pixels: an obstacle's outline belongs to the obstacle, the
        nearer side, but a matching window centred on it sees the background's texture as
        well and, where the obstacle's face is nearly uniform, returns the background's
        disparity (the window "fattens" the background over the outline).
    edge_texture : float, optional
        Grey levels per pixel (``None``: off). An edge pixel counts only where the mean
        horizontal gradient over the matching window (:func:`stereors.maps.ged_filters.epipolar_texture`)
        reaches this: a stereo matcher shifts along the rows, so a window with no change
        along them has no disparity of its own.
    foot_rows : int
        Rows (15; 0: off). Only with the floor removed (``ground``): an edge pixel the floor
        test calls floor is kept when it lies at least 0.25 px of disparity above the floor and at least a third
        of the ``foot_rows`` pixels above it are obstacle pixels within 0.5 px of its
        disparity (:func:`stereors.maps.ged_filters.obstacle_feet`): the base of an obstacle
        standing on the floor has nearly the floor's disparity, and a cell that holds only
        that base would otherwise read ``far``. The 0.25 px keeps the floor just below the
        foot of a wall out.
    support_radius : int
        Pixels (0: off). When set, an edge depth counts only with at least
        ``min_edge_pixels`` edge pixels within ``speckle_range`` of its disparity in the
        square window of this radius (:func:`stereors.maps.ged_filters.supported_edges`),
        and the cell value is then taken over the supported pixels alone: support counted
        around each pixel, not inside the cell, so a sliver of an obstacle counts.
    shiftable_jump : float, optional
        Pixels (``None``: off). Edge pixels whose matching window holds valid disparities
        spanning more than this, or that have none themselves while their window has some,
        are matched again with shiftable windows (the least SAD of nine windows holding the
        pixel at their centre, corners and sides, Bobick and Intille / Fusiello et al.,
        :func:`stereors.maps.ged_outline.rematch_outline`), so the window that lies on the
        pixel's own side of the outline decides. With :meth:`for_robot` and 6 px, on random
        rooms (seeds 0-99) the mean cell error fell from 5.8 to 3.5 cm, the share within 5 %
        rose from 95.8 to 96.2 % and the cells off by more than 20 % fell from 9 to 4, but on
        the held-out seeds 1000-1049 the mean rose from 3.11 to 3.19 cm, the share within 5 %
        fell from 94.9 to 94.4 % and the empty cells reading ``far`` from 98.2 to 96.8 %, so
        it is not a default; on a uniform face the windows that hold no outline have flat
        costs and the outline's own windows hold the other surface too.
    top_rows : int
        Pixels (0: off). Going up each column from a face at least 2 px above the floor's
        disparity (any valid disparity when the floor is kept) that rises over 3 pixels of
        little texture along the rows (mean absolute horizontal gradient below 11 grey levels
        over the matching window just below, :func:`stereors.maps.ged_filters.epipolar_texture`), the
        first run of edge pixels within this many pixels above its topmost measured pixel
        is its upper outline and takes its disparity where it reads more than
        ``speckle_range`` px farther or nothing (:func:`stereors.maps.ged_filters.face_tops`):
        at the top of a nearly uniform face the matching window is won by the textured
        background above, so the face's top rows read the background, and a cell that holds
        only those rows read the wall behind.

    Examples
    --------
    >>> from stereors import synthetic
    >>> frame = synthetic.room_with_obstacles()
    >>> ged = GEDMapper(frame.rig).compute(frame.left, frame.right)
    >>> ged.min_depth.shape, bool(ged.occupied.any())
    ((5, 5), True)
    """

    Config = GEDConfig  # the settings' type: GEDMapper.Config(num_disparities=64)

    def __init__(self, rig: StereoRig | StereoCalibration, config: GEDConfig | None = None, **options: Any) -> None:
        # The settings live in one frozen GEDConfig; keywords override the given config's.
        config = GEDConfig() if config is None else config
        if not isinstance(config, GEDConfig):
            raise TypeError(f"config must be a GEDConfig, got {type(config).__name__}")
        object.__setattr__(self, "config", dataclasses.replace(config, **options) if options else config)
        if isinstance(rig, StereoCalibration):
            self._rectifier: Rectifier | None = Rectifier(rig)
            self.rig = rig.rig
        elif isinstance(rig, StereoRig):
            self._rectifier = None
            self.rig = rig
        else:
            raise TypeError(f"rig must be a StereoRig or a StereoCalibration, got {type(rig).__name__}")

    def __getattr__(self, name: str) -> Any:
        # The settings read as attributes (mapper.num_disparities), from the config.
        config = self.__dict__.get("config")
        if config is not None and name in type(config).__dataclass_fields__:
            return getattr(config, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        if name in GEDConfig.__dataclass_fields__:
            raise AttributeError(
                f"{name} is a setting of the frozen GEDConfig: make the mapper with "
                f"GEDMapper(rig, config=dataclasses.replace(mapper.config, {name}=...))"
            )
        object.__setattr__(self, name, value)

    @classmethod
    def as_published(cls, rig: StereoRig | StereoCalibration, **options: Any) -> GEDMapper:
        """Seed 000's GED exactly as published: SAD over 48 disparities with a 25 px block
        (refined to sub-pixel), no left-right check, no speckle filter, MATLAB's automatic
        Sobel threshold, the plain per-cell minimum of the edge depths. ``options`` override any of them."""
        settings: dict[str, Any] = dict(
            matcher="sad",
            block_size=25,
            lr_check=None,
            speckle_size=0,
            cell_percentile=0.0,
            min_edge_pixels=1,
            edge_threshold=None,
        )
        settings.update(options)
        return cls(rig, **settings)

    @classmethod
    def for_robot(
        cls,
        rig: StereoRig | StereoCalibration,
        *,
        camera_height: float,
        pitch: float,
        roll: float = 0.0,
        **options: Any,
    ) -> GEDMapper:
        """GED settings for a robot that knows how its camera is mounted.

        The floor is removed with the plane of a camera ``camera_height`` metres above it
        (the left optical centre), tilted down by ``pitch`` radians and turned by ``roll``
        radians about the optical axis, edge pixels within 1 px of the floor's disparity
        dropped; disparity from ``"sgbm_unique"`` (cv2.StereoSGBM, 8 paths, block 9,
        uniqueness 15) with a 1 px left-right check: its window drags a depth edge's
        background over a nearly uniform obstacle face far less than SAD's 25 px one, its
        path costs carry the outline's disparity into the face, and the uniqueness check
        drops the face pixels whose winner sensor noise chose; a Sobel threshold of 0.02
        (the faint texture of a face counts, not only its outline); an edge depth counts
        when 3 edge pixels within 1 px of its disparity lie within 3 px of it
        (``support_radius=3``, :func:`stereors.maps.ged_filters.supported_edges`), and the
        cell value is the nearest supported one, so a cell that holds only a sliver of an
        obstacle's outline reads the obstacle (on random rooms, seeds 0-199: the share of
        cells within 5 % rose from 93.8 to 95.8 %, the mean error fell from 7.2 to 4.9 cm);
        the feet of obstacles kept (``foot_rows=15``: an edge pixel within 1 px of the
        floor's disparity but at least 0.25 px above it, with the obstacle's face rising
        above it at the same disparity, is the obstacle's base, which the floor test alone
        removes, so a cell holding only an obstacle's base read ``far``; on random rooms,
        seeds 0-49, the mean cell error fell from 17.0 to 9.8 cm, the empty cells read
        ``far`` in 98.7 % of cases against 99.1 %; without the 0.25 px the error falls to
        6.1 cm but the floor at the foot of a wall fills 94.6 % only); the upper outline of
        a face given the face's disparity when the background won the matching window there
        (``top_rows=3``, :func:`stereors.maps.ged_filters.face_tops`, faces of little
        texture only: on random rooms, seeds 0-49 and 100-149, the mean cell error fell from
        5.7 and 4.2 to 3.0 and 2.8 cm, the share within 5 % rose from 94.8 and 93.6 to 96.2
        and 95.7 %, the cells off by more than 20 % fell from 5 and 4 to 1 and 1, the empty
        cells reading ``far`` unchanged; on textured faces too it reached 1.9 cm on seeds
        0-49 but read an obstacle's top into the cell above on the ready-made living room).
        Chosen on random
        rooms (:func:`stereors.synthetic.random_room`, seeds 0-49; the window, the
        uniqueness and the support on seeds 0-199) against SAD and cv2's 3-way SGBM, keeping
        the accuracy bar on the ready-made living room (``outline_radius=1`` lowers the mean
        error on random rooms but reads a neighbouring obstacle's depth into a cell there);
        examples/ged_accuracy.py prints the figures on held-out seeds. A registered dense
        matcher can be passed as ``matcher`` (with its ``block_size``); ``"dense"`` is worse
        here (on the held-out rooms 74.5 % of the cells within 5 %, against 94.9 %).
        ``options`` override any of them.
        """
        plain_rig = rig.rig if isinstance(rig, StereoCalibration) else rig
        settings: dict[str, Any] = dict(
            ground=ground_from_pose(plain_rig, camera_height, pitch, roll),
            ground_tolerance=1.0,
            lr_check=1.0,
            edge_threshold=0.02,
            min_edge_pixels=3,
            # Uniqueness 15 and a 9 px window: on a nearly uniform face sensor noise picks
            # the winner of a small window, and the cell minimum takes the nearest outlier.
            matcher="sgbm_unique",
            block_size=9,
            # the 3rd-smallest edge depth and no speckle filter: what the random rooms were tuned with
            cell_percentile=0.0,
            speckle_size=0,
            # support counted around each pixel: a cell holding a sliver of an obstacle reads it
            support_radius=3,
            # the upper outline of a face that its background won: the face's disparity
            top_rows=3,
        )
        settings.update(options)
        return cls(rig, **settings)

    def _disparity(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        n, b = self.num_disparities, self.block_size
        match = build_matcher(self.matcher, n, b)
        d_left = match(left, right) if self.reference == "left" or self.lr_check else None
        d_right = right_disparity(match, left, right) if self.reference == "right" or self.lr_check else None
        if self.lr_check is None:
            return d_left if self.reference == "left" else d_right  # type: ignore[return-value]
        assert d_left is not None and d_right is not None
        if self.reference == "left":
            return left_right_check(d_left, d_right, self.lr_check)
        # The right view's check is the left view's check of the mirrored pair.
        mirrored = left_right_check(
            np.ascontiguousarray(d_right[:, ::-1]), np.ascontiguousarray(d_left[:, ::-1]), self.lr_check
        )
        return np.ascontiguousarray(mirrored[:, ::-1])

    @boundary("GEDMapper.compute")
    def compute(self, left: np.ndarray, right: np.ndarray) -> GEDMap:
        """The GED map of one pair (uint8 gray or BGR images of the rig's size).

        Raises TypeError / ValueError naming ``left`` or ``right`` for wrong images.
        """
        left_g, right_g = gray_u8(left, "left"), gray_u8(right, "right")
        if self._rectifier is None and left_g.shape != (self.rig.height, self.rig.width):
            raise ValueError(
                f"left must be {self.rig.width}x{self.rig.height} like the rig, got {left_g.shape[1]}x{left_g.shape[0]}"
            )
        if right_g.shape != left_g.shape:
            raise ValueError(f"left and right must have the same size, got {left_g.shape} and {right_g.shape}")
        if self.equalize:
            left_g, right_g = cv2.equalizeHist(left_g), cv2.equalizeHist(right_g)
        if self._rectifier is not None:
            left_g, right_g = self._rectifier.rectify(left_g, right_g)
        if self.block_size > min(left_g.shape):
            raise ValueError(f"block_size {self.block_size} does not fit in images of shape {left_g.shape}")
        reference = right_g if self.reference == "right" else left_g
        if self.bilateral:
            left_g, right_g = bilateral_smooth(left_g), bilateral_smooth(right_g)
        disparity = self._disparity(left_g, right_g)
        if self.speckle_size > 0:
            disparity = drop_speckles(disparity, self.speckle_size, self.speckle_range)
        if self.wls:
            disparity = wls_filter(disparity, reference)
        edges = sobel_edges(reference, threshold=self.edge_threshold)
        if self.edge_texture:
            edges &= epipolar_texture(reference, self.block_size) >= self.edge_texture
        # The disparity the edges read: re-matched with shiftable windows at a jump, the
        # outline's nearer side where asked.
        at_edges = disparity
        if self.shiftable_jump is not None:
            at_edges = rematch_outline(
                left_g,
                right_g,
                disparity,
                edges,
                reference=self.reference,
                block_size=self.block_size,
                num_disparities=self.num_disparities,
                jump=self.shiftable_jump,
            )
        if self.outline_radius:
            at_edges = _outline_disparity(at_edges, edges, self.outline_radius)
        ground_fit = None
        if isinstance(self.ground, GroundPlane):
            ground_fit = GroundFit(True, self.ground, "given", 0)
        elif self.ground == "remove":
            ground_fit = fit_ground_plane(disparity, self.rig)
        if self.top_rows:
            # The upper outline of a face the window read as its background: the face's own.
            if ground_fit is not None and ground_fit.plane is not None:
                face = ground_fit.plane.classify(at_edges, low=self.ground_tolerance + _FACE_MARGIN) >= OBSTACLE
            else:
                face = np.isfinite(at_edges)
            # Only a smooth face loses its top to the background: texture measured in the
            # window just below each pixel, inside the face.
            tex = epipolar_texture(reference, self.block_size)
            below = np.minimum(np.arange(tex.shape[0]) + self.block_size // 2 + 1, tex.shape[0] - 1)
            smooth = tex[below] < _FACE_TEXTURE
            at_edges = face_tops(at_edges, face, edges, self.top_rows, self.speckle_range, smooth)
        depth = disparity_to_depth(at_edges, self.rig)
        if ground_fit is not None:
            if ground_fit.plane is not None:
                labels = ground_fit.plane.classify(at_edges, low=self.ground_tolerance)
                above = labels != FREE
                if self.foot_rows:
                    # Under a face rising at their disparity, pixels need only _FOOT_MARGIN above
                    # the floor: an obstacle's base, not the floor at the foot of a wall.
                    lifted = ground_fit.plane.classify(at_edges, low=_FOOT_MARGIN) != FREE
                    feet = obstacle_feet(
                        at_edges, labels >= OBSTACLE, self.foot_rows, _FOOT_TOLERANCE, max(1, self.foot_rows // 3)
                    )
                    above |= feet & lifted
                edges = edges & above
        k = self.min_edge_pixels
        if self.support_radius:
            # Support counted around each pixel, so a sliver of an obstacle in a cell counts.
            edges = supported_edges(at_edges, edges, self.support_radius, k, self.speckle_range)
            k = 1
        ed = edge_depth(depth, edges, far=self.far)
        if self.rows > ed.shape[0] or self.cols > ed.shape[1]:
            raise ValueError(f"a {self.rows} x {self.cols} grid does not fit in images of shape {ed.shape}")
        if self.cell_percentile > 0:
            cells = cell_low_percentile(
                ed, self.rows, self.cols, percentile=self.cell_percentile, min_pixels=k, far=self.far
            )
        elif k == 1:
            cells = grid_reduce(ed, self.rows, self.cols, reduce="min")
        else:
            cells = _core.grid_kth_smallest(ed, self.rows, self.cols, k)
        cells = np.minimum(np.nan_to_num(cells, nan=self.far), self.far)
        h, w = disparity.shape
        # Pixels per cell, split as numpy.array_split does (the first cells one pixel longer).
        heights = np.full(self.rows, h // self.rows) + (np.arange(self.rows) < h % self.rows)
        widths = np.full(self.cols, w // self.cols) + (np.arange(self.cols) < w % self.cols)
        coverage = grid_reduce(disparity, self.rows, self.cols, reduce="count_finite") / np.outer(heights, widths)
        return GEDMap(
            min_depth=cells,
            occupied=cells < self.far,
            edge_depth=ed,
            disparity=disparity,
            depth=depth,
            edges=edges,
            image=reference,
            far=self.far,
            coverage=coverage,
            measured=np.broadcast_to(
                search_reach(
                    w,
                    self.cols,
                    num_disparities=self.num_disparities,
                    block_size=self.block_size,
                    reference=self.reference,
                ),
                (self.rows, self.cols),
            ).copy(),
            ground=ground_fit,
        )
