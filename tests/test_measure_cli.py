"""The gap, objects and terrain commands, on the synthetic scenes and on image files."""

from __future__ import annotations

import math

import cv2
import numpy as np

from stereors import synthetic
from stereors.cli import main


def test_gap_synthetic(tmp_path, capsys):
    assert main(["gap", "--synthetic", "-q", "--frames", "2", "--width", "0.33", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "class 0.33 m" in out and (tmp_path / "gap.png").stat().st_size > 0


def test_gap_on_files_and_no_gap(tmp_path, capsys):
    f = synthetic.gap(0.22, 0.3)
    cv2.imwrite(str(tmp_path / "left1.png"), f.left_bgr)
    cv2.imwrite(str(tmp_path / "right1.png"), f.right_bgr)
    args = [
        "gap",
        str(tmp_path / "left*.png"),
        str(tmp_path / "right*.png"),
        "-q",
        "-o",
        str(tmp_path / "out"),
        "--focal",
        str(f.rig.focal_px),
        "--baseline",
        str(f.rig.baseline),
    ]
    assert main(args) == 0
    assert "class 0.22 m" in capsys.readouterr().out
    blank = np.full((240, 320, 3), 90, np.uint8)
    cv2.imwrite(str(tmp_path / "left1.png"), blank)
    cv2.imwrite(str(tmp_path / "right1.png"), blank)
    assert main(args) == 1
    assert "no gap measured" in capsys.readouterr().out


def test_gap_needs_a_rig(tmp_path, capsys):
    f = synthetic.gap()
    cv2.imwrite(str(tmp_path / "left1.png"), f.left)
    cv2.imwrite(str(tmp_path / "right1.png"), f.right)
    assert main(["gap", str(tmp_path / "left*.png"), str(tmp_path / "right*.png"), "-q"]) == 2
    assert "--focal" in capsys.readouterr().err


def test_objects_synthetic(tmp_path, capsys):
    assert main(["objects", "--synthetic", "-q", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "4 object(s)" in out and "2.000" in out
    assert (tmp_path / "objects_000.png").is_file()


def test_objects_mismatched_sizes(tmp_path, capsys):
    cv2.imwrite(str(tmp_path / "left1.png"), np.zeros((240, 320), np.uint8))
    cv2.imwrite(str(tmp_path / "right1.png"), np.zeros((200, 320), np.uint8))
    rc = main(
        [
            "objects",
            str(tmp_path / "left*.png"),
            str(tmp_path / "right*.png"),
            "-q",
            "--focal",
            "428",
            "--baseline",
            "0.07",
        ]
    )
    assert rc == 2 and "different sizes" in capsys.readouterr().err


def test_terrain_from_folder(tmp_path, capsys):
    views = synthetic.turret_sweep([0.0, math.pi])
    for v in views:
        deg = round(math.degrees(v.truth["yaw"]))
        cv2.imwrite(str(tmp_path / f"left_yaw{deg:03d}.png"), v.left_bgr)
        cv2.imwrite(str(tmp_path / f"right_yaw{deg:03d}.png"), v.right_bgr)
    out = tmp_path / "out"
    rc = main(
        [
            "terrain",
            str(tmp_path),
            "-q",
            "-o",
            str(out),
            "--focal",
            "428",
            "--baseline",
            "0.07",
            "--camera-height",
            "0.3",
            "--pitch",
            "3",
            "--min-distance",
            "0.5",
        ]
    )
    assert rc == 0
    assert "2 turret positions" in capsys.readouterr().out
    assert (out / "terrain.ply").stat().st_size > 1000 and (out / "terrain_top_down.png").is_file()
    from stereors import OccupancyGrid

    grid = OccupancyGrid.load(out / "terrain_occupancy.yaml")  # map_server files of the merged grid
    assert (grid.data == 100).any() and (grid.data == 0).any()


def test_terrain_duplicate_yaw_is_an_error(tmp_path, capsys):
    csv = tmp_path / "sweep.csv"
    csv.write_text("left,right,yaw_deg\na.png,b.png,90\na.png,b.png,90\n")
    assert main(["terrain", str(csv), "-q", "--focal", "428", "--baseline", "0.07"]) == 2
    assert "twice" in capsys.readouterr().err
