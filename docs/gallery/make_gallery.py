"""Regenerate the README's gallery: run every stereors subcommand that writes pictures on the
synthetic scenes and on the real data (STEREORS_TEST_DATA, default ../shared/data), and keep a
small copy of each kind of picture in docs/gallery/ (``make gallery``).

Each copy is shrunk to at most 640 px wide and palette-quantised so it stays under 100 KB.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from stereors.cli import main

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
DATA = Path(os.environ.get("STEREORS_TEST_DATA", ROOT.parent / "shared" / "data")).resolve()
MAX_WIDTH = 640
MAX_BYTES = 100_000


def keep(src: Path, name: str) -> None:
    """Copy ``src`` as docs/gallery/``name``.png, shrunk and quantised."""
    from PIL import Image

    image = cv2.imread(str(src), cv2.IMREAD_COLOR)
    if image is None:
        raise SystemExit(f"gallery: {src} was not written")
    width = MAX_WIDTH
    while True:
        scale = min(1.0, width / image.shape[1])
        small = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA) if scale < 1 else image
        rgb = Image.fromarray(np.ascontiguousarray(small[:, :, ::-1]))
        target = HERE / f"{name}.png"
        rgb.quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(target, optimize=True)
        if target.stat().st_size < MAX_BYTES or width < 300:
            break
        width = int(width * 0.85)
    print(f"{target.relative_to(ROOT)}: {small.shape[1]}x{small.shape[0]} px, {target.stat().st_size // 1024} KB")


def run(*argv: str) -> None:
    code = main(list(argv))
    if code not in (0, 1):
        raise SystemExit(f"gallery: stereors {' '.join(argv)} failed with exit code {code}")


def main_gallery() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        run("demo", "-o", str(t / "demo"))
        for src, name in (
            ("disparity", "demo_disparity"),
            ("depth", "demo_depth"),
            ("edges", "demo_edges"),
            ("ged_grid", "demo_ged_grid"),
            ("stereo_grid", "demo_stereo_grid"),
            ("lidar_grid", "demo_lidar_grid"),
            ("fused_grid", "demo_fused_grid"),
        ):
            keep(t / "demo" / f"{src}.png", name)
        run("gap", "--synthetic", "-q", "-o", str(t / "gap"))
        keep(t / "gap" / "gap.png", "gap_synthetic")
        run("objects", "--synthetic", "-q", "-o", str(t / "objects"))
        keep(t / "objects" / "objects_000.png", "objects_synthetic")
        run("terrain", "--synthetic", "-q", "--positions", "8", "-o", str(t / "terrain"))
        keep(t / "terrain" / "terrain_top_down.png", "terrain_top_down")
        keep(t / "terrain" / "terrain_occupancy.png", "terrain_occupancy")
        keep(sorted((t / "terrain").glob("overlay_00_*.png"))[0], "terrain_overlay")
        if not DATA.is_dir():
            print(f"gallery: no real data at {DATA}; only the synthetic pictures were made", file=sys.stderr)
            return
        kitti = DATA / "kitti2015_000046"
        run(
            "ged",
            str(kitti / "image_2_000046_10.png"),
            str(kitti / "image_3_000046_10.png"),
            "--focal",
            "721.5377",
            "--baseline",
            "0.537",
            "--min-distance",
            "4",
            "--far",
            "40",
            "-o",
            str(t / "kitti"),
        )
        keep(t / "kitti" / "ged_grid.png", "kitti_ged_grid")
        keep(t / "kitti" / "disparity.png", "kitti_disparity")
        run(
            "objects",
            str(kitti / "image_2_*.png"),
            str(kitti / "image_3_*.png"),
            "--focal",
            "721.5377",
            "--baseline",
            "0.537",
            "-q",
            "-o",
            str(t / "kitti_objects"),
        )
        keep(t / "kitti_objects" / "objects_000.png", "objects_kitti")
        chess = DATA / "opencv_stereo_calib_chessboard"
        run(
            "calibrate",
            str(chess / "left*.jpg"),
            str(chess / "right*.jpg"),
            "--square",
            "0.025",
            "-q",
            "--pictures",
            "1",
            "-o",
            str(t / "calib"),
        )
        keep(sorted((t / "calib" / "rig_corners").glob("*.png"))[0], "calibrate_corners")
        run(
            "rectify",
            str(chess / "left03.jpg"),
            str(chess / "right03.jpg"),
            "--rig",
            str(t / "calib" / "rig.yaml"),
            "-o",
            str(t / "rectified"),
        )
        keep(t / "rectified" / "left03_side_by_side.png", "rectify_side_by_side")
        run(
            "objects",
            str(chess / "left0*.jpg"),
            str(chess / "right0*.jpg"),
            "--rig",
            str(t / "calib" / "rig.yaml"),
            "-q",
            "-o",
            str(t / "chess_objects"),
        )
        keep(t / "chess_objects" / "objects_004.png", "objects_chessboard")
        run("lidar", str(DATA / "lidar2d_breezyslam_mines" / "exp2.dat"), "--every", "4", "-o", str(t / "lidar"))
        keep(t / "lidar" / "lidar_grid.png", "lidar_mines")


if __name__ == "__main__":
    main_gallery()
