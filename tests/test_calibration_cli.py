"""``stereors calibrate`` and ``stereors rectify`` on OpenCV's sample pairs."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from stereors.calibration import StereoCalibration, find_corners
from stereors.cli import main


@pytest.fixture(scope="module")
def folder(test_data: Path) -> Path:
    path = test_data / "opencv_stereo_calib_chessboard"
    if not path.is_dir():
        pytest.skip(f"OpenCV stereo chessboard sample not found at {path}")
    return path


def test_calibrate_then_rectify(folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rig = tmp_path / "rig.yaml"
    code = main(
        [
            "calibrate",
            str(folder / "left*.jpg"),
            str(folder / "right*.jpg"),
            "--pattern",
            "9x6",
            "--square",
            "0.025",
            "-o",
            str(rig),
            "-q",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    calib = StereoCalibration.load(rig)
    assert len(calib.views) == 13 and calib.square_size == 0.025
    assert sum(line.endswith("  used") for line in out.splitlines()) == 13  # one table row per view
    assert "left09.jpg" in out and "left11.jpg" in out and f"stereo {calib.rms:.3f} px" in out
    pictures = sorted((tmp_path / "rig_corners").glob("*.png"))
    assert len(pictures) == 4
    first = cv2.imread(str(pictures[0]))
    assert first.shape == (480, 1280, 3)

    outdir = tmp_path / "rectified"
    code = main(
        ["rectify", str(folder / "left03.jpg"), str(folder / "right03.jpg"), "--rig", str(rig), "-o", str(outdir)]
    )
    assert code == 0
    left = cv2.imread(str(outdir / "left03_rectified.png"), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(str(outdir / "right03_rectified.png"), cv2.IMREAD_GRAYSCALE)
    side = cv2.imread(str(outdir / "left03_side_by_side.png"))
    assert left.shape == right.shape == (480, 640) and side.shape == (480, 1280, 3)
    cl, cr = find_corners(left), find_corners(right)
    assert cl is not None and cr is not None
    assert float(np.median(np.abs(cl[:, 1] - cr[:, 1]))) < 0.5
    # The guide lines are drawn in green across both halves.
    row = side[16]
    assert np.all(row[:, 1] > 200) and np.all(row[:, 0] < 100)


def test_calibrate_reports_bad_globs_and_shell_expansion(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "rig.yaml")
    assert (
        main(["calibrate", str(tmp_path / "nothing*.jpg"), str(folder / "right*.jpg"), "--square", "1", "-o", out]) == 2
    )
    assert "LEFT_GLOB" in capsys.readouterr().err
    expanded = [str(p) for p in sorted(folder.glob("left0*.jpg"))]
    assert main(["calibrate", *expanded, "--square", "1", "-o", out]) == 2
    assert "quotes" in capsys.readouterr().err
    assert main(["calibrate", str(folder / "left0*.jpg"), str(folder / "right*.jpg"), "--square", "1", "-o", out]) == 2
    assert "matches 9 files but RIGHT_GLOB matches 13" in capsys.readouterr().err
    assert (
        main(
            [
                "calibrate",
                str(folder / "left*.jpg"),
                str(folder / "right*.jpg"),
                "--square",
                "1",
                "-o",
                str(tmp_path / "rig.txt"),
            ]
        )
        == 2
    )
    assert "-o must name a folder or a .yaml" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    for bad in (["--pattern", "9by6"], ["--square", "-1"], ["--square", "abc"], ["--pictures", "-2"]):
        assert main(["calibrate", "a*", "b*", "--square", "1", *bad]) == 2
        assert bad[0] in capsys.readouterr().err
    assert main(["calibrate", "a*", "b*"]) == 2  # --square is required
    assert "--square" in capsys.readouterr().err


def test_rectify_reports_a_bad_rig_file_and_images(
    folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    broken = tmp_path / "rig.yaml"
    broken.write_text("%YAML 1.2\n---\nformat: stereors-calibration\n")
    left, right = str(folder / "left01.jpg"), str(folder / "right01.jpg")
    assert main(["rectify", left, right, "--rig", str(broken), "-o", str(tmp_path / "out")]) == 2
    assert "rig.yaml" in capsys.readouterr().err
    assert main(["rectify", left, right, "--rig", str(tmp_path / "missing.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
