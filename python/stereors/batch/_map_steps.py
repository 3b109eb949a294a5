"""The map pipelines of ``stereors run``: seed 000's GED per frame, and the two that
accumulate a map over the recording - the stereo occupancy grid (log-odds over every frame's
grid, in frame order) and the terrain cloud (every frame's points in the map frame).

An accumulating step's workers return each frame's contribution (its grid, its points) and
the parent folds them in frame order, so a run split over processes or machines gives the
serial run's map exactly.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .. import _core
from .._io import write_bytes_atomic, write_image
from ..cloud import _ply_bytes, load_ply
from ..maps.ged import GEDMap, GEDMapper
from ..maps.occupancy import LOG_ODDS_CLAMP, LOG_ODDS_HIT, LOG_ODDS_MISS, OccupancyGrid
from ..maps.stereo_occupancy import StereoOccupancy, StereoOccupancyMapper
from ..measure.terrain import TerrainMapper
from ..sources import Frame
from ._result import FrameResult
from ._steps import Step, finite_or_blank, npy_bytes

__all__ = ["GedStep", "OccupancyAccumulator", "OccupancyStep", "TerrainAccumulator", "TerrainStep"]


def _png(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"could not encode an image of shape {image.shape}")
    return buf.tobytes()


class GedStep(Step):
    """Seed 000's grid-edge-depth map of each frame: the grid picture and the per-cell
    nearest edge depth (metres) as ``.npy``."""

    name = "ged"
    PARAMS = {"matcher": None, "num_disparities": None, "block_size": None, "rows": 5, "cols": 5, "far": 5.0}

    def __init__(self, rig: Any, params: dict[str, Any]) -> None:
        super().__init__(rig, params)
        opts = {k: v for k, v in self.params.items() if v is not None}
        self.mapper = GEDMapper(self.rig, **opts)  # type: ignore[arg-type]

    def compute(self, frame: Frame) -> GEDMap:
        """The frame's GED map (no files)."""
        left, right = self.images(frame)
        return self.mapper.compute(left, right)

    def process(self, frame: Frame) -> FrameResult:
        ged = self.compute(frame)
        near = float(ged.min_depth.min())
        row = {"occupied_cells": int(ged.occupied.sum()), "nearest": finite_or_blank(near) if near < ged.far else ""}
        files = {f"ged/{frame.index:06d}.png": _png(ged.plot()), f"ged/{frame.index:06d}.npy": npy_bytes(ged.min_depth)}
        return self.result(frame, row, files, {"min_depth": ged.min_depth, "disparity": ged.disparity})

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        return {"min_depth": np.load(folder / next(p for p in paths if p.endswith(".npy")), allow_pickle=False)}


class OccupancyStep(Step):
    """Seed 002's stereo occupancy grid of each frame, on one fixed map of ``map_size``
    metres square centred on the map origin (each frame placed at its pose, or at the origin
    when the source has none); the frames' grids are integrated in log-odds into ``map``."""

    name = "occupancy"
    accumulates = True
    CONTRIBUTION = ("grid",)
    PARAMS = {
        "matcher": None,
        "num_disparities": None,
        "block_size": None,
        "camera_height": None,
        "pitch": None,
        "resolution": 0.05,
        "max_range": 3.0,
        "map_size": 12.0,
    }

    def __init__(self, rig: Any, params: dict[str, Any]) -> None:
        super().__init__(rig, params)
        p = dict(self.params)
        size, res = float(p.pop("map_size")), float(p["resolution"])
        if not size > 0:
            raise ValueError(f"map_size must be > 0 metres, got {size}")
        if p["pitch"] is not None:
            p["pitch"] = math.radians(p["pitch"])
        self.mapper = StereoOccupancyMapper(self.rig, **{k: v for k, v in p.items() if v is not None})  # type: ignore[arg-type]
        n = int(math.ceil(size / res))
        self.like = OccupancyGrid.empty((n, n), resolution=res, origin=(-n * res / 2, -n * res / 2), frame="map")

    def compute(self, frame: Frame) -> StereoOccupancy:
        """The frame's grid on the fixed map, with its disparity and ground fit (no files)."""
        left, right = self.images(frame)
        pose = frame.pose if frame.pose is not None else (0.0, 0.0, 0.0)
        return self.mapper.compute_all(left, right, like=self.like, pose=pose)

    def process(self, frame: Frame) -> FrameResult:
        out = self.compute(frame)
        g = out.grid
        # map_server's "raw" mode keeps the values themselves, so the grid reads back exactly.
        yaml_path = f"grids/{frame.index:06d}.yaml"
        files = _grid_files(g, yaml_path)
        row = {
            "occupied_cells": int((g.data == 100).sum()),
            "free_cells": int((g.data == 0).sum()),
            "ground": "yes" if out.ground.plane is not None else out.ground.reason,
        }
        return self.result(frame, row, files, {"grid": g, "disparity": out.disparity})

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        return {"grid": OccupancyGrid.load(folder / next(p for p in paths if p.endswith(".yaml")))}

    def accumulator(self) -> OccupancyAccumulator:
        return OccupancyAccumulator()


def _grid_files(grid: OccupancyGrid, yaml_path: str) -> dict[str, bytes]:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        written = grid.save(Path(tmp) / Path(yaml_path).name, mode="raw")
        pgm = written.with_suffix(".pgm")
        return {yaml_path: written.read_bytes(), str(Path(yaml_path).with_suffix(".pgm")): pgm.read_bytes()}


class OccupancyAccumulator:
    """Log-odds integration of the frames' grids in frame order: the same clamped sums as
    :meth:`stereors.OccupancyGrid.from_observations` over all of them, one grid at a time."""

    def __init__(self) -> None:
        self.first: OccupancyGrid | None = None
        self.log_odds: np.ndarray | None = None
        self.frames = 0

    def add(self, data: dict[str, Any]) -> None:
        g = data["grid"]
        if self.first is None:
            self.first, self.log_odds = g, np.zeros(g.shape, np.float32)
        assert self.log_odds is not None
        self.log_odds = _core.integrate_observation(self.log_odds, g.data, LOG_ODDS_HIT, LOG_ODDS_MISS, *LOG_ODDS_CLAMP)
        self.frames += 1

    def grid(self) -> OccupancyGrid:
        assert self.first is not None and self.log_odds is not None
        return OccupancyGrid(
            _core.log_odds_to_occupancy(self.log_odds), self.first.resolution, self.first.origin, self.first.frame
        )

    def finish(self, folder: Path) -> dict[str, Any]:
        if self.first is None:
            return {}
        g = self.grid()
        yaml_path = g.save(folder / "map.yaml")
        g.plot(folder / "map.png")
        return {"map": yaml_path.name, "map_picture": "map.png", "map_occupied_cells": int(g.occupied().sum())}


class TerrainStep(Step):
    """Seed 004's terrain cloud: each frame's points in the map frame (the turret yaw is the
    pose's yaw; the pose's x, y move the robot), per frame as PLY; merged into
    ``terrain.ply``, a map_server grid and the top-down picture."""

    name = "terrain"
    accumulates = True
    CONTRIBUTION = ("points", "colors")
    PARAMS = {
        "matcher": None,
        "turret_height": 0.3,
        "pitch": 3.0,
        "min_range": 0.3,
        "max_range": 3.0,
        "cell_size": 0.05,
        "subpixel": True,
    }

    def __init__(self, rig: Any, params: dict[str, Any]) -> None:
        super().__init__(rig, params)
        self.options = self._mapper_options(self.params)

    @staticmethod
    def _mapper_options(p: dict[str, Any]) -> dict[str, Any]:
        return dict(
            turret_offset=(0.0, 0.0, float(p["turret_height"])),
            pitch=math.radians(float(p["pitch"])),
            matcher=p["matcher"],
            min_range=p["min_range"],
            max_range=p["max_range"],
            cell_size=p["cell_size"],
            subpixel=bool(p["subpixel"]),
        )

    def compute(self, frame: Frame) -> tuple[np.ndarray, np.ndarray, float]:
        """The frame's points in the map frame (float32 (N, 3) metres), their RGB colours
        (uint8 (N, 3)) and the floor tolerance that splits obstacle points (metres)."""
        left, right = self.images(frame)
        x, y, yaw = frame.pose if frame.pose is not None else (0.0, 0.0, 0.0)
        mapper = TerrainMapper(self.rig, **self.options)  # type: ignore[arg-type]
        mapper.add(left, right, yaw)
        pts = (mapper.points + np.array([x, y, 0.0])).astype(np.float32)
        colors = np.ascontiguousarray(mapper.colours[:, ::-1])  # BGR to RGB
        return pts, colors, float(mapper.floor_tolerance)

    def process(self, frame: Frame) -> FrameResult:
        pts, colors, floor = self.compute(frame)
        data = _ply_bytes(pts, colors, f"stereors terrain frame {frame.index}, map frame, metres")
        row = {"points": int(len(pts)), "obstacle_points": int((pts[:, 2] > floor).sum())}
        return self.result(frame, row, {f"terrain/{frame.index:06d}.ply": data}, {"points": pts, "colors": colors})

    def load(self, folder: Path, paths: list[str]) -> dict[str, Any]:
        pts, colors = load_ply(folder / paths[0])
        return {"points": pts, "colors": colors}

    def accumulator(self) -> TerrainAccumulator:
        assert self.rig is not None
        return TerrainAccumulator(TerrainMapper(self.rig, **self.options))


class TerrainAccumulator:
    """The frames' points concatenated in frame order, mapped by a TerrainMapper's own
    occupancy grid and top-down picture."""

    def __init__(self, mapper: TerrainMapper) -> None:
        self.mapper = mapper
        self.points: list[np.ndarray] = []
        self.colors: list[np.ndarray] = []

    def add(self, data: dict[str, Any]) -> None:
        self.points.append(np.asarray(data["points"], np.float32))
        self.colors.append(np.asarray(data["colors"], np.uint8))

    def finish(self, folder: Path) -> dict[str, Any]:
        if not self.points:
            return {}
        pts, colors = np.concatenate(self.points), np.concatenate(self.colors)
        write_bytes_atomic(folder / "terrain.ply", _ply_bytes(pts, colors, "stereors terrain map, map frame, metres"))
        m = self.mapper
        # The mapper's map functions read its merged points; hand it the recording's.
        m._points, m._colours = [pts.astype(np.float64)], [colors[:, ::-1]]
        m.frames = [None] * len(self.points)  # type: ignore[list-item]
        # The frames were added at their own poses: the grid is in the recording's map frame.
        dataclasses.replace(m.occupancy_grid(), frame="map").save(folder / "terrain_map.yaml")
        write_image(folder / "terrain_top_down.png", m.top_down())
        return {
            "map": "terrain_map.yaml",
            "cloud": "terrain.ply",
            "map_picture": "terrain_top_down.png",
            "points": int(len(pts)),
        }
