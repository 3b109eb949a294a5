"""A simulated 2D LIDAR and the ground-truth obstacle footprint it is compared with.

The scanner sweeps a horizontal plane at ``height`` metres above the floor; angles are
radians counter-clockwise from the scanner's heading (ROS LaserScan convention), ranges are
metres along the beam, ``inf`` where nothing is hit within ``max_range``. Beams are cast by
the same Rust ray caster that renders the images (rust/src/synthetic/raycast.rs), so the scan and the
pictures show one world.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _core
from ..kernels.validate import positive_finite, real
from .primitives import Box, Cylinder
from .scene import Scene

__all__ = ["LidarScan", "lidar_scan", "Footprint", "obstacle_footprint"]

_MAX_BEAMS = 1_000_000


@dataclass(frozen=True)
class LidarScan:
    """One 2D scan: ``angles`` (radians, relative to the heading) and ``ranges`` (metres,
    inf = no return), both float64 (N,), from ``pose`` = (x, y, yaw) at ``height`` metres.
    Unpacks as ``angles, ranges = scan``."""

    angles: np.ndarray
    ranges: np.ndarray
    pose: tuple[float, float, float]
    height: float
    max_range: float

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.angles, self.ranges))

    def points(self) -> np.ndarray:
        """(M, 2) world x, y of the returns (beams that hit something), metres."""
        hit = np.isfinite(self.ranges)
        a = self.angles[hit] + self.pose[2]
        r = self.ranges[hit]
        return np.stack([self.pose[0] + r * np.cos(a), self.pose[1] + r * np.sin(a)], axis=1)


def _pose(pose: Any) -> tuple[float, float, float]:
    if not isinstance(pose, (tuple, list, np.ndarray)) or len(pose) != 3:
        raise TypeError(f"pose must be (x, y, yaw) in metres and radians, got {pose!r}")
    p = tuple(real(v, "pose") for v in pose)
    if not all(math.isfinite(v) for v in p):
        raise ValueError(f"pose must be finite, got {p}")
    return p  # type: ignore[return-value]


def lidar_scan(
    scene: Scene,
    pose: tuple[float, float, float],
    fov: float = 2 * math.pi,
    resolution: float = math.radians(0.5),
    max_range: float = 10.0,
    *,
    height: float = 0.2,
) -> LidarScan:
    """Scan ``scene`` with a 2D LIDAR.

    Parameters
    ----------
    scene : Scene
        The world.
    pose : (x, y, yaw)
        Scanner position on the floor (metres) and heading (radians).
    fov : float
        Angle covered, radians, in (0, 2 pi]; beams span [-fov/2, fov/2] (a full turn has no
        repeated beam).
    resolution : float
        Angle between beams, radians (> 0).
    max_range : float
        Farthest return, metres (> 0); beams that hit nothing nearer read ``inf``.
    height : float
        Height of the scan plane above the floor, metres (> 0).

    Examples
    --------
    >>> from stereors.synthetic import Box, Scene, SceneObject
    >>> box = Box.on_floor(2.0, 0.0, (0.5, 1.0, 0.5))
    >>> scan = lidar_scan(Scene((SceneObject("box", (box,)),)), (0.0, 0.0, 0.0), fov=0.2, resolution=0.1)
    >>> scan.angles.round(3).tolist(), scan.ranges.round(3).tolist()
    ([-0.1, 0.0, 0.1], [1.759, 1.75, 1.759])
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a synthetic.Scene, got {type(scene).__name__}")
    x, y, yaw = _pose(pose)
    fov = positive_finite(fov, "fov")
    if fov > 2 * math.pi + 1e-12:
        raise ValueError(f"fov must be at most 2 pi radians, got {fov}")
    res = positive_finite(resolution, "resolution")
    max_r = positive_finite(max_range, "max_range")
    h = positive_finite(height, "height")
    full_turn = fov >= 2 * math.pi - 1e-9
    n = int(math.floor(fov / res + 1e-9)) + (0 if full_turn else 1)
    if n > _MAX_BEAMS:
        raise ValueError(f"resolution {res} rad gives {n} beams over fov {fov}; at most {_MAX_BEAMS}")
    n = max(n, 1)
    angles = (-math.pi + res * np.arange(n)) if full_turn else (-fov / 2 + res * np.arange(n))
    origin = np.array([x, y, h])
    scene.check_viewpoint(origin, "pose")
    heading = angles + yaw
    dirs = np.stack([np.cos(heading), np.sin(heading), np.zeros(n)], axis=1)
    rows, _ = scene.packed()
    t, _ids = _core.cast_rays(rows, np.ascontiguousarray(np.broadcast_to(origin, (n, 3))), dirs)
    ranges = np.where(np.isfinite(t) & (t <= max_r), t, np.inf)
    if not np.isfinite(ranges).any():
        warnings.warn("no LIDAR beam hit anything within max_range", RuntimeWarning, stacklevel=2)
    return LidarScan(angles=angles, ranges=ranges, pose=(x, y, yaw), height=h, max_range=max_r)


@dataclass(frozen=True)
class Footprint:
    """A ground-truth occupancy grid (ROS OccupancyGrid layout, int8: 100 occupied, 0 free).

    Cell (i, j) covers x in origin[0] + [j, j+1) * resolution and y in origin[1] + [i, i+1) *
    resolution (metres); row 0 is the lowest y.
    """

    grid: np.ndarray
    resolution: float
    origin: tuple[float, float]


# Each cell is tested at SUB x SUB points, so a leg thinner than a cell still marks it.
_SUB = 5


def obstacle_footprint(
    scene: Scene,
    bounds: tuple[float, float, float, float],
    *,
    resolution: float = 0.05,
    z_min: float = 0.0,
    z_max: float = math.inf,
) -> Footprint:
    """Cells covered by the floor projection of the scene's obstacles (objects of kind
    ``"obstacle"``, their boxes and cylinders) whose height range meets [z_min, z_max].

    ``bounds`` = (x_min, x_max, y_min, y_max) in metres; ``resolution`` is metres per cell.
    With z_min = z_max = a LIDAR's height, this is what the LIDAR can see.
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"scene must be a synthetic.Scene, got {type(scene).__name__}")
    if not isinstance(bounds, (tuple, list)) or len(bounds) != 4:
        raise TypeError(f"bounds must be (x_min, x_max, y_min, y_max) in metres, got {bounds!r}")
    x0, x1, y0, y1 = (real(b, "bounds") for b in bounds)
    if not all(math.isfinite(v) for v in (x0, x1, y0, y1)) or x1 <= x0 or y1 <= y0:
        raise ValueError(f"bounds must be finite with x_min < x_max and y_min < y_max, got {bounds!r}")
    res = positive_finite(resolution, "resolution")
    lo, hi = real(z_min, "z_min"), real(z_max, "z_max")
    if math.isnan(lo) or math.isnan(hi) or hi < lo:
        raise ValueError(f"z_max must be >= z_min, got z_min={lo}, z_max={hi}")
    cols, rows = int(math.ceil((x1 - x0) / res)), int(math.ceil((y1 - y0) / res))
    if rows * cols * _SUB * _SUB > 50_000_000:
        raise ValueError(f"resolution {res} m gives a {rows} x {cols} grid: too fine for these bounds")
    sub = (np.arange(cols * _SUB) + 0.5) * res / _SUB + x0, (np.arange(rows * _SUB) + 0.5) * res / _SUB + y0
    px, py = np.meshgrid(*sub)
    fine = np.zeros(px.shape, bool)
    for o in scene.objects:
        if o.kind != "obstacle":
            continue
        for p in o.parts:
            if isinstance(p, Box):
                bottom, top = p.centre[2] - p.size[2] / 2, p.centre[2] + p.size[2] / 2
                if top < lo or bottom > hi:
                    continue
                c, s = math.cos(p.yaw), math.sin(p.yaw)
                dx, dy = px - p.centre[0], py - p.centre[1]
                fine |= (np.abs(c * dx + s * dy) <= p.size[0] / 2) & (np.abs(-s * dx + c * dy) <= p.size[1] / 2)
            elif isinstance(p, Cylinder):
                if p.base[2] + p.height < lo or p.base[2] > hi:
                    continue
                fine |= (px - p.base[0]) ** 2 + (py - p.base[1]) ** 2 <= p.radius**2
    occupied = fine.reshape(rows, _SUB, cols, _SUB).any(axis=(1, 3))
    return Footprint(grid=np.where(occupied, 100, 0).astype(np.int8), resolution=res, origin=(x0, y0))
