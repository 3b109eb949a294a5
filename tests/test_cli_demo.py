"""`stereors demo` writes its pictures and a summary; the stub matches the extension."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

import stereors
from stereors.demo import run_demo


def _stereors_command() -> list[str]:
    exe = Path(sys.executable).with_name("stereors")
    return [str(exe)] if exe.exists() else [shutil.which("stereors") or "stereors"]


def test_demo_command_writes_pictures_and_summary(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.run(_stereors_command() + ["demo", "-o", str(out)], capture_output=True, text=True, check=True)
    assert str(out.resolve()) in proc.stdout
    assert "GED grid" in proc.stdout and "sad_disparity" in proc.stdout
    for name in ("disparity.png", "depth.png", "ged_grid.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.size > 0, name
    assert not list(out.glob("*.tmp")), "no temporary files left behind"


def test_demo_measures_the_scene_it_renders(tmp_path):
    result = run_demo(tmp_path)
    # Ground truth: the same grid computed from the renderer's true depth on the same edges.
    frame = stereors.synthetic.room_with_obstacles(seed=0)
    edges = stereors.sobel_edges(frame.left)
    truth_depth = np.where(np.isfinite(frame.depth), frame.depth, np.inf).astype(np.float32)
    truth = stereors.grid_reduce(stereors.edge_depth(truth_depth, edges, far=5.0), 5, 5)
    assert result.grid.shape == truth.shape == (5, 5)
    # Plain SAD with seed 000's 25 px block fattens near objects over far cells and cannot see
    # the left border strip; where both see something the typical cell is within 10 %.
    seen = (result.grid < 5.0) & (truth < 5.0)
    assert seen.sum() >= 15
    assert float(np.median(np.abs(result.grid[seen] - truth[seen]) / truth[seen])) < 0.10, (result.grid, truth)
    assert result.within_one_px > 0.9


def test_stub_matches_the_extension():
    env = dict(os.environ, MYPYPATH=str(Path(stereors.__file__).parent.parent))
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "stereors._core", "--ignore-missing-stub"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_public_names_are_exported():
    for name in stereors.__all__:
        assert hasattr(stereors, name), name
