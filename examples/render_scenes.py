"""Write a picture of each ready-made synthetic scene of stereors.synthetic.

Each picture shows the left and right images and the true disparity (and, for the table
scene, a top view of the LIDAR scan over the true obstacle footprints; for the chessboard,
the left views with the true corners). Run from the repository root:

    .venv/bin/python examples/render_scenes.py [-o synthetic-scenes] [--width 320 --height 240]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import numpy as np

from stereors import synthetic as syn
from stereors._io import write_image
from stereors.visualize import colorize_disparity


def _label(image: np.ndarray, text: str) -> np.ndarray:
    out = image.copy()
    cv2.putText(out, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(out, text, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def pair_picture(frame: syn.StereoFrame, title: str) -> np.ndarray:
    finite = frame.disparity[np.isfinite(frame.disparity)]
    top = float(finite.max()) if finite.size else 1.0
    disp = colorize_disparity(frame.disparity, max_disparity=top)
    return np.hstack(
        [
            _label(frame.left_bgr, f"{title}: left"),
            _label(frame.right_bgr, "right"),
            _label(disp, f"true disparity (0-{top:.0f} px)"),
        ]
    )


def lidar_picture(frame: syn.StereoFrame, px_per_m: int = 100) -> np.ndarray:
    fp, lfp = frame.truth["footprint"], frame.truth["lidar_footprint"]
    img = np.full((*fp.grid.shape, 3), 255, np.uint8)
    img[fp.grid == 100] = (200, 200, 255)  # what the camera must see
    img[lfp.grid == 100] = (0, 0, 200)  # what the LIDAR plane cuts
    scale = px_per_m * fp.resolution
    img = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    for x, y in frame.truth["lidar"].points():
        col, row = (x - fp.origin[0]) * px_per_m, (y - fp.origin[1]) * px_per_m
        cv2.circle(img, (int(col), int(row)), 2, (0, 140, 0), -1)
    robot = (int(-fp.origin[0] * px_per_m), int(-fp.origin[1] * px_per_m))
    cv2.circle(img, robot, 5, (255, 0, 0), -1)
    img = img[::-1].copy()  # north (+y) up: OccupancyGrid row 0 is the lowest y
    return _label(img, "LIDAR returns (green) over footprints: all obstacles (pink), LIDAR plane (red)")


def chessboard_picture(views: syn.ChessboardViews) -> np.ndarray:
    tiles = []
    for image, corners in zip(views.left[:6], views.left_corners[:6], strict=False):
        tile = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        for u, v in corners:
            cv2.circle(tile, (int(round(u)), int(round(v))), 2, (0, 0, 255), -1)
        tiles.append(tile)
    return np.vstack([np.hstack(tiles[:3]), np.hstack(tiles[3:6])])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", default="synthetic-scenes", help="output folder (default: %(default)s)")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    args = parser.parse_args()
    out, size = Path(args.output), dict(width=args.width, height=args.height)

    scenes = {
        "plane_at": syn.plane_at(1.5, **size),
        "room_with_obstacles": syn.room_with_obstacles(**size),
        "table_above_lidar": syn.table_above_lidar(**size),
        "gap": syn.gap(image_width=args.width, image_height=args.height),
        "blobs": syn.blobs(**size),
    }
    for name, frame in scenes.items():
        path = write_image(out / f"{name}.png", pair_picture(frame, name))
        print(f"wrote {path}")
    path = write_image(out / "table_above_lidar_scan.png", lidar_picture(scenes["table_above_lidar"]))
    print(f"wrote {path}")
    sweep = syn.turret_sweep([k * math.pi / 4 for k in range(8)], **size)
    tiles = [_label(f.left_bgr, f"yaw {math.degrees(f.truth['yaw']):.0f} deg") for f in sweep]
    path = write_image(out / "turret_sweep.png", np.vstack([np.hstack(tiles[:4]), np.hstack(tiles[4:])]))
    print(f"wrote {path}")
    path = write_image(out / "chessboard_views.png", chessboard_picture(syn.chessboard_views(6, **size)))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
