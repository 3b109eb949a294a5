"""Calibration on OpenCV's own stereo sample pairs, compared with OpenCV's procedure run side by side."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

import stereors
from stereors.calibration import (
    Rectifier,
    RejectionReason,
    StereoCalibration,
    calibrate_stereo,
    find_corners,
)

PATTERN = (9, 6)
SQUARE = 0.025


@pytest.fixture(scope="module")
def sample(test_data: Path) -> tuple[list[str], list[str]]:
    folder = test_data / "opencv_stereo_calib_chessboard"
    if not folder.is_dir():
        pytest.skip(f"OpenCV stereo chessboard sample not found at {folder}")
    lefts = sorted(str(p) for p in folder.glob("left*.jpg"))
    rights = sorted(str(p) for p in folder.glob("right*.jpg"))
    assert len(lefts) == len(rights) == 13
    return lefts, rights


@pytest.fixture(scope="module")
def calib(sample: tuple[list[str], list[str]]) -> StereoCalibration:
    return calibrate_stereo(*sample, pattern=PATTERN, square_size=SQUARE)


def opencv_sample_procedure(lefts: list[str], rights: list[str]) -> tuple[float, float, float]:
    """The stereo_calib sample's steps as the issue states them: cornerSubPix 11x11,
    calibrateCamera per camera, stereoCalibrate with CALIB_FIX_INTRINSIC."""
    board = np.zeros((PATTERN[0] * PATTERN[1], 3), np.float32)
    board[:, :2] = np.mgrid[0 : PATTERN[0], 0 : PATTERN[1]].T.reshape(-1, 2) * SQUARE
    points: dict[str, list[np.ndarray]] = {"l": [], "r": []}
    for side, files in (("l", lefts), ("r", rights)):
        for f in files:
            gray = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
            found, corners = cv2.findChessboardCorners(
                gray, PATTERN, flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
            )
            assert found, f
            crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, 0.01)
            points[side].append(cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1), crit))
    size = (640, 480)
    objects = [board] * len(lefts)
    rms_l, k1, d1, _, _ = cv2.calibrateCamera(objects, points["l"], size, None, None)
    rms_r, k2, d2, _, _ = cv2.calibrateCamera(objects, points["r"], size, None, None)
    rms, *_ = cv2.stereoCalibrate(
        objects, points["l"], points["r"], k1, d1, k2, d2, size, flags=cv2.CALIB_FIX_INTRINSIC
    )
    return float(rms_l), float(rms_r), float(rms)


def test_all_thirteen_pairs_are_found_and_used(calib: StereoCalibration) -> None:
    assert len(calib.views) == 13
    assert calib.rejected == ()
    assert calib.image_size == (640, 480)
    assert [v.left_name for v in calib.views][:2] == ["left01.jpg", "left02.jpg"]


def test_stereo_rms_no_worse_than_opencv_sample_procedure(sample, calib: StereoCalibration) -> None:
    rms_l, rms_r, rms = opencv_sample_procedure(*sample)
    print(
        f"stereors rms {calib.rms:.4f} (L {calib.rms_left:.4f}, R {calib.rms_right:.4f}); "
        f"OpenCV sample procedure rms {rms:.4f} (L {rms_l:.4f}, R {rms_r:.4f}); ratio {calib.rms / rms:.3f}"
    )
    assert calib.rms <= 1.1 * rms
    assert calib.rms_left <= 1.1 * rms_l and calib.rms_right <= 1.1 * rms_r


def test_intrinsics_agree_with_opencvs_published_result(test_data: Path, calib: StereoCalibration) -> None:
    fs = cv2.FileStorage(str(test_data / "opencv_stereo_calib_chessboard" / "intrinsics.yml"), cv2.FILE_STORAGE_READ)
    m1, m2 = fs.getNode("M1").mat(), fs.getNode("M2").mat()
    fs.release()
    for ours, theirs in ((calib.K1, m1), (calib.K2, m2)):
        assert ours[0, 0] == pytest.approx(theirs[0, 0], rel=0.01)
        assert ours[1, 1] == pytest.approx(theirs[1, 1], rel=0.01)
        assert np.abs(ours[:2, 2] - theirs[:2, 2]).max() < 8.0
    # PROVENANCE: |T| = 3.336 squares from the stereo_calib.cpp flag set.
    assert calib.baseline / SQUARE == pytest.approx(3.336, rel=0.01)
    assert calib.T[0, 0] < 0  # the right camera is at +x


def test_rectified_pairs_have_corners_on_the_same_row(sample, calib: StereoCalibration) -> None:
    rect = Rectifier(calib)
    row_gaps = []
    for left_path, right_path in zip(*sample, strict=False):
        pair = rect.rectify(cv2.imread(left_path, cv2.IMREAD_GRAYSCALE), cv2.imread(right_path, cv2.IMREAD_GRAYSCALE))
        cl, cr = find_corners(pair.left, PATTERN), find_corners(pair.right, PATTERN)
        if cl is None or cr is None:
            continue  # alpha=0 crops the border; a board near it may be cut
        if np.dot(cl[-1] - cl[0], cr[-1] - cr[0]) < 0:
            cr = cr[::-1]
        row_gaps.append(np.abs(cl[:, 1] - cr[:, 1]))
        assert np.all(cl[:, 0] > cr[:, 0])  # positive disparity
    assert len(row_gaps) >= 11
    median = float(np.median(np.concatenate(row_gaps)))
    print(f"median row gap of re-detected corners in rectified pairs: {median:.3f} px over {len(row_gaps)} pairs")
    assert median < 0.5
    # The detected raw corners mapped through the rectification agree too.
    mapped = [
        np.abs(rect.rectify_points(v.left_corners)[:, 1] - rect.rectify_points(v.right_corners, "right")[:, 1])
        for v in calib.views
    ]
    assert float(np.median(np.concatenate(mapped))) < 0.5


def test_rectified_images_keep_size_dtype_and_channels(sample, calib: StereoCalibration) -> None:
    colour = cv2.imread(sample[0][0], cv2.IMREAD_COLOR)
    pair = Rectifier(calib, interpolation="cubic").rectify(colour, colour)
    assert pair.left.shape == colour.shape and pair.left.dtype == np.uint8
    left, right = pair  # unpacks like a tuple
    assert right.shape == colour.shape
    f32 = Rectifier(calib).rectify(colour[:, :, 0].astype(np.float32), colour[:, :, 1].astype(np.float32))
    assert f32.left.dtype == np.float32 and f32.left.shape == (480, 640)
    # Strided, Fortran-ordered and byte-swapped inputs give the same pixels.
    gray = colour[:, :, 1]
    expected = Rectifier(calib).rectify(gray, gray).left
    for variant in (np.asfortranarray(gray), np.repeat(np.repeat(gray, 2, 0), 2, 1)[::2, ::2]):
        assert np.array_equal(Rectifier(calib).rectify(variant, variant).left, expected)
    wide = gray.astype(np.uint16) * 200
    swapped = wide.astype(">u2")
    assert np.array_equal(Rectifier(calib).rectify(swapped, swapped).left, Rectifier(calib).rectify(wide, wide).left)


def test_rig_is_the_rectified_pair(calib: StereoCalibration) -> None:
    rig = calib.rig
    assert isinstance(rig, stereors.StereoRig)
    np.testing.assert_allclose(rig.Q, calib.Q, rtol=1e-12, atol=1e-12)
    assert rig.baseline == pytest.approx(calib.baseline, rel=1e-9)
    assert rig.focal_px == calib.focal_px == calib.P1[0, 0]
    assert (rig.width, rig.height) == calib.image_size
    # Depth of a board corner from its rectified disparity matches the board's distance from
    # solvePnP in the left camera, to within a few percent.
    v = calib.views[0]
    rect = Rectifier(calib)
    disparity = rect.rectify_points(v.left_corners)[:, 0] - rect.rectify_points(v.right_corners, "right")[:, 0]
    board = np.zeros((54, 3), np.float32)
    board[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2) * SQUARE
    _, rvec, tvec = cv2.solvePnP(board, v.left_corners, calib.K1, calib.D1)
    in_left = cv2.Rodrigues(rvec)[0] @ board.T + tvec  # corners in the left camera frame
    z_rect = (calib.R1 @ in_left)[2]  # depth in the rectified left frame
    np.testing.assert_allclose([rig.depth(d) for d in disparity], z_rect, rtol=0.02)


def test_blurred_and_over_exposed_copies_are_rejected_with_the_reason(sample) -> None:
    # Seven good pairs are enough to fit; the rejections are decided per image before it.
    lefts, rights = list(sample[0][:7]), list(sample[1][:7])
    gray = cv2.imread(lefts[0], cv2.IMREAD_GRAYSCALE)
    blurred = cv2.GaussianBlur(gray, (0, 0), 3.0)
    over = cv2.convertScaleAbs(cv2.imread(rights[1], cv2.IMREAD_GRAYSCALE), alpha=1.8)
    assert find_corners(blurred) is not None and find_corners(over) is not None  # found, yet unfit
    calib = calibrate_stereo(
        [*lefts, blurred, lefts[1]], [*rights, rights[0], over], pattern=PATTERN, square_size=SQUARE
    )
    assert len(calib.views) == 7
    by_index = {r.index: r for r in calib.rejected}
    assert set(by_index) == {7, 8}
    assert by_index[7].reason is RejectionReason.BLURRED and by_index[7].detail.startswith("left:")
    assert by_index[8].reason is RejectionReason.OVER_EXPOSED and by_index[8].detail.startswith("right:")
    assert by_index[7].left_name == "left_images[7]" and by_index[8].right_name == "right_images[8]"


def test_an_outlier_view_is_dropped(sample) -> None:
    # Eight good pairs, then left01 paired with right02: each image is fine, the pair is not one view.
    lefts, rights = [*sample[0][:8], sample[0][0]], [*sample[1][:8], sample[1][1]]
    calib = calibrate_stereo(lefts, rights, pattern=PATTERN, square_size=SQUARE)
    assert [(r.index, r.reason) for r in calib.rejected] == [(8, RejectionReason.OUTLIER)]
    kept = calibrate_stereo(lefts, rights, pattern=PATTERN, square_size=SQUARE, drop_outliers=False)
    assert len(kept.views) == 9 and kept.rms > 2 * calib.rms


@pytest.mark.parametrize("suffix", [".yaml", ".yml", ".json", ".xml"])
def test_save_load_round_trip_is_exact(calib: StereoCalibration, tmp_path: Path, suffix: str) -> None:
    path = calib.save(tmp_path / f"rig{suffix}")
    loaded = StereoCalibration.load(path)
    assert loaded == calib
    for name in ("K1", "D1", "K2", "D2", "R", "T", "E", "F", "R1", "R2", "P1", "P2", "Q"):
        assert np.array_equal(getattr(loaded, name), getattr(calib, name)), name
    assert loaded.views[3].left_corners.tobytes() == calib.views[3].left_corners.tobytes()
    assert (loaded.rms, loaded.rms_left, loaded.rms_right) == (calib.rms, calib.rms_left, calib.rms_right)


def test_file_opens_in_cv2_filestorage_with_the_same_matrices(calib: StereoCalibration, tmp_path: Path) -> None:
    path = calib.save(tmp_path / "rig.yaml")
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert fs.isOpened()
    keys = {
        "M1": "K1",
        "D1": "D1",
        "M2": "K2",
        "D2": "D2",
        "R": "R",
        "T": "T",
        "E": "E",
        "F": "F",
        "R1": "R1",
        "R2": "R2",
        "P1": "P1",
        "P2": "P2",
        "Q": "Q",
    }
    for key, field in keys.items():
        assert np.array_equal(fs.getNode(key).mat(), getattr(calib, field)), key
    assert int(fs.getNode("image_width").real()) == 640 and int(fs.getNode("image_height").real()) == 480
    assert fs.getNode("rms").real() == calib.rms
    fs.release()


def test_a_kill_during_save_leaves_the_old_file(calib: StereoCalibration, tmp_path: Path) -> None:
    target = tmp_path / "rig.yaml"
    calib.save(target)
    before = target.read_bytes()
    # A child saves a different calibration over it and is killed after writing, before the rename.
    script = f"""
import os, signal, stereors._io as io
from stereors.calibration import StereoCalibration
c = StereoCalibration.load({str(target)!r})
os.fsync = lambda fd: os.kill(os.getpid(), signal.SIGKILL)
import dataclasses
dataclasses.replace(c, rms=99.0).save({str(target)!r})
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    assert target.read_bytes() == before
    assert StereoCalibration.load(target) == calib
    leftovers = [p for p in os.listdir(tmp_path) if p != "rig.yaml"]
    assert all(p.startswith(".rig.yaml.") for p in leftovers)  # never under the real name


def test_repr_summarises(calib: StereoCalibration) -> None:
    text = repr(calib)
    assert "13 views used" in text and "rms=" in text and "baseline=" in text


@pytest.mark.parametrize("flags", [cv2.CALIB_RATIONAL_MODEL, cv2.CALIB_FIX_K3 | cv2.CALIB_ZERO_TANGENT_DIST])
def test_camera_models_carry_through_to_the_stereo_fit(sample, calib: StereoCalibration, flags: int) -> None:
    # The stereo step must use the same distortion model as the per-camera step.
    other = calibrate_stereo(*sample, pattern=PATTERN, square_size=SQUARE, camera_flags=flags)
    assert len(other.views) == 13
    assert other.rms < 1.2 * calib.rms
    assert other.baseline == pytest.approx(calib.baseline, rel=0.01)


ODD_NAMES = [
    "a: b.jpg",
    '"q".jpg',
    "#x.jpg",
    "é ü.jpg",
    "it's [1], {2}.png",
    " lead.jpg",
    "",
    "two\nlines",
    "tab\there",
    "1.5",
    "true",
    "false",
    "null",
    "\\true",
    "\\\\x",
]


@pytest.mark.parametrize("suffix", [".yaml", ".json", ".xml"])
def test_any_view_name_survives_the_file(calib: StereoCalibration, tmp_path: Path, suffix: str) -> None:
    import dataclasses

    from stereors.calibration import RejectedView

    views = tuple(
        dataclasses.replace(v, left_name=n, right_name=n[::-1]) for v, n in zip(calib.views, ODD_NAMES, strict=False)
    )
    rejected = tuple(RejectedView(20 + i, n, n, RejectionReason.NOT_FOUND, n) for i, n in enumerate(ODD_NAMES))
    odd = dataclasses.replace(calib, views=views, rejected=rejected)
    assert StereoCalibration.load(odd.save(tmp_path / f"odd{suffix}")) == odd
