"""A surface seen from below reaches back to where the view passes under it.

On a nearly uniform underside (a tabletop above the camera) a matcher measures the front
edge and little else: the rows between the front edge and the back edge carry no texture
and stay unmatched, so the cells under the far part of the surface stay unknown. The rows
still say where the surface ends: walking down an image column from the last measured point
of a surface above the camera, every row that is unmatched, or matched at the disparity a
horizontal plane at that point's height predicts, may lie on the surface; the first row
measured clearly farther than that plane is the background seen past its back edge. A
vertical face gives the opposite (the floor or the face itself nearer than the plane
predicts), so only a run ended by such a see-through row is taken, and the cells under it
are covered (the plane-and-occlusion reading of a horizontal edge, as in shape from
occluding contours). Seen at a grazing angle, an underside is only a few rows tall and the
matcher's window smears the front edge's disparity over it; runs also start at the top row
of a near face with the background measured just above it (a front edge), take the face's
lowest point for the plane's height, and accept rows between the face's disparity and the
plane's. A run is cut to the runs of the columns beside it, so a mixed pixel at a surface's
left or right outline does not stretch along its ray. Metres and pixels; the robot frame is
:mod:`stereors.stereo_occupancy`'s.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..kernels.validate import array_2d, integer, positive_finite, positive_int, real, same_shape
from .ground import GroundPlane

__all__ = ["underside_run_cells"]


def _finite_tuple(value: object, name: str, n: int) -> tuple[float, ...]:
    if not (isinstance(value, (tuple, list)) and len(value) == n):
        raise TypeError(f"{name} must be a tuple of {n} numbers, got {value!r}")
    out = tuple(real(v, name) for v in value)
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"{name} must hold finite numbers, got {value!r}")
    return out


def underside_run_cells(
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
    tolerance: float = 1.0,
    max_depth: float = 1.5,
    neighbours: int = 2,
) -> np.ndarray:
    """bool (rows, cols) grid cells under surfaces seen from below, reached by unmatched rows.

    Parameters
    ----------
    labels, disparity : numpy.ndarray
        uint8 labels (``OBSTACLE`` pixels start runs) and float32 disparity, pixels, NaN
        where unmatched, (H, W).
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
        How far above the camera a point must lie to start a run, metres.
    tolerance : float
        Largest difference between a measured disparity and the plane's for the row to
        continue the surface, pixels; a row measured farther than the plane by more ends
        the run (seen past the back edge), nearer by more discards it.
    max_depth : float
        Longest run along the ground, metres (a run longer than any table is discarded).
    neighbours : int
        A run is cut to the longest run within this many image columns on either side
        (0 keeps every run whole).

    Returns
    -------
    numpy.ndarray
        bool (rows, cols), True on the covered cells. The walks down the columns are Rust
        (rust/src/mapping/underside.rs).
    """
    labels = array_2d(labels, "labels", (np.uint8,))
    disparity = array_2d(disparity, "disparity", (np.float32,))
    same_shape(labels, "labels", disparity, "disparity")
    if not isinstance(ground, GroundPlane):
        raise TypeError(f"ground must be a GroundPlane, got {type(ground).__name__}")
    ox, oy = _finite_tuple(origin, "origin", 2)
    px, py, yaw = _finite_tuple(pose, "pose", 3)
    origin, pose = (ox, oy), (px, py, yaw)
    resolution = positive_finite(resolution, "resolution")
    if not (isinstance(shape, (tuple, list)) and len(shape) == 2):
        raise TypeError(f"shape must be a (rows, cols) pair, got {shape!r}")
    shape = (positive_int(shape[0], "shape"), positive_int(shape[1], "shape"))
    min_height, max_height, tolerance = (
        real(min_height, "min_height"),
        real(max_height, "max_height"),
        real(tolerance, "tolerance"),
    )
    if not (math.isfinite(min_height) and math.isfinite(max_height) and min_height < max_height):
        raise ValueError(
            f"min_height and max_height must be finite with min_height < max_height, got {min_height}, {max_height}"
        )
    max_range, max_depth = positive_finite(max_range, "max_range"), positive_finite(max_depth, "max_depth")
    above_camera = real(above_camera, "above_camera")
    for name, v in (("above_camera", above_camera), ("tolerance", tolerance)):
        if not (math.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v}")
    neighbours = integer(neighbours, "neighbours")
    if neighbours < 0:
        raise ValueError(f"neighbours must be >= 0 image columns, got {neighbours}")
    rig = ground.rig
    rot, t = ground.camera_to_robot()
    c, s = math.cos(pose[2]), math.sin(pose[2])
    to_map = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rot, t = to_map @ rot, to_map @ t + np.array([pose[0], pose[1], 0.0])
    lowest = ground.camera_height + above_camera
    # The runs as segments (column, start x, y, end x, y) in the grid's frame.
    runs = _core.underside_runs(
        labels,
        disparity,
        (rig.focal_px, rig.baseline, rig.cx, rig.cy),
        rot.tolist(),
        t.tolist(),
        [pose[0], pose[1]],
        (lowest, min_height, max_height),
        max_range,
        tolerance,
        max_depth,
    )
    segments = [(int(r[0]), r[1:3], r[3:5]) for r in runs]
    return _clip_to_neighbours(segments, disparity.shape[1], neighbours, np.zeros(shape, bool), origin, resolution)


def _clip_to_neighbours(
    segments: list[tuple[int, np.ndarray, np.ndarray]],
    width: int,
    neighbours: int,
    out: np.ndarray,
    origin: tuple[float, float],
    resolution: float,
) -> np.ndarray:
    """Mark each run, shortened to the longest run within ``neighbours`` columns on each side
    and by half a cell at its far end.

    Inside a surface the columns on both sides run about as far; at its left or right outline
    the columns outside have none, and a run there (a mixed pixel over the background) would
    stretch along its ray past the surface.
    """
    longest = np.zeros(width + 2 * neighbours)
    lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for _, a, b in segments]
    for (u, _, _), n in zip(segments, lengths, strict=True):
        longest[u + neighbours] = max(longest[u + neighbours], n)
    for (u, a, b), n in zip(segments, lengths, strict=True):
        left = float(longest[u : u + neighbours].max()) if neighbours else n
        right = float(longest[u + neighbours + 1 : u + 2 * neighbours + 1].max()) if neighbours else n
        # The back edge lies somewhere within the last row's span: stop half a cell short.
        m = min(n - 0.5 * resolution, left, right)
        if m > 0:
            _mark_segment(out, a, a + (b - a) * (m / n), origin, resolution)
    return out


def _mark_segment(
    out: np.ndarray, a: np.ndarray, b: np.ndarray, origin: tuple[float, float], resolution: float
) -> None:
    """Set the cells a straight segment from a to b (x, y metres) passes through."""
    n = max(1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * resolution)))
    f = np.linspace(0.0, 1.0, n + 1)
    cols = np.floor((a[0] + (b[0] - a[0]) * f - origin[0]) / resolution).astype(np.int64)
    rows = np.floor((a[1] + (b[1] - a[1]) * f - origin[1]) / resolution).astype(np.int64)
    inside = (rows >= 0) & (rows < out.shape[0]) & (cols >= 0) & (cols < out.shape[1])
    out[rows[inside], cols[inside]] = True
