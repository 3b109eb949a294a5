"""``stereors lidar``: the occupancy grid of a 2D LIDAR recording (map_server files and a
picture with the trajectory).

Reads a CoreSLAM/BreezySLAM Hokuyo log (``.dat``: one scan per line with wheel odometry; the
poses come from dead reckoning) or a one-scan CSV of ``angle,range`` (radians, metres; the
scanner at the origin facing +x).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_image
from ..maps.lidar import URG04LX, read_hokuyo_log, read_scan_csv
from ..maps.occupancy import OccupancyGrid
from .options import add_command, add_output, library_default, metres, positive_int

__all__ = ["add_parser"]


def _lidar(args: argparse.Namespace) -> int:
    from ..figures import occupancy_picture

    path = Path(args.log)
    if not path.is_file():
        raise FileNotFoundError(f"LOG {str(path)!r} does not exist")
    if path.suffix.lower() == ".csv":
        angles, ranges = read_scan_csv(path)
        scans, poses = ranges[None, :], np.zeros((1, 3))
        max_range = args.max_range or float(np.nanmax(ranges[np.isfinite(ranges)], initial=1.0)) + args.resolution
    else:
        log = read_hokuyo_log(path)
        if len(log) == 0:
            raise ValueError(f"LOG {str(path)!r} holds no scans")
        keep = slice(0, len(log), args.every)
        angles, scans, poses = log.angles, log.ranges[keep], log.poses[keep]
        max_range = args.max_range or URG04LX.max_range
    grid = OccupancyGrid.from_scans(scans, poses, angles=angles, resolution=args.resolution, max_range=max_range)
    out = Path(args.output)
    yaml_path = grid.save(out / "lidar_grid.yaml")
    title = f"LIDAR map of {path.name} ({len(scans)} scans)"
    picture = occupancy_picture(grid, title=title, pose=tuple(poses[-1]), trajectory=poses[:, :2])
    png = write_image(out / "lidar_grid.png", picture)
    occupied, free = int((grid.data > 65).sum()), int(((grid.data >= 0) & (grid.data < 19.6)).sum())
    print(
        f"{len(scans)} scans, {grid.shape[1]} x {grid.shape[0]} cells of {args.resolution:g} m: "
        f"{occupied} occupied, {free} free, the rest unknown"
    )
    print(f"wrote {yaml_path} (+ .pgm) and {png}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``stereors lidar``."""
    p = add_command(
        sub,
        "lidar",
        "occupancy grid of a 2D LIDAR log (map_server files + picture)",
        "Occupancy grid of a 2D LIDAR recording: a Hokuyo/BreezySLAM .dat log (poses by wheel "
        "odometry) or a one-scan CSV angle,range (radians, metres).",
    )
    p.add_argument("log", metavar="LOG", help="the .dat log or .csv scan")
    add_output(p, "lidar")
    p.add_argument(
        "--resolution",
        type=metres,
        default=library_default(OccupancyGrid.from_scans, "resolution"),
        help="cell side, metres",
    )
    p.add_argument(
        "--max-range",
        type=metres,
        metavar="M",
        help="returns beyond it count as nothing hit, metres (omitted: the sensor's rated reach)",
    )
    p.add_argument("--every", type=positive_int, default=1, help="use every N-th scan of a log")
    p.set_defaults(func=_lidar)
