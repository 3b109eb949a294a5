"""``stereors demo``: seed 000's grid-edge-depth steps on the built-in scene.

Runs SAD disparity, depth, Sobel edges, edge-depth substitution and the 5 x 5 grid minimum,
writes the pictures to a folder and returns what it measured.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, TypeVar

import numpy as np

from ._io import write_image
from .depth import disparity_to_depth
from .disparity import sad_disparity
from .edges import sobel_edges
from .grid import edge_depth, grid_reduce
from .synthetic import room_with_obstacles
from .visualize import colorize_depth, colorize_disparity, draw_grid

__all__ = ["DemoResult", "run_demo", "format_summary"]

T = TypeVar("T")

FAR_M = 5.0


@dataclass(frozen=True)
class DemoResult:
    """What the demo wrote and measured (times in milliseconds, depths in metres)."""

    out_dir: Path
    files: dict[str, Path]
    timings_ms: dict[str, float]
    grid: np.ndarray
    valid_fraction: float
    within_one_px: float
    objects: list[dict]


def _timed(fn: Callable[[], T], repeats: int = 5) -> tuple[T, float]:
    times = []
    result = fn()
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return result, float(np.median(times))


def run_demo(out_dir: str | Path = "stereors-demo", *, seed: int = 0) -> DemoResult:
    """Run the demo pipeline and write its pictures to ``out_dir``."""
    out = Path(out_dir)
    scene = room_with_obstacles(seed=seed)
    rig = scene.rig
    timings: dict[str, float] = {}
    disparity, timings["sad_disparity (nd48, block 25)"] = _timed(
        lambda: sad_disparity(scene.left, scene.right, num_disparities=48, block_size=25)
    )
    depth, timings["disparity_to_depth"] = _timed(lambda: disparity_to_depth(disparity, rig))
    edges, timings["sobel_edges"] = _timed(lambda: sobel_edges(scene.left))
    ged, timings["edge_depth"] = _timed(lambda: edge_depth(depth, edges, far=FAR_M))
    grid, timings["grid_reduce (5x5 min)"] = _timed(lambda: grid_reduce(ged, 5, 5, reduce="min"))

    valid = np.isfinite(disparity)
    err = np.abs(disparity[valid] - scene.disparity[valid])
    files = {
        "left": write_image(out / "left.png", scene.left),
        "right": write_image(out / "right.png", scene.right),
        "disparity": write_image(out / "disparity.png", colorize_disparity(disparity, max_disparity=48)),
        "depth": write_image(out / "depth.png", colorize_depth(depth, max_depth=FAR_M)),
        "edges": write_image(out / "edges.png", (edges * 255).astype(np.uint8)),
        "ged_grid": write_image(out / "ged_grid.png", draw_grid(scene.left, grid, far=FAR_M)),
    }
    return DemoResult(
        out_dir=out,
        files=files,
        timings_ms=timings,
        grid=grid,
        valid_fraction=float(valid.mean()),
        within_one_px=float((err <= 1.0).mean()) if err.size else 0.0,
        objects=[
            {"name": o.name, "depth": o.nearest_depth, "range": o.range, "pixels": o.pixels}
            for o in scene.objects
            if o.kind == "obstacle" and o.pixels > 0
        ],
    )


def format_summary(result: DemoResult) -> str:
    """The terminal summary: timings, accuracy against ground truth, the grid."""
    lines = ["stereors demo - seed 000 grid-edge-depth steps on the synthetic living room", ""]
    lines.append(f"{'step':<34}{'median ms':>10}")
    for name, ms in result.timings_ms.items():
        lines.append(f"{name:<34}{ms:>10.3f}")
    lines += [
        "",
        f"valid disparity pixels: {100 * result.valid_fraction:.1f} %;"
        f" within 1 px of ground truth: {100 * result.within_one_px:.1f} %",
        "objects (ground truth): "
        + ", ".join(f"{o['name']} at {o['depth']:.2f} m" for o in result.objects),
        "",
        "GED grid, nearest edge depth per cell (m; 'far' = nothing nearer than 5 m):",
    ]
    for row in result.grid:
        lines.append("  " + " ".join(f"{v:6.2f}" if v < FAR_M else "   far" for v in row))
    lines += ["", f"pictures written to {result.out_dir.resolve()}:"]
    lines += [f"  {name:<10} {path.name}" for name, path in result.files.items()]
    return "\n".join(lines)
