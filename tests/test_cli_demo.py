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
    # Ground truth: the nearest object is what the grid's minimum must find.
    nearest = min(o["depth"] for o in result.objects)
    assert abs(float(np.min(result.grid)) - nearest) < 0.05
    assert result.within_one_px > 0.9
    assert result.grid.shape == (5, 5)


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
