"""A 360-degree terrain map from a stereo rig on a turning turret.

Each turret position gives a disparity map (a matcher of :mod:`stereors.matching`), points by
reprojection with Q in the left camera frame, and those points turned into the robot frame
by the turret's yaw. The merged cloud gives the paper's top-down picture (robot at the
centre, points coloured by distance bins), the distances written on each left image, a
coloured PLY point cloud and a 2D occupancy grid.

Robot frame (ROS REP 103): x forward, y left, z up, metres, origin on the floor below the
turret axis. Yaw is radians, counter-clockwise seen from above, 0 = looking along +x. The
turret carries the rig's centre (midpoint of the optical centres) at ``turret_offset`` and
tilts it down by ``pitch`` radians. Occupancy grids are int8 in the ROS convention
(-1 unknown, 0 free, 100 occupied).

References
----------
.. [1] "Design of a Terrain Mapping System for Low-cost Exploration Robots based on Stereo
   Vision" (the turret sweep, the merged 360-degree map, the distance colour bins).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .._io import write_bytes_atomic, write_image
from ..errors import boundary
from ..kernels.depth import reproject_image_to_3d
from ..kernels.validate import image_u8, positive_finite, positive_int, real, same_shape
from ..maps.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from ..matching.registry import MatcherLike, resolve_matcher
from ..rig import StereoRig
from ..visualize import draw_text_box

__all__ = ["TerrainMapper", "TerrainFrame", "DistanceBin", "PAPER_BINS", "read_ply"]


@dataclass(frozen=True)
class DistanceBin:
    """Points nearer than ``below`` metres (horizontal, from the turret axis) get ``bgr``."""

    below: float
    bgr: tuple[int, int, int]
    name: str


# "Terrain Mapping System", figure 15: red < 50 cm, orange < 80, yellow < 120, lemon green < 160, green beyond.
PAPER_BINS = (
    DistanceBin(0.5, (0, 0, 255), "red"),
    DistanceBin(0.8, (0, 140, 255), "orange"),
    DistanceBin(1.2, (0, 255, 255), "yellow"),
    DistanceBin(1.6, (0, 255, 191), "lemon green"),
    DistanceBin(math.inf, (0, 160, 0), "green"),
)

# Optical frame (x right, y down, z forward) to robot frame (x forward, y left, z up).
_OPTICAL_TO_ROBOT = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class TerrainFrame:
    """One turret position: its yaw (radians), the left image (BGR), the range of each pixel
    from the turret axis along the floor (metres, NaN where unmeasured) and how many points
    it added."""

    yaw: float
    left_bgr: np.ndarray
    distance: np.ndarray
    points: int


def _images(left: Any, right: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(left gray, right gray, left BGR) from gray or BGR uint8 images."""
    out = []
    for name, img in (("left", left), ("right", right)):
        g = image_u8(img, name)  # gray_u8's rule
        if img.ndim == 3 and img.shape[2] == 3:
            out.append((g, img))
        elif img.ndim == 3 and img.shape[2] == 4:
            out.append((g, cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)))
        else:
            out.append((g, cv2.cvtColor(np.ascontiguousarray(g), cv2.COLOR_GRAY2BGR)))
    same_shape(out[0][0], "left", out[1][0], "right")
    return out[0][0], out[1][0], out[0][1]


class TerrainMapper:
    """Merge stereo pairs taken at several turret yaws into one map around the robot.

    Parameters
    ----------
    rig : StereoRig
        The rectified rig; every pair must have its size.
    turret_offset : (float, float, float)
        Position of the rig's centre at yaw 0 in the robot frame, metres; the turret turns it
        about the robot's z axis (its z is the camera height above the floor).
    pitch : float
        Downward tilt of the rig on the turret, radians.
    matcher : None, str, cv2-style matcher or callable
        See :mod:`stereors.matching` (default cv2.StereoSGBM).
    min_range, max_range : float
        Points nearer or farther than this (metres, along the floor) are dropped: the
        matcher's search covers ``min_range``; beyond ``max_range`` depth is too coarse.
    floor_tolerance : float
        Points within this height of the floor (metres) are floor (free), higher ones
        obstacles.
    cell_size : float
        Side of an occupancy cell, metres.
    subpixel : bool
        Refine each disparity map with :func:`stereors.kernels.subpixel.refine_disparity` (on the
        synthetic room: median error 0.6 mm instead of 6 mm, for about 15 ms more per frame).

    Examples
    --------
    >>> import math
    >>> from stereors import synthetic
    >>> views = synthetic.turret_sweep([0.0, math.pi])
    >>> mapper = TerrainMapper(views[0].rig, turret_offset=(0.0, 0.0, 0.3), pitch=math.radians(3))
    >>> for v in views:
    ...     _ = mapper.add(v.left, v.right, v.truth["yaw"])
    >>> mapper.points.shape[1], len(mapper.frames)
    (3, 2)
    """

    def __init__(
        self,
        rig: StereoRig,
        turret_offset: Sequence[float] = (0.0, 0.0, 0.3),
        *,
        pitch: float = 0.0,
        matcher: MatcherLike = None,
        min_range: float = 0.3,
        max_range: float = 3.0,
        floor_tolerance: float = 0.05,
        cell_size: float = 0.05,
        subpixel: bool = True,
    ) -> None:
        if not isinstance(rig, StereoRig):
            raise TypeError(f"rig must be a stereors.StereoRig, got {type(rig).__name__}")
        if isinstance(turret_offset, (str, bytes)) or not isinstance(turret_offset, (Sequence, np.ndarray)):
            raise TypeError(f"turret_offset must be an (x, y, z) triple of metres, got {type(turret_offset).__name__}")
        off = [real(v, "turret_offset") for v in turret_offset]
        if len(off) != 3 or not all(math.isfinite(v) for v in off):
            raise ValueError(f"turret_offset must be three finite numbers (metres), got {turret_offset!r}")
        p = real(pitch, "pitch")
        if not -math.pi / 2 < p < math.pi / 2:
            raise ValueError(f"pitch must be in (-pi/2, pi/2) radians, got {p}")
        self.rig = rig
        self.turret_offset = np.array(off)
        self.pitch = p
        self.min_range = positive_finite(min_range, "min_range")
        self.max_range = positive_finite(max_range, "max_range")
        if self.max_range <= self.min_range:
            raise ValueError(f"max_range must exceed min_range = {self.min_range}, got {self.max_range}")
        self.floor_tolerance = positive_finite(floor_tolerance, "floor_tolerance")
        self.cell_size = positive_finite(cell_size, "cell_size")
        num, _ = rig.disparity_range(self.min_range)
        if num >= rig.width:
            raise ValueError(
                f"min_range = {self.min_range} m needs {num} disparities, more than the rig's "
                f"{rig.width}-pixel-wide images can hold"
            )
        if not isinstance(subpixel, bool):
            raise TypeError(f"subpixel must be a bool, got {type(subpixel).__name__}")
        self._disparity = resolve_matcher(matcher, num_disparities=num, block_size=5, refine=subpixel)
        self._points: list[np.ndarray] = []
        self._colours: list[np.ndarray] = []
        self.frames: list[TerrainFrame] = []

    def _rotation(self, yaw: float) -> np.ndarray:
        """Left-camera optical frame to robot frame at turret ``yaw``."""
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        tilt = np.array([[1.0, 0.0, 0.0], [0.0, cp, sp], [0.0, -sp, cp]])
        return self._turn(yaw) @ _OPTICAL_TO_ROBOT @ tilt

    @boundary("TerrainMapper.add")
    def add(self, left: np.ndarray, right: np.ndarray, yaw: float) -> TerrainFrame:
        """Add the rectified pair taken at turret ``yaw`` (radians); returns its frame.

        Raises ``ValueError`` for a yaw already added (within 0.01 degree, modulo 360) or
        images not of the rig's size.
        """
        y = real(yaw, "yaw")
        if not math.isfinite(y):
            raise ValueError(f"yaw must be finite radians, got {y}")
        for f in self.frames:
            if abs(math.remainder(f.yaw - y, 2 * math.pi)) < math.radians(0.01):
                raise ValueError(f"yaw {y:.6f} rad was already added (as {f.yaw:.6f} rad); each turret position once")
        gl, gr, bgr = _images(left, right)
        if gl.shape != (self.rig.height, self.rig.width):
            raise ValueError(f"left must have the rig's size {(self.rig.height, self.rig.width)}, got {gl.shape}")
        d = self._disparity(gl, gr)
        valid = np.isfinite(d) & ~_at_depth_edge(d)
        pts = reproject_image_to_3d(np.where(valid, d, 0.0).astype(np.float32), self.rig.Q).astype(np.float64)
        rot = self._rotation(y)
        # The turret turns the rig's centre about the robot's z axis; the left camera sits half
        # a baseline to the left of that centre.
        left_origin = self._turn(y) @ self.turret_offset - 0.5 * self.rig.baseline * rot[:, 0]
        flat = valid.reshape(-1)
        world = pts.reshape(-1, 3)[flat] @ rot.T + left_origin
        horiz = np.hypot(world[:, 0], world[:, 1])
        near = (horiz >= self.min_range) & (horiz <= self.max_range)
        distance = np.full(flat.shape, np.nan, np.float32)
        distance[np.flatnonzero(flat)[near]] = horiz[near]
        self._points.append(world[near])
        self._colours.append(bgr.reshape(-1, 3)[flat][near])
        distance = distance.reshape(d.shape)
        keep = near
        frame = TerrainFrame(y, bgr, distance, int(keep.sum()))
        self.frames.append(frame)
        return frame

    @staticmethod
    def _turn(yaw: float) -> np.ndarray:
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def points(self) -> np.ndarray:
        """(N, 3) float64 merged points in the robot frame, metres."""
        return np.concatenate(self._points) if self._points else np.empty((0, 3))

    @property
    def colours(self) -> np.ndarray:
        """(N, 3) uint8 BGR colour of each point, from the left images."""
        return np.concatenate(self._colours) if self._colours else np.empty((0, 3), np.uint8)

    def obstacle_points(self) -> np.ndarray:
        """Merged points higher than ``floor_tolerance`` above the floor (walls, boxes)."""
        p = self.points
        return p[p[:, 2] > self.floor_tolerance]

    def occupancy_grid(self) -> OccupancyGrid:
        """The merged 2D grid as an :class:`~stereors.OccupancyGrid` in the robot frame
        (``data`` int8 -1 unknown / 0 free / 100 occupied, ``origin`` the (x, y) of cell (0, 0)'s
        corner, metres; rows grow with y, columns with x), spanning ``max_range`` around the
        turret; ``.save()`` writes map_server files. A cell is occupied when it holds at least
        two obstacle points, free when it holds floor points only."""
        self._need_frames()
        n = int(math.ceil(2 * self.max_range / self.cell_size))
        origin = (-n * self.cell_size / 2, -n * self.cell_size / 2)
        grid = np.full((n, n), UNKNOWN, np.int8)
        p = self.points
        ij = np.floor((p[:, :2] - origin) / self.cell_size).astype(np.int64)
        inside = np.all((ij >= 0) & (ij < n), axis=1)
        ij, z = ij[inside], p[inside, 2]
        floor = np.abs(z) <= self.floor_tolerance
        obstacle = z > self.floor_tolerance
        counts = np.zeros((n, n), np.int64)
        np.add.at(counts, (ij[obstacle, 1], ij[obstacle, 0]), 1)
        grid[np.bincount(ij[floor, 1] * n + ij[floor, 0], minlength=n * n).reshape(n, n) > 0] = FREE
        grid[counts >= 2] = OCCUPIED
        return OccupancyGrid(grid, self.cell_size, origin, "robot")

    def _need_frames(self) -> None:
        if not self.frames:
            raise ValueError("no turret position added yet: call add(left, right, yaw) first")

    def top_down(self, *, size: int = 600, bins: Sequence[DistanceBin] = PAPER_BINS, floor: bool = False) -> np.ndarray:
        """The paper's picture: the robot as a blue dot at the centre, obstacle points (and
        the floor in gray with ``floor=True``) seen from above, coloured by ``bins`` of
        horizontal distance, with range rings at the bin limits. BGR uint8 (size, size)."""
        self._need_frames()
        if not isinstance(size, int) or size < 64:
            raise ValueError(f"size must be an int >= 64 pixels, got {size!r}")
        checked = _check_bins(bins)
        img = np.full((size, size, 3), 255, np.uint8)
        px_per_m = (size / 2 - 10) / self.max_range
        centre = size // 2

        def to_px(xy: np.ndarray) -> np.ndarray:
            # x forward is up the picture, y left is to the left.
            return np.stack([centre - xy[:, 1] * px_per_m, centre - xy[:, 0] * px_per_m], axis=1).round().astype(int)

        p = self.points
        if floor:
            f = p[np.abs(p[:, 2]) <= self.floor_tolerance]
            q = to_px(f[:, :2])
            img[np.clip(q[:, 1], 0, size - 1), np.clip(q[:, 0], 0, size - 1)] = (220, 220, 220)
        for b in checked:
            if math.isfinite(b.below):
                cv2.circle(img, (centre, centre), int(round(b.below * px_per_m)), (200, 200, 200), 1, cv2.LINE_AA)
        obs = self.obstacle_points()
        dist = np.hypot(obs[:, 0], obs[:, 1])
        q = to_px(obs[:, :2])
        ok = np.all((q >= 0) & (q < size), axis=1)
        colours = _bin_colours(dist, checked)
        img[q[ok, 1], q[ok, 0]] = colours[ok]
        cv2.circle(img, (centre, centre), 6, (255, 0, 0), -1, cv2.LINE_AA)
        font = cv2.FONT_HERSHEY_SIMPLEX
        for k, b in enumerate(checked):
            label = f"< {b.below * 100:.0f} cm" if math.isfinite(b.below) else f">= {checked[k - 1].below * 100:.0f} cm"
            cv2.rectangle(img, (8, 8 + 16 * k), (20, 20 + 16 * k), b.bgr, -1)
            cv2.putText(img, label, (26, 19 + 16 * k), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        # Title, orientation and a scale bar, so the picture reads on its own.
        k = len(checked)
        cv2.putText(img, "distance from the turret axis", (26, 19 + 16 * k), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        cv2.circle(img, (14, 14 + 16 * (k + 1)), 5, (255, 0, 0), -1, cv2.LINE_AA)
        cv2.putText(
            img, "robot; rings at the bin limits", (26, 19 + 16 * (k + 1)), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA
        )
        title = "terrain, top view (x forward = up, y left = left)"
        (tw, _), _ = cv2.getTextSize(title, font, 0.45, 1)
        cv2.putText(img, title, (max(4, size - tw - 8), size - 30), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
        bar_m = next((m for m in (5.0, 2.0, 1.0, 0.5, 0.2, 0.1) if m * px_per_m <= size / 4), 0.1)
        x1 = size - 10
        x0 = x1 - int(round(bar_m * px_per_m))
        cv2.rectangle(img, (x0, size - 16), (x1, size - 12), (0, 0, 0), -1)
        label = f"{bar_m:g} m"
        (lw, _), _ = cv2.getTextSize(label, font, 0.4, 1)
        cv2.putText(img, label, (x0 - lw - 6, size - 10), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
        return img

    def overlay(self, left: int | np.ndarray = -1, *, rows: int = 4, cols: int = 6) -> np.ndarray:
        """A left image with distances written on it (the paper's figure 7c): in each of
        rows x cols cells, how near the cell's surfaces come (10th percentile of the horizontal
        distances of its pixels from the turret axis), coloured by the paper's bins.

        ``left`` is the index of an added frame, or the left image (gray or BGR) of one.
        """
        self._need_frames()
        rows, cols = positive_int(rows, "rows"), positive_int(cols, "cols")
        if isinstance(left, np.ndarray):
            bgr = left if left.ndim == 3 else cv2.cvtColor(np.ascontiguousarray(left), cv2.COLOR_GRAY2BGR)
            matches = [f for f in self.frames if f.left_bgr.shape == bgr.shape and np.array_equal(f.left_bgr, bgr)]
            if not matches:
                raise ValueError("left is not the left image of any frame added to this map")
            frame = matches[-1]
        elif isinstance(left, (int, np.integer)) and not isinstance(left, bool):
            if not -len(self.frames) <= int(left) < len(self.frames):
                raise ValueError(f"left must index one of the {len(self.frames)} frames, got {left}")
            frame = self.frames[int(left)]
        else:
            raise TypeError(f"left must be a frame index or a left image, got {type(left).__name__}")
        img = frame.left_bgr.copy()
        scale = max(1, 640 // img.shape[1])
        img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        h, w = frame.distance.shape
        for i in range(rows):
            for j in range(cols):
                y0, y1 = i * h // rows, (i + 1) * h // rows
                x0, x1 = j * w // cols, (j + 1) * w // cols
                cell = frame.distance[y0:y1, x0:x1]
                vals = cell[np.isfinite(cell)]
                cv2.rectangle(img, (x0 * scale, y0 * scale), (x1 * scale - 1, y1 * scale - 1), (255, 255, 255), 1)
                if vals.size < 20:
                    continue
                v = float(np.percentile(vals, 10))
                colour = tuple(int(c) for c in _bin_colours(np.array([v]), PAPER_BINS)[0])
                text = f"{v * 100:.0f} cm"
                org = (x0 * scale + 6, (y0 + y1) * scale // 2 - 10)
                draw_text_box(img, [text], org, scale=0.5, background=colour)  # type: ignore[arg-type]
        bins = ", ".join(f"< {b.below * 100:.0f}" for b in PAPER_BINS if math.isfinite(b.below))
        draw_text_box(
            img,
            [
                f"nearest distance per cell, cm (10th percentile), turret yaw {math.degrees(frame.yaw):.0f} deg",
                f"box colour: distance bin ({bins} cm and beyond, as on the top view)",
            ],
            (4, img.shape[0] - 44),
            scale=0.45,
        )
        return img

    def save_ply(self, path: str | Path) -> Path:
        """Write the merged cloud as binary little-endian PLY (float x y z in metres, uchar
        red green blue), atomically; Open3D, MeshLab and CloudCompare read it."""
        self._need_frames()
        p = self.points.astype("<f4")
        c = self.colours[:, ::-1].astype(np.uint8)  # BGR to RGB
        header = (
            "ply\nformat binary_little_endian 1.0\ncomment stereors terrain map, robot frame, metres\n"
            f"element vertex {len(p)}\nproperty float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n"
        )
        rec = np.empty(len(p), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
        rec["x"], rec["y"], rec["z"] = p[:, 0], p[:, 1], p[:, 2]
        rec["r"], rec["g"], rec["b"] = c[:, 0], c[:, 1], c[:, 2]
        return write_bytes_atomic(path, header.encode("ascii") + rec.tobytes())

    def save_pictures(self, folder: str | Path) -> dict[str, Path]:
        """Write the top-down map, every frame's overlay and the occupancy grid as PNGs, and the
        grid as map_server files (``terrain_occupancy.yaml`` + ``.pgm``)."""
        from ..figures import occupancy_picture

        out = Path(folder)
        files = {"top_down": write_image(out / "terrain_top_down.png", self.top_down())}
        for k, f in enumerate(self.frames):
            files[f"overlay_{k}"] = write_image(
                out / f"overlay_{k:02d}_yaw{math.degrees(f.yaw):05.1f}.png", self.overlay(k)
            )
        grid = self.occupancy_grid()
        files["occupancy"] = write_image(
            out / "terrain_occupancy.png", occupancy_picture(grid, title="terrain occupancy", pose=(0.0, 0.0, 0.0))
        )
        files["occupancy_map"] = grid.save(out / "terrain_occupancy.yaml")
        return files


def _at_depth_edge(disparity: np.ndarray, jump: float = 1.0) -> np.ndarray:
    """Pixels whose 5 x 5 neighbourhood spans more than ``jump`` pixels of disparity: at a
    silhouette the matcher smears foreground and background into points floating between
    them, which a map should not show as obstacles."""
    filled = np.nan_to_num(disparity, nan=0.0).astype(np.float32)
    element = np.ones((5, 5), np.uint8)
    spread = cv2.dilate(filled, element) - cv2.erode(filled, element)
    return spread > jump


def _check_bins(bins: Sequence[DistanceBin]) -> tuple[DistanceBin, ...]:
    if isinstance(bins, (str, bytes)) or not isinstance(bins, Sequence) or not bins:
        raise TypeError("bins must be a non-empty sequence of DistanceBin")
    out = tuple(bins)
    for b in out:
        if not isinstance(b, DistanceBin):
            raise TypeError(f"bins must hold DistanceBin values, got {type(b).__name__}")
    limits = [b.below for b in out]
    if any(not b > a for a, b in zip(limits, limits[1:], strict=False)) or limits[0] <= 0:
        raise ValueError(f"bins must have increasing positive limits, got {limits}")
    if math.isfinite(limits[-1]):
        raise ValueError(f"bins: the last bin must be unbounded (below = inf), got {limits[-1]}")
    return out


def _bin_colours(distance: np.ndarray, bins: Sequence[DistanceBin]) -> np.ndarray:
    limits = np.array([b.below for b in bins])
    idx = np.searchsorted(limits, distance, side="right")
    palette = np.array([b.bgr for b in bins], np.uint8)
    return palette[np.clip(idx, 0, len(bins) - 1)]


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) float32 and RGB colours (N, 3) uint8 of a PLY file written by
    :meth:`TerrainMapper.save_ply` (binary little-endian x y z red green blue)."""
    data = Path(path).read_bytes()
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise ValueError(f"{path} is not a PLY file")
    header = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in header:
        raise ValueError(f"{path}: only binary little-endian PLY is read")
    count = next(int(line.split()[2]) for line in header if line.startswith("element vertex"))
    rec = np.frombuffer(
        data,
        dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")],
        count=count,
        offset=end + len(b"end_header\n"),
    )
    return np.stack([rec["x"], rec["y"], rec["z"]], axis=1), np.stack([rec["r"], rec["g"], rec["b"]], axis=1)
