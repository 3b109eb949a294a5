"""Stereo + LIDAR fusion over random tables (``synthetic.random_table``): distributions.

For each seed a 2D LIDAR 0.2 m up sees only the table's legs; the stereo occupancy chain
(``StereoOccupancyMapper``, ground plane fitted to each pair: no pose given) maps the pair
and the grids are fused by seed 002's rule. Over the cells in the camera's view (within
3 m and the horizontal field of view of the left camera) it counts the tabletop cells the
LIDAR misses that the fused grid marks occupied, and the truly free cells (one 5 cm cell
away from any obstacle, 0.2 m from the walls: a wall 3 m away is placed
within about 0.1 m) the fused grid marks occupied, per table; then prints the mean,
5th percentile and worst (lowest) tabletop share, the mean, 95th percentile and worst false
share, and the error of the fitted camera height and pitch.

    .venv/bin/python examples/fusion_accuracy.py                    # held-out seeds 7000-7019
    .venv/bin/python examples/fusion_accuracy.py --seeds 0 20        # the tuning seeds
    .venv/bin/python examples/fusion_accuracy.py --overhangs          # surfaces seen from below joined
    .venv/bin/python examples/fusion_accuracy.py --overhangs --overhang-matcher dense_fast   # joined on DenseStereo's points
    .venv/bin/python examples/fusion_accuracy.py --matcher sad --block 11
    .venv/bin/python examples/fusion_accuracy.py --no-depth-tails     # keep the depth-noise tails
    .venv/bin/python examples/fusion_accuracy.py --no-underside-runs  # unmatched rows under a top left unknown
    .venv/bin/python examples/fusion_accuracy.py --no-uniform-bands   # uniform bands left to the matcher
    .venv/bin/python examples/fusion_accuracy.py --keep-edges         # keep the pixels on vertical depth edges
"""

from __future__ import annotations

import argparse
import math

import cv2
import numpy as np

from stereors import OccupancyGrid, StereoOccupancyMapper, synthetic


def table_figures(seed: int, options: dict, known_pose: bool) -> dict[str, float]:
    frame = synthetic.random_table(seed)
    t = frame.truth
    scan, fp = t["lidar"], t["footprint"]
    lidar = OccupancyGrid.from_scans(
        [scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape, max_range=scan.max_range
    )
    left_y = frame.camera.left_origin[1]
    if known_pose:
        options = dict(options, camera_height=t["camera_height"], pitch=t["pitch"], roll=t["roll"])
    mapper = StereoOccupancyMapper(frame.rig, **options)
    res = mapper.compute_all(frame.left, frame.right, like=lidar, pose=(0.0, float(left_y), 0.0))
    fused = OccupancyGrid.fuse(lidar, res.grid).data == 100
    rows, cols = np.mgrid[0 : fp.grid.shape[0], 0 : fp.grid.shape[1]]
    x, y = lidar.cell_to_world(rows, cols)
    y = y - left_y
    # In view of both cameras: left-image columns from num_disparities + block/2 to the right edge.
    rig = frame.rig
    bearing = np.arctan2(y, x)
    first = mapper.num_disparities + mapper.block_size // 2
    view = (bearing > -math.atan((rig.width - 1 - rig.cx) / rig.focal_px)) & (
        bearing < math.atan((rig.cx - first) / rig.focal_px)
    )
    view &= np.hypot(x, y) < mapper.max_range
    table = (t["table"].grid == 100) & view & (lidar.data != 100)
    # Free: one cell away from any obstacle and from the walls (the footprint holds only obstacles).
    x0, x1, y0, y1 = t["room_bounds"]
    inside = (x > x0 + 0.2) & (x < x1 - 0.2) & (y + left_y > y0 + 0.2) & (y + left_y < y1 - 0.2)
    free = view & inside & ~(cv2.dilate((fp.grid == 100).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    plane = res.ground.plane
    return {
        "top": float(fused[table].mean()) if table.any() else math.nan,
        "false": float(fused[free].mean()),
        "height": (plane.camera_height - t["camera_height"]) if plane else math.nan,
        "pitch": math.degrees(plane.pitch - t["pitch"]) if plane else math.nan,
        "cells": int(table.sum()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", nargs=2, type=int, default=(7000, 7020), metavar=("FIRST", "STOP"))
    ap.add_argument("--matcher", default=None, help="a registered matcher name (default: the mapper's)")
    ap.add_argument("--block", type=int, default=None)
    ap.add_argument("--overhangs", action="store_true", help="join the points of surfaces seen from below")
    ap.add_argument("--overhang-matcher", default=None, help="the matcher whose points the overhang join uses")
    ap.add_argument("--no-depth-tails", action="store_true", help="keep the depth-noise tails along the rays")
    ap.add_argument("--keep-edges", action="store_true", help="keep the mixed pixels on vertical depth edges")
    ap.add_argument(
        "--no-underside-runs", action="store_true", help="leave the unmatched rows under a surface unmapped"
    )
    ap.add_argument("--no-uniform-bands", action="store_true", help="no disparity across uniform bands from their ends")
    ap.add_argument("--verbose", action="store_true", help="one line per table")
    args = ap.parse_args()
    pairs = (("matcher", args.matcher), ("block_size", args.block), ("overhang_matcher", args.overhang_matcher))
    options = {k: v for k, v in pairs if v is not None}
    options["overhangs"] = args.overhangs
    options["depth_tails"] = not args.no_depth_tails
    options["underside_runs"] = not args.no_underside_runs
    options["uniform_bands"] = not args.no_uniform_bands
    if args.keep_edges:
        options["edge_jump"] = None
    seeds = range(*args.seeds)
    for known in (False, True):
        report(seeds, options, known, args.verbose)


def report(seeds: range, options: dict, known: bool, verbose: bool) -> None:
    figs = []
    for s in seeds:
        f = table_figures(s, options, known)
        figs.append(f)
        if verbose:
            print(
                f"  seed {s:5d}: tabletop {100 * f['top']:6.1f} % of {f['cells']:3d}  false {100 * f['false']:5.2f} %  "
                f"height err {f['height']:+.3f} m  pitch err {f['pitch']:+.2f} deg"
            )
    top = np.array([f["top"] for f in figs])
    false = np.array([f["false"] for f in figs])
    h = np.abs([f["height"] for f in figs])
    p = np.abs([f["pitch"] for f in figs])
    name = options.get("matcher", "default matcher")
    ground = "camera height, pitch and roll given" if known else "ground plane fitted to each pair"
    ground += ", overhangs joined" if options.get("overhangs") else ""
    ground += f" on {options['overhang_matcher']}'s points" if options.get("overhang_matcher") else ""
    ground += "" if options.get("depth_tails", True) else ", depth tails kept"
    ground += ", edge pixels kept" if "edge_jump" in options else ""
    ground += "" if options.get("underside_runs", True) else ", no underside runs"
    ground += "" if options.get("uniform_bands", True) else ", no uniform bands"
    print(f"fusion, {name}, {ground}, {len(figs)} tables (seeds {seeds.start}-{seeds.stop - 1})")
    print(
        f"  tabletop cells the LIDAR misses marked occupied %: mean {100 * np.nanmean(top):6.1f}  "
        f"p5 {100 * np.nanpercentile(top, 5):6.1f}  worst {100 * np.nanmin(top):6.1f}"
    )
    print(
        f"  free cells in view marked occupied %:             mean {100 * false.mean():6.2f}  "
        f"p95 {100 * np.percentile(false, 95):6.2f}  worst {100 * false.max():6.2f}"
    )
    if not known:
        print(
            f"  ground fit |height error| m: mean {np.nanmean(h):.3f}  worst {np.nanmax(h):.3f};  "
            f"|pitch error| deg: mean {np.nanmean(p):.2f}  worst {np.nanmax(p):.2f}"
        )
    print(f"  tables under 80 %: {[s for s, f in zip(seeds, figs, strict=False) if not f['top'] >= 0.8]}")


if __name__ == "__main__":
    main()
