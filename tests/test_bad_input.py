"""Every public kernel rejects bad arguments with TypeError/ValueError naming the argument,
and never panics (a Rust panic would surface as a BaseException and fail these tests)."""

from __future__ import annotations

import numpy as np
import pytest

import stereors

U8 = np.zeros((30, 40), np.uint8)
F32 = np.ones((20, 30), np.float32)
RIG = stereors.StereoRig(428.0, 0.07, 15.0, 10.0, 30, 20)

CASES = [
    # sad_disparity
    (stereors.sad_disparity, (U8.tolist(), U8), {}, TypeError, "left"),
    (stereors.sad_disparity, (U8, U8.astype(np.int8)), {}, TypeError, "right"),
    (stereors.sad_disparity, (U8.astype(np.float32), U8), {}, TypeError, "left"),
    (stereors.sad_disparity, (np.zeros((30, 40, 2), np.uint8), U8), {}, TypeError, "left"),
    (stereors.sad_disparity, (np.zeros(40, np.uint8), np.zeros(40, np.uint8)), {}, TypeError, "left"),
    (stereors.sad_disparity, (np.zeros((0, 30), np.uint8), np.zeros((0, 30), np.uint8)), {}, ValueError, "left"),
    (stereors.sad_disparity, (U8, U8[:, :39]), {}, ValueError, "same shape"),
    (stereors.sad_disparity, (U8, U8), {"block_size": 4}, ValueError, "block_size"),
    (stereors.sad_disparity, (U8, U8), {"block_size": -3}, ValueError, "block_size"),
    (stereors.sad_disparity, (U8, U8), {"block_size": 31}, ValueError, "block_size"),
    (stereors.sad_disparity, (U8, U8), {"block_size": 257}, ValueError, "block_size"),
    (stereors.sad_disparity, (U8, U8), {"block_size": 5.0}, TypeError, "block_size"),
    (stereors.sad_disparity, (U8, U8), {"num_disparities": 0}, ValueError, "num_disparities"),
    (stereors.sad_disparity, (U8, U8), {"num_disparities": -16}, ValueError, "num_disparities"),
    (stereors.sad_disparity, (U8, U8), {"num_disparities": None}, TypeError, "num_disparities"),
    (stereors.sad_disparity, (U8, U8), {"num_disparities": 2**40}, ValueError, "num_disparities"),
    (stereors.sad_disparity, (U8, U8), {"min_disparity": 1.5}, TypeError, "min_disparity"),
    (stereors.sad_disparity, (U8, U8), {"min_disparity": -(2**40)}, ValueError, "min_disparity"),
    (stereors.sad_disparity, (U8, U8), {"subpixel": "yes"}, TypeError, "subpixel"),
    # disparity_to_depth
    (stereors.disparity_to_depth, (F32, 0.0, 0.07), {}, ValueError, "focal_px"),
    (stereors.disparity_to_depth, (F32, float("nan"), 0.07), {}, ValueError, "focal_px"),
    (stereors.disparity_to_depth, (F32, 428.0, -1.0), {}, ValueError, "baseline"),
    (stereors.disparity_to_depth, (F32, 428.0, float("inf")), {}, ValueError, "baseline"),
    (stereors.disparity_to_depth, (F32, 428.0), {}, TypeError, "baseline"),
    (stereors.disparity_to_depth, (F32, 1e30, 1e30), {}, ValueError, "focal_px"),
    (stereors.disparity_to_depth, (F32, RIG, 0.07), {}, TypeError, "baseline"),
    (stereors.disparity_to_depth, (F32, "428", 0.07), {}, TypeError, "focal_px"),
    (stereors.disparity_to_depth, (F32.astype(np.float64), 428.0, 0.07), {}, TypeError, "disparity"),
    (stereors.disparity_to_depth, (F32[None], 428.0, 0.07), {}, TypeError, "disparity"),
    (stereors.disparity_to_depth, (F32.astype(np.int16), 428.0, 0.07), {}, ValueError, "scale"),
    (stereors.disparity_to_depth, (F32, 428.0, 0.07), {"scale": 0}, ValueError, "scale"),
    (stereors.disparity_to_depth, (F32, 428.0, 0.07), {"invalid": "x"}, TypeError, "invalid"),
    # reproject_image_to_3d
    (stereors.reproject_image_to_3d, (F32, np.eye(3)), {}, ValueError, "Q"),
    (stereors.reproject_image_to_3d, (F32, "Q"), {}, TypeError, "Q"),
    (stereors.reproject_image_to_3d, (F32, [["a"] * 4] * 4), {}, TypeError, "Q"),
    (stereors.reproject_image_to_3d, (F32.astype(np.float64), np.eye(4)), {}, TypeError, "disparity"),
    (stereors.reproject_image_to_3d, (np.zeros((0, 4), np.float32), np.eye(4)), {}, ValueError, "disparity"),
    (stereors.reproject_image_to_3d, (F32, np.eye(4)), {"handle_missing_values": 1}, TypeError, "handle_missing"),
    # sobel_edges
    (stereors.sobel_edges, (F32,), {}, TypeError, "image"),
    (stereors.sobel_edges, (np.zeros((4, 4, 2), np.uint8),), {}, TypeError, "image"),
    (stereors.sobel_edges, (U8,), {"threshold": -0.1}, ValueError, "threshold"),
    (stereors.sobel_edges, (U8,), {"threshold": float("nan")}, ValueError, "threshold"),
    (stereors.sobel_edges, (U8,), {"threshold": "auto"}, TypeError, "threshold"),
    # edge_depth
    (stereors.edge_depth, (F32, F32 > 0), {"far": float("nan")}, ValueError, "far"),
    (stereors.edge_depth, (F32, (F32 > 0)[:, :5]), {}, ValueError, "same shape"),
    (stereors.edge_depth, (F32, F32), {}, TypeError, "edges"),
    (stereors.edge_depth, (F32, (F32 > 0).astype(np.int8)), {}, TypeError, "edges"),
    (stereors.edge_depth, (U8, F32 > 0), {}, TypeError, "depth"),
    # grid_reduce
    (stereors.grid_reduce, (F32, 21, 5), {}, ValueError, "rows"),
    (stereors.grid_reduce, (F32, 5, 31), {}, ValueError, "cols"),
    (stereors.grid_reduce, (F32, 0, 5), {}, ValueError, "rows"),
    (stereors.grid_reduce, (F32, 5, -1), {}, ValueError, "cols"),
    (stereors.grid_reduce, (F32, 5.0, 5), {}, TypeError, "rows"),
    (stereors.grid_reduce, (F32, 5, 5), {"reduce": "median"}, ValueError, "reduce"),
    (stereors.grid_reduce, (F32, 5, 5), {"reduce": min}, TypeError, "reduce"),
    (stereors.grid_reduce, (U8, 5, 5), {}, TypeError, "values"),
    (stereors.grid_reduce, (np.ones((2, 3, 4)), 1, 1), {}, TypeError, "values"),
    # fuse_occupancy
    (stereors.fuse_occupancy, (np.zeros((3, 3), np.int16), np.zeros((3, 3), np.int8)), {}, TypeError, "lidar"),
    (stereors.fuse_occupancy, (np.zeros((3, 3), np.int8), np.zeros((3, 4), np.int8)), {}, ValueError, "same shape"),
    (stereors.fuse_occupancy, (np.full((3, 3), 101, np.int8), np.zeros((3, 3), np.int8)), {}, ValueError, "lidar"),
    (stereors.fuse_occupancy, (np.zeros((3, 3), np.int8), np.full((3, 3), -2, np.int8)), {}, ValueError, "camera"),
    (
        stereors.fuse_occupancy,
        (np.zeros((3, 3), np.int8),) * 2,
        {"occupied_thresh": 1.5},
        ValueError,
        "occupied_thresh",
    ),
    (stereors.fuse_occupancy, (np.zeros((3, 3), np.int8),) * 2, {"free_thresh": 0.9}, ValueError, "free_thresh"),
    (stereors.fuse_occupancy, (np.zeros((3, 3), np.int8),) * 2, {"free_thresh": None}, TypeError, "free_thresh"),
]


@pytest.mark.parametrize(
    ("func", "args", "kwargs", "exc", "needle"),
    CASES,
    ids=[f"{c[0].__name__}-{i}" for i, c in enumerate(CASES)],
)
def test_bad_argument_raises_naming_it(func, args, kwargs, exc, needle):
    with pytest.raises(exc, match=needle):
        func(*args, **kwargs)


def test_value_errors_are_stereo_errors_when_the_kernel_rejects():
    # Kernel-side checks raise stereors.StereoError, a ValueError subclass.
    assert issubclass(stereors.StereoError, ValueError)
    from stereors import _core

    with pytest.raises(stereors.StereoError, match="block_size"):
        _core.sad_disparity(U8, U8, 4, 4, 0, False)
    with pytest.raises(stereors.StereoError, match="reduce"):
        _core.grid_reduce(F32, 2, 2, "median")
    with pytest.raises(stereors.StereoError, match="lidar"):
        _core.fuse_occupancy(np.full((2, 2), 101, np.int8), np.zeros((2, 2), np.int8), 0.65, 0.196)


def test_search_wider_than_the_image_is_all_invalid_not_an_error():
    d = stereors.sad_disparity(U8, U8, num_disparities=64, block_size=5)
    assert d.shape == U8.shape and np.isnan(d).all()


def test_byte_swapped_input_is_read_correctly():
    z = np.array([[2.0, 4.0]], dtype=">f4")
    np.testing.assert_array_equal(stereors.disparity_to_depth(z, 10.0, 1.0), [[5.0, 2.5]])
