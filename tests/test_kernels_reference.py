"""Differential and metamorphic properties: every Rust kernel against its numpy reference."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import reference as ref
import stereors


def same_with_nan(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and bool(np.array_equal(a, b, equal_nan=True))


@st.composite
def stereo_pairs(draw):
    block = draw(st.sampled_from([1, 3, 5, 7, 9, 17]))
    h = draw(st.integers(block, block + 12))
    w = draw(st.integers(block, block + 40))
    nd = draw(st.integers(1, 24))
    md = draw(st.integers(-8, 8))
    # Texture with some flat patches so ties (first minimum wins) are exercised.
    levels = draw(st.sampled_from([2, 4, 256]))
    left = draw(hnp.arrays(np.uint8, (h, w), elements=st.integers(0, levels - 1)))
    right = draw(hnp.arrays(np.uint8, (h, w), elements=st.integers(0, levels - 1)))
    return left, right, nd, block, md


@given(stereo_pairs(), st.booleans())
def test_sad_disparity_equals_reference(pair, subpixel):
    left, right, nd, block, md = pair
    got = stereors.sad_disparity(left, right, num_disparities=nd, block_size=block, min_disparity=md, subpixel=subpixel)
    want = ref.sad_disparity(left, right, nd, block, md, subpixel)
    assert same_with_nan(got, want)


@given(st.integers(0, 20), st.integers(0, 2**32 - 1), st.sampled_from([3, 5, 9, 15]))
def test_texture_shifted_by_k_gives_disparity_k(k, seed, block):
    rng = np.random.default_rng(seed)
    h, w = 30, 90
    right = rng.integers(0, 256, (h, w + k), dtype=np.uint8)
    # left(x) = right(x - k): the whole view is k pixels of disparity.
    left = right[:, :w]
    right = right[:, k : k + w]
    d = stereors.sad_disparity(left, right, num_disparities=24, block_size=block)
    valid = np.isfinite(d)
    assert valid.sum() > 0
    assert np.all(d[valid] == k)
    # Sub-pixel refinement moves a perfect match by less than half a pixel.
    sub = stereors.sad_disparity(left, right, num_disparities=24, block_size=block, subpixel=True)
    assert np.array_equal(np.isfinite(sub), valid)
    assert np.all(np.abs(sub[valid] - k) < 0.5)


def test_sad_disparity_on_image_one_block_wide():
    rng = np.random.default_rng(1)
    left = rng.integers(0, 256, (9, 9), dtype=np.uint8)
    d = stereors.sad_disparity(left, left, num_disparities=1, block_size=9)
    assert d[4, 4] == 0 and np.isnan(d).sum() == 80


def test_sad_disparity_accepts_non_contiguous_fortran_and_channel_views():
    rng = np.random.default_rng(2)
    big_l = rng.integers(0, 256, (40, 120), dtype=np.uint8)
    big_r = rng.integers(0, 256, (40, 120), dtype=np.uint8)
    base = stereors.sad_disparity(
        np.ascontiguousarray(big_l[:, ::2]), np.ascontiguousarray(big_r[:, ::2]), num_disparities=8, block_size=5
    )
    strided = stereors.sad_disparity(big_l[:, ::2], big_r[:, ::2], num_disparities=8, block_size=5)
    fortran = stereors.sad_disparity(
        np.asfortranarray(big_l[:, ::2]), np.asfortranarray(big_r[:, ::2]), num_disparities=8, block_size=5
    )
    channel = stereors.sad_disparity(
        big_l[:, ::2, None].copy(), big_r[:, ::2, None].copy(), num_disparities=8, block_size=5
    )
    assert same_with_nan(base, strided) and same_with_nan(base, fortran) and same_with_nan(base, channel)


# Depth is computed in float32 as (f B scale) / raw: two roundings, within 2 ulp of the
# float64 reference (which is within half an ulp of the exact quotient).
DEPTH_RTOL = 2 * np.finfo(np.float32).eps


def assert_depth_close(got, want):
    assert got.dtype == np.float32 and got.shape == want.shape
    assert np.array_equal(np.isfinite(got), np.isfinite(want))
    assert np.array_equal(got[~np.isfinite(want)], want[~np.isfinite(want)])
    both = np.isfinite(want)
    np.testing.assert_allclose(got[both], want[both], rtol=DEPTH_RTOL, atol=0)


finite_disp = st.one_of(st.floats(-4, 200, width=32), st.just(np.float32(np.nan)))


@given(
    hnp.arrays(np.float32, hnp.array_shapes(min_dims=2, max_dims=2, max_side=20), elements=finite_disp),
    st.floats(1, 5000),
    st.floats(0.001, 2),
)
def test_disparity_to_depth_equals_reference_and_inverts(disp, f, b):
    z = stereors.disparity_to_depth(disp, f, b)
    assert_depth_close(z, ref.disparity_to_depth(disp, f, b))
    good = disp > 0
    assert np.all(np.isinf(z[~good]))
    good &= np.isfinite(z)  # a subnormal disparity overflows float32 depth to inf
    np.testing.assert_allclose(z[good].astype(np.float64) * disp[good], f * b, rtol=1e-6)
    # Doubling the baseline doubles every depth.
    z2 = stereors.disparity_to_depth(disp, f, 2 * b)
    both = good & np.isfinite(z2)
    np.testing.assert_allclose(z2[both], 2 * z[both], rtol=1e-6)


@given(hnp.arrays(np.int16, hnp.array_shapes(min_dims=2, max_dims=2, max_side=16)), st.sampled_from([1.0, 16.0, 256.0]))
def test_disparity_to_depth_fixed_point(raw, scale):
    rig = stereors.StereoRig(428.0, 0.07, 160.0, 120.0, 320, 240)
    z = stereors.disparity_to_depth(raw, rig, scale=scale, invalid=-1.0)
    assert_depth_close(z, ref.disparity_to_depth(raw, 428.0, 0.07, scale, -1.0))


@given(
    hnp.arrays(np.float32, hnp.array_shapes(min_dims=2, max_dims=2, max_side=16), elements=finite_disp),
    st.floats(-20, 60),
    st.sampled_from([1.0, 16.0]),
)
def test_disparity_to_depth_honours_the_rigs_doffs(disp, doffs, scale):
    # Middlebury 2014's Z = f B / (d + doffs): the rig's doffs reaches the kernel.
    rig = stereors.StereoRig(999.421, 0.193, 294.0, 252.0, 741, 497, doffs=doffs)
    raw = disp * np.float32(scale)
    z = stereors.disparity_to_depth(raw, rig, scale=scale)
    want = ref.disparity_to_depth(raw, 999.421, 0.193, scale, np.inf, doffs)
    assert np.array_equal(np.isfinite(z), np.isfinite(want))
    both = np.isfinite(want)
    np.testing.assert_allclose(z[both], want[both], rtol=8 * np.finfo(np.float32).eps, atol=0)
    # The same as a rig without doffs whose disparity is shifted by doffs, where both are valid.
    plain = stereors.disparity_to_depth((disp + np.float32(doffs)).astype(np.float32), 999.421, 0.193)
    np.testing.assert_allclose(z[both], plain[both], rtol=1e-5)


q_entry = st.floats(-1000, 1000, allow_nan=False, width=64)


rig_q = st.builds(
    lambda f, b, cx, cy: stereors.StereoRig(f, b, cx, cy, 640, 480).Q,
    st.floats(50, 2000),
    st.floats(0.01, 1.0),
    st.floats(0, 640),
    st.floats(0, 480),
)


def q_matrices():
    return st.one_of(rig_q, hnp.arrays(np.float64, (4, 4), elements=q_entry))


@given(
    st.sampled_from([np.float32, np.int16, np.uint8, np.int32]),
    hnp.array_shapes(min_dims=2, max_dims=2, max_side=24),
    q_matrices(),
    st.booleans(),
    st.data(),
)
def test_reproject_equals_cv2(dtype, shape, q, missing, data):
    info = np.iinfo(dtype) if dtype != np.float32 else None
    lo, hi = (-50, 300) if info is None else (max(info.min, -2000), min(info.max, 2000))
    elements = st.floats(lo, hi, width=32) if dtype == np.float32 else st.integers(lo, hi)
    disp = data.draw(hnp.arrays(dtype, shape, elements=elements))
    got = stereors.reproject_image_to_3d(disp, q, handle_missing_values=missing)
    with np.errstate(all="ignore"):
        want = cv2.reprojectImageTo3D(disp, q, handleMissingValues=missing)
    assert same_with_nan(got, want)


# Entries far from float32's underflow: cv2 rounds X, Y, Z to float32 before dividing by W.
q_entry_normal = st.one_of(st.just(0.0), st.floats(1e-3, 1000), st.floats(-1000, -1e-3))


@given(
    hnp.arrays(
        np.float32, hnp.array_shapes(min_dims=2, max_dims=2, max_side=16), elements=st.floats(0.5, 100, width=32)
    ),
    st.one_of(rig_q, hnp.arrays(np.float64, (4, 4), elements=q_entry_normal)),
)
def test_reproject_matches_direct_product(disp, q):
    got = stereors.reproject_image_to_3d(disp, q).astype(np.float64)
    with np.errstate(all="ignore"):
        want = ref.reproject_direct(disp, q)
    ok = np.isfinite(want).all(axis=-1) & (np.abs(want).max(axis=-1) < 1e6)
    np.testing.assert_allclose(got[ok], want[ok], rtol=1e-4, atol=1e-3)


@given(
    hnp.arrays(np.uint8, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=24)),
    st.one_of(st.none(), st.floats(0, 1.5)),
)
def test_sobel_edges_equals_reference(img, threshold):
    got = stereors.sobel_edges(img, threshold=threshold)
    want = ref.sobel_edges(img, threshold)
    assert got.dtype == np.bool_ and np.array_equal(got, want)


def test_sobel_edges_on_a_real_image_matches_reference(test_data):
    img = cv2.imread(str(test_data / "middlebury_v2_eval_tsukuba" / "imL.png"), cv2.IMREAD_GRAYSCALE)
    got = stereors.sobel_edges(img)
    assert np.array_equal(got, ref.sobel_edges(img))
    # MATLAB's automatic cutoff keeps a minority of thin edge pixels on a natural image.
    assert 0.01 < got.mean() < 0.2


depth_values = st.one_of(st.floats(0, 10, width=32), st.just(np.float32(np.nan)), st.just(np.float32(np.inf)))


@given(st.data(), hnp.array_shapes(min_dims=2, max_dims=2, max_side=20), st.floats(0.5, 10))
def test_edge_depth_equals_reference(data, shape, far):
    depth = data.draw(hnp.arrays(np.float32, shape, elements=depth_values))
    edges = data.draw(
        st.one_of(hnp.arrays(np.bool_, shape), hnp.arrays(np.uint8, shape, elements=st.sampled_from([0, 1, 255])))
    )
    assert same_with_nan(stereors.edge_depth(depth, edges, far=far), ref.edge_depth(depth, edges, far))


@given(
    st.data(),
    st.sampled_from([np.float32, np.float64]),
    st.sampled_from(["min", "max", "mean", "count_finite"]),
)
def test_grid_reduce_equals_reference(data, dtype, how):
    h, w = data.draw(st.integers(1, 23)), data.draw(st.integers(1, 23))
    rows, cols = data.draw(st.integers(1, h)), data.draw(st.integers(1, w))
    vals = st.one_of(st.floats(-100, 100, width=32), st.just(np.nan), st.just(np.inf))
    values = data.draw(hnp.arrays(dtype, (h, w), elements=vals))
    got = stereors.grid_reduce(values, rows, cols, reduce=how)
    want = ref.grid_reduce(values, rows, cols, how)
    if how == "count_finite":
        assert got.dtype == np.int64 and np.array_equal(got, want.astype(np.int64))
    elif how == "mean":
        np.testing.assert_allclose(got, want, rtol=1e-12, equal_nan=True)
    else:
        assert same_with_nan(got, want)


@given(st.data())
def test_grid_min_ignores_pixel_order_within_cells(data):
    h, w = data.draw(st.integers(2, 20)), data.draw(st.integers(2, 20))
    values = data.draw(hnp.arrays(np.float64, (h, w), elements=st.floats(0, 10)))
    flipped = values.copy()
    # Mirror each 1x1 grid (the whole image is one cell).
    flipped = flipped[::-1, ::-1]
    assert stereors.grid_reduce(values, 1, 1)[0, 0] == stereors.grid_reduce(flipped, 1, 1)[0, 0]


occupancy_values = st.one_of(st.just(-1), st.integers(0, 100))


@given(st.data(), hnp.array_shapes(min_dims=2, max_dims=2, max_side=16), st.floats(0.5, 1.0), st.floats(0.0, 0.5))
def test_fuse_occupancy_equals_reference(data, shape, occ, free):
    lidar = data.draw(hnp.arrays(np.int8, shape, elements=occupancy_values))
    camera = data.draw(hnp.arrays(np.int8, shape, elements=occupancy_values))
    got = stereors.fuse_occupancy(lidar, camera, occupied_thresh=occ, free_thresh=free)
    assert np.array_equal(got, ref.fuse_occupancy(lidar, camera, occ, free))
    assert got.dtype == np.int8 and got is not lidar


@pytest.mark.parametrize(
    ("lidar", "camera", "fused"),
    [(0, -1, 0), (-1, -1, -1), (100, -1, 100), (-1, 100, 100), (0, 100, 100), (100, 0, 100), (-1, 0, -1)],
)
def test_fuse_occupancy_follows_equation_12(lidar, camera, fused):
    out = stereors.fuse_occupancy(np.array([[lidar]], np.int8), np.array([[camera]], np.int8))
    assert out[0, 0] == fused
