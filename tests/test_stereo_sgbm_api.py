"""stereors.StereoSGBM's cv2 API: create/alias, getters and setters, constants, output rules,
compute_float, FileStorage round trips with cv2, and bad input (cv2's errors where cv2 raises,
a clear StereoError where cv2 crashes or reads garbage)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import stereors
from stereors import StereoSGBM
from test_stereo_sgbm_exact import textured_pair

PARAMS = dict(minDisparity=-2, numDisparities=32, blockSize=5, P1=200, P2=800, disp12MaxDiff=2, preFilterCap=40,
              uniquenessRatio=7, speckleWindowSize=30, speckleRange=3, mode=StereoSGBM.MODE_SGBM_3WAY)  # fmt: skip
ACCESSORS = ("MinDisparity", "NumDisparities", "BlockSize", "P1", "P2", "Disp12MaxDiff", "PreFilterCap",
             "UniquenessRatio", "SpeckleWindowSize", "SpeckleRange", "Mode")  # fmt: skip


def test_constants_defaults_and_alias_match_cv2():
    for name in ("MODE_SGBM", "MODE_HH", "MODE_SGBM_3WAY", "MODE_HH4"):
        assert getattr(StereoSGBM, name) == getattr(cv2, f"STEREO_SGBM_{name}")
        assert getattr(stereors, f"StereoSGBM_{name}") == getattr(cv2, f"StereoSGBM_{name}")
    ours, theirs = stereors.StereoSGBM_create(), cv2.StereoSGBM_create()
    for a in ACCESSORS:
        assert getattr(ours, f"get{a}")() == getattr(theirs, f"get{a}")(), a
    assert StereoSGBM.DISP_SCALE == 16 and StereoSGBM.DISP_SHIFT == 4


def test_setters_store_any_int_and_getters_return_it():
    m = StereoSGBM.create()
    for i, a in enumerate(ACCESSORS):
        getattr(m, f"set{a}")(-5 + 7 * i)
        assert getattr(m, f"get{a}")() == -5 + 7 * i
    with pytest.raises(TypeError, match="P1"):
        m.setP1(2.5)
    with pytest.raises(TypeError, match="mode"):
        m.setMode(True)
    with pytest.raises(ValueError, match="numDisparities"):
        m.setNumDisparities(2**40)


def test_output_rules_and_float_output():
    left, right = textured_pair(1, 50, 120, 3, 6, 2)
    m = StereoSGBM.create(**{**PARAMS, "mode": StereoSGBM.MODE_SGBM})
    d = m.compute(left, right)
    out = np.zeros((50, 120), np.int16)
    assert m.compute(left, right, out) is out
    np.testing.assert_array_equal(out, d)
    wrong = np.zeros((50, 120), np.float32)
    assert m.compute(left, right, wrong) is not wrong and not wrong.any()
    f = m.compute_float(left, right)
    assert f.dtype == np.float32
    invalid = d == 16 * (PARAMS["minDisparity"] - 1)
    assert np.isnan(f[invalid]).all()
    np.testing.assert_array_equal(f[~invalid], d[~invalid] / np.float32(16))
    # (H, W, 1) inputs and strided views are images too, without copies needed by the caller
    g1, g2 = cv2.cvtColor(left, cv2.COLOR_BGR2GRAY), cv2.cvtColor(right, cv2.COLOR_BGR2GRAY)
    np.testing.assert_array_equal(m.compute(g1[:, :, None], g2[:, :, None]), m.compute(g1, g2))
    np.testing.assert_array_equal(m.compute(left[:, :, ::-1], right[:, :, ::-1]),
                                  cv2.StereoSGBM.create(**{**PARAMS, "mode": 0}).compute(
                                      np.ascontiguousarray(left[:, :, ::-1]), np.ascontiguousarray(right[:, :, ::-1])))  # fmt: skip


@pytest.mark.parametrize("suffix", [".yml", ".xml", ".json"])
def test_save_load_round_trip_with_cv2(tmp_path, suffix):
    ours = StereoSGBM.create(**PARAMS)
    path = tmp_path / f"sgbm{suffix}"
    ours.save(path)
    cv2.StereoSGBM.create(**PARAMS).save(str(tmp_path / f"cv{suffix}"))
    assert path.read_text() == (tmp_path / f"cv{suffix}").read_text()
    back = StereoSGBM.load(tmp_path / f"cv{suffix}")
    for a in ACCESSORS:
        assert getattr(back, f"get{a}")() == getattr(ours, f"get{a}")(), a
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    theirs = cv2.StereoSGBM.create()
    theirs.read(fs.getFirstTopLevelNode())
    fs.release()
    for a in ACCESSORS:
        assert getattr(theirs, f"get{a}")() == getattr(ours, f"get{a}")(), a


def test_file_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        StereoSGBM.load(tmp_path / "missing.yml")
    cv2.StereoBM.create().save(str(tmp_path / "bm.yml"))
    with pytest.raises(stereors.StereoError, match="name_"):
        StereoSGBM.load(tmp_path / "bm.yml")
    with pytest.raises(TypeError, match="fs"):
        StereoSGBM.create().write("not a FileStorage")


def _both_raise(kw: dict, left, right):
    with pytest.raises(cv2.error) as theirs:
        cv2.StereoSGBM.create(**kw).compute(left, right)
    with pytest.raises(stereors.StereoError) as ours:
        StereoSGBM.create(**kw).compute(left, right)
    assert ours.value.code == theirs.value.code  # type: ignore[attr-defined]
    return ours.value


def test_errors_where_cv2_raises():
    a = np.zeros((20, 40), np.uint8)
    for left, right in ((a, np.zeros((20, 41), np.uint8)), (a, a.astype(np.uint16)), (a.astype(np.int16),) * 2,
                        (a, np.zeros((20, 40, 3), np.uint8))):  # fmt: skip
        e = _both_raise({}, left, right)
        assert "left.size() == right.size()" in str(e)
    e = _both_raise({"numDisparities": 32, "blockSize": 17}, a, a)  # 40 - 32 <= 8
    assert "too small for your window size" in str(e) and "is 8" in str(e)
    _both_raise({"numDisparities": 0}, a, a)


@pytest.mark.parametrize(
    "kw, left_shape, match",
    [
        ({}, (20, 40, 2), "1 or 3 channels"),
        ({}, (20, 40, 4), "1 or 3 channels"),
        ({"numDisparities": -16}, (20, 40), "numDisparities"),
        ({"mode": 2, "uniquenessRatio": 100}, (20, 40), "uniquenessRatio"),
        ({"mode": 2, "numDisparities": 12}, (20, 40), "multiple of 8"),
        ({"mode": 2, "minDisparity": 40}, (20, 40), "minDisparity"),
        ({"minDisparity": -30, "numDisparities": 16, "blockSize": 21}, (20, 40), "blockSize"),
        ({"minDisparity": 30000}, (20, 40), "minDisparity"),
        ({"mode": 2, "blockSize": -40}, (20, 40), "blockSize"),
    ],
)
def test_stereo_error_where_cv2_crashes_or_reads_garbage(kw, left_shape, match):
    a = np.zeros(left_shape, np.uint8)
    with pytest.raises(stereors.StereoError, match=match):
        StereoSGBM.create(**kw).compute(a, a)


def test_wrong_argument_types():
    a = np.zeros((20, 40), np.uint8)
    m = StereoSGBM.create()
    with pytest.raises(TypeError, match="left"):
        m.compute([[0] * 40] * 20, a)
    with pytest.raises(TypeError, match="right"):
        m.compute(a, None)
    with pytest.raises(stereors.StereoError):
        m.compute(np.zeros((2, 20, 40, 1), np.uint8), np.zeros((2, 20, 40, 1), np.uint8))
    with pytest.raises(TypeError, match="disparity"):
        m.compute(a, a, disparity=[0])
    ro = np.zeros((20, 40), np.int16)
    ro.flags.writeable = False
    with pytest.raises(TypeError, match="readonly"):
        m.compute(a, a, disparity=ro)
    with pytest.raises(TypeError, match="minDisparity"):
        StereoSGBM.create(minDisparity="0")


def test_a_huge_cost_volume_is_refused_with_its_size():
    # 8 x 300000 px, 1024 disparities: the HH volumes would need ~9 GiB
    a = np.zeros((8, 300_000), np.uint8)
    with pytest.raises(stereors.StereoError, match="MiB"):
        StereoSGBM.create(0, 1024, 3, mode=StereoSGBM.MODE_HH4).compute(a, a)


def test_the_kernel_refuses_a_workspace_of_another_type():
    left = np.zeros((20, 60, 1), np.uint8)
    params = stereors._core.SgbmParams(min_disparity=0, num_disparities=16, block_size=3, p1=0, p2=0, disp12_max_diff=0,
                                       pre_filter_cap=0, uniqueness_ratio=0, speckle_window_size=0, speckle_range=0,
                                       mode=0)  # fmt: skip
    args = (left, left, params)
    assert stereors._core.stereo_sgbm(*args, workspace=stereors._core.SgbmWorkspace()).shape == (20, 60)
    with pytest.raises(TypeError, match="workspace"):
        stereors._core.stereo_sgbm(*args, workspace=3)


@pytest.mark.parametrize("bad", [None, [[1, 2]], 3, "left.png"])
def test_except_cv2_error_catches_every_matcher_error(bad):
    """Code written for cv2 catches ``cv2.error``: every error of both drop-ins is one."""
    import cv2

    import stereors

    img = np.zeros((40, 60), np.uint8)
    for matcher in (stereors.StereoBM_create(16, 9), stereors.StereoSGBM_create(0, 16, 5)):
        for args in ((bad, img), (img, bad)):
            with pytest.raises(cv2.error) as info:
                matcher.compute(*args)
            assert isinstance(info.value, stereors.StereoError)
            assert isinstance(info.value.code, int) and info.value.func and info.value.file and info.value.line > 0
    with pytest.raises(cv2.error):
        stereors.StereoSGBM_create(0, 0, 5).compute(img, img)
    with pytest.raises(cv2.error):
        stereors.StereoBM_create(16, 4).compute(img, img)
    with pytest.raises(cv2.error):
        stereors.sad_disparity(img, img[:, :50])


def test_factories_document_every_parameter():
    import inspect
    import pydoc

    for factory in (
        stereors.StereoSGBM_create,
        stereors.StereoSGBM.create,
        stereors.StereoBM_create,
        stereors.StereoBM.create,
    ):
        text = pydoc.render_doc(factory, renderer=pydoc.plaintext)
        documented = {n.strip() for line in text.splitlines() if " : " in line for n in line.split(" : ")[0].split(",")}
        missing = set(inspect.signature(factory).parameters) - documented
        assert not missing, (factory.__qualname__, missing)
