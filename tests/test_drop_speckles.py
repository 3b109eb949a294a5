"""The maps' float speckle filter (Rust) against cv2.filterSpeckles on the 1/16-pixel map."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stereors.matching import drop_speckles


def _cv2_drop_speckles(d: np.ndarray, max_size: int, max_diff: float) -> np.ndarray:
    """The same steps with numpy and OpenCV itself: quantise, filter, read back."""
    raw = np.full(d.shape, -32768, np.int16)
    ok = np.isfinite(d)
    raw[ok] = np.rint(np.clip(d[ok], -2047, 2047) * np.float32(16)).astype(np.int16)
    cv2.filterSpeckles(raw, -32768, max_size, round(max_diff * 16))
    out = raw.astype(np.float32) / np.float32(16)
    out[raw == -32768] = np.nan
    return out


@st.composite
def disparities(draw):
    h, w = draw(st.integers(1, 16)), draw(st.integers(1, 16))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    # Patches of a few levels (blobs of many sizes), noise, holes and out-of-range values.
    levels = rng.uniform(-10, 80, draw(st.integers(1, 5))).astype(np.float32)
    d = levels[rng.integers(0, levels.size, (h, w))]
    d += rng.normal(0, draw(st.floats(0, 1)), (h, w)).astype(np.float32)
    d[rng.random((h, w)) < draw(st.floats(0, 0.3))] = np.nan
    d[rng.random((h, w)) < 0.03] = np.float32(3000.0)
    d[rng.random((h, w)) < 0.03] = np.float32(-np.inf)
    return d.astype(np.float32)


@given(disparities(), st.integers(0, 60), st.floats(0, 4))
def test_matches_cv2_filter_speckles(d, max_size, max_diff):
    got = drop_speckles(d, max_size, max_diff)
    assert got.dtype == np.float32 and got.shape == d.shape
    np.testing.assert_array_equal(got, _cv2_drop_speckles(d, max_size, max_diff))


def test_a_full_frame_matches_cv2():
    rng = np.random.default_rng(4)
    d = cv2.resize(rng.uniform(5, 60, (30, 40)).astype(np.float32), (640, 480), interpolation=cv2.INTER_NEAREST)
    d += rng.normal(0, 0.3, d.shape).astype(np.float32)
    d[rng.random(d.shape) < 0.1] = np.nan
    np.testing.assert_array_equal(drop_speckles(d, 100, 1.0), _cv2_drop_speckles(d, 100, 1.0))
    # The input is left as it was.
    assert np.isfinite(d).mean() > 0.85


def test_winding_blobs_match_cv2():
    # Combs and spirals: blobs that a raster scan meets as several pieces before they join.
    rng = np.random.default_rng(7)
    d = np.where(rng.random((480, 640)) < 0.55, np.float32(20.0), np.float32(np.nan)).astype(np.float32)
    d[::4, :] = 30.0
    d[:, ::7] = np.nan
    d[200:, 100:400:2] = 12.0
    for size in (3, 50, 2000):
        np.testing.assert_array_equal(drop_speckles(d, size, 0.5), _cv2_drop_speckles(d, size, 0.5))


@pytest.mark.parametrize(
    ("args", "err", "name"),
    [
        ((np.zeros((4, 4), np.int16), 10, 1.0), TypeError, "disparity"),
        ((np.zeros((4, 4, 3), np.float32), 10, 1.0), TypeError, "disparity"),
        ((np.zeros((4, 4), np.float32), 10.5, 1.0), TypeError, "max_size"),
        ((np.zeros((4, 4), np.float32), 10, "1"), TypeError, "max_diff"),
        ((np.zeros((4, 4), np.float32), 10, math.nan), ValueError, "max_diff"),
    ],
)
def test_bad_input_names_the_argument(args, err, name):
    with pytest.raises(err, match=name):
        drop_speckles(*args)
