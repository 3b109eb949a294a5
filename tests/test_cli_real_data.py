"""The command line on real pairs: results or a clear per-pair reason, never an exception, and
no metres without a rig."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from stereors.cli import main

KITTI_F, KITTI_B = "721.5377", "0.537"


@pytest.fixture(scope="module")
def chessboard_rig(test_data, tmp_path_factory) -> Path:
    from stereors.calibration import calibrate_stereo

    folder = test_data / "opencv_stereo_calib_chessboard"
    lefts, rights = sorted(folder.glob("left*.jpg")), sorted(folder.glob("right*.jpg"))
    path = tmp_path_factory.mktemp("chess") / "rig.yaml"
    calibrate_stereo([str(p) for p in lefts], [str(p) for p in rights], pattern=(9, 6), square_size=0.025).save(path)
    return path


def _kitti(test_data) -> list[str]:
    d = test_data / "kitti2015_000046"
    return [str(d / "image_2_*.png"), str(d / "image_3_*.png")]


@pytest.mark.parametrize("threshold", ["otsu", "triangle"])
def test_objects_on_the_kitti_pair(test_data, tmp_path, capsys, threshold):
    rc = main(
        [
            "objects",
            *_kitti(test_data),
            "--focal",
            KITTI_F,
            "--baseline",
            KITTI_B,
            "--threshold",
            threshold,
            "-q",
            "-o",
            str(tmp_path),
        ]
    )
    captured = capsys.readouterr()
    assert rc in (0, 1), captured.err
    assert "image_2_000046_10.png:" in captured.out and "Traceback" not in captured.err
    assert (tmp_path / "objects_000.png").is_file()


def test_objects_on_every_chessboard_pair(test_data, chessboard_rig, tmp_path, capsys):
    folder = test_data / "opencv_stereo_calib_chessboard"
    rc = main(
        [
            "objects",
            str(folder / "left*.jpg"),
            str(folder / "right*.jpg"),
            "--rig",
            str(chessboard_rig),
            "-q",
            "-o",
            str(tmp_path),
        ]
    )
    captured = capsys.readouterr()
    assert rc in (0, 1), captured.err
    names = re.findall(r"^(left\d+\.jpg): (\d+) object\(s\)", captured.out, flags=re.M)
    assert len(names) == 13, captured.out
    assert len(list(tmp_path.glob("objects_*.png"))) == 13


def test_ged_warns_when_the_search_cannot_reach_the_chessboard(test_data, chessboard_rig, tmp_path, capsys):
    folder = test_data / "opencv_stereo_calib_chessboard"
    left, right = str(folder / "left01.jpg"), str(folder / "right01.jpg")
    assert main(["ged", left, right, "--rig", str(chessboard_rig), "-o", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "top of the disparity search" in err and "--min-distance" in err
    assert main(["ged", left, right, "--rig", str(chessboard_rig), "--min-distance", "0.15", "-o", str(tmp_path)]) == 0
    assert "top of the disparity search" not in capsys.readouterr().err


def test_ged_without_a_rig_prints_no_metres(test_data, tmp_path, capsys):
    d = test_data / "eth3d_twoview_terrace"
    assert main(["ged", str(d / "im0.png"), str(d / "im1.png"), "-o", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "needs the rig" in captured.err
    assert not tmp_path.joinpath("ged_grid.png").exists()


def _read_pfm(path: Path) -> np.ndarray:
    with path.open("rb") as fh:
        assert fh.readline().strip() == b"Pf"
        width, height = (int(v) for v in fh.readline().split())
        scale = float(fh.readline())
        data = np.frombuffer(fh.read(), dtype="<f4" if scale < 0 else ">f4").reshape(height, width)
    return np.flipud(data).astype(np.float64)


def test_ged_on_the_eth3d_terrace_gives_the_ground_truths_metres(test_data, tmp_path, capsys):
    pytest.importorskip("stereors.calibration.datasets", reason="the data-set calibration readers are not merged yet")
    from stereors.calibration.datasets import read_dataset_calibration
    from stereors.cli.options import load_rig
    from stereors.maps.ged import GEDMapper

    d = test_data / "eth3d_twoview_terrace"
    rig = load_rig(d / "calib.txt")
    assert rig == read_dataset_calibration(d / "calib.txt")
    assert (
        main(
            [
                "ged",
                str(d / "im0.png"),
                str(d / "im1.png"),
                "--rig",
                str(d / "calib.txt"),
                "--reference",
                "left",
                "-o",
                str(tmp_path),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    printed = np.array(
        [[float(v.rstrip("?")) if v != "far" else np.inf for v in line.split()] for line in out.splitlines()[1:6]]
    )
    # The ground truth's nearest distance over the same edge pixels of each cell (left view).
    edges = (
        GEDMapper(rig, reference="left").compute(cv2.imread(str(d / "im0.png")), cv2.imread(str(d / "im1.png"))).edges
    )
    gt = _read_pfm(d / "disp0.pfm")
    fb = rig.focal_px * rig.baseline
    valid = np.isfinite(gt) & (gt > 0)
    z = np.where(valid, fb / np.where(valid, gt + getattr(rig, "doffs", 0.0), 1.0), np.inf)
    errors = []
    for i, rows in enumerate(np.array_split(np.arange(gt.shape[0]), 5)):
        for j, cols in enumerate(np.array_split(np.arange(gt.shape[1]), 5)):
            cell = z[np.ix_(rows, cols)][edges[np.ix_(rows, cols)]]
            truth = float(cell.min()) if np.isfinite(cell).any() else np.inf
            if np.isfinite(truth) and np.isfinite(printed[i, j]):
                errors.append(abs(fb / printed[i, j] - fb / truth))  # pixels of disparity
    # Measured with a hand-made rig of calib.txt: 24 of 25 cells within 1.5 px (median 0.3 px).
    assert len(errors) >= 20 and np.mean(np.array(errors) <= 1.5) >= 0.8 and np.median(errors) < 0.6, errors


@pytest.mark.parametrize(
    "log, args",
    [("lidar2d_breezyslam_mines/exp1.dat", ["--every", "20"]), ("lidar2d_pythonrobotics_scan/lidar01.csv", [])],
)
def test_lidar_log_to_a_grid(test_data, tmp_path, capsys, log, args):
    from stereors import OccupancyGrid

    assert main(["lidar", str(test_data / log), *args, "-o", str(tmp_path)]) == 0
    grid = OccupancyGrid.load(tmp_path / "lidar_grid.yaml")
    assert (grid.data > 65).sum() > 20 and (grid.data == 0).sum() > (grid.data > 65).sum()
    picture = cv2.imread(str(tmp_path / "lidar_grid.png"))
    assert picture is not None and picture.shape[1] >= 600
    assert "occupied" in capsys.readouterr().out
