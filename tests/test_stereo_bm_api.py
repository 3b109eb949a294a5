"""The cv2.StereoBM API of stereors.StereoBM: defaults, setters, every error of docs/dropins.md §2.2 with
cv2's message, output and input layout rules, FileStorage compatibility both ways,
compute_float, sharing one matcher between threads, and a battery of bad inputs."""

from __future__ import annotations

import sys
import threading
import time

import cv2
import numpy as np
import pytest

import stereors
from stereors import StereoError

GETTERS = {
    "NumDisparities": 64,
    "BlockSize": 21,
    "MinDisparity": 0,
    "PreFilterType": 1,
    "PreFilterSize": 9,
    "PreFilterCap": 31,
    "TextureThreshold": 10,
    "UniquenessRatio": 15,
    "SpeckleWindowSize": 0,
    "SpeckleRange": 0,
    "Disp12MaxDiff": -1,
    "SmallerBlockSize": 0,
    "ROI1": (0, 0, 0, 0),
    "ROI2": (0, 0, 0, 0),
}


def pair(h=48, w=96, shift=5, seed=0):
    rng = np.random.default_rng(seed)
    base = cv2.GaussianBlur(rng.integers(0, 256, (h, w + 40)).astype(np.float32), (5, 5), 1.0).astype(np.uint8)
    return base[:, 20 : 20 + w].copy(), base[:, 20 + shift : 20 + shift + w].copy()


def test_defaults_and_constants_match_cv2():
    ours, theirs = stereors.StereoBM_create(), cv2.StereoBM_create()
    for name, default in GETTERS.items():
        assert getattr(ours, "get" + name)() == getattr(theirs, "get" + name)() == default, name
    for nd, bs in [(0, 21), (-5, 9), (17, 4), (32, 300)]:
        a, b = stereors.StereoBM.create(nd, bs), cv2.StereoBM.create(nd, bs)
        assert (a.getNumDisparities(), a.getBlockSize()) == (b.getNumDisparities(), b.getBlockSize())
    assert stereors.StereoBM.create(numDisparities=32, blockSize=9).getBlockSize() == 9
    assert stereors.StereoBM.PREFILTER_XSOBEL == cv2.StereoBM_PREFILTER_XSOBEL == 1
    assert stereors.StereoBM.PREFILTER_NORMALIZED_RESPONSE == cv2.StereoBM_PREFILTER_NORMALIZED_RESPONSE == 0
    assert stereors.StereoBM.DISP_SHIFT == cv2.StereoMatcher_DISP_SHIFT == 4
    assert stereors.StereoBM.DISP_SCALE == cv2.StereoMatcher_DISP_SCALE == 16
    assert ours.getDefaultName() == theirs.getDefaultName() and ours.empty() == theirs.empty()


def test_setters_store_without_checking_and_refuse_what_cv2_refuses():
    ours, theirs = stereors.StereoBM_create(), cv2.StereoBM_create()
    for name in GETTERS:
        if name.startswith("ROI"):
            continue
        for v in (-7, 0, 17, 2**31 - 1, np.int64(3), None):
            getattr(ours, "set" + name)(v)
            getattr(theirs, "set" + name)(v)
            assert getattr(ours, "get" + name)() == getattr(theirs, "get" + name)(), (name, v)
        for bad in (1.5, "3", True):
            with pytest.raises(TypeError):
                getattr(theirs, "set" + name)(bad)
            with pytest.raises(TypeError):
                getattr(ours, "set" + name)(bad)
        with pytest.raises(ValueError):
            getattr(ours, "set" + name)(2**40)
    for roi in [(1, 2, 3, 4), [-5, 0, 7, 9], np.array([1, 2, 3, 4]), None]:
        ours.setROI1(roi)
        theirs.setROI1(roi)
        assert ours.getROI1() == theirs.getROI1()
    for bad in ([1, 2, 3], (1.5, 2, 3, 4), "abcd", 5):
        with pytest.raises(TypeError):
            ours.setROI2(bad)


def raised(fn):
    try:
        fn()
    except Exception as e:  # noqa: BLE001 - the test compares what each library raises
        return e
    raise AssertionError("no error raised")


ERROR_CASES = {
    "size": (lambda a: (a, a[:, :-1]), {}),
    "size_none": (lambda a: (a, None), {}),
    "type_uint16": (lambda a: (a.astype(np.uint16), a.astype(np.uint16)), {}),
    "type_float": (lambda a: (a.astype(np.float32), a), {}),
    "type_int8": (lambda a: (a.astype(np.int8), a.astype(np.int8)), {}),
    "type_3ch": (lambda a: (np.dstack([a] * 3), np.dstack([a] * 3)), {}),
    "type_bool": (lambda a: (a > 9, a > 9), {}),
    "prefilter_type": (lambda a: (a, a), {"setPreFilterType": 2}),
    "prefilter_size_even": (lambda a: (a, a), {"setPreFilterSize": 8}),
    "prefilter_size_small": (lambda a: (a, a), {"setPreFilterSize": 3}),
    "prefilter_size_large": (lambda a: (a, a), {"setPreFilterSize": 257}),
    "prefilter_cap_0": (lambda a: (a, a), {"setPreFilterCap": 0}),
    "prefilter_cap_64": (lambda a: (a, a), {"setPreFilterCap": 64}),
    "block_even": (lambda a: (a, a), {"setBlockSize": 8}),
    "block_negative": (lambda a: (a, a), {"setBlockSize": -5}),
    "prefilter_size_negative": (lambda a: (a, a), {"setPreFilterSize": -9}),
    "block_small": (lambda a: (a, a), {"setBlockSize": 3}),
    "block_too_big_for_image": (lambda a: (a, a), {"setBlockSize": 49}),
    "block_255_plus": (lambda a: (a, a), {"setBlockSize": 257}),
    "nd_zero": (lambda a: (a, a), {"setNumDisparities": 0}),
    "nd_not_16": (lambda a: (a, a), {"setNumDisparities": 24}),
    "nd_negative": (lambda a: (a, a), {"setNumDisparities": -16}),
    "texture": (lambda a: (a, a), {"setTextureThreshold": -1}),
    "uniqueness": (lambda a: (a, a), {"setUniquenessRatio": -1}),
    "order_prefilter_before_block": (lambda a: (a, a), {"setPreFilterCap": 0, "setBlockSize": 4}),
    "order_block_before_nd": (lambda a: (a, a), {"setBlockSize": 4, "setNumDisparities": 7}),
    "empty": (lambda a: (a[:0], a[:0]), {}),
    "none_none": (lambda a: (None, None), {}),
    "one_d": (lambda a: (a.ravel(), a.ravel()), {}),
    "four_d": (lambda a: (a[:, :, None, None], a[:, :, None, None]), {}),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_compute_errors_carry_cv2s_code_and_message(case):
    make, setters = ERROR_CASES[case]
    left, right = make(pair()[0])
    ours, theirs = stereors.StereoBM_create(16, 9), cv2.StereoBM_create(16, 9)
    for k, v in setters.items():
        getattr(ours, k)(v)
        getattr(theirs, k)(v)
    want = raised(lambda: theirs.compute(left, right))
    got = raised(lambda: ours.compute(left, right))
    assert isinstance(want, cv2.error)
    assert isinstance(got, StereoError) and isinstance(got, ValueError)
    assert (got.code, got.err, got.func) == (want.code, want.err, want.func)
    assert want.err in str(got) and f"({want.code}:" in str(got)
    # compute_float runs the same checks.
    got_f = raised(lambda: ours.compute_float(left, right))
    assert (got_f.code, got_f.err) == (want.code, want.err)


def test_dtype_errors_are_also_type_errors():
    a = pair()[0]
    with pytest.raises(TypeError, match="CV_8UC1"):
        stereors.StereoBM_create(16, 9).compute(a.astype(np.float32), a)


def test_non_arrays_are_type_errors_naming_the_argument():
    a = pair()[0]
    bm = stereors.StereoBM_create(16, 9)
    with pytest.raises(TypeError, match="left"):
        bm.compute(a.tolist(), a)
    with pytest.raises(TypeError, match="right"):
        bm.compute(a, "image.png")
    with pytest.raises(TypeError, match="disparity"):
        bm.compute(a, a, [1, 2])


def test_inputs_of_any_layout_give_the_same_numbers():
    left, right = pair(60, 130)
    want = cv2.StereoBM_create(32, 11).compute(left, right)
    bm = stereors.StereoBM_create(32, 11)
    big_l = np.zeros((120, 300), np.uint8)
    big_l[::2, 10:270:2] = left
    big_r = np.zeros((120, 300), np.uint8)
    big_r[::2, 10:270:2] = right
    for l_, r_ in [
        (left, right),
        (np.asfortranarray(left), np.asfortranarray(right)),
        (big_l[::2, 10:270:2], big_r[::2, 10:270:2]),
        (left[:, :, None], right[:, :, None]),
        (left, right[:, :, None]),
    ]:
        np.testing.assert_array_equal(bm.compute(l_, r_), want)
    flipped_l, flipped_r = left[::-1, ::-1], right[::-1, ::-1]  # negative strides
    np.testing.assert_array_equal(
        bm.compute(flipped_l, flipped_r), cv2.StereoBM_create(32, 11).compute(flipped_l, flipped_r)
    )


def test_output_rules_follow_cv2():
    left, right = pair()
    h, w = left.shape
    bm = stereors.StereoBM_create(16, 9)
    want = cv2.StereoBM_create(16, 9).compute(left, right)
    for out in [
        np.zeros((h, w), np.int16),
        np.zeros((h, w + 10), np.int16)[:, :w],
        np.zeros((h, w, 1), np.int16),
        np.zeros((2 * h, w), np.int16)[::2],
    ]:
        got = bm.compute(left, right, out)
        assert got is out
        np.testing.assert_array_equal(got.reshape(h, w), want)
    for ignored in [
        np.zeros((h, w), np.float32),
        np.zeros((h, w), np.int32),
        np.zeros((h + 1, w), np.int16),
        np.zeros((h, w, 2), np.int16),
    ]:
        before = ignored.copy()
        got = bm.compute(left, right, ignored)
        assert got is not ignored and got.dtype == np.int16 and got.shape == (h, w)
        np.testing.assert_array_equal(ignored, before)
        np.testing.assert_array_equal(got, want)
    readonly = np.zeros((h, w), np.int16)
    readonly.flags.writeable = False
    for bad in [
        np.zeros((h, w), np.int16, order="F"),
        np.zeros((h, 2 * w), np.int16)[:, ::2],
        np.zeros((h, w), ">i2"),
        readonly,
    ]:
        e_cv = raised(lambda: cv2.StereoBM_create(16, 9).compute(left, right, bad))
        e = raised(lambda: bm.compute(left, right, bad))
        assert isinstance(e, StereoError) and isinstance(e, TypeError) and e.code == e_cv.code == -5


def test_compute_float_is_the_same_decision_in_pixels():
    left, right = pair(64, 140, shift=7)
    bm = stereors.StereoBM_create(32, 11)
    bm.setDisp12MaxDiff(1)
    bm.setSpeckleWindowSize(20)
    bm.setSpeckleRange(16)
    d16 = bm.compute(left, right)
    f = bm.compute_float(left, right)
    assert f.dtype == np.float32 and f.shape == d16.shape
    valid = d16 != -16
    np.testing.assert_array_equal(np.isnan(f), ~valid)
    # 1/256 px values round to the 1/16 px ones as (256 d + q + 15) >> 4.
    np.testing.assert_array_equal(((f[valid] * 256).astype(np.int64) + 15) >> 4, d16[valid])
    assert abs(float(np.median(f[valid])) - 7) < 0.5


def test_compute_float_applies_the_speckle_filter_on_tsukuba(test_data):
    # nd 32, block 9, speckles of up to 100 px within 2: thousands of pixels removed.
    folder = test_data / "middlebury_v2_eval_tsukuba"
    left = cv2.imread(str(folder / "imL.png"), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(str(folder / "imR.png"), cv2.IMREAD_GRAYSCALE)
    bm = stereors.StereoBM_create(32, 9)
    bm.setSpeckleWindowSize(100)
    bm.setSpeckleRange(2)
    d16 = bm.compute(left, right)
    f = bm.compute_float(left, right)
    valid = d16 != -16
    unfiltered = stereors.StereoBM_create(32, 9).compute(left, right) != -16
    assert (unfiltered & ~valid).sum() > 1000  # the filter did remove speckles here
    np.testing.assert_array_equal(np.isnan(f), ~valid)
    np.testing.assert_array_equal(((f[valid] * 256).astype(np.int64) + 15) >> 4, d16[valid])
    np.testing.assert_allclose(f[valid], d16[valid] / 16.0, atol=1 / 16)


def test_yaml_saved_by_cv2_loads_in_stereors_and_back(tmp_path):
    theirs = cv2.StereoBM_create(48, 15)
    for name, v in [("MinDisparity", -3), ("PreFilterType", 0), ("PreFilterSize", 11), ("PreFilterCap", 40), ("TextureThreshold", 7),
                    ("UniquenessRatio", 3), ("SpeckleWindowSize", 50), ("SpeckleRange", 2), ("Disp12MaxDiff", 1)]:  # fmt: skip
        getattr(theirs, "set" + name)(v)
    for ext in (".yml", ".xml", ".json"):
        p_cv, p_rs = tmp_path / f"cv{ext}", tmp_path / f"rs{ext}"
        theirs.save(str(p_cv))
        ours = stereors.StereoBM.load(p_cv)
        for name in GETTERS:
            assert getattr(ours, "get" + name)() == getattr(theirs, "get" + name)(), name
        ours.save(p_rs)
        assert p_rs.read_bytes() == p_cv.read_bytes()
        back = cv2.StereoBM_create()
        fs = cv2.FileStorage(str(p_rs), cv2.FILE_STORAGE_READ)
        back.read(fs.getNode("my_object"))
        fs.release()
        for name in GETTERS:
            assert getattr(back, "get" + name)() == getattr(theirs, "get" + name)(), name
    # write/read on open FileStorage objects, with and without a node name.
    fs = cv2.FileStorage(".yml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
    ours.write(fs, "bm")
    text = fs.releaseAndGetString()
    fs = cv2.FileStorage(".yml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
    theirs.write(fs, "bm")
    assert text == fs.releaseAndGetString()
    fs = cv2.FileStorage(text, cv2.FILE_STORAGE_READ | cv2.FILE_STORAGE_MEMORY)
    fresh = stereors.StereoBM_create()
    fresh.setROI1((1, 1, 5, 5))
    fresh.read(fs.getNode("bm"))
    assert fresh.getNumDisparities() == 48 and fresh.getROI1() == (0, 0, 0, 0)
    with pytest.raises(StereoError, match="name_"):
        fresh.read(fs.root())
    with pytest.raises(TypeError):
        fresh.read("bm.yml")
    with pytest.raises(FileNotFoundError):
        stereors.StereoBM.load(tmp_path / "missing.yml")


def test_eight_threads_share_one_matcher():
    pairs = [pair(120, 200, shift=s, seed=s) for s in range(8)]
    bm = stereors.StereoBM_create(48, 15)
    bm.setDisp12MaxDiff(1)
    bm.setSpeckleWindowSize(30)
    bm.setSpeckleRange(16)
    sequential = [bm.compute(l_, r_) for l_, r_ in pairs]
    results: list = [None] * 8
    errors: list = []
    spans: list = []
    barrier = threading.Barrier(8)

    def work(i):
        try:
            barrier.wait()
            for _ in range(3):
                t0 = time.perf_counter()
                results[i] = bm.compute(*pairs[i])
                spans.append((t0, time.perf_counter()))
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for got, want in zip(results, sequential, strict=False):
        np.testing.assert_array_equal(got, want)
    # Some calls ran at the same time (the GIL is released inside compute).
    assert any(a0 < b1 and b0 < a1 for i, (a0, a1) in enumerate(spans) for (b0, b1) in spans[i + 1 :])


def test_compute_releases_the_gil():
    # With a 1 s switch interval a Python thread can run during compute only if compute
    # releases the GIL.
    left, right = pair(480, 640, seed=3)
    bm = stereors.StereoBM_create(128, 21)
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    old = sys.getswitchinterval()
    t = threading.Thread(target=spin)
    t.start()
    try:
        sys.setswitchinterval(1.0)
        before = count[0]
        for _ in range(3):
            bm.compute(left, right)
        during = count[0] - before
    finally:
        sys.setswitchinterval(old)
        stop.set()
        t.join()
    assert during > 1000


BAD_INPUTS = [
    np.zeros((0, 0), np.uint8),
    np.zeros((0, 40), np.uint8),
    np.zeros((6, 6), np.uint8),
    np.zeros((40, 40, 3), np.uint8),
    np.zeros((40, 40), np.int8),
    np.zeros((40, 40), np.float64),
    np.zeros((40, 40), np.complex64),
    np.zeros((40, 40), object),
    np.zeros((3, 40, 40), np.uint8),
    np.zeros(40, np.uint8),
    np.zeros((), np.uint8),
    None,
]


@pytest.mark.parametrize("i", range(len(BAD_INPUTS)))
def test_bad_inputs_raise_clear_errors(i):
    bad = BAD_INPUTS[i]
    good = pair(40, 40)[0]
    bm = stereors.StereoBM_create(16, 9)
    for args in [(bad, bad), (bad, good), (good, bad)]:
        with pytest.raises((TypeError, ValueError)):
            bm.compute(*args)


@pytest.mark.parametrize(
    "setting",
    [
        ("setNumDisparities", 2**31 - 16),
        ("setNumDisparities", 1024),
        ("setMinDisparity", -(2**31)),
        ("setMinDisparity", 2**31 - 1),
        ("setMinDisparity", 5000),
        ("setUniquenessRatio", 2**31 - 1),
        ("setTextureThreshold", 2**31 - 1),
        ("setSpeckleWindowSize", 2**31 - 1),
        ("setSpeckleRange", -(2**31)),
        ("setDisp12MaxDiff", 2**31 - 1),
        ("setROI1", (-(2**31), 2**31 - 1, 2**31 - 1, 5)),
        ("setROI2", (2**31 - 1, -(2**31), -5, 2**31 - 1)),
        ("setBlockSize", 39),
    ],  # fmt: skip
)
def test_extreme_parameters_give_an_answer_not_a_crash(setting):
    left, right = pair(40, 64)
    bm = stereors.StereoBM_create(16, 9)
    getattr(bm, setting[0])(setting[1])
    d = bm.compute(left, right)
    assert d.shape == (40, 64) and d.dtype == np.int16
    if setting[0] in ("setNumDisparities", "setTextureThreshold"):
        # Where cv2 is well defined, the same numbers (a huge uniquenessRatio overflows cv2's
        # int arithmetic, docs/dropins.md §2.12 f; stereors computes it exactly).
        theirs = cv2.StereoBM_create(16, 9)
        getattr(theirs, setting[0])(setting[1])
        np.testing.assert_array_equal(d, theirs.compute(left, right))


def test_constructors_and_file_methods_reject_wrong_types(tmp_path):
    for bad in (1.5, "64", True):
        with pytest.raises(TypeError):
            stereors.StereoBM_create(bad)
        with pytest.raises(TypeError):
            stereors.StereoBM.create(16, bad)
    bm = stereors.StereoBM_create()
    with pytest.raises(TypeError, match="fs"):
        bm.write("params.yml")
    fs = cv2.FileStorage(".yml", cv2.FILE_STORAGE_WRITE | cv2.FILE_STORAGE_MEMORY)
    with pytest.raises(TypeError, match="name"):
        bm.write(fs, 5)
    fs.release()
    with pytest.raises(TypeError):
        bm.save(None)
    # A failed save leaves no file behind; a good one replaces the old file whole.
    target = tmp_path / "bm.yml"
    target.write_text("old")
    bm.save(target)
    assert target.read_text().startswith("%YAML") and not list(tmp_path.glob(".bm.yml.*"))
    with pytest.raises(StereoError, match="name_"):
        (tmp_path / "other.yml").write_text("%YAML:1.0\n---\nmy_object:\n   name: StereoMatcher.SGBM\n")
        stereors.StereoBM.load(tmp_path / "other.yml")


def test_module_constants_equal_cv2s():
    import cv2

    import stereors

    names = [
        n
        for n in dir(cv2)
        if n.startswith(
            ("STEREO_BM_", "STEREO_SGBM_", "STEREO_MATCHER_", "StereoBM_P", "StereoSGBM_MODE", "StereoMatcher_")
        )
    ]
    assert len(names) == 16  # 2 spellings of: 2 prefilters, 4 modes, 2 fixed-point constants
    for n in names:
        assert getattr(stereors, n) == getattr(cv2, n), n
    for cls, cv_cls in ((stereors.StereoBM, cv2.StereoBM), (stereors.StereoSGBM, cv2.StereoSGBM)):
        for n in dir(cv_cls):
            if n.isupper() and not n.startswith("_"):
                assert getattr(cls, n) == getattr(cv_cls, n), (cls.__name__, n)


def test_filter_speckles_returns_cv2s_buffer():
    import cv2

    import stereors

    for shape in ((10, 10), (30, 40), (7, 3)):
        ours = stereors.filterSpeckles(np.zeros(shape, np.int16), 0, 10, 2)[1]
        theirs = cv2.filterSpeckles(np.zeros(shape, np.int16), 0, 10, 2)[1]
        assert ours.shape == theirs.shape and ours.dtype == theirs.dtype
    big = np.zeros((1, 20000), np.uint8)
    assert stereors.filterSpeckles(np.zeros((30, 40), np.int16), 0, 10, 2, big)[1] is big
    assert cv2.filterSpeckles(np.zeros((30, 40), np.int16), 0, 10, 2, big)[1] is big
