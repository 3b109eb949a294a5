"""Bad input to stereors.calibration: clear exceptions that name the argument, file or view."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np
import pytest

from stereors import StereoError
from stereors.calibration import (
    Rectifier,
    StereoCalibration,
    calibrate_stereo,
    find_corners,
    image_sharpness,
    saturated_fraction,
    subpixel_window,
)

PATTERN = (9, 6)


@pytest.fixture(scope="module")
def sample(test_data: Path) -> tuple[list[str], list[str]]:
    folder = test_data / "opencv_stereo_calib_chessboard"
    if not folder.is_dir():
        pytest.skip(f"OpenCV stereo chessboard sample not found at {folder}")
    return sorted(str(p) for p in folder.glob("left*.jpg")), sorted(str(p) for p in folder.glob("right*.jpg"))


@pytest.fixture(scope="module")
def calib(sample) -> StereoCalibration:
    return calibrate_stereo(sample[0][:6], sample[1][:6], pattern=PATTERN, square_size=0.025)


@pytest.fixture(scope="module")
def saved(calib: StereoCalibration, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return calib.save(tmp_path_factory.mktemp("rig") / "rig.yaml")


# ------------------------------------------------------------------ find_corners & co


@pytest.mark.parametrize(
    "image, exc, words",
    [
        ([[0, 1], [2, 3]], TypeError, "image must be a numpy.ndarray"),
        (np.zeros((48, 64), np.float32), TypeError, "dtype uint8"),
        (np.zeros((48, 64), np.uint16), TypeError, "dtype uint8"),
        (np.zeros((2, 48, 64, 3), np.uint8), TypeError, "shape"),
        (np.zeros((48, 64, 2), np.uint8), TypeError, "shape"),
        (np.zeros((4, 64), np.uint8), ValueError, "at least 8x8"),
        (np.zeros((0, 0), np.uint8), ValueError, "at least 8x8"),
    ],
)
def test_find_corners_rejects_bad_images(image, exc, words) -> None:
    with pytest.raises(exc, match=words):
        find_corners(image)
    for fn in (image_sharpness, saturated_fraction):
        with pytest.raises(exc, match=words):
            fn(image)


@pytest.mark.parametrize(
    "pattern, exc, words",
    [
        ("9x6", TypeError, "pattern must be a"),
        ((9,), TypeError, "pattern must be a"),
        ((9.0, 6), TypeError, r"pattern\[0\] must be an integer"),
        ((9, True), TypeError, r"pattern\[1\] must be an integer"),
        ((1, 6), ValueError, "at least 2x2"),
        ((6, 6), ValueError, "must not be square"),
    ],
)
def test_find_corners_rejects_bad_patterns(pattern, exc, words) -> None:
    with pytest.raises(exc, match=words):
        find_corners(np.zeros((48, 64), np.uint8), pattern)


def test_find_corners_rejects_bad_windows_and_finds_nothing_in_noise() -> None:
    image = np.random.default_rng(0).integers(0, 256, (120, 160), dtype=np.uint8)
    with pytest.raises(ValueError, match="window must be a positive integer"):
        find_corners(image, window=0)
    with pytest.raises(TypeError, match="window must be an integer"):
        find_corners(image, window=2.5)
    assert find_corners(image) is None
    assert find_corners(image[:, :, None].repeat(3, axis=2)) is None  # BGR accepted


@pytest.mark.parametrize(
    "corners, exc, words",
    [
        ([[0.0, 0.0]] * 54, TypeError, "corners must be a numpy.ndarray"),
        (np.zeros((54, 2), dtype="<U1"), TypeError, "real numbers"),
        (np.zeros((10, 2)), ValueError, r"54 \(x, y\) points for a 9x6 pattern, got shape \(10, 2\)"),
        (np.zeros((36, 3)), ValueError, "54 .x, y. points"),
        (np.full((54, 2), np.nan), ValueError, "corners must be finite"),
    ],
)
def test_corner_arguments_are_checked(corners, exc, words) -> None:
    image = np.zeros((48, 64), np.uint8)
    with pytest.raises(exc, match=words):
        subpixel_window(corners, PATTERN)
    for fn in (image_sharpness, saturated_fraction):
        with pytest.raises(exc, match=words):
            fn(image, corners, PATTERN)


# ------------------------------------------------------------------------ calibrate_stereo


def _call(left, right, **kwargs):
    kwargs.setdefault("pattern", PATTERN)
    kwargs.setdefault("square_size", 0.025)
    return calibrate_stereo(left, right, **kwargs)


def test_mismatched_counts_and_empty_inputs(sample) -> None:
    with pytest.raises(ValueError, match="pair up one to one, got 3 and 2"):
        _call(sample[0][:3], sample[1][:2])
    with pytest.raises(ValueError, match="must not be empty"):
        _call([], [])


@pytest.mark.parametrize("bad", ["left*.jpg", np.zeros((3, 48, 64), np.uint8), 5, None])
def test_image_lists_must_be_sequences(bad) -> None:
    with pytest.raises(TypeError, match="left_images must be a list"):
        _call(bad, [])


def test_elements_of_the_wrong_type_are_named(sample) -> None:
    with pytest.raises(
        TypeError, match=r"right_images\[1\] must be a uint8 image array or an image file path, got int"
    ):
        _call(sample[0][:3], [sample[1][0], 7, sample[1][2]])
    with pytest.raises(TypeError, match=r"left_images\[0\] must have dtype uint8"):
        _call([np.zeros((48, 64), np.float64)] * 3, sample[1][:3])


def test_missing_and_unreadable_files_are_named(sample, tmp_path: Path) -> None:
    missing = tmp_path / "left99.jpg"
    with pytest.raises(FileNotFoundError, match=r"left_images\[1\]: no such image file: .*left99.jpg"):
        _call([sample[0][0], missing, sample[0][2]], sample[1][:3])
    junk = tmp_path / "right02.jpg"
    junk.write_bytes(b"this is not a JPEG")
    with pytest.raises(ValueError, match=r"right_images\[1\]: cannot read .*right02.jpg"):
        _call(sample[0][:3], [sample[1][0], junk, sample[1][2]])
    truncated = tmp_path / "right03.jpg"
    truncated.write_bytes(Path(sample[1][2]).read_bytes()[:300])
    with pytest.raises(ValueError, match=r"right_images\[2\]: .*right03.jpg' is a truncated JPEG"):
        _call(sample[0][:3], [sample[1][0], sample[1][1], truncated])
    empty = tmp_path / "left04.png"
    empty.write_bytes(b"")
    with pytest.raises(ValueError, match=r"left_images\[0\]: cannot read .*left04.png"):
        _call([empty, *sample[0][1:3]], sample[1][:3])


def test_mismatched_image_sizes_name_the_view(sample) -> None:
    small = cv2.resize(cv2.imread(sample[1][2], cv2.IMREAD_GRAYSCALE), (320, 240))
    with pytest.raises(ValueError, match=r"right_images\[2\] .* is 320x240 but left_images\[0\] is 640x480"):
        _call(sample[0][:3], [sample[1][0], sample[1][1], small])


def test_fewer_than_three_usable_pairs(sample) -> None:
    blank = np.full((480, 640), 128, np.uint8)
    with pytest.raises(StereoError, match=r"only 2 of 3 stereo pairs are usable, at least 3 are needed.*view 2"):
        _call(sample[0][:3], [sample[1][0], sample[1][1], blank])
    with pytest.raises(StereoError, match="only 4 of 4 stereo pairs are usable, at least 5"):
        _call(sample[0][:4], sample[1][:4], min_views=5)


def test_a_pattern_that_is_never_found(sample) -> None:
    with pytest.raises(
        StereoError,
        match=r"the 7x4 chessboard was not found in both images of any of the 3 views \(found in 1 of 6 images\); check pattern",
    ):
        _call(sample[0][:3], sample[1][:3], pattern=(7, 4))


@pytest.mark.parametrize(
    "kwargs, exc, words",
    [
        ({"square_size": 0}, ValueError, "square_size must be a finite number > 0"),
        ({"square_size": float("nan")}, ValueError, "square_size"),
        ({"square_size": "1"}, TypeError, "square_size must be a real number"),
        ({"alpha": 2.0}, ValueError, r"alpha must be -1 or in \[0, 1\]"),
        ({"alpha": None}, TypeError, "alpha must be a real number"),
        ({"camera_flags": -1}, ValueError, "camera_flags"),
        ({"camera_flags": 1.0}, TypeError, "camera_flags must be an integer"),
        ({"camera_flags": cv2.CALIB_USE_INTRINSIC_GUESS}, ValueError, "starts without a camera matrix"),
        ({"min_sharpness": -1}, ValueError, "min_sharpness"),
        ({"max_saturated": 1.5}, ValueError, "max_saturated"),
        ({"outlier_factor": 0}, ValueError, "outlier_factor"),
        ({"outlier_floor": float("inf")}, ValueError, "outlier_floor"),
        ({"min_views": 2}, ValueError, "min_views must be at least 3"),
        ({"drop_outliers": 1}, TypeError, "drop_outliers must be a bool"),
        ({"progress": "yes"}, TypeError, "progress must be callable"),
        ({"pattern": (9, 9)}, ValueError, "must not be square"),
    ],
)
def test_bad_options(sample, kwargs, exc, words) -> None:
    with pytest.raises(exc, match=words):
        _call(sample[0][:3], sample[1][:3], **kwargs)


def test_progress_is_reported_per_view(sample) -> None:
    seen: list[tuple[int, int]] = []
    _call(sample[0][:3], sample[1][:3], progress=lambda done, total: seen.append((done, total)))
    assert seen == [(1, 3), (2, 3), (3, 3)]


# --------------------------------------------------------------------------- the file


def test_load_missing_empty_and_foreign_files(tmp_path: Path, test_data: Path) -> None:
    with pytest.raises(FileNotFoundError, match="calibration file .* does not exist"):
        StereoCalibration.load(tmp_path / "nope.yaml")
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(StereoError, match="empty.yaml: the file is empty"):
        StereoCalibration.load(empty)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(StereoError, match="binary.yaml: not a text calibration file"):
        StereoCalibration.load(binary)
    garbage = tmp_path / "garbage.yaml"
    garbage.write_text("%YAML 1.2\n---\nM1: [1, 2\n  : ]]\n")
    with pytest.raises(StereoError, match="garbage.yaml: not a valid OpenCV FileStorage file"):
        StereoCalibration.load(garbage)
    opencv_intrinsics = test_data / "opencv_stereo_calib_chessboard" / "intrinsics.yml"
    with pytest.raises(StereoError, match="intrinsics.yml: not a stereors calibration file"):
        StereoCalibration.load(opencv_intrinsics)
    with pytest.raises(TypeError, match="path must be a str or os.PathLike"):
        StereoCalibration.load(3)


def test_every_truncation_of_the_file_is_caught(saved: Path, tmp_path: Path) -> None:
    text = saved.read_text()
    cuts = sorted({*range(0, len(text), max(1, len(text) // 150)), len(text) - 30, len(text) - 5})
    for cut in cuts:
        part = tmp_path / "part.yaml"
        part.write_text(text[:cut])
        with pytest.raises(StereoError, match="part.yaml"):
            StereoCalibration.load(part)


def _edit(saved: Path, tmp_path: Path, old: str, new: str) -> Path:
    text = saved.read_text()
    assert old in text
    out = tmp_path / "edited.yaml"
    out.write_text(text.replace(old, new, 1))
    return out


@pytest.mark.parametrize(
    "old, new, words",
    [
        ("\nQ: !!opencv-matrix", "\nQQ: !!opencv-matrix", "missing key 'Q'"),
        (
            "M1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [",
            "M1: !!opencv-matrix\n   rows: 1\n   cols: 9\n   dt: d\n   data: [",
            "K1 must have shape",
        ),
        ("image_width: 640", "image_width: -640", "image_width|image_size"),
        ("image_width: 640", "image_width: wide", "image_width' must be an integer"),
        ("format_version: 1", "format_version: 7", "format_version 7 is not supported"),
        ("view_count: 6", "view_count: 7", "view_count says 7 but the file holds 6"),
        ("square_size: 0.025000000000000001", "square_size: -0.025", "square_size"),
    ],
)
def test_corrupted_files_name_the_key(saved: Path, tmp_path: Path, old: str, new: str, words: str) -> None:
    with pytest.raises(StereoError, match=words):
        StereoCalibration.load(_edit(saved, tmp_path, old, new))


def test_save_rejects_unknown_formats_and_bad_paths(calib: StereoCalibration, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"path must end in .yaml, .yml, .json or .xml"):
        calib.save(tmp_path / "rig.txt")
    with pytest.raises(TypeError, match="path must be a str or os.PathLike"):
        calib.save(None)  # type: ignore[arg-type]
    assert not list(tmp_path.iterdir())


def test_results_are_immutable_and_validated(calib: StereoCalibration) -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        calib.rms = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        calib.K1[0, 0] = 1.0
    with pytest.raises(ValueError, match=r"K1 must have shape \(3, 3\)"):
        dataclasses.replace(calib, K1=np.eye(2))
    with pytest.raises(ValueError, match="Q must be finite"):
        dataclasses.replace(calib, Q=np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="D1 must have shape"):
        dataclasses.replace(calib, D1=np.zeros((1, 3)))


def test_rig_refuses_swapped_and_vertical_pairs(calib: StereoCalibration) -> None:
    swapped_q = calib.Q.copy()
    swapped_q[3, 2] = -swapped_q[3, 2]
    with pytest.raises(StereoError, match="not a left/right rig.*negative baseline"):
        _ = dataclasses.replace(calib, Q=swapped_q).rig
    vertical = calib.P2.copy()
    vertical[1, 3], vertical[0, 3] = vertical[0, 3], 0.0
    with pytest.raises(StereoError, match="stacked vertically"):
        _ = dataclasses.replace(calib, P2=vertical).rig


# ------------------------------------------------------------------------- Rectifier


def test_rectifier_rejects_bad_input(calib: StereoCalibration) -> None:
    with pytest.raises(TypeError, match="calibration must be a StereoCalibration"):
        Rectifier("rig.yaml")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="interpolation must be one of"):
        Rectifier(calib, interpolation="bilinear")
    rect = Rectifier(calib)
    good = np.zeros((480, 640), np.uint8)
    with pytest.raises(TypeError, match="left must be a numpy.ndarray"):
        rect.rectify([[0]], good)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="right must have dtype uint8, uint16 or float32"):
        rect.rectify(good, good.astype(np.int64))
    with pytest.raises(ValueError, match="right must be 640x480 pixels like the calibration images, got 320x240"):
        rect.rectify(good, np.zeros((240, 320), np.uint8))
    with pytest.raises(TypeError, match=r"left must be an \(H, W\) or \(H, W, 1\|3\|4\) image"):
        rect.rectify(np.zeros((480, 640, 2), np.uint8), good)
    with pytest.raises(ValueError, match="camera must be 'left' or 'right'"):
        rect.rectify_points(np.zeros((1, 2)), "middle")
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        rect.rectify_points(np.zeros((3, 3)))
