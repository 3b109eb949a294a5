"""``stereors occupancy``: the stereo occupancy grid of one pair (ground plane, obstacles above
it), optionally fused with a LIDAR map_server map.

The camera's pose over the floor is fitted from the pair unless ``--camera-height`` and
``--pitch`` (degrees) are both given; ``--pose X Y YAW`` (metres, degrees) places the robot in
the LIDAR map and so needs ``--lidar-map``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from .._io import write_image
from ..maps.occupancy import OccupancyGrid
from ..maps.stereo_occupancy import StereoOccupancyMapper
from .options import (
    add_command,
    add_matcher_options,
    add_output,
    add_rig_options,
    angle_deg,
    check_range_reaches,
    check_rig_options,
    library_default,
    metres,
    num_disparities_for,
    read_pair,
    rig_for_pair,
)
from .runner import warn

__all__ = ["add_parser"]


def _default(name: str) -> Any:
    return library_default(StereoOccupancyMapper, name)


def _occupancy(args: argparse.Namespace) -> int:
    from ..figures import disparity_picture, occupancy_picture

    check_rig_options(args)
    if (args.camera_height is None) != (args.pitch is None):
        raise ValueError(
            "--camera-height and --pitch go together (or give neither: both are then fitted "
            "from the floor the pair sees)"
        )
    if args.pose is not None and not args.lidar_map:
        raise ValueError("--pose places the robot in a LIDAR map: give --lidar-map too")
    lidar = OccupancyGrid.load(args.lidar_map) if args.lidar_map else None
    left, right = read_pair(args.left, args.right)
    rig, rectify = rig_for_pair(args, left.shape[1], left.shape[0])
    left, right = rectify(left, right)
    n = num_disparities_for(args, rig)
    pitch = None if args.pitch is None else math.radians(args.pitch)
    mapper = StereoOccupancyMapper(
        rig,
        camera_height=args.camera_height,
        pitch=pitch,
        resolution=args.resolution,
        max_range=args.max_range,
        matcher=args.matcher,
        num_disparities=n,
        free_rays=args.free_rays,
    )
    x, y, yaw_deg = args.pose if args.pose is not None else (0.0, 0.0, 0.0)
    pose = (x, y, math.radians(yaw_deg))
    result = mapper.compute_all(left, right, like=lidar, pose=pose)
    check_range_reaches("occupancy", result.disparity, n, rig)
    if result.ground.plane is not None:
        g = result.ground.plane
        print(
            f"ground plane: camera {g.camera_height:.3f} m above the floor, pitch {math.degrees(g.pitch):.2f} deg"
            f" ({result.ground.reason})"
        )
    else:
        warn(
            "occupancy",
            f"no ground plane: {result.ground.reason}; the grid is all unknown. Give --camera-height M "
            "and --pitch DEG of the camera",
        )
    grids = {"stereo_grid": result.grid}
    if lidar is not None:
        grids["lidar_grid"] = lidar
        grids["fused_grid"] = OccupancyGrid.fuse(lidar, result.grid)
        added = (grids["fused_grid"].data == 100) & (lidar.data != 100)
        print(f"cells the camera added to the LIDAR map: {int(added.sum())}")
    out = Path(args.output)
    titles = {"stereo_grid": "stereo occupancy grid", "lidar_grid": "LIDAR map", "fused_grid": "LIDAR + stereo fused"}
    for name, grid in grids.items():
        grid.save(out / f"{name}.yaml")
        write_image(out / f"{name}.png", occupancy_picture(grid, title=titles[name], pose=pose))
    write_image(
        out / "disparity.png", disparity_picture(result.disparity, title="disparity (left view)", max_disparity=n)
    )
    print(f"occupied cells in the stereo grid: {int((result.grid.data == 100).sum())}")
    print(f"written to {out.resolve()}: " + ", ".join(f"{n}.yaml/.pgm/.png" for n in grids) + ", disparity.png")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``stereors occupancy``."""
    p = add_command(
        sub,
        "occupancy",
        "stereo occupancy grid of a pair, optionally fused with a LIDAR map",
        "Occupancy grid (map_server files and a picture) of what stands on the floor ahead of the "
        "camera. Distances in metres, angles in degrees.",
    )
    p.add_argument("left", metavar="LEFT", help="left image file")
    p.add_argument("right", metavar="RIGHT", help="right image file")
    add_rig_options(p)
    add_output(p, "occupancy")
    add_matcher_options(p, num_disparities=_default("num_disparities"))
    p.add_argument(
        "--lidar-map",
        metavar="YAML",
        help="map_server YAML of a LIDAR map to fuse with (the grid is made on its cells)",
    )
    p.add_argument(
        "--pose",
        type=angle_deg,
        nargs=3,
        metavar=("X", "Y", "YAW"),
        help="robot in the LIDAR map's frame: metres, metres, degrees (needs --lidar-map)",
    )
    p.add_argument(
        "--camera-height",
        type=metres,
        metavar="M",
        help="camera height above the floor, metres (with --pitch; omitted: fitted from the floor)",
    )
    p.add_argument(
        "--pitch", type=angle_deg, metavar="DEG", help="downward tilt of the camera, degrees (with --camera-height)"
    )
    p.add_argument("--resolution", type=metres, default=_default("resolution"), help="cell side, metres")
    p.add_argument("--max-range", type=metres, default=_default("max_range"), help="farthest distance mapped, metres")
    p.add_argument("--free-rays", action="store_true", help="mark cells between the camera and the floor free")
    p.set_defaults(func=_occupancy)
