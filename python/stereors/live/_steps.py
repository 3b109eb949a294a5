"""The map steps of the live pipeline: the per-frame steps of ``stereors run``
(:mod:`stereors.batch`) fed with the pipeline's own rectified pair and its one disparity.

The pipeline matches each pair once; every map step's matcher is the frame's
:class:`~stereors.live._frame_disparity.FrameDisparity`, so a map is exactly what the step
computes on its own with that matcher, without matching the same pair twice.
"""

from __future__ import annotations

import dataclasses
import time
from collections import deque
from concurrent.futures import Executor, wait
from typing import Any

import numpy as np

from ..batch._map_steps import GedStep, OccupancyAccumulator, OccupancyStep, TerrainStep
from ..batch._measure_steps import GapStep, ObjectsStep
from ..maps.occupancy import OccupancyGrid, fuse_occupancy
from ..rig import StereoRig
from ..sources import Frame
from ._frame_disparity import FrameDisparity

__all__ = ["STEPS", "LiveSteps"]

#: The steps a live pipeline can run, in the order it runs them.
STEPS = ("disparity", "depth", "ged", "occupancy", "objects", "gap", "terrain")

# The GED and occupancy mappers' settings the pipeline changes from their defaults: GED's
# histogram equalisation would make it match a different pair than the one shown.
_GED_LIVE = {"equalize": False}


class LiveSteps:
    """The chosen steps for one rig and one matcher setting, with the maps they accumulate.

    Parameters
    ----------
    rig : StereoRig
        The rectified rig.
    steps : sequence of str
        Names from :data:`STEPS`.
    shared : FrameDisparity
        The matcher every step uses.
    num_disparities, block_size : int
        The matcher's search range and window (the maps' reach and GED's window).
    params : dict
        Step name -> options: those of the ``stereors run`` step, and for ``"ged"`` /
        ``"occupancy"`` any setting of :class:`stereors.GEDConfig` /
        :class:`stereors.maps.stereo_occupancy.StereoOccupancyConfig`.
    lidar_map : OccupancyGrid, optional
        A LIDAR map the stereo map is fused into (Vyroubalová's rule); the stereo map is made
        over its cells (instead of the occupancy step's ``map_size`` square).
    terrain_frames : int
        Frames of terrain points kept (the newest), so a long run's cloud stays bounded.
    """

    def __init__(
        self,
        rig: StereoRig,
        steps: tuple[str, ...],
        shared: FrameDisparity,
        num_disparities: int,
        block_size: int,
        params: dict[str, dict[str, Any]],
        lidar_map: OccupancyGrid | None = None,
        terrain_frames: int = 72,
    ) -> None:
        self.rig, self.steps = rig, steps
        self.ged: GedStep | None = None
        self.occupancy: OccupancyStep | None = None
        self.objects: ObjectsStep | None = None
        self.gap: GapStep | None = None
        self.terrain: TerrainStep | None = None
        for name in ("ged", "occupancy", "objects", "gap", "terrain"):
            if name not in steps:
                continue
            cls: Any = {"ged": GedStep, "occupancy": OccupancyStep, "objects": ObjectsStep, "gap": GapStep}.get(
                name, TerrainStep
            )
            given = dict(params.get(name, {}))
            own = {k: given.pop(k) for k in list(given) if k in cls.PARAMS}
            if name in ("ged", "occupancy"):
                own.update(num_disparities=num_disparities, block_size=block_size)
            step = cls(rig, {**own, "matcher": shared})
            if name == "ged":
                given = {**_GED_LIVE, **given}
            if name in ("ged", "occupancy"):
                fields = type(step.mapper.config).__dataclass_fields__
                wrong = sorted(set(given) - set(fields))
                if wrong:
                    raise TypeError(
                        f"step {name!r} takes no option {', '.join(wrong)}; it takes "
                        f"{', '.join(sorted(set(cls.PARAMS) | set(fields)))}"
                    )
                if given:
                    # The step's own fresh mapper takes the further settings (its frozen
                    # config replaced, validated); a fixed ground plane it holds stays.
                    object.__setattr__(step.mapper, "config", dataclasses.replace(step.mapper.config, **given))
            elif given:
                raise TypeError(f"step {name!r} takes no option {', '.join(sorted(given))}")
            setattr(self, name, step)
        self.accumulated = OccupancyAccumulator() if self.occupancy is not None else None
        if lidar_map is not None:
            if not isinstance(lidar_map, OccupancyGrid):
                raise TypeError(f"lidar_map must be an OccupancyGrid, got {type(lidar_map).__name__}")
            if self.occupancy is None:
                raise ValueError("lidar_map needs the 'occupancy' step")
            # The stereo map is made over the LIDAR map's cells (the frames' poses in its frame).
            self.occupancy.like = lidar_map
        self.lidar_map = lidar_map
        self.terrain_points: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=max(1, int(terrain_frames)))
        # The mirrored pair is matched too when a map checks left against right or maps the right view.
        built: list[Any] = [getattr(self, "ged"), getattr(self, "occupancy")]  # noqa: B009 - set by setattr above
        mappers = [st.mapper for st in built if st is not None]
        self.mirrored = any(m.lr_check is not None or getattr(m, "reference", "left") == "right" for m in mappers)

    def _compute(self, name: str, frame: Frame) -> tuple[Any, float]:
        """Step ``name``'s own result on ``frame`` and the milliseconds it took."""
        t0 = time.perf_counter()
        step: Any = getattr(self, name)
        raw = step.compute(frame)
        return raw, (time.perf_counter() - t0) * 1000.0

    def _fold(self, name: str, raw: Any, out: dict[str, Any]) -> None:
        """The frame's result of step ``name`` into ``out``, the maps accumulated (in frame order)."""
        if name == "ged":
            out["ged"] = raw
        elif name == "occupancy":
            assert self.accumulated is not None
            self.accumulated.add({"grid": raw.grid})
            grid = self.accumulated.grid()
            if self.lidar_map is not None:
                grid = OccupancyGrid(
                    fuse_occupancy(self.lidar_map.data, grid.data), grid.resolution, grid.origin, grid.frame
                )
            out["occupancy"] = grid
            out["frame_grid"] = raw
        elif name in ("objects", "gap"):
            out[name] = raw[1]
        elif name == "terrain":
            pts, colors, _ = raw
            self.terrain_points.append((pts, colors))
            out["terrain"] = (
                np.concatenate([p for p, _ in self.terrain_points]),
                np.concatenate([c for _, c in self.terrain_points]),
            )

    def run(self, frame: Frame, timings: dict[str, float], pool: Executor | None = None) -> dict[str, Any]:
        """Every chosen map step on ``frame`` (already rectified), timing each (ms).

        With ``pool``, the steps run at once (each in its own thread: the kernels release
        the GIL, so GED's and the occupancy grid's share the cores); the maps are then
        accumulated in step order, so the results are those of the steps one after another.
        """
        names = [n for n in self.steps if n not in ("disparity", "depth")]
        if pool is not None and len(names) > 1:
            futures = {n: pool.submit(self._compute, n, frame) for n in names[1:]}
            try:
                done = {names[0]: self._compute(names[0], frame)}
            finally:  # no step of this frame may still run when the next frame's start
                wait(futures.values())
            done.update({n: f.result() for n, f in futures.items()})
        else:
            done = {n: self._compute(n, frame) for n in names}
        out: dict[str, Any] = {}
        for name in names:
            raw, ms = done[name]
            t0 = time.perf_counter()
            self._fold(name, raw, out)
            timings[name] = ms + (time.perf_counter() - t0) * 1000.0
        return out
