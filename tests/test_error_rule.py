"""One error rule: only TypeError / ValueError (StereoError) / MemoryError leave the public
API, naming the argument - for the inputs that used to raise OverflowError, cv2.error,
SystemError or AttributeError, and for damaged files given to every loader."""

from __future__ import annotations

import math
import os
import pickle
import time
from pathlib import Path

import numpy as np
import pytest

import stereors as s
from stereors import StereoError

RIG = s.StereoRig(focal_px=100.0, baseline=0.1, cx=16.0, cy=12.0, width=32, height=24)
_RNG = np.random.default_rng(0)
LEFT = _RNG.integers(0, 256, (24, 32), dtype=np.uint8)
RIGHT = np.roll(LEFT, -2, 1)
GRID = s.OccupancyGrid(np.zeros((4, 4), np.int8), 0.1)

CASES = {
    "z_min": lambda: RIG.disparity_range(5e-324),
    "z_min ": lambda: RIG.disparity_range(2**1024),
    "scale": lambda: GRID.plot(scale=2**31 - 1),
    "scale  ": lambda: s.measure_objects(LEFT, RIGHT, RIG, scale=1e-300),
    "median": lambda: s.measure_objects(LEFT, RIGHT, RIG, median=2**31 - 1),
    "morphology": lambda: s.measure_objects(LEFT, RIGHT, RIG, morphology=2**31 - 1),
    "pattern": lambda: s.find_corners(LEFT, pattern=(2**40, 2)),
    "min_range  ": lambda: s.TerrainMapper(RIG, min_range=1e-6).add(LEFT, RIGHT, 0.0),
    "too narrow": lambda: s.measure_gap(LEFT, RIGHT, RIG),
    "min_range": lambda: s.TerrainMapper(RIG, min_range=2**1024),
    "iterations": lambda: s.fit_ground_plane(np.ones((24, 32), np.float32), RIG, iterations=2**1024),
    "x": lambda: GRID.world_to_cell(math.nan, 0.0),
    "x ": lambda: GRID.world_to_cell(None, 0.0),
    "x  ": lambda: GRID.world_to_cell(1e300, 0.0),
    "y": lambda: GRID.world_to_cell(0.0, math.inf),
    "rig": lambda: s.GEDMapper.for_robot(np.zeros(3), camera_height=1.0, pitch=0.1),  # type: ignore[arg-type]
    "other": lambda: GRID.same_geometry((4, 4)),  # type: ignore[arg-type]
    "focal": lambda: s.disparity_to_depth(np.ones((4, 4), np.float32), 2**1024, 0.1),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_numbers_raise_an_allowed_error_naming_the_argument(name: str) -> None:
    with pytest.raises((TypeError, ValueError)) as info:
        CASES[name]()
    assert name.strip() in str(info.value)


def test_world_to_cell_of_arrays_still_works() -> None:
    rows, cols = GRID.world_to_cell(np.array([0.05, 0.35]), np.array([0.15, -0.05]))
    assert rows.tolist() == [1, -1] and cols.tolist() == [0, 3]


def _files(tmp_path: Path) -> dict[str, Path]:
    bm = tmp_path / "bm.yml"
    s.StereoBM_create(16, 9).save(str(bm))
    return {"bm": bm}


@pytest.mark.parametrize("loader", [s.StereoBM.load, s.StereoSGBM.load])
@pytest.mark.parametrize(
    "text", ["", "%YAML:1.0\n---\n", "%YAML:1.0\nnumDisparities: [", "\x00\xff\xfe garbage", "- 1\n- 2\n"]
)
def test_matcher_load_of_damaged_files_names_the_file(tmp_path: Path, loader: object, text: str) -> None:
    p = tmp_path / "m.yml"
    p.write_bytes(text.encode("latin-1"))
    with pytest.raises(ValueError, match="m.yml"):
        loader(str(p))  # type: ignore[operator]


@pytest.mark.parametrize("value", [".inf", ".nan", "1e30", "-1e30"])
def test_matcher_load_of_extreme_values_names_the_key(tmp_path: Path, value: str) -> None:
    p = _files(tmp_path)["bm"]
    p.write_text(p.read_text().replace("numDisparities: 16", f"numDisparities: {value}"))
    with pytest.raises(StereoError, match="numDisparities"):
        s.StereoBM.load(str(p))


def test_calibration_load_of_inconsistent_matrices_names_the_key(tmp_path: Path) -> None:
    p = tmp_path / "c.yaml"
    p.write_text(
        "%YAML:1.0\n---\nformat: stereors-calibration\nformat_version: 1\nend_of_calibration: 1\n"
        "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 2. ]\n"
    )
    with pytest.raises(StereoError, match="c.yaml"):
        s.StereoCalibration.load(p)
    p.write_text("%YAML:1.0\n---\n- 1\n- 2\n")
    with pytest.raises(StereoError, match="c.yaml"):
        s.StereoCalibration.load(p)


LOADERS = {
    "map": lambda p: s.OccupancyGrid.load(p),
    "calibration": lambda p: s.StereoCalibration.load(p),
    "bm": lambda p: s.StereoBM.load(str(p)),
    "sgbm": lambda p: s.StereoSGBM.load(str(p)),
    "ply": lambda p: s.load_ply(p),
    "hokuyo": lambda p: s.read_hokuyo_log(p),
    "scan": lambda p: s.read_scan_csv(p),
    "dataset": lambda p: s.read_dataset_calibration(p),
}


@pytest.mark.parametrize("loader", list(LOADERS))
def test_every_loader_reads_only_regular_files(tmp_path: Path, loader: str) -> None:
    load = LOADERS[loader]
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load(tmp_path / "nope")
    with pytest.raises(IsADirectoryError, match="is a directory"):
        load(tmp_path)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path, kind in ((fifo, "FIFO"), (Path("/dev/zero"), "character device")):
        start = time.monotonic()
        with pytest.raises(StereoError, match=kind):
            load(path)
        assert time.monotonic() - start < 1.0


def test_missing_files_are_also_value_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="does not exist"):
        s.load_ply(tmp_path / "nope.ply")


def test_frozen_objects_stay_read_only_after_pickling() -> None:
    grid = pickle.loads(pickle.dumps(s.OccupancyGrid(np.zeros((3, 3), np.int8), 0.1)))
    with pytest.raises(ValueError, match="read-only"):
        grid.data[0, 0] = 100


def test_calibrate_checks_the_output_path_before_calibrating(tmp_path: Path, test_data: Path, capsys) -> None:
    from stereors.cli import main

    (tmp_path / "afile").write_text("not a folder")
    folder = test_data / "opencv_stereo_calib_chessboard"
    start = time.monotonic()
    out = str(tmp_path / "afile" / "rig.yaml")
    code = main(["calibrate", str(folder / "left*.jpg"), str(folder / "right*.jpg"), "--square", "0.025", "-o", out])
    assert code == 2 and "is a file, not a folder" in capsys.readouterr().err
    assert time.monotonic() - start < 5.0  # refused before the views are calibrated


def test_version_flag(capsys) -> None:
    from stereors.cli import main

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.startswith("stereors ")
