"""Occupancy grids in the ROS convention (int8: -1 unknown, 0 free ... 100 occupied).

:class:`OccupancyGrid` holds a grid with its resolution (metres per cell) and origin (world
x, y of the corner of cell (0, 0), metres); it is built from 2D LIDAR scans
(:meth:`OccupancyGrid.from_scans`) or from a stereo pair (:mod:`stereors.maps.stereo_occupancy`),
fused by Vyroubalová's rule (:meth:`OccupancyGrid.fuse`), saved and loaded as ROS map_server
files and drawn as a picture.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .. import _core
from .._io import write_image
from ..kernels.validate import ReadOnlyArrays, array_2d, flag, positive_finite, positive_int, real, same_shape
from ..rig import StereoRig
from . import map_files as _map_io
from .ground import OBSTACLE, GroundPlane, ground_from_pose

__all__ = ["fuse_occupancy", "occupancy_from_stereo", "OccupancyGrid", "OCCUPIED", "FREE", "UNKNOWN"]

OCCUPIED, FREE, UNKNOWN = 100, 0, -1


def fuse_occupancy(
    lidar: np.ndarray,
    camera: np.ndarray,
    *,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.196,
) -> np.ndarray:
    """Fuse a LIDAR grid and a stereo-camera grid by Vyroubalová's rule (equation 12).

    Each cell of each grid is read as map_server reads a map: occupied if its probability
    (value / 100) is above ``occupied_thresh``, free if below ``free_thresh``, unknown
    otherwise and for -1. Then the camera's obstacles are added to the LIDAR map:

    * occupied (100) if the LIDAR or the camera says occupied;
    * free (0) if the LIDAR says free and the camera does not say occupied;
    * unknown (-1) otherwise — a camera "free" never frees a cell the LIDAR has not seen.

    Parameters
    ----------
    lidar, camera : numpy.ndarray
        int8 (H, W) grids of equal shape, values -1 or 0..100.
    occupied_thresh, free_thresh : float
        Probabilities in [0, 1], ``free_thresh <= occupied_thresh`` (map_server's defaults).

    Returns
    -------
    numpy.ndarray
        A new int8 (H, W) grid with values in {-1, 0, 100}.

    Examples
    --------
    >>> lidar = np.array([[0, 0, -1, 100]], dtype=np.int8)
    >>> camera = np.array([[-1, 100, -1, -1]], dtype=np.int8)
    >>> fuse_occupancy(lidar, camera)
    array([[  0, 100,  -1, 100]], dtype=int8)
    """
    lid = array_2d(lidar, "lidar", (np.int8,))
    cam = array_2d(camera, "camera", (np.int8,))
    same_shape(lid, "lidar", cam, "camera")
    occ = real(occupied_thresh, "occupied_thresh")
    free = real(free_thresh, "free_thresh")
    for name, v in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{name} must be a probability in [0, 1], got {v}")
    if free > occ:
        raise ValueError(f"free_thresh must be at most occupied_thresh = {occ}, got {free}")
    for name, g in (("lidar", lid), ("camera", cam)):
        bad = (g < -1) | (g > 100)
        if bad.any():
            raise ValueError(f"{name} values must be -1 or 0..100, got {int(g[bad][0])}")
    return _core.fuse_occupancy(lid, cam, occ, free)


# Log-odds of the inverse sensor model, chosen so one clean observation already reads as
# map_server reads a map: a return makes a cell 70 % occupied (> occupied_thresh 0.65), a pass
# 18 % (< free_thresh 0.196); clamping keeps a cell able to change its mind within a few scans.
LOG_ODDS_HIT = 0.85
LOG_ODDS_MISS = -1.5
LOG_ODDS_CLAMP = (-2.0, 3.5)


def _origin(value: Any, name: str = "origin") -> tuple[float, float]:
    if not isinstance(value, (tuple, list, np.ndarray)) or len(value) != 2:
        raise TypeError(f"{name} must be an (x, y) pair of metres, got {value!r}")
    x, y = (real(v, name) for v in value)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite, got ({x}, {y})")
    return (x, y)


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
    """Project labelled pixels into a 2D grid (the kernel is Rust: rust/src/mapping/stereo_grid.rs).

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
        d,
        lab,
        (rig.focal_px, rig.baseline, rig.cx, rig.cy),
        rot.tolist(),
        t.tolist(),
        (lo, hi),
        reach,
        grid.origin,
        res,
        grid.shape,
        k,
        flag(free_rays, "free_rays"),
    )
    return OccupancyGrid(data, res, grid.origin, grid.frame)


@dataclass(frozen=True, eq=False)
class OccupancyGrid(ReadOnlyArrays):
    """A 2D occupancy grid in the ROS OccupancyGrid convention.

    Attributes
    ----------
    data : numpy.ndarray
        int8 (rows, cols): -1 unknown, 0 free ... 100 occupied (percent). Row 0 is the lowest
        y; cell (i, j) covers x in ``origin[0] + [j, j + 1) * resolution`` and y in
        ``origin[1] + [i, i + 1) * resolution``.
    resolution : float
        Cell side, metres.
    origin : tuple of float
        World (x, y) of the outer corner of cell (0, 0), metres.
    frame : str
        Name of the frame the grid is in (``"robot"``: x forward, y left, origin on the floor
        below the left camera; ``"map"``: a fixed world frame).
    yaw : float
        map_server's origin yaw, radians, kept so a loaded map saves back unchanged (the
        cells are axis-aligned with ``frame`` whatever it is).

    Examples
    --------
    >>> g = OccupancyGrid.empty((4, 6), resolution=0.5, origin=(-1.0, -1.0))
    >>> g.world_to_cell(0.2, -0.9)
    (0, 2)
    >>> g.cell_to_world(0, 2)
    (0.25, -0.75)
    """

    data: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)
    frame: str = "map"
    yaw: float = 0.0

    def __post_init__(self) -> None:
        d = array_2d(self.data, "data", (np.int8,))
        bad = (d < -1) | (d > 100)
        if bad.any():
            raise ValueError(f"data values must be -1 or 0..100, got {int(d[bad][0])}")
        d = d.copy()
        d.setflags(write=False)
        object.__setattr__(self, "data", d)
        object.__setattr__(self, "resolution", positive_finite(self.resolution, "resolution"))
        object.__setattr__(self, "origin", _origin(self.origin))
        if not isinstance(self.frame, str):
            raise TypeError(f"frame must be a str, got {type(self.frame).__name__}")
        y = real(self.yaw, "yaw")
        if not math.isfinite(y):
            raise ValueError(f"yaw must be finite, got {y}")
        object.__setattr__(self, "yaw", y)

    @classmethod
    def empty(
        cls, shape: tuple[int, int], *, resolution: float, origin: tuple[float, float] = (0.0, 0.0), frame: str = "map"
    ) -> OccupancyGrid:
        """An all-unknown grid of ``shape`` = (rows, cols)."""
        if not isinstance(shape, (tuple, list)) or len(shape) != 2:
            raise TypeError(f"shape must be (rows, cols), got {shape!r}")
        rows, cols = (positive_int(v, "shape") for v in shape)
        if rows * cols > 100_000_000:
            raise ValueError(f"shape {rows} x {cols} is too large (at most 1e8 cells)")
        return cls(np.full((rows, cols), UNKNOWN, np.int8), resolution, origin, frame)

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.data.shape[0]), int(self.data.shape[1]))

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in metres."""
        rows, cols = self.shape
        x0, y0 = self.origin
        return (x0, x0 + cols * self.resolution, y0, y0 + rows * self.resolution)

    def world_to_cell(self, x: Any, y: Any) -> tuple[Any, Any]:
        """(row, col) of the cells holding world points (scalars or arrays; may fall outside).
        Raises ValueError for a non-finite point or one too far away for an int64 index."""
        wx = _finite_coords(x, "x")
        wy = _finite_coords(y, "y")
        cx = np.floor((wx - self.origin[0]) / self.resolution)
        cy = np.floor((wy - self.origin[1]) / self.resolution)
        for name, c in (("x", cx), ("y", cy)):
            if not (np.isfinite(c).all() and (np.abs(c) < 2.0**62).all()):
                raise ValueError(f"{name} lies too far from the grid for a cell index (|index| >= 2**62)")
        fx, fy = cx.astype(np.int64), cy.astype(np.int64)
        if fx.ndim == 0:
            return (int(fy), int(fx))
        return (fy, fx)

    def cell_to_world(self, row: Any, col: Any) -> tuple[Any, Any]:
        """World (x, y) of cell centres (scalars or arrays), metres."""
        x = self.origin[0] + (np.asarray(col, np.float64) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(row, np.float64) + 0.5) * self.resolution
        if x.ndim == 0:
            return (float(x), float(y))
        return (x, y)

    def occupied(self, occupied_thresh: float = 0.65) -> np.ndarray:
        """bool (rows, cols): cells map_server reads as occupied (p > occupied_thresh)."""
        return self.data > int(math.floor(100 * occupied_thresh + 1e-9))

    def free(self, free_thresh: float = 0.196) -> np.ndarray:
        """bool (rows, cols): cells map_server reads as free (0 <= p < free_thresh)."""
        return (self.data >= 0) & (self.data < 100 * free_thresh)

    def same_geometry(self, other: OccupancyGrid) -> bool:
        """Whether ``other`` covers the same cells (shape, resolution and origin)."""
        if not isinstance(other, OccupancyGrid):
            raise TypeError(f"other must be an OccupancyGrid, got {type(other).__name__}")
        return (
            self.shape == other.shape
            and math.isclose(self.resolution, other.resolution, rel_tol=1e-9)
            and all(
                math.isclose(a, b, abs_tol=1e-9 * self.resolution)
                for a, b in zip(self.origin, other.origin, strict=False)
            )
        )

    @staticmethod
    def fuse(lidar_grid: OccupancyGrid, camera_grid: OccupancyGrid, **thresholds: float) -> OccupancyGrid:
        """Vyroubalová's fusion (equation 12) of two grids over the same cells: see :func:`fuse_occupancy`."""
        for name, g in (("lidar_grid", lidar_grid), ("camera_grid", camera_grid)):
            if not isinstance(g, OccupancyGrid):
                raise TypeError(f"{name} must be an OccupancyGrid, got {type(g).__name__}")
        if lidar_grid.shape != camera_grid.shape:
            raise ValueError(
                f"lidar_grid and camera_grid must have the same shape, got {lidar_grid.shape} and {camera_grid.shape}"
            )
        if not math.isclose(lidar_grid.resolution, camera_grid.resolution, rel_tol=1e-9):
            raise ValueError(
                "lidar_grid and camera_grid must have the same resolution, "
                f"got {lidar_grid.resolution} and {camera_grid.resolution} m"
            )
        if not lidar_grid.same_geometry(camera_grid):
            raise ValueError(
                "lidar_grid and camera_grid must have the same origin, "
                f"got {lidar_grid.origin} and {camera_grid.origin}"
            )
        fused = fuse_occupancy(lidar_grid.data, camera_grid.data, **thresholds)
        return replace(lidar_grid, data=fused)

    @classmethod
    def from_scans(
        cls,
        scans: Any,
        poses: Any,
        *,
        angles: Any = None,
        resolution: float = 0.05,
        origin: tuple[float, float] | None = None,
        shape: tuple[int, int] | None = None,
        max_range: float = 10.0,
        hit: float = LOG_ODDS_HIT,
        miss: float = LOG_ODDS_MISS,
        clamp: tuple[float, float] = LOG_ODDS_CLAMP,
        frame: str = "map",
    ) -> OccupancyGrid:
        """Occupancy grid of 2D LIDAR scans by ray casting and a log-odds inverse sensor model.

        Each beam frees the cells it crosses (Bresenham) and marks the cell of its return
        occupied; per scan a cell is updated once (occupied wins), log-odds ``hit`` / ``miss``
        are added and clamped to ``clamp`` (all in Rust). Cells never observed are -1; the
        others are round(100 p).

        Parameters
        ----------
        scans : sequence
            Either a float (S, N) array of ranges with ``angles`` (N,) given, or a sequence
            of ``(angles, ranges)`` pairs / LidarScan objects (all with the same angles).
            Ranges are metres; inf = nothing within range (frees the beam up to
            ``max_range``), NaN or <= 0 = no information.
        poses : array_like
            (S, 3) sensor x, y (metres) and yaw (radians) per scan, in the grid's frame.
        angles : array_like, optional
            Beam angles, radians, relative to the sensor's heading.
        resolution : float
            Cell side, metres.
        origin, shape : optional
            The grid's corner (x, y) and (rows, cols); by default the bounding box of the
            poses and returns plus one cell.
        max_range : float
            Returns beyond it are treated as "nothing hit", metres.
        hit, miss : float
            Log-odds added to a cell seen occupied (> 0) or free (< 0).
        clamp : (float, float)
            Log-odds bounds (min < 0 < max).
        frame : str
            Name of the grid's frame.

        Returns
        -------
        OccupancyGrid
        """
        a, r = _scans_arrays(scans, angles)
        q = np.asarray(poses, dtype=np.float64) if isinstance(poses, (np.ndarray, list, tuple)) else None
        if q is None:
            raise TypeError(f"poses must be an (S, 3) array of (x, y, yaw), got {type(poses).__name__}")
        if q.ndim == 1 and q.shape == (3,):
            q = q[None]
        if q.shape != (r.shape[0], 3):
            raise ValueError(f"poses must have shape ({r.shape[0]}, 3) (one (x, y, yaw) per scan), got {q.shape}")
        if not np.isfinite(q).all():
            bad = int(np.flatnonzero(~np.isfinite(q).all(axis=1))[0])
            raise ValueError(f"poses must be finite, got {q[bad].tolist()} for scan {bad}")
        res = positive_finite(resolution, "resolution")
        reach = positive_finite(max_range, "max_range")
        if reach / res > 1e6:
            raise ValueError(f"max_range / resolution must be at most 1e6 cells, got {reach / res:.3g}")
        lo, hi = _clamp(clamp)
        h_v, m_v = real(hit, "hit"), real(miss, "miss")
        if not (math.isfinite(h_v) and h_v > 0):
            raise ValueError(f"hit must be a finite log-odds > 0, got {h_v}")
        if not (math.isfinite(m_v) and m_v < 0):
            raise ValueError(f"miss must be a finite log-odds < 0, got {m_v}")
        if origin is None or shape is None:
            o, s = _bounding_grid(a, r, q, res, reach)
            origin = o if origin is None else origin
            shape = s if shape is None else shape
        grid = cls.empty(shape, resolution=res, origin=origin, frame=frame)
        log_odds = np.zeros(grid.shape, np.float32)
        log_odds = _core.integrate_scans(log_odds, grid.origin, res, a, r, q, reach, h_v, m_v, lo, hi)
        return replace(grid, data=_core.log_odds_to_occupancy(log_odds))

    @classmethod
    def from_stereo(cls, obstacle_pixels: np.ndarray, disparity: np.ndarray, rig: Any, **kwargs: Any) -> OccupancyGrid:
        """Grid of back-projected obstacle pixels (Vyroubalová, section 3.4).

        ``obstacle_pixels`` is a bool mask or the labels of :meth:`GroundPlane.classify`;
        ``rig`` is a :class:`~stereors.maps.ground.GroundPlane` (it knows the rig and the camera's
        height and pitch), or a :class:`~stereors.StereoRig` with ``camera_height`` and
        ``pitch`` keywords. Other keywords: see :func:`stereors.maps.stereo_occupancy.occupancy_from_stereo`.
        """
        if isinstance(rig, StereoRig):
            if "camera_height" not in kwargs or "pitch" not in kwargs:
                raise TypeError("camera_height and pitch are required when rig is a StereoRig (or pass a GroundPlane)")
            ground = ground_from_pose(rig, kwargs.pop("camera_height"), kwargs.pop("pitch"))
        elif isinstance(rig, GroundPlane):
            ground = rig
        else:
            raise TypeError(f"rig must be a GroundPlane or a StereoRig, got {type(rig).__name__}")
        return occupancy_from_stereo(obstacle_pixels, disparity, ground, **kwargs)

    @classmethod
    def from_observations(
        cls,
        grids: Any,
        *,
        hit: float = LOG_ODDS_HIT,
        miss: float = LOG_ODDS_MISS,
        clamp: tuple[float, float] = LOG_ODDS_CLAMP,
    ) -> OccupancyGrid:
        """Integrate several grids over the same cells (e.g. one stereo grid per frame) in
        log-odds: each grid's occupied cells (> 50) add ``hit``, its free cells (< 50) add
        ``miss``, unknown cells nothing; the sum is clamped to ``clamp`` after every grid (in
        Rust). Cells no grid observed are -1, the others round(100 p)."""
        if not isinstance(grids, (list, tuple)) or not grids:
            raise TypeError("grids must be a non-empty list of OccupancyGrid")
        first = grids[0]
        for k, g in enumerate(grids):
            if not isinstance(g, OccupancyGrid):
                raise TypeError(f"grids[{k}] must be an OccupancyGrid, got {type(g).__name__}")
            if not g.same_geometry(first):
                raise ValueError(
                    f"grids[{k}] must have the shape, resolution and origin of grids[0]: "
                    f"{g.shape}, {g.resolution}, {g.origin} vs {first.shape}, {first.resolution}, {first.origin}"
                )
        lo, hi = _clamp(clamp)
        h_v, m_v = real(hit, "hit"), real(miss, "miss")
        if not (math.isfinite(h_v) and h_v > 0):
            raise ValueError(f"hit must be a finite log-odds > 0, got {h_v}")
        if not (math.isfinite(m_v) and m_v < 0):
            raise ValueError(f"miss must be a finite log-odds < 0, got {m_v}")
        log_odds = np.zeros(first.shape, np.float32)
        for g in grids:
            log_odds = _core.integrate_observation(log_odds, g.data, h_v, m_v, lo, hi)
        return replace(first, data=_core.log_odds_to_occupancy(log_odds))

    def save(self, path: str | os.PathLike[str], *, mode: str = "trinary") -> Path:
        """Write the map as map_server files: ``path`` (YAML; ``.yaml`` added if missing) and
        the image it names beside it. Returns the YAML path.

        ``mode="trinary"`` writes a PGM of occupied 0, free 254, unknown 205 (map_saver's
        values); ``"scale"`` a PNG of every probability as grey, unknown transparent (a PGM
        cannot hold unknown in scale mode); ``"raw"`` a PGM of the values, unknown 255. Loading
        gives back exactly what map_server would publish: the same cells in scale and raw
        modes, the trinary reading of them in trinary mode.

        The image goes under a fresh name (``<stem>.<hash>.pgm``), the YAML is renamed into
        place last and the images of earlier saves are removed, so a crash or a kill leaves
        the old map or the new one. A ``path`` that is a symbolic link is written through.
        See :mod:`stereors.maps.map_files`.
        """
        if mode not in _map_io.MODES:
            raise ValueError(f"mode must be one of {_map_io.MODES}, got {mode!r}")
        yaml_path, _ = _map_io.write_map(
            path, self.data, resolution=self.resolution, origin=(*self.origin, self.yaw), mode=mode
        )
        return yaml_path

    @classmethod
    def load(cls, path: str | os.PathLike[str], *, frame: str = "map", allow_outside: bool = False) -> OccupancyGrid:
        """Read a map_server map (YAML + PGM or PNG image), as nav2_map_server reads it.

        Raises FileNotFoundError (also a StereoError) for a missing YAML or image and
        StereoError (a ValueError) naming the file for a directory, FIFO or device, a PGM
        whose size does not match its header, bad fields, or an image that is not the one the
        YAML was saved with. The image must lie in the YAML's folder unless ``allow_outside``
        is true (a map file from elsewhere should not make the program open ``/etc/...``)."""
        if not isinstance(frame, str):
            raise TypeError(f"frame must be a str, got {type(frame).__name__}")
        m = _map_io.read_map(path, allow_outside=flag(allow_outside, "allow_outside"))
        return cls(m.data, m.resolution, (m.origin[0], m.origin[1]), frame, m.origin[2])

    def plot(
        self, path: str | os.PathLike[str] | None = None, *, scale: int | None = None, trinary: bool = True
    ) -> np.ndarray:
        """A BGR picture, +y up: with ``trinary`` (default) as map_server reads the map - free
        (p < 0.196) white, occupied (p > 0.65) black, everything else grey; otherwise the
        occupancy as shades (unknown mid-grey). Written to ``path`` (atomically) when given.

        ``scale`` is pixels per cell (default: enough for about 600 pixels on the long side).
        """
        rows, cols = self.shape
        s = scale if scale is not None else max(1, 600 // max(rows, cols))
        s = positive_int(s, "scale")
        if rows * s * cols * s > _map_io.MAX_MAP_PIXELS:
            raise ValueError(
                f"scale {s} makes a {rows * s} x {cols * s} picture; at most {_map_io.MAX_MAP_PIXELS} pixels are drawn"
            )
        d = self.data
        if flag(trinary, "trinary"):
            gray = np.full(d.shape, 160, np.uint8)
            gray[self.free()] = 255
            gray[self.occupied()] = 0
        else:
            gray = np.where(d < 0, 160, 255 - np.clip(d, 0, 100).astype(np.int32) * 255 // 100).astype(np.uint8)
        img = cv2.cvtColor(np.flipud(gray), cv2.COLOR_GRAY2BGR)
        img = cv2.resize(img, (cols * s, rows * s), interpolation=cv2.INTER_NEAREST)
        if path is not None:
            write_image(path, img)
        return img


def _finite_coords(v: Any, name: str) -> np.ndarray:
    if v is None or isinstance(v, (str, bytes)):
        raise TypeError(f"{name} must be a number or an array of numbers (metres), got {type(v).__name__}")
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise TypeError(f"{name} must be a number or an array of numbers (metres), got {type(v).__name__}") from None
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite metres, got a NaN or an infinity")
    return a


def _clamp(clamp: Any) -> tuple[float, float]:
    if not isinstance(clamp, (tuple, list)) or len(clamp) != 2:
        raise TypeError(f"clamp must be a (min, max) pair of log-odds, got {clamp!r}")
    lo, hi = (real(v, "clamp") for v in clamp)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < 0 < hi):
        raise ValueError(f"clamp must be finite with min < 0 < max, got ({lo}, {hi})")
    return lo, hi


def _scans_arrays(scans: Any, angles: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(scans, np.ndarray):
        if angles is None:
            raise TypeError("angles are required when scans is an array of ranges")
        r = scans.astype(np.float64)
        a = np.asarray(angles, dtype=np.float64)
    elif isinstance(scans, (list, tuple)):
        if not scans:
            raise ValueError("scans must hold at least one scan")
        pairs = [tuple(s) for s in scans]
        if any(len(p) != 2 for p in pairs):
            raise TypeError("scans must be (angles, ranges) pairs or an (S, N) array of ranges")
        a = np.asarray(pairs[0][0], dtype=np.float64)
        if any(np.asarray(p[0]).shape != a.shape or not np.array_equal(np.asarray(p[0], np.float64), a) for p in pairs):
            raise ValueError("every scan in scans must have the same beam angles")
        r = np.stack([np.asarray(p[1], dtype=np.float64) for p in pairs])
    else:
        raise TypeError(
            f"scans must be an (S, N) array of ranges or a sequence of (angles, ranges), got {type(scans).__name__}"
        )
    if r.ndim == 1:
        r = r[None]
    if r.ndim != 2 or r.shape[0] == 0 or r.shape[1] == 0:
        raise ValueError(f"scans must be (S, N) ranges with S, N >= 1, got shape {r.shape}")
    if a.shape != (r.shape[1],):
        raise ValueError(f"angles must have shape ({r.shape[1]},) (one per beam), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError("angles must be finite")
    return np.ascontiguousarray(a), np.ascontiguousarray(r)


def _bounding_grid(
    a: np.ndarray, r: np.ndarray, q: np.ndarray, res: float, reach: float
) -> tuple[tuple[float, float], tuple[int, int]]:
    hit = np.isfinite(r) & (r > 0) & (r <= reach)
    heading = q[:, 2:3] + a[None, :]
    xs = np.concatenate([q[:, 0], (q[:, 0:1] + r * np.cos(heading))[hit]])
    ys = np.concatenate([q[:, 1], (q[:, 1:2] + r * np.sin(heading))[hit]])
    x0, y0 = math.floor(xs.min() / res) - 1, math.floor(ys.min() / res) - 1
    x1, y1 = math.floor(xs.max() / res) + 2, math.floor(ys.max() / res) + 2
    return (x0 * res, y0 * res), (int(y1 - y0), int(x1 - x0))
