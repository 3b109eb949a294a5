"""Data-set calibration readers on the real files: the values are read off the files by hand."""

from __future__ import annotations

import numpy as np
import pytest

import stereors
from stereors import StereoError, read_dataset_calibration
from stereors.calibration import read_calib_txt, read_kitti_calib


def _rig_equals(rig, f, b, cx, cy, w, h, doffs):
    assert rig.focal_px == pytest.approx(f, rel=1e-12)
    assert rig.baseline == pytest.approx(b, rel=1e-12)
    assert (rig.cx, rig.cy) == (pytest.approx(cx, rel=1e-12), pytest.approx(cy, rel=1e-12))
    assert rig.size == (w, h)
    assert rig.doffs == pytest.approx(doffs, abs=1e-12)


def test_middlebury_2014_calib_txt(test_data):
    # cam0=[999.421 0 294.182; ...], cam1 cx 326.96, doffs=32.778, baseline=193.001 (mm), 741 x 497.
    path = test_data / "middlebury2014_trainingQ_motorcycle" / "calib.txt"
    rig = read_dataset_calibration(path)
    _rig_equals(rig, 999.421, 0.193001, 294.182, 252.932, 741, 497, 32.778)
    assert stereors.read_dataset_calibration(str(path)) == rig  # the top-level name, a str path
    # Middlebury's depth formula: Z[mm] = baseline * f / (d + doffs).
    d = np.array([[9.39, 40.0, 62.88]], dtype=np.float32)
    z = stereors.disparity_to_depth(d, rig)
    np.testing.assert_allclose(z * 1000, 193.001 * 999.421 / (d.astype(np.float64) + 32.778), rtol=1e-6)
    # And Q reprojects to the same depth.
    p = stereors.reproject_image_to_3d(d, rig)
    np.testing.assert_allclose(p[..., 2], z, rtol=1e-6)


@pytest.mark.parametrize(
    ("folder", "f", "b_mm", "cx", "cy", "w", "h"),
    [
        ("eth3d_twoview_terrace", 711.499, 59.9432, 376.135, 227.447, 713, 434),
        ("eth3d_twoview_playground", 542.019, 59.5549, 541.836, 255.198, 941, 490),
    ],
)
def test_eth3d_calib_txt(test_data, folder, f, b_mm, cx, cy, w, h):
    rig = read_calib_txt(test_data / folder / "calib.txt")
    _rig_equals(rig, f, b_mm / 1000, cx, cy, w, h, 0.0)


def test_kitti_calib_cam_to_cam(test_data):
    # P_rect_02: f 721.5377, cx 609.5593, cy 172.854, P[0, 3] 44.85728; P_rect_03[0, 3] -339.5242.
    path = test_data / "kitti2015_000046" / "calib_cam_to_cam_2011_09_26.txt"
    rig = read_dataset_calibration(path)
    _rig_equals(rig, 721.5377, (44.85728 + 339.5242) / 721.5377, 609.5593, 172.854, 1242, 375, 0.0)
    assert rig.baseline == pytest.approx(0.5327, abs=1e-4)
    # The grey pair 00 / 01 of the same file: baseline 387.5744 / f.
    gray = read_kitti_calib(path, left="00", right="01")
    assert gray.baseline == pytest.approx(387.5744 / 721.5377, rel=1e-9)


def test_bad_calibration_files(tmp_path):
    with pytest.raises(TypeError, match="path"):
        read_dataset_calibration(3)
    with pytest.raises(FileNotFoundError, match="calibration file .* does not exist"):
        read_dataset_calibration(tmp_path / "missing.txt")
    junk = tmp_path / "junk.txt"
    junk.write_text("hello\n")
    with pytest.raises(StereoError, match="neither"):
        read_dataset_calibration(junk)
    base = "cam0=[1000 0 300; 0 1000 250; 0 0 1]\ncam1=[1000 0 330; 0 1000 250; 0 0 1]\nbaseline=190\nwidth=740\n"
    no_height = tmp_path / "calib.txt"
    no_height.write_text(base)
    with pytest.raises(StereoError, match="height"):
        read_calib_txt(no_height)
    no_height.write_text(base + "height=500\n")
    assert read_calib_txt(no_height).doffs == pytest.approx(30.0)  # from the two cx when doffs is absent
    no_height.write_text(base.replace("0 1000 250; 0 0 1]\nbase", "0 1000 251; 0 0 1]\nbase") + "height=500\n")
    with pytest.raises(StereoError, match="cy"):
        read_calib_txt(no_height)
    no_height.write_text(base.replace("[1000 0 330", "[1000 0 x") + "height=500\n")
    with pytest.raises(StereoError, match="cam1"):
        read_calib_txt(no_height)
    kitti = tmp_path / "calib_cam_to_cam.txt"
    kitti.write_text("P_rect_02: 700 0 600 0 0 700 170 0 0 0 1 0\nS_rect_02: 1242 375\n")
    with pytest.raises(StereoError, match="P_rect_03"):
        read_dataset_calibration(kitti)
    kitti.write_text(
        "P_rect_02: 700 0 600 0 0 700 170 0 0 0 1 0\nP_rect_03: 700 0 600 350 0 700 170 0 0 0 1 0\nS_rect_02: 1242 375\n"
    )
    with pytest.raises(StereoError, match="right"):
        read_dataset_calibration(kitti)
