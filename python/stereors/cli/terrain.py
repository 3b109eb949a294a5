"""``stereors terrain``: a 360-degree map around the robot (point cloud, top-down picture,
occupancy grid with map_server files) from a turret sweep of stereo pairs.

The source is a folder of pairs whose file names carry the turret yaw in degrees
(``left_yaw090.png`` / ``right_yaw090.png``) or a CSV file with the columns
``left,right,yaw_deg``; or the built-in sweep with ``--synthetic``. Without ``--pitch`` the
rig is taken as level: a tilted camera then maps the floor as obstacles, so the command warns.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
from pathlib import Path
from typing import Any

from ..measure.terrain import TerrainMapper
from .options import (
    add_command,
    add_matcher_options,
    add_output,
    add_rig_options,
    add_synthetic_options,
    angle_deg,
    check_rig_options,
    library_default,
    load_pairs,
    metres,
    number,
    positive_int,
    progress,
)
from .runner import warn

__all__ = ["add_parser", "yaw_pairs"]

_YAW = re.compile(r"yaw[_-]?(-?\d+(?:\.\d+)?)", re.IGNORECASE)


def yaw_pairs(source: str | Path) -> list[tuple[Path, Path, float]]:
    """(left, right, yaw in radians) of a terrain sweep: a CSV with columns left, right,
    yaw_deg (paths relative to the CSV), or a folder whose ``left*``/``right*`` file names
    carry ``yaw<degrees>``. Raises ``ValueError`` for a missing, unpaired or repeated yaw."""
    src = Path(source)
    items: list[tuple[Path, Path, float]] = []
    if src.is_file():
        with src.open(newline="") as fh:
            reader = csv.DictReader(fh)
            missing = {"left", "right", "yaw_deg"} - set(reader.fieldnames or ())
            if missing:
                raise ValueError(f"{src}: the CSV needs columns left, right, yaw_deg; missing {sorted(missing)}")
            for n, row in enumerate(reader, start=2):
                try:
                    yaw = float(row["yaw_deg"])
                except (TypeError, ValueError):
                    raise ValueError(f"{src} line {n}: yaw_deg {row['yaw_deg']!r} is not a number") from None
                if not math.isfinite(yaw):
                    raise ValueError(f"{src} line {n}: yaw_deg must be finite, got {yaw}")
                items.append((src.parent / row["left"], src.parent / row["right"], math.radians(yaw)))
    elif src.is_dir():

        def by_yaw(prefix: str) -> dict[float, Path]:
            found: dict[float, Path] = {}
            for p in sorted(src.glob(f"{prefix}*")):
                m = _YAW.search(p.stem)
                if m is None:
                    raise ValueError(f"{p.name}: no yaw in the file name (expected e.g. {prefix}_yaw090.png)")
                yaw = float(m.group(1))
                if yaw in found:
                    raise ValueError(f"yaw {yaw} degrees appears twice: {found[yaw].name} and {p.name}")
                found[yaw] = p
            return found

        lefts, rights = by_yaw("left"), by_yaw("right")
        if set(lefts) != set(rights):
            odd = sorted(set(lefts) ^ set(rights))
            raise ValueError(f"yaw angles {odd} degrees have a left or a right image but not both")
        items = [(lefts[y], rights[y], math.radians(y)) for y in sorted(lefts)]
    else:
        raise FileNotFoundError(f"no such folder or CSV file: {str(src)!r}")
    if not items:
        raise ValueError(f"{src}: no stereo pairs found")
    seen: dict[float, int] = {}
    for k, (_, _, yaw) in enumerate(items):
        key = round(math.degrees(yaw) % 360.0, 4)
        if key in seen:
            raise ValueError(
                f"{src}: yaw {math.degrees(yaw):g} degrees is given twice (pairs {seen[key] + 1} and {k + 1})"
            )
        seen[key] = k
    return items


def _terrain(args: argparse.Namespace) -> int:
    if args.synthetic:
        from .. import synthetic

        angles = [2 * math.pi * k / args.positions for k in range(args.positions)]
        views = synthetic.turret_sweep(angles, seed=args.seed)
        rig, pairs = views[0].rig, [(v.left_bgr, v.right_bgr) for v in views]
        yaws = angles
        offset, pitch, min_range = (0.0, 0.0, 0.3), math.radians(3.0), 0.5  # the built-in sweep's rig
    else:
        check_rig_options(args)
        if not args.source:
            raise ValueError("give the SOURCE folder or CSV of the sweep (or --synthetic)")
        items = yaw_pairs(args.source)
        rig, pairs = load_pairs(args, [(str(l), str(r)) for l, r, _ in items])
        yaws = [y for _, _, y in items]
        if args.pitch is None:
            warn(
                "terrain",
                "no --pitch given: the rig is taken as level, and a camera tilted down maps the floor "
                "as obstacles. Give --pitch DEG (downward tilt) for a tilted rig",
            )
        pitch_deg = 0.0 if args.pitch is None else args.pitch
        offset, pitch, min_range = (args.offset_x, 0.0, args.camera_height), math.radians(pitch_deg), args.min_distance
    mapper = TerrainMapper(
        rig, turret_offset=offset, pitch=pitch, matcher=args.matcher, min_range=min_range, max_range=args.max_range
    )
    with progress(len(pairs), "terrain", args.quiet) as bar:
        for (left, right), yaw in zip(pairs, yaws, strict=False):
            mapper.add(left, right, yaw)
            bar.update(1)
    out = Path(args.output)
    files = mapper.save_pictures(out)
    files["cloud"] = mapper.save_ply(out / "terrain.ply")
    obs = mapper.obstacle_points()
    grid = mapper.occupancy_grid()
    print(
        f"{len(mapper.frames)} turret positions, {len(mapper.points)} points "
        f"({len(obs)} above the floor) within {args.max_range:g} m"
    )
    if not args.synthetic and args.pitch is None and len(mapper.points):
        share = (grid.data == 100).sum() / max(1, (grid.data >= 0).sum())
        if share > 0.5:
            warn(
                "terrain",
                f"{100 * share:.0f} % of the mapped cells are obstacles: is the floor mapped as "
                "obstacles? Give --pitch DEG and --camera-height M of the rig",
            )
    for name, path in files.items():
        print(f"  {name:<14} {path}")
    return 0


def add_parser(sub: Any) -> None:
    """Register ``stereors terrain``."""
    p = add_command(
        sub,
        "terrain",
        "360-degree terrain map from a turret sweep",
        "Point cloud, top-down picture and occupancy grid (map_server files) around the robot from "
        "stereo pairs taken at several turret yaws. Distances in metres, angles in degrees.",
    )
    p.add_argument(
        "source",
        nargs="?",
        default="",
        metavar="SOURCE",
        help="folder of left_yawDEG/right_yawDEG images, or a CSV left,right,yaw_deg",
    )
    add_rig_options(p)
    add_output(p, "terrain")
    add_matcher_options(p, min_distance=library_default(TerrainMapper, "min_range"))
    p.add_argument(
        "--camera-height",
        type=metres,
        default=library_default(TerrainMapper, "turret_offset")[2],
        metavar="M",
        help="camera height above the floor, metres",
    )
    p.add_argument(
        "--offset-x",
        type=number,
        default=library_default(TerrainMapper, "turret_offset")[0],
        metavar="M",
        help="rig centre ahead of the turret axis, metres",
    )
    p.add_argument(
        "--pitch",
        type=angle_deg,
        metavar="DEG",
        help="downward tilt of the rig, degrees (omitted: level, with a warning)",
    )
    p.add_argument(
        "--max-range",
        type=metres,
        default=library_default(TerrainMapper, "max_range"),
        help="farthest point kept, metres",
    )
    add_synthetic_options(p)
    p.add_argument("--positions", type=positive_int, default=12, help="synthetic turret positions")
    p.set_defaults(func=_terrain)
