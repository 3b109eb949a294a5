"""The shiftable-window matcher of chosen pixels against its numpy reference, its bad input,
its thread independence, and the GED option that uses it."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reference_shiftable import shiftable_disparity as reference
from stereors import GEDMapper, StereoError, synthetic
from stereors.kernels.shiftable import shiftable_disparity
from stereors.maps.ged_outline import rematch_outline


@st.composite
def pairs(draw):
    h, w = draw(st.integers(1, 14)), draw(st.integers(1, 20))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    levels = draw(st.sampled_from([2, 8, 256]))  # few levels: ties between disparities
    left = (rng.integers(0, levels, (h, w)) * (255 // max(levels - 1, 1))).astype(np.uint8)
    shift = draw(st.integers(0, 4))
    right = np.roll(left, -shift, axis=1)
    right = np.where(rng.random((h, w)) < 0.2, rng.integers(0, 256, (h, w)), right).astype(np.uint8)
    n = draw(st.integers(0, 6))
    ys, xs = rng.integers(0, h, n), rng.integers(0, w, n)
    lo = rng.integers(0, min(4, w), n)
    hi = np.minimum(lo + rng.integers(0, 6, n), w - 1)
    b = draw(st.sampled_from([1, 3, 5]))
    return left, right, ys, xs, lo, hi, b


@given(pairs())
def test_shiftable_disparity_matches_reference(case):
    left, right, ys, xs, lo, hi, b = case
    d, c = shiftable_disparity(left, right, ys, xs, lo, hi, b)
    rd, rc = reference(left, right, ys, xs, lo, hi, b)
    assert d.dtype == np.float32 and c.dtype == np.float32 and d.shape == (len(ys),)
    np.testing.assert_array_equal(np.isnan(d), np.isnan(rd))
    np.testing.assert_allclose(d, rd, atol=1e-5, equal_nan=True)
    np.testing.assert_allclose(c, rc, rtol=1e-6, equal_nan=True)


def test_a_shifted_window_reads_the_corner_of_a_rectangle_a_centred_one_misses():
    # A textured rectangle at disparity 6 before a textured background at disparity 2: the
    # window centred on its top-right corner holds mostly background.
    rng = np.random.default_rng(3)
    fg_tex, bg_tex = rng.integers(0, 256, (2, 24, 56), dtype=np.uint8)
    yy, xx = np.mgrid[:24, :48]
    fg = lambda y, x: (6 <= y) & (y < 18) & (14 <= x) & (x < 30)  # noqa: E731
    left = np.where(fg(yy, xx), fg_tex[yy, xx], bg_tex[yy, xx]).astype(np.uint8)
    right = np.where(fg(yy, xx + 6), fg_tex[yy, xx + 6], bg_tex[yy, xx + 2]).astype(np.uint8)
    d, _ = shiftable_disparity(left, right, np.array([6]), np.array([29]), np.array([0]), np.array([10]), 5)
    assert round(float(d[0])) == 6
    centred = [np.abs(left[4:9, 27:32].astype(int) - right[4:9, 27 - k : 32 - k].astype(int)).sum() for k in range(11)]
    assert int(np.argmin(centred)) == 2  # what a plain window reads there


@pytest.mark.parametrize(
    "change, error, words",
    [
        (dict(left=np.zeros((5, 5), np.float32)), TypeError, "left"),
        (dict(right=np.zeros((5, 6), np.uint8)), StereoError, "left and right"),
        (dict(ys=np.array([1.5])), TypeError, "ys"),
        (dict(xs=np.array([[1]])), ValueError, "xs must be 1-D"),
        (dict(lo=np.array([0, 0])), ValueError, "ys and lo"),
        (dict(ys=np.array([5])), StereoError, "inside the image"),
        (dict(xs=np.array([-1])), StereoError, "inside the image"),
        (dict(lo=np.array([-1])), StereoError, "lo, hi"),
        (dict(lo=np.array([3]), hi=np.array([2])), StereoError, "lo, hi"),
        (dict(hi=np.array([5])), StereoError, "image width"),
        (dict(hi=np.array([2**63 - 1])), StereoError, "image width"),
        (dict(block_size=4), StereoError, "block_size"),
        (dict(block_size=2.0), TypeError, "block_size"),
    ],
)
def test_bad_input_names_the_argument(change, error, words):
    args = dict(
        left=np.zeros((5, 5), np.uint8),
        right=np.zeros((5, 5), np.uint8),
        ys=np.array([1]),
        xs=np.array([1]),
        lo=np.array([0]),
        hi=np.array([2]),
        block_size=3,
    )
    args.update(change)
    with pytest.raises(error, match=words):
        shiftable_disparity(**args)


def test_no_pixels_and_no_fitting_window():
    img = np.zeros((6, 6), np.uint8)
    e = np.array([], np.int64)
    d, c = shiftable_disparity(img, img, e, e, e, e, 3)
    assert d.shape == c.shape == (0,)
    d, c = shiftable_disparity(img, img, np.array([3]), np.array([0]), np.array([5]), np.array([5]), 3)
    assert np.isnan(d[0]) and np.isnan(c[0])


def test_results_do_not_depend_on_the_thread_count(tmp_path):
    code = (
        "import numpy as np, sys; from stereors.kernels.shiftable import shiftable_disparity as s; "
        "r = np.random.default_rng(0); L = r.integers(0, 256, (60, 80), dtype=np.uint8); R = np.roll(L, -3, 1); "
        "ys, xs = r.integers(0, 60, 3000), r.integers(0, 80, 3000); lo = r.integers(0, 5, 3000); "
        "d, c = s(L, R, ys, xs, lo, lo + 8, 7); sys.stdout.buffer.write(d.tobytes() + c.tobytes())"
    )
    outs = [
        subprocess.run(
            [sys.executable, "-c", code], env={**os.environ, "RAYON_NUM_THREADS": n}, capture_output=True, check=True
        ).stdout
        for n in ("1", "2")
    ]
    assert outs[0] == outs[1] and len(outs[0]) == 2 * 4 * 3000


def test_rematch_outline_right_reference_is_the_mirrored_left_one():
    rng = np.random.default_rng(2)
    left = rng.integers(0, 256, (30, 60), dtype=np.uint8)
    right = np.roll(left, -4, axis=1)
    d = np.full((30, 60), 4.0, np.float32)
    d[10:14, 30:34] = np.nan  # holes on edges the re-match fills
    e = np.zeros((30, 60), bool)
    e[10:14, 30:34] = True
    out_left = rematch_outline(left, right, d, e, reference="left", block_size=5, num_disparities=16)
    np.testing.assert_allclose(np.round(out_left[10:14, 30:34]), 4)
    # The mirrored pair's right view is the left view turned over.
    mirrored = rematch_outline(
        right[:, ::-1].copy(),
        left[:, ::-1].copy(),
        d[:, ::-1].copy(),
        e[:, ::-1].copy(),
        reference="right",
        block_size=5,
        num_disparities=16,
    )
    np.testing.assert_array_equal(mirrored[:, ::-1], out_left)
    assert np.all(out_left[~e] == d[~e])


def test_ged_option_validates_and_maps_a_room():
    frame = synthetic.room_with_obstacles()
    with pytest.raises(StereoError, match="shiftable_jump"):
        GEDMapper(frame.rig, shiftable_jump=-1.0)
    ged = GEDMapper(frame.rig, shiftable_jump=1.0).compute(frame.left, frame.right)
    plain = GEDMapper(frame.rig).compute(frame.left, frame.right)
    assert ged.occupied.any() and not np.array_equal(ged.depth, plain.depth)
