"""`stereors ged` and `stereors occupancy` on files."""

from __future__ import annotations

import cv2
import pytest
import yaml

from stereors import OccupancyGrid, synthetic
from stereors.cli import main


@pytest.fixture(scope="module")
def table_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("pair")
    f = synthetic.table_above_lidar()
    cv2.imwrite(str(d / "L.png"), f.left_bgr)
    cv2.imwrite(str(d / "R.png"), f.right_bgr)
    r = f.rig
    (d / "rig.yaml").write_text(
        yaml.safe_dump(dict(focal_px=r.focal_px, baseline=r.baseline, cx=r.cx, cy=r.cy, width=r.width, height=r.height))
    )
    s, fp = f.truth["lidar"], f.truth["footprint"]
    OccupancyGrid.from_scans([s], [s.pose], origin=fp.origin, shape=fp.grid.shape).save(d / "lidar.yaml")
    return d


def test_ged_command(table_files, capsys, tmp_path):
    d = table_files
    assert main(["ged", str(d / "L.png"), str(d / "R.png"), "--rig", str(d / "rig.yaml"), "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "GED map (5 x 5)" in out and len([ln for ln in out.splitlines() if ln.startswith("  ") and "." in ln]) >= 5
    for name in ("ged_grid.png", "disparity.png", "edges.png"):
        assert cv2.imread(str(tmp_path / name)) is not None


def test_occupancy_command_fuses_with_a_lidar_map(table_files, capsys, tmp_path):
    d = table_files
    args = [
        "occupancy",
        str(d / "L.png"),
        str(d / "R.png"),
        "--rig",
        str(d / "rig.yaml"),
        "--lidar-map",
        str(d / "lidar.yaml"),
        "--pose",
        "0",
        "0.035",
        "0",
        "-o",
        str(tmp_path),
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "ground plane: camera 0.5" in out and "cells the camera added" in out
    fused = OccupancyGrid.load(tmp_path / "fused_grid.yaml")
    lidar = OccupancyGrid.load(d / "lidar.yaml")
    assert fused.same_geometry(lidar) and (fused.data == 100).sum() > (lidar.data == 100).sum() + 200
    assert cv2.imread(str(tmp_path / "fused_grid.png")) is not None


def test_commands_reject_bad_files(table_files, tmp_path, capsys):
    d = table_files
    assert main(["ged", str(tmp_path / "none.png"), str(d / "R.png"), "--rig", str(d / "rig.yaml")]) == 2
    assert "no such image file" in capsys.readouterr().err
    (tmp_path / "rig.yaml").write_text("focal_px: 1\n")
    assert (
        main(
            ["occupancy", str(d / "L.png"), str(d / "R.png"), "--rig", str(tmp_path / "rig.yaml"), "-o", str(tmp_path)]
        )
        == 2
    )
    assert "rig YAML without baseline" in capsys.readouterr().err
    assert (
        main(["occupancy", str(d / "L.png"), str(d / "R.png"), "--rig", str(tmp_path / "no.yaml"), "-o", str(tmp_path)])
        == 2
    )
    assert "rig file" in capsys.readouterr().err


def test_ged_command_reads_a_data_sets_calib_txt(test_data, capsys, tmp_path):
    # Middlebury 2014 Motorcycle with its calib.txt (baseline in mm, doffs 32.778 px): the
    # printed cells are metres, between the scene's nearest and farthest true depths.
    folder = test_data / "middlebury2014_trainingQ_motorcycle"
    args = [
        "ged",
        str(folder / "im0.png"),
        str(folder / "im1.png"),
        "--rig",
        str(folder / "calib.txt"),
        "--reference",
        "left",
        "--num-disparities",
        "80",
        "--far",
        "10",
        "-o",
        str(tmp_path),
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    cells = [
        float(v.rstrip("?"))
        for ln in out.splitlines()
        if ln.startswith("  ") and "." in ln
        for v in ln.split()
        if v.rstrip("?").replace(".", "").isdigit()
    ]
    assert len(cells) >= 20
    z_near, z_far = 999.421 * 0.193001 / (63.0 + 32.778), 999.421 * 0.193001 / (9.3 + 32.778)
    assert all(z_near * 0.95 <= z <= z_far * 1.05 for z in cells), cells
