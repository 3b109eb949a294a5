"""stereors.reproject_image_to_3d called as cv2 code calls cv2.reprojectImageTo3D gives cv2's
arrays: the positional (disparity, Q, None, True) form, handleMissingValues= and ddepth=,
an output array, (H, W, 1) and 1-D maps, and non-finite Q with missing values handled."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import stereors

RNG = np.random.default_rng(20)
Q = np.array([[1, 0, 0, -31.5], [0, 1, 0, -22.0], [0, 0, 0, 420.0], [0, 0, 1 / 0.07, 0.5]])


def disparity(dtype: type, shape: tuple[int, ...] = (23, 41)) -> np.ndarray:
    d = RNG.integers(0 if dtype is np.uint8 else -4, 60, shape).astype(dtype)
    if dtype is np.float32:
        d += RNG.random(shape, dtype=np.float32)
    d.flat[::7] = d.min()
    return d


def same(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape and a.dtype == b.dtype, (a.shape, a.dtype, b.shape, b.dtype)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("dtype", [np.float32, np.int16, np.uint8, np.int32])
def test_positional_and_keyword_forms(dtype: type) -> None:
    d = disparity(dtype)
    same(stereors.reproject_image_to_3d(d, Q, None, True), cv2.reprojectImageTo3D(d, Q, None, True))
    same(
        stereors.reproject_image_to_3d(d, Q, handleMissingValues=True),
        cv2.reprojectImageTo3D(d, Q, handleMissingValues=True),
    )
    same(stereors.reproject_image_to_3d(d, Q, None, 1, -1), cv2.reprojectImageTo3D(d, Q, None, 1, -1))
    same(stereors.reproject_image_to_3d(d, Q), cv2.reprojectImageTo3D(d, Q))


@pytest.mark.parametrize("ddepth", [-1, cv2.CV_16S, cv2.CV_32S, cv2.CV_32F])
def test_ddepth_rounds_and_saturates_as_cv2(ddepth: int) -> None:
    d = disparity(np.float32)
    d[0, :6] = [0.5, 1.5, 2.5, -0.5, np.nan, np.inf]
    wild = np.array([[1e6, 0, 0, np.nan], [0, -1e6, 0, 0], [0, 0, 3e4, 1], [0, 0, 1, 0.25]])
    for q in (Q, wild):
        same(stereors.reproject_image_to_3d(d, q, ddepth=ddepth), cv2.reprojectImageTo3D(d, q, ddepth=ddepth))


def test_bad_ddepth_is_cv2s_error() -> None:
    d = disparity(np.float32)
    with pytest.raises(cv2.error):
        cv2.reprojectImageTo3D(d, Q, ddepth=cv2.CV_64F)
    with pytest.raises(cv2.error, match="CV_32FC3"):
        stereors.reproject_image_to_3d(d, Q, ddepth=cv2.CV_64F)


def test_channel_and_one_dimensional_maps() -> None:
    d3 = disparity(np.float32)[:, :, None]
    same(stereors.reproject_image_to_3d(d3, Q), cv2.reprojectImageTo3D(d3, Q))
    d1 = disparity(np.int16, (37,))
    same(stereors.reproject_image_to_3d(d1, Q, None, True), cv2.reprojectImageTo3D(d1, Q, None, True))
    assert stereors.reproject_image_to_3d(d1, Q).shape == (1, 37, 3)


def test_output_array_filled_only_when_it_fits() -> None:
    d = disparity(np.float32)
    for out_dtype, ddepth in ((np.float32, -1), (np.int16, cv2.CV_16S), (np.float64, -1), (np.int16, -1)):
        ours, theirs = np.zeros(d.shape + (3,), out_dtype), np.zeros(d.shape + (3,), out_dtype)
        got = stereors.reproject_image_to_3d(d, Q, ours, ddepth=ddepth)
        want = cv2.reprojectImageTo3D(d, Q, theirs, ddepth=ddepth)
        same(got, want)
        assert (got is ours) == (want is theirs)
        same(ours, theirs)


def test_non_finite_q_with_missing_values() -> None:
    d = disparity(np.float32)
    for bad in (np.nan, np.inf, -np.inf):
        for i, j in ((3, 3), (2, 3), (3, 2), (0, 0)):
            q = Q.copy()
            q[i, j] = bad
            for missing in (False, True):
                same(stereors.reproject_image_to_3d(d, q, None, missing), cv2.reprojectImageTo3D(d, q, None, missing))
        q = np.full((4, 4), bad)
        same(stereors.reproject_image_to_3d(d, q, None, True), cv2.reprojectImageTo3D(d, q, None, True))


def test_both_spellings_must_agree() -> None:
    d = disparity(np.float32)
    same(
        stereors.reproject_image_to_3d(d, Q, handleMissingValues=True, handle_missing_values=True),
        cv2.reprojectImageTo3D(d, Q, handleMissingValues=True),
    )
    with pytest.raises(ValueError, match="disagree"):
        stereors.reproject_image_to_3d(d, Q, handleMissingValues=False, handle_missing_values=True)
