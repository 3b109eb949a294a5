"""`stereors demo` writes its pictures and a summary, and measures the scenes it renders."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

import stereors
from stereors.cli.demo import format_summary, run_demo


def _stereors_command() -> list[str]:
    exe = Path(sys.executable).with_name("stereors")
    return [str(exe)] if exe.exists() else [shutil.which("stereors") or "stereors"]


def test_demo_command_writes_pictures_and_summary(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.run(_stereors_command() + ["demo", "-o", str(out)], capture_output=True, text=True, check=True)
    assert str(out.resolve()) in proc.stdout
    assert "GED grid" in proc.stdout and "sad_disparity" in proc.stdout
    for name in ("disparity.png", "depth.png", "ged_grid.png", "lidar_grid.png", "stereo_grid.png", "fused_grid.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.size > 0, name
    for name in ("lidar_grid", "stereo_grid", "fused_grid"):
        assert stereors.OccupancyGrid.load(out / f"{name}.yaml").shape == (60, 100)
    assert "cells the fusion added that the LIDAR missed" in proc.stdout
    assert not list(out.glob("*.tmp")), "no temporary files left behind"


def test_demo_measures_the_scenes_it_renders(tmp_path):
    result = run_demo(tmp_path)
    # It renders the synthetic room and finds its furniture.
    assert {"chair 1", "table 1"} <= {o["name"] for o in result.objects}
    assert "chair 1" in format_summary(result)
    for key in ("disparity", "depth", "ged_grid"):
        assert result.files[key].exists()
    # GED against the true nearest depth of walls and obstacles, in the cells the matcher
    # sees (the left 60 columns are blind with 48 disparities and a 25 px block).
    seen = (result.true_grid < 2.0) & (np.arange(5)[None, :] > 0)
    err = np.abs(result.grid - result.true_grid)[seen]
    assert seen.sum() >= 10 and err.mean() < 0.02 and (err / result.true_grid[seen]).max() < 0.05
    assert (result.grid[np.isinf(result.true_grid)] == 5.0).all()
    assert result.within_one_px > 0.9
    assert result.grid.shape == (5, 5)
    # The table scene: LIDAR alone misses the tabletop, the fusion adds it.
    assert result.fusion["lidar_on_tabletop"] == 0.0
    assert result.fusion["fused_on_tabletop"] >= 0.9
    assert abs(result.ground["height"] - result.ground["true_height"]) < 0.02
    assert abs(result.ground["pitch_deg"] - result.ground["true_pitch_deg"]) < 1.0


def test_public_names_are_exported():
    for name in stereors.__all__:
        assert hasattr(stereors, name), name
