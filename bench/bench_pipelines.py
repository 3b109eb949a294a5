"""The grid-edge-depth (GED) pipeline and the stereo occupancy chain at 320 x 240, stage by stage.

Prints the median time of each stage, the whole GED pipeline's frames per second, and the
same GED pipeline written with cv2 + numpy only (equalizeHist, StereoBM with the same 48
disparities and 25 px block, f B / d, cv2.Sobel with MATLAB's automatic threshold, np.where,
a reshape-min over the 5 x 5 cells), measured side by side in this run, with their ratio.

    .venv/bin/python bench/bench_pipelines.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os

import cv2
import numpy as np

import stereors
from _timing import compare, median_ms
from stereors import GEDMapper, OccupancyGrid, StereoOccupancyMapper, synthetic
from stereors.maps.ground import fit_ground_plane
from stereors.maps.stereo_occupancy import occupancy_from_stereo


def cv2_numpy_ged(left: np.ndarray, right: np.ndarray, bm, fb: float) -> np.ndarray:
    """The GED steps with cv2 + numpy only (left reference)."""
    l, r = cv2.equalizeHist(left), cv2.equalizeHist(right)
    raw = bm.compute(l, r)
    d = raw.astype(np.float32) / 16.0
    with np.errstate(divide="ignore"):
        z = np.where(d > 0, fb / d, np.inf).astype(np.float32)
    gx = cv2.Sobel(l, cv2.CV_32F, 1, 0, ksize=3)
    gy = cv2.Sobel(l, cv2.CV_32F, 0, 1, ksize=3)
    mag = gx * gx + gy * gy
    edges = mag > 4.0 * mag.mean()
    ed = np.where(edges & np.isfinite(z), z, np.float32(5.0))
    return ed.reshape(5, 48, 5, 64).min(axis=(1, 3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=31)
    args = parser.parse_args()
    threads = int(os.environ.get("RAYON_NUM_THREADS", os.cpu_count() or 1))
    cv2.setNumThreads(threads)
    room = synthetic.room_with_obstacles()
    left, right, rig = room.left, room.right, room.rig
    fb = rig.focal_px * rig.baseline
    print(f"320 x 240, threads: stereors (rayon) {threads}, cv2 {cv2.getNumThreads()}; median of {args.repeats} runs\n")

    print("GED map, stage by stage (stereors, left reference):")
    eq = cv2.equalizeHist(left), cv2.equalizeHist(right)
    d = stereors.sad_disparity(*eq, num_disparities=48, block_size=25, subpixel=True)
    z = stereors.disparity_to_depth(d, rig)
    e = stereors.sobel_edges(eq[0])
    g = stereors.edge_depth(z, e, far=5.0)
    stages = {
        "equalizeHist x2 (cv2)": lambda: (cv2.equalizeHist(left), cv2.equalizeHist(right)),
        "sad_disparity (48, block 25, subpixel)": lambda: stereors.sad_disparity(
            *eq, num_disparities=48, block_size=25, subpixel=True
        ),
        "disparity_to_depth": lambda: stereors.disparity_to_depth(d, rig),
        "sobel_edges": lambda: stereors.sobel_edges(eq[0]),
        "edge_depth": lambda: stereors.edge_depth(z, e, far=5.0),
        "grid_reduce 5x5 min": lambda: stereors.grid_reduce(g, 5, 5),
    }
    for name, fn in stages.items():
        print(f"  {name:<50}{median_ms(fn, args.repeats):8.3f} ms")

    ours_left = GEDMapper(rig, reference="left")
    ours_right = GEDMapper(rig, reference="right")
    robot = GEDMapper.for_robot(rig, camera_height=room.camera.camera_height, pitch=room.camera.pitch, reference="left")
    bm = cv2.StereoBM.create(numDisparities=48, blockSize=25)
    # The peer and our left-reference pipeline interleaved: their ratio is the figure to trust.
    timed = compare(lambda: cv2_numpy_ged(left, right, bm, fb), lambda: ours_left.compute(left, right), args.repeats)
    t_left, t_cv2 = timed.ours_s * 1e3, timed.peer_s * 1e3
    t_right = median_ms(lambda: ours_right.compute(left, right), args.repeats)
    t_robot = median_ms(lambda: robot.compute(left, right), args.repeats)
    print("\nwhole GED pipeline (no rectification):")
    print(f"  {'stereors GEDMapper, reference left':<42}{t_left:8.3f} ms  {1e3 / t_left:7.0f} fps")
    print(f"  {'stereors GEDMapper, reference right':<42}{t_right:8.3f} ms  {1e3 / t_right:7.0f} fps")
    print(f"  {'stereors GEDMapper.for_robot (LR check)':<42}{t_robot:8.3f} ms  {1e3 / t_robot:7.0f} fps")
    print(f"  {'cv2 + numpy (StereoBM), left reference':<42}{t_cv2:8.3f} ms  {1e3 / t_cv2:7.0f} fps")
    print(f"  ratio cv2+numpy / stereors (left reference): {t_cv2 / t_left:.2f}x")

    table = synthetic.table_above_lidar()
    scan, fp = table.truth["lidar"], table.truth["footprint"]
    mapper = StereoOccupancyMapper(table.rig)
    res = mapper.compute_all(table.left, table.right)
    plane = res.ground.require()
    labels = plane.classify(res.disparity)
    lidar = OccupancyGrid.from_scans([scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape)
    print("\nstereo occupancy chain, stage by stage (table_above_lidar):")
    stages = {
        "matcher cv2_sgbm (one view; x2 with the LR check)": lambda: mapper._match(table.left, table.right, 48, 5),
        "fit_ground_plane (RANSAC 200 + LSQ)": lambda: fit_ground_plane(res.disparity, table.rig),
        "classify (equation 11)": lambda: plane.classify(res.disparity),
        "occupancy_from_stereo (projection)": lambda: occupancy_from_stereo(labels, res.disparity, plane),
        "from_scans (720 beams, 60 x 100)": lambda: OccupancyGrid.from_scans(
            [scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape
        ),
        "fuse": lambda: OccupancyGrid.fuse(lidar, lidar),
        "wls_filter (optional)": lambda: stereors.wls_filter(res.disparity, table.left),
        "StereoOccupancyMapper.compute (whole)": lambda: mapper.compute(table.left, table.right),
    }
    for name, fn in stages.items():
        print(f"  {name:<50}{median_ms(fn, args.repeats):8.3f} ms")


if __name__ == "__main__":
    main()
