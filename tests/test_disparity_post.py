"""filterSpeckles, validateDisparity and getValidDisparityROI: identical to cv2 and to the numpy
reference on generated inputs, in place as in cv2, and clear errors for bad input."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference_stereobm as ref
import stereors
from stereors import StereoError


@st.composite
def blobby(draw, dtype):
    h, w = draw(st.integers(1, 24)), draw(st.integers(1, 24))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    levels = draw(st.integers(1, 6))
    base = rng.integers(0, levels, (h, w)) * draw(st.sampled_from([1, 3, 16]))
    base = base + rng.integers(0, draw(st.integers(1, 4)), (h, w))
    if dtype == np.int16:
        base = base - draw(st.integers(0, 40))
    return base.astype(dtype)


@given(
    st.sampled_from([np.int16, np.uint8]).flatmap(lambda t: blobby(t)),
    st.integers(-2, 40),
    st.integers(-20, 300),
    st.sampled_from([-1.0, 0.0, 1.0, 2.5, 3.5, 16.0]),
)
def test_filter_speckles_equals_cv2_and_reference(img, new_val, max_size, max_diff):
    if img.dtype == np.uint8:
        new_val = abs(new_val)
    want, _ = cv2.filterSpeckles(img.copy(), new_val, max_size, max_diff)
    got = img.copy()
    res, buf = stereors.filterSpeckles(got, new_val, max_size, max_diff)
    assert res is got and isinstance(buf, np.ndarray)
    np.testing.assert_array_equal(got, want)
    diff = round(max_diff) & 0xFF if img.dtype == np.uint8 else round(max_diff)  # cv2 casts to uchar
    np.testing.assert_array_equal(ref.filter_speckles(img, int(new_val), max_size, diff), want)


def test_filter_speckles_rounds_and_wraps_new_val_like_cv2():
    d = np.zeros((4, 4), np.int16)
    d[0, 0] = 5
    for nv in (2.5, 3.5, -0.5, 1e9, -40000):
        want = cv2.filterSpeckles(d.copy(), nv, 3, 1)[0]
        np.testing.assert_array_equal(stereors.filter_speckles(d.copy(), nv, 3, 1)[0], want)
    u = np.zeros((3, 3), np.uint8)
    u[1, 1] = 9
    for nv in (300, -5):
        np.testing.assert_array_equal(
            stereors.filterSpeckles(u.copy(), nv, 3, 1)[0], cv2.filterSpeckles(u.copy(), nv, 3, 1)[0]
        )
    hw1 = d[:, :, None].copy()
    assert stereors.filterSpeckles(hw1, 0, 3, 1)[0] is hw1 and hw1[0, 0, 0] == 0


@st.composite
def lr_case(draw):
    h, w = draw(st.integers(1, 12)), draw(st.integers(1, 60))
    md = draw(st.integers(-20, 10))
    nd = draw(st.integers(1, 48))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    inv = 16 * (md - 1)
    disp = rng.integers(16 * md - 8, 16 * (md + nd), (h, w))
    disp[rng.random((h, w)) < 0.2] = inv
    ctype = draw(st.sampled_from([np.int16, np.int32]))
    cost = rng.integers(0, 3000 if ctype == np.int16 else 10**6, (h, w)).astype(ctype)
    return disp.astype(np.int16), cost, md, nd, draw(st.integers(-1, 4))


@given(lr_case())
def test_validate_disparity_equals_cv2_and_reference(case):
    disp, cost, md, nd, d12 = case
    want = cv2.validateDisparity(disp.copy(), cost, md, nd, d12)
    got = disp.copy()
    assert stereors.validateDisparity(got, cost, md, nd, d12) is got
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(ref.validate_disparity(disp, cost, md, nd, d12), want)


def test_validate_disparity_default_max_diff_is_one():
    disp = np.array([[-16, -16, 16, 32, -16]], np.int16)
    cost = np.array([[0, 0, 9, 3, 0]], np.int32)
    np.testing.assert_array_equal(
        stereors.validate_disparity(disp.copy(), cost, 0, 2), cv2.validateDisparity(disp.copy(), cost, 0, 2)
    )


@given(
    st.tuples(*[st.integers(-50, 200)] * 4),
    st.tuples(*[st.integers(-50, 200)] * 4),
    st.integers(-64, 64),
    st.integers(1, 128),
    st.integers(1, 61),
)
def test_valid_disparity_roi_equals_cv2(r1, r2, md, nd, bs):
    want = cv2.getValidDisparityROI(r1, r2, md, nd, bs)
    assert stereors.getValidDisparityROI(r1, r2, md, nd, bs) == tuple(want)
    assert stereors.get_valid_disparity_roi(list(r1), np.array(r2), md, nd, bs) == ref.valid_disparity_roi(
        r1, r2, md, nd, bs
    )


def test_post_processing_bad_inputs():
    d = np.zeros((6, 6), np.int16)
    for bad in (
        np.zeros((6, 6), np.int32),
        np.zeros((6, 6), np.float32),
        np.zeros((6, 6, 3), np.uint8),
        np.zeros((2, 6, 6), np.int16),
    ):
        with pytest.raises(StereoError, match="CV_16SC1"):
            stereors.filterSpeckles(bad, 0, 10, 1)
    with pytest.raises(TypeError, match="img"):
        stereors.filterSpeckles([[1, 2]], 0, 10, 1)
    with pytest.raises(StereoError, match="Layout"):
        stereors.filterSpeckles(np.zeros((6, 12), np.int16)[:, ::2], 0, 10, 1)
    ro = d.copy()
    ro.flags.writeable = False
    with pytest.raises(StereoError, match="readonly"):
        stereors.filterSpeckles(ro, 0, 10, 1)
    for bad_val in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="newVal"):
            stereors.filterSpeckles(d.copy(), bad_val, 10, 1)
    with pytest.raises(TypeError, match="maxDiff"):
        stereors.filterSpeckles(d.copy(), 0, 10, "1")
    with pytest.raises(TypeError, match="maxSpeckleSize"):
        stereors.filterSpeckles(d.copy(), 0, 1.5, 1)
    stereors.filterSpeckles(np.zeros((0, 5), np.int16), 0, 10, 1)  # empty: nothing to do

    good_cost = np.zeros((6, 6), np.int16)
    for disp, cost, nd in [
        (np.zeros((6, 6), np.int32), good_cost, 16),
        (d, np.zeros((6, 6), np.uint8), 16),
        (d, np.zeros((6, 7), np.int16), 16),
        (d, good_cost, 0),
        (d, np.zeros((6, 6), np.float32), 16),
    ]:
        with pytest.raises(StereoError, match="numberOfDisparities > 0"):
            stereors.validateDisparity(disp.copy(), cost, 0, nd)
    with pytest.raises(TypeError, match="cost"):
        stereors.validateDisparity(d.copy(), None, 0, 16)
    with pytest.raises(TypeError, match="minDisparity"):
        stereors.validateDisparity(d.copy(), good_cost, 0.5, 16)
    # Extreme values are answers, not crashes.
    stereors.validateDisparity(d.copy(), good_cost, -(2**31), 2**31 - 1, 2**31 - 1)

    with pytest.raises(TypeError, match="roi1"):
        stereors.getValidDisparityROI((0, 0, 40), (0, 0, 40, 30), 0, 16, 5)
    with pytest.raises(TypeError, match="roi2"):
        stereors.getValidDisparityROI((0, 0, 40, 30), None and 5 or "xxxx", 0, 16, 5)
    with pytest.raises(TypeError, match="blockSize"):
        stereors.getValidDisparityROI((0, 0, 40, 30), (0, 0, 40, 30), 0, 16, None or 5.0)
    big = (2**31 - 1, -(2**31), 2**31 - 1, 2**31 - 1)
    assert len(stereors.getValidDisparityROI(big, big, -(2**31), 2**31 - 1, 2**31 - 1)) == 4
