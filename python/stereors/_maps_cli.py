"""``stereors ged`` and ``stereors occupancy``: seed 000's GED map and seed 002's stereo
occupancy grid (optionally fused with a LIDAR map) for one pair of image files.

``--rig`` names either a stereors calibration file (``stereors calibrate``; the pair is then
rectified first) or a small YAML file with the rectified rig's ``focal_px``, ``baseline``
(metres), ``cx``, ``cy``, ``width`` and ``height``. Without it, ``ged`` assumes seed 000's
rig (f = 428 px at 320 px wide, B = 7 cm, centred principal point).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml  # type: ignore[import-untyped]

from ._core import StereoError
from ._io import write_image
from .calibration import StereoCalibration
from .calibration.datasets import read_dataset_calibration
from .ged import GEDMapper
from .matchers import MATCHERS
from .occupancy import OccupancyGrid
from .rig import StereoRig
from .stereo_occupancy import StereoOccupancyMapper
from .visualize import colorize_disparity

__all__ = ["add_map_commands", "read_rig"]


def read_rig(path: str | Path) -> StereoRig | StereoCalibration:
    """A calibration file, a data set's calibration (Middlebury / ETH3D ``calib.txt``, KITTI
    ``calib_cam_to_cam.txt``), or a YAML mapping of StereoRig's fields (``doffs`` optional)."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"rig file {p} does not exist")
    try:
        return StereoCalibration.load(p)
    except StereoError as exc:
        if "not a stereors calibration file" not in str(exc) and "FileStorage" not in str(exc):
            raise
    text = p.read_text(errors="replace")
    if re.search(r"^\s*(cam0\s*=|P_rect_02\s*:)", text, re.MULTILINE):
        return read_dataset_calibration(p)
    try:
        fields = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"rig file {p} is neither a calibration nor a YAML rig: {exc}") from None
    names = ("focal_px", "baseline", "cx", "cy", "width", "height")
    if not isinstance(fields, dict) or any(n not in fields for n in names):
        raise ValueError(f"rig file {p} must be a calibration file or hold {', '.join(names)}")
    return StereoRig(**{n: fields[n] for n in names}, doffs=fields.get("doffs", 0.0))


def _read_pair(args: argparse.Namespace) -> tuple[np.ndarray, np.ndarray]:
    images = []
    for name in ("left", "right"):
        path = getattr(args, name)
        img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if img is None:
            raise SystemExit(f"stereors {args.command}: cannot read {name} image {path}")
        images.append(img)
    return images[0], images[1]


def _seed000_rig(width: int, height: int) -> StereoRig:
    return StereoRig(focal_px=428.0 * width / 320.0, baseline=0.07, cx=(width - 1) / 2, cy=(height - 1) / 2,
                     width=width, height=height)


def _ged(args: argparse.Namespace) -> int:
    left, right = _read_pair(args)
    rig: Any = read_rig(args.rig) if args.rig else _seed000_rig(left.shape[1], left.shape[0])
    # Options left out take GEDMapper's defaults (the settings measured on real scenes).
    given = {k: getattr(args, k) for k in ("block_size", "matcher", "min_edge_pixels", "cell_percentile") if getattr(args, k) is not None}
    if args.lr_check is not None:
        given["lr_check"] = None if args.lr_check == 0 else args.lr_check
    mapper = GEDMapper(rig, num_disparities=args.num_disparities, rows=args.rows, cols=args.cols, far=args.far,
                       reference=args.reference, ground=args.ground, **given)
    ged = mapper.compute(left, right)
    out = Path(args.output)
    ged.plot(out / "ged_grid.png")
    write_image(out / "disparity.png", colorize_disparity(ged.disparity, max_disparity=args.num_disparities))
    write_image(out / "edges.png", (ged.edges * 255).astype(np.uint8))
    print(f"GED map ({args.rows} x {args.cols}), nearest edge depth per cell in metres ('far' = none within {args.far} m):")
    for row, seen in zip(ged.min_depth, ged.measured):
        print("  " + " ".join((f"{v:6.2f}" if v < args.far else "   far") + (" " if s else "?") for v, s in zip(row, seen)))
    print("  (? = the matcher's search does not reach this cell)")
    print(f"pictures written to {out.resolve()}: ged_grid.png, disparity.png, edges.png")
    return 0


def _occupancy(args: argparse.Namespace) -> int:
    left, right = _read_pair(args)
    rig = read_rig(args.rig)
    if isinstance(rig, StereoCalibration):
        from .calibration import Rectifier

        left, right = Rectifier(rig).rectify(left, right)
        rig = rig.rig
    height = args.camera_height
    pitch = None if args.pitch is None else math.radians(args.pitch)
    mapper = StereoOccupancyMapper(rig, camera_height=height, pitch=pitch, resolution=args.resolution,
                                   max_range=args.max_range, matcher=args.matcher, free_rays=args.free_rays)
    lidar = OccupancyGrid.load(args.lidar_map) if args.lidar_map else None
    pose = tuple(args.pose) if args.pose else (0.0, 0.0, 0.0)
    result = mapper.compute_all(left, right, like=lidar, pose=pose)
    out = Path(args.output)
    if result.ground.plane is not None:
        g = result.ground.plane
        print(f"ground plane: camera {g.camera_height:.3f} m above the floor, pitch {math.degrees(g.pitch):.2f} deg")
    else:
        print(f"no ground plane: {result.ground.reason}")
    grids = {"stereo_grid": result.grid}
    if lidar is not None:
        grids["lidar_grid"] = lidar
        grids["fused_grid"] = OccupancyGrid.fuse(lidar, result.grid)
        added = (grids["fused_grid"].data == 100) & (lidar.data != 100)
        print(f"cells the camera added to the LIDAR map: {int(added.sum())}")
    for name, grid in grids.items():
        grid.save(out / f"{name}.yaml")
        grid.plot(out / f"{name}.png")
    write_image(out / "disparity.png", colorize_disparity(result.disparity))
    print(f"occupied cells in the stereo grid: {int((result.grid.data == 100).sum())}")
    print(f"written to {out.resolve()}: " + ", ".join(f"{n}.yaml/.pgm/.png" for n in grids) + ", disparity.png")
    return 0


def add_map_commands(sub: Any) -> None:
    ged = sub.add_parser("ged", help="seed 000's grid-edge-depth obstacle map of a stereo pair")
    ged.add_argument("left")
    ged.add_argument("right")
    ged.add_argument("--rig", help="calibration file or rig YAML (default: seed 000's 320x240 rig scaled to the image)")
    ged.add_argument("-o", "--output", default="stereors-ged", help="output folder (default: %(default)s)")
    ged.add_argument("--num-disparities", type=int, default=48)
    ged.add_argument("--block-size", type=int, default=None, help="matching window, pixels (default: 5)")
    ged.add_argument("--rows", type=int, default=5)
    ged.add_argument("--cols", type=int, default=5)
    ged.add_argument("--far", type=float, default=5.0, help="metres reported where nothing is found")
    ged.add_argument("--reference", choices=("right", "left"), default="right")
    ged.add_argument("--matcher", choices=sorted(MATCHERS), default=None, help="default: stereors_sgbm (the paper: sad)")
    ged.add_argument("--min-edge-pixels", type=int, default=None, help="fewest edge pixels that make an obstacle (default: 3)")
    ged.add_argument("--cell-percentile", type=float, default=None,
                     help="cell value = this percentile of its edge depths (default: 1; 0 with --min-edge-pixels 1 = the paper's minimum)")
    ged.add_argument("--lr-check", type=float, default=None, help="left-right check tolerance, pixels (default: 1; 0 = off)")
    ged.add_argument("--ground", choices=("keep", "remove"), default="keep", help="drop floor edges found by the ground plane")
    ged.set_defaults(func=_ged)

    occ = sub.add_parser("occupancy", help="seed 002's stereo occupancy grid, optionally fused with a LIDAR map")
    occ.add_argument("left")
    occ.add_argument("right")
    occ.add_argument("--rig", required=True, help="calibration file or rig YAML")
    occ.add_argument("-o", "--output", required=True, help="output folder")
    occ.add_argument("--lidar-map", help="map_server YAML of a LIDAR map to fuse with (the grid is made on its cells)")
    occ.add_argument("--pose", type=float, nargs=3, metavar=("X", "Y", "YAW"),
                     help="robot-frame origin in the LIDAR map's frame (metres, radians)")
    occ.add_argument("--camera-height", type=float, help="metres (with --pitch; default: from the ground plane)")
    occ.add_argument("--pitch", type=float, help="downward tilt in degrees (with --camera-height)")
    occ.add_argument("--resolution", type=float, default=0.05, help="metres per cell (default: %(default)s)")
    occ.add_argument("--max-range", type=float, default=3.0, help="metres (default: %(default)s)")
    occ.add_argument("--matcher", choices=sorted(MATCHERS), default="cv2_sgbm")
    occ.add_argument("--free-rays", action="store_true", help="mark cells between the camera and the floor free")
    occ.set_defaults(func=_occupancy)
