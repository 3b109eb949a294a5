"""``stereors demo``: the grid-edge-depth map and the LIDAR + stereo occupancy chain on built-in scenes.

On :func:`synthetic.room_with_obstacles`: disparity, depth, Sobel edges, the 5 x 5 GED grid,
compared cell by cell with the true nearest depth. On :func:`synthetic.table_above_lidar`:
the ground plane (camera height and pitch against the truth), the stereo occupancy grid, the
grid of the simulated LIDAR scan, and their fusion, with the tabletop cells the fusion added
that the LIDAR missed. Every result is written as a picture, the grids also as map_server
files; the summary gives per-stage timings.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .._io import write_image
from ..figures import depth_picture, disparity_picture, edges_picture, occupancy_picture
from ..kernels.depth import disparity_to_depth
from ..kernels.edges import sobel_edges
from ..kernels.grid import edge_depth, grid_reduce
from ..maps.ged import GEDMapper
from ..maps.occupancy import OccupancyGrid
from ..maps.stereo_occupancy import StereoOccupancyMapper
from ..matching.sad import sad_disparity
from ..synthetic import Scene, StereoFrame, obstacle_footprint, room_with_obstacles, table_above_lidar

__all__ = ["DemoResult", "add_parser", "run_demo", "format_summary", "true_cell_depths"]

T = TypeVar("T")

FAR_M = 5.0


@dataclass(frozen=True)
class DemoResult:
    """What the demo wrote and measured (times in milliseconds, depths in metres)."""

    out_dir: Path
    files: dict[str, Path]
    timings_ms: dict[str, float]
    grid: np.ndarray
    paper_grid: np.ndarray
    true_grid: np.ndarray
    valid_fraction: float
    within_one_px: float
    objects: list[dict]
    ground: dict[str, float] = field(default_factory=dict)
    fusion: dict[str, float] = field(default_factory=dict)


def _timed(fn: Callable[[], T], repeats: int = 5) -> tuple[T, float]:
    times = []
    result = fn()
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return result, float(np.median(times))


def true_cell_depths(
    frame: StereoFrame, rows: int = 5, cols: int = 5, *, kinds: tuple[str, ...] = ("obstacle", "wall")
) -> np.ndarray:
    """Per grid cell of the left view, the smallest true depth over pixels of objects of
    ``kinds`` (inf where there is none), metres."""
    ids = [i for i, o in enumerate(frame.scene.objects) if o.kind in kinds]
    z = np.where(np.isin(frame.object_ids, ids), frame.depth, np.inf).astype(np.float64)
    z[np.isnan(z)] = np.inf
    return np.array([[c.min() for c in np.array_split(band, cols, axis=1)] for band in np.array_split(z, rows, axis=0)])


def run_demo(out_dir: str | Path = "stereors-demo", *, seed: int = 0) -> DemoResult:
    """Run both demo pipelines and write their pictures and maps to ``out_dir``."""
    out = Path(out_dir)
    timings: dict[str, float] = {}
    room = room_with_obstacles(seed=seed)
    rig = room.rig
    disparity, timings["sad_disparity (nd48, block 25)"] = _timed(
        lambda: sad_disparity(room.left, room.right, num_disparities=48, block_size=25, subpixel=True)
    )
    depth, timings["disparity_to_depth"] = _timed(lambda: disparity_to_depth(disparity, rig))
    edges, timings["sobel_edges"] = _timed(lambda: sobel_edges(room.left))
    ged, timings["edge_depth"] = _timed(lambda: edge_depth(depth, edges, far=FAR_M))
    grid, timings["grid_reduce (5x5 min)"] = _timed(lambda: grid_reduce(ged, 5, 5, reduce="min"))
    paper = GEDMapper.as_published(rig, reference="left")
    paper_map, timings["GEDMapper.compute (paper's settings)"] = _timed(lambda: paper.compute(room.left, room.right))
    # The robot knows how its camera is mounted: the floor can be removed with that plane.
    mapper = GEDMapper.for_robot(
        rig, camera_height=room.camera.camera_height, pitch=room.camera.pitch, reference="left"
    )
    ged_map, timings["GEDMapper.for_robot(...).compute"] = _timed(lambda: mapper.compute(room.left, room.right))

    valid = np.isfinite(disparity) & np.isfinite(room.disparity)
    err = np.abs(disparity[valid] - room.disparity[valid])
    files = {
        "left": write_image(out / "left.png", room.left),
        "right": write_image(out / "right.png", room.right),
        "disparity": write_image(
            out / "disparity.png",
            disparity_picture(disparity, title="disparity, living room (SAD, 25 px block)", max_disparity=48),
        ),
        "depth": write_image(out / "depth.png", depth_picture(depth, title="distance, living room", max_depth=FAR_M)),
        "edges": write_image(out / "edges.png", edges_picture(edges, title="Sobel edges, living room")),
        "ged_grid": out / "ged_grid.png",
    }
    ged_map.plot(files["ged_grid"])
    files["ged_grid_paper"] = out / "ged_grid_paper.png"
    paper_map.plot(files["ged_grid_paper"])

    table = table_above_lidar(seed=seed)
    truth = table.truth
    scan, fp = truth["lidar"], truth["footprint"]
    occ_mapper = StereoOccupancyMapper(table.rig)
    pose = (0.0, table.rig.baseline / 2, 0.0)  # the left camera sits B/2 left of the robot centre
    lidar, timings["OccupancyGrid.from_scans (1 scan)"] = _timed(
        lambda: OccupancyGrid.from_scans(
            [scan],
            [scan.pose],
            resolution=fp.resolution,
            origin=fp.origin,
            shape=fp.grid.shape,
            max_range=scan.max_range,
        )
    )
    stereo, timings["StereoOccupancyMapper (pair to grid)"] = _timed(
        lambda: occ_mapper.compute_all(table.left, table.right, like=lidar, pose=pose)
    )
    fused, timings["OccupancyGrid.fuse"] = _timed(lambda: OccupancyGrid.fuse(lidar, stereo.grid))
    tabletop = (
        obstacle_footprint(Scene(tuple(o for o in table.scene.objects if o.name == "table")), truth["room_bounds"]).grid
        == 100
    )
    added = (fused.data == 100) & (lidar.data != 100)
    ground = {}
    if stereo.ground.plane is not None:
        ground = {
            "height": stereo.ground.plane.camera_height,
            "pitch_deg": math.degrees(stereo.ground.plane.pitch),
            "true_height": table.camera.camera_height,
            "true_pitch_deg": math.degrees(table.camera.pitch),
        }
    fusion = {
        "tabletop_cells": float(tabletop.sum()),
        "lidar_on_tabletop": float((lidar.data[tabletop] == 100).mean()),
        "fused_on_tabletop": float((fused.data[tabletop] == 100).mean()),
        "cells_added": float(added.sum()),
        "added_on_tabletop": float((added & tabletop).sum()),
    }
    files["table_left"] = write_image(out / "table_left.png", table.left)
    files["table_disparity"] = write_image(
        out / "table_disparity.png",
        disparity_picture(stereo.disparity, title="disparity, table above the LIDAR", max_disparity=48),
    )
    titles = {
        "lidar_grid": "LIDAR scan grid",
        "stereo_grid": "stereo occupancy grid",
        "fused_grid": "LIDAR + stereo fused",
    }
    for name, g in (("lidar_grid", lidar), ("stereo_grid", stereo.grid), ("fused_grid", fused)):
        files[name] = write_image(out / f"{name}.png", occupancy_picture(g, title=titles[name], pose=pose))
        files[name + "_yaml"] = g.save(out / f"{name}.yaml")
    return DemoResult(
        out_dir=out,
        files=files,
        timings_ms=timings,
        grid=ged_map.min_depth,
        paper_grid=paper_map.min_depth,
        true_grid=true_cell_depths(room),
        valid_fraction=float(np.isfinite(disparity).mean()),
        within_one_px=float((err <= 1.0).mean()) if err.size else 0.0,
        objects=[
            {"name": o.name, "depth": o.nearest_depth, "range": o.range, "pixels": o.pixels}
            for o in room.objects
            if o.kind == "obstacle" and o.pixels > 0
        ],
        ground=ground,
        fusion=fusion,
    )


def _cells(grid: np.ndarray) -> list[str]:
    return ["  " + " ".join(f"{v:6.2f}" if v < FAR_M else "   far" for v in row) for row in grid]


def format_summary(result: DemoResult) -> str:
    """The terminal summary: timings, accuracy against ground truth, the grids."""
    lines = ["stereors demo - grid-edge-depth (GED) map and LIDAR + stereo occupancy fusion on synthetic scenes", ""]
    lines.append(f"{'step':<40}{'median ms':>10}")
    for name, ms in result.timings_ms.items():
        lines.append(f"{name:<40}{ms:>10.3f}")
    lines += [
        "",
        f"living room: valid disparity pixels {100 * result.valid_fraction:.1f} %;"
        f" within 1 px of ground truth: {100 * result.within_one_px:.1f} %",
        "obstacles (ground truth): " + ", ".join(f"{o['name']} at {o['depth']:.2f} m" for o in result.objects),
        "",
        "GED grid, nearest edge depth per cell (m; 'far' = nothing nearer than 5 m),",
        "GEDMapper.for_robot: left-right check, floor removed with the camera's known pose:",
        *_cells(result.grid),
        "the paper's settings (every Sobel edge counts, the textured floor's too):",
        *_cells(result.paper_grid),
        "true nearest depth of walls and obstacles per cell (the floor's texture also has edges):",
        *_cells(result.true_grid),
    ]
    if result.ground:
        g = result.ground
        lines += [
            "",
            f"ground plane: camera {g['height']:.3f} m up (truth {g['true_height']:.3f}),"
            f" pitch {g['pitch_deg']:.2f} deg (truth {g['true_pitch_deg']:.2f})",
        ]
    else:
        lines += ["", "ground plane: not found"]
    f = result.fusion
    lines += [
        f"table above the LIDAR: tabletop {f['tabletop_cells']:.0f} cells; "
        f"LIDAR marks {100 * f['lidar_on_tabletop']:.1f} % of them, the fused map {100 * f['fused_on_tabletop']:.1f} %",
        f"cells the fusion added that the LIDAR missed: {f['cells_added']:.0f} "
        f"({f['added_on_tabletop']:.0f} on the tabletop)",
        "",
        f"pictures and map_server files written to {result.out_dir.resolve()}:",
    ]
    lines += [f"  {name:<16} {path.name}" for name, path in result.files.items()]
    return "\n".join(lines)


def _run(args: Any) -> int:
    print(format_summary(run_demo(args.output, seed=args.seed)))
    return 0


def add_parser(sub: Any) -> None:
    """Register ``stereors demo``."""
    from .options import add_command, add_output, count

    p = add_command(sub, "demo", "run the mapping steps on the built-in scenes and write pictures")
    add_output(p, "demo")
    p.add_argument("--seed", type=count, default=0, help="scene seed")
    p.set_defaults(func=_run)
