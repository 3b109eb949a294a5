"""LIDAR + stereo fusion (Vyroubalová) on ``synthetic.table_above_lidar``: per seed, the share of
the tabletop's footprint cells the LIDAR grid and the fused grid mark occupied, the share of
truly free cells in the camera's view (within 3 m and +-20.5 degrees, one 5 cm cell away from
any obstacle) the fused grid marks occupied, and the ground plane's camera height and pitch
against the truth; for each matcher.

    .venv/bin/python examples/fusion_accuracy.py
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from stereors import OccupancyGrid, StereoOccupancyMapper, synthetic

MATCHERS = [("cv2_sgbm", 5), ("sad", 11), ("cv2_bm", 11)]


def main() -> None:
    print(f"{'matcher':<10}{'block':>6}{'seed':>6}{'LIDAR on top %':>16}{'fused on top %':>16}{'false %':>9}"
          f"{'height m':>10}{'pitch deg':>11}")
    for seed in range(5):
        frame = synthetic.table_above_lidar(seed=seed)
        scan, fp = frame.truth["lidar"], frame.truth["footprint"]
        lidar = OccupancyGrid.from_scans([scan], [scan.pose], origin=fp.origin, shape=fp.grid.shape, max_range=scan.max_range)
        table = synthetic.obstacle_footprint(synthetic.Scene(tuple(o for o in frame.scene.objects if o.name == "table")),
                                             frame.truth["room_bounds"]).grid == 100
        rows, cols = np.mgrid[0 : fp.grid.shape[0], 0 : fp.grid.shape[1]]
        x, y = lidar.cell_to_world(rows, cols)
        y = y - frame.rig.baseline / 2
        view = (np.abs(np.arctan2(y, x)) < math.atan(frame.rig.width / 2 / frame.rig.focal_px)) & (np.hypot(x, y) < 3.0)
        free = view & ~(cv2.dilate((fp.grid == 100).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
        for name, block in MATCHERS:
            res = StereoOccupancyMapper(frame.rig, matcher=name, block_size=block).compute_all(
                frame.left, frame.right, like=lidar, pose=(0.0, frame.rig.baseline / 2, 0.0))
            fused = OccupancyGrid.fuse(lidar, res.grid).data == 100
            plane = res.ground.plane
            h, p = (plane.camera_height, math.degrees(plane.pitch)) if plane else (math.nan, math.nan)
            print(f"{name:<10}{block:>6}{seed:>6}{100 * (lidar.data[table] == 100).mean():>16.1f}"
                  f"{100 * fused[table].mean():>16.1f}{100 * fused[free].mean():>9.2f}{h:>10.3f}{p:>11.2f}")
    print(f"truth: camera height {frame.camera.camera_height} m, pitch {math.degrees(frame.camera.pitch):.2f} deg")


if __name__ == "__main__":
    main()
